"""Equal quality: the time each renderer needs to reach one RMSE against a high-spp reference,
both in ``--physical`` mode on the same scene, view and depth.

gi_pathtracer renders with ``--physical --mis -l 1`` (one light sample and one BSDF sample per
vertex, combined by the power heuristic, as Mitsuba's ``path`` integrator does), with each of
its samplers (``sobol``, ``independent``); Mitsuba 3 with each of its samplers (``independent``,
its default, and the low-discrepancy ``ldsampler``, ``multijitter`` and ``orthogonal``) in each
variant that runs here (``scalar_rgb``, ``llvm_ad_rgb``). The reference is Mitsuba's own
high-spp image (``llvm_ad_rgb`` if it runs, else ``scalar_rgb``) with a seed of its own; our
agreement with Mitsuba in expectation is a test (tests/test_modes.py).

Each renderer gets a curve: mean MSE and mean seconds over a few seeds at each spp of
4, 16, 64, 256. For independent samples ``MSE x time`` is constant, but randomized quasi-Monte
Carlo converges faster than 1/N, so no single constant compares them; instead the *target* is
the MSE Mitsuba ``scalar_rgb`` with its default sampler reaches at 64 spp, and each curve's time
to that MSE is interpolated in log-log between its two neighbouring points (extrapolated from
the nearest segment, and flagged, if the target lies outside the curve). A ratio above 1 means
we need more time than that peer. The reference's own noise adds the same small term to every
MSE (about 1/32 of the target's with a 2048-spp reference).
"""

from __future__ import annotations

import math
import os
import tempfile

import numpy as np

from .common import SCENE, camera
from .peers import mitsuba

OUR_SAMPLERS = ("sobol", "independent")
MITSUBA_SAMPLERS = ("independent", "ldsampler", "multijitter", "orthogonal")
VARIANTS = ("scalar_rgb", "llvm_ad_rgb")
SPP = (4, 16, 64, 256)
TARGET_SPP = 64  # the target is Mitsuba scalar_rgb independent's MSE at this spp


def mse(img: np.ndarray, ref: np.ndarray) -> float:
    return float(np.mean((np.asarray(img, np.float64) - ref) ** 2))


def repeats_at(spp: int) -> int:
    """Renders averaged per point: the MSE of one low-spp render moves by +-25 % with the seed."""
    return 3 if spp <= 16 else 2 if spp <= 64 else 1


def curve(points: list[dict]) -> list[dict]:
    """Mean seconds and MSE per spp of a list of single renders ``{spp, seconds, mse}``."""
    out = []
    for n in sorted({p["spp"] for p in points}):
        at = [p for p in points if p["spp"] == n]
        m = float(np.mean([p["mse"] for p in at]))
        out.append({"spp": n, "seconds": float(np.mean([p["seconds"] for p in at])), "mse": m})
    for p in out:
        p["rmse"] = math.sqrt(max(p["mse"], 0.0))
    return out


def time_to(points: list[dict], target: float) -> tuple[float, bool]:
    """Seconds for the curve `points` (sorted by spp) to reach MSE `target`, interpolated in
    log-log between the neighbouring points; and whether it had to be extrapolated."""
    pts = [p for p in points if p["mse"] > 0]
    if len(pts) < 2:
        raise ValueError("a curve needs two points with a positive MSE")
    lx = [math.log(p["mse"]) for p in pts]
    ly = [math.log(p["seconds"]) for p in pts]
    lt = math.log(target)
    inside = min(lx) <= lt <= max(lx)
    # the segment whose MSE range holds the target, else the nearest end segment
    k = next((i for i in range(len(pts) - 1) if min(lx[i], lx[i + 1]) <= lt <= max(lx[i], lx[i + 1])), None)
    if k is None:
        k = 0 if lt > max(lx) else len(pts) - 2
    if lx[k + 1] == lx[k]:
        return math.exp(ly[k]), not inside
    slope = (ly[k + 1] - ly[k]) / (lx[k + 1] - lx[k])
    return math.exp(ly[k] + slope * (lt - lx[k])), not inside


def equal_quality(
    width: int = 160,
    height: int = 120,
    max_depth: int = 5,
    spp=SPP,
    ref_spp: int = 4096,
    target_spp: int = TARGET_SPP,
    threads: int = 2,
    mitsuba_samplers=MITSUBA_SAMPLERS,
) -> dict:
    import gi_pathtracer as gp

    scene = gp.load_scene(SCENE)
    cam = camera(scene, width, height)
    runs = [n for n in spp for _ in range(repeats_at(n))]
    out: dict = {"resolution": [width, height], "max_depth": max_depth, "ref_spp": ref_spp, "spp": list(spp)}
    with tempfile.TemporaryDirectory() as tmp:
        ref_file = os.path.join(tmp, "ref.npz")
        ref = None
        for variant in ("llvm_ad_rgb", "scalar_rgb"):
            r = mitsuba(variant, SCENE, [ref_spp], width, height, max_depth, seed=7777, save=ref_file)
            if "error" not in r:
                ref = np.load(ref_file)["run0"].astype(np.float64)
                out["reference"] = {"variant": variant, "seconds": r["runs"][0]["seconds"]}
                break
            out.setdefault("reference_errors", {})[variant] = r["error"]
        if ref is None:
            out["error"] = "no Mitsuba variant could render the reference"
            return out

        def ours(n: int, seed: int, sampler: str) -> dict:
            r = gp.render(
                scene,
                spp=n,
                light_samples=1,
                max_depth=max_depth,
                resolution=(width, height),
                camera=cam,
                threads=threads,
                mode="physical",
                mis=True,
                adaptive=(n, 0.0),
                seed=seed,
                sampler=sampler,
            )
            return {"spp": n, "seconds": r.stats.seconds, "mse": mse(r.image, ref)}

        ours(1, 0, "sobol")  # warm-up: imports, first-call costs
        curves: dict = {}
        for sampler in OUR_SAMPLERS:
            curves[f"ours {sampler}"] = curve([ours(n, 100 + i, sampler) for i, n in enumerate(runs)])
        for variant in VARIANTS:
            for sampler in mitsuba_samplers:
                f = os.path.join(tmp, f"{variant}-{sampler}.npz")
                r = mitsuba(variant, SCENE, runs, width, height, max_depth, seed=300, save=f, sampler=sampler)
                if "error" in r:
                    out.setdefault("errors", {})[f"{variant} {sampler}"] = r["error"]
                    continue
                imgs = np.load(f)
                pts = [
                    {"spp": run["spp"], "seconds": run["seconds"], "mse": mse(imgs[f"run{i}"], ref)}
                    for i, run in enumerate(r["runs"])
                ]
                curves[f"{variant} {sampler}"] = curve(pts)
    out["curves"] = curves
    base = curves.get("scalar_rgb independent")
    if base is None:
        out["error"] = "Mitsuba scalar_rgb did not run: no target"
        return out
    target = next(p["mse"] for p in base if p["spp"] == target_spp)
    source = f"scalar_rgb independent {target_spp} spp"
    out["target"] = {"mse": target, "rmse": math.sqrt(target), "from": source}
    times = {}
    for name, pts in curves.items():
        t, extrapolated = time_to(pts, target)
        times[name] = {"seconds": t, "extrapolated": extrapolated}
    out["time_to_target"] = times
    ours_best = min(OUR_SAMPLERS, key=lambda s: times[f"ours {s}"]["seconds"])
    out["ours_best"] = ours_best
    ratios = {}
    for name, t in times.items():
        if not name.startswith("ours"):
            ratios[name] = times[f"ours {ours_best}"]["seconds"] / t["seconds"]
            ratios[f"{name} (ours independent)"] = times["ours independent"]["seconds"] / t["seconds"]
    out["ratios"] = ratios  # > 1: we need that many times the peer's time to reach the target
    for variant in VARIANTS:
        mine = {k: v for k, v in times.items() if k.startswith(variant)}
        if mine:
            best = min(mine, key=lambda k: mine[k]["seconds"])
            out[f"best_{variant}"] = {"sampler": best.split(" ", 1)[1], "ratio": ratios[best]}
    return out
