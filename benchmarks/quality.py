"""Equal quality: the time each renderer needs to reach one RMSE against a high-spp reference,
both in ``--physical`` mode on the same scene, view and depth.

gi_pathtracer renders with ``--physical --mis -l 1`` (one light sample and one BSDF sample per
vertex, combined by the power heuristic, as Mitsuba's ``path`` integrator does), with each of
its samplers (``sobol``, ``independent``); Mitsuba 3 with each of its samplers (``independent``,
its default, and the low-discrepancy ``ldsampler``, ``multijitter`` and ``orthogonal``) in each
variant that runs here (``scalar_rgb``, ``llvm_ad_rgb``). The reference is Mitsuba's own
high-spp image (``llvm_ad_rgb`` if it runs, else ``scalar_rgb``) with a seed of its own; our
agreement with Mitsuba in expectation is a test (tests/test_modes.py).

Each renderer gets a curve: at each spp of 4, 16, 64, 256, three renders with different seeds,
their mean MSE and the fastest one's seconds (the same work each, so the fastest of 3 is the
time on a quiet machine). Ours run in a process of their own per sampler, once with the compiled
kernels (`gi_pathtracer.kernels`, the default) and once without (``GI_PATHTRACER_KERNELS=0``:
the NumPy expressions), the curves ``ours <sampler>`` and ``ours <sampler> (NumPy)``; the ratios
use the default build. For independent samples ``MSE x time`` is constant, but randomized
quasi-Monte Carlo converges faster than 1/N, so no single constant compares them; instead the *target*
is the MSE Mitsuba ``scalar_rgb`` with its default sampler reaches at 64 spp, and each curve's
time to that MSE is interpolated in log-log between its two neighbouring points (extrapolated
from the nearest segment, and flagged, if the target lies outside the curve). A ratio above 1
means we need more time than that peer. The reference's own noise adds the same small term to
every MSE (about 1/32 of the target's with a 2048-spp reference).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile

import numpy as np

from .common import SCENE, camera, run_json
from .peers import mitsuba

OUR_SAMPLERS = ("sobol", "independent")
#: Our builds: the compiled kernels (the default) and the NumPy expressions (``GI_PATHTRACER_KERNELS``).
OUR_BUILDS = {"": "1", " (NumPy)": "0"}
MITSUBA_SAMPLERS = ("independent", "ldsampler", "multijitter", "orthogonal")
VARIANTS = ("scalar_rgb", "llvm_ad_rgb")
SPP = (4, 16, 64, 256)
TARGET_SPP = 64  # the target is Mitsuba scalar_rgb independent's MSE at this spp


def mse(img: np.ndarray, ref: np.ndarray) -> float:
    return float(np.mean((np.asarray(img, np.float64) - ref) ** 2))


#: Renders per point: the MSE of one low-spp render moves by +-25 % with the seed; the time is
#: the fastest of them.
REPEATS = 3


def curve(points: list[dict]) -> list[dict]:
    """The fastest seconds and the mean MSE per spp of a list of single renders ``{spp, seconds,
    mse}`` (several seeds per spp)."""
    out = []
    for n in sorted({p["spp"] for p in points}):
        at = [p for p in points if p["spp"] == n]
        m = float(np.mean([p["mse"] for p in at]))
        out.append({"spp": n, "seconds": float(min(p["seconds"] for p in at)), "mse": m, "renders": len(at)})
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


def _add_curve(out: dict, curves: dict, name: str, r: dict, images: str, ref: np.ndarray) -> None:
    """Curve `name` from a renderer's subprocess result `r` (its runs' spp and seconds) and the
    images it saved to `images` (``run<i>``), or its error in ``out["errors"]``."""
    if "error" in r:
        out.setdefault("errors", {})[name] = r["error"]
        return
    imgs = np.load(images)
    pts = [
        {"spp": run["spp"], "seconds": run["seconds"], "mse": mse(imgs[f"run{i}"], ref)}
        for i, run in enumerate(r["runs"])
    ]
    curves[name] = curve(pts)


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
    runs = [n for n in spp for _ in range(REPEATS)]
    out: dict = {
        "resolution": [width, height],
        "max_depth": max_depth,
        "ref_spp": ref_spp,
        "spp": list(spp),
        "target_spp": target_spp,
    }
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

        curves: dict = {}
        for sampler in OUR_SAMPLERS:
            for suffix, kernels_env in OUR_BUILDS.items():
                f = os.path.join(tmp, f"ours-{sampler}{kernels_env}.npz")
                args = [sampler, ",".join(map(str, runs)), str(width), str(height), str(max_depth), "100"]
                r = run_json(
                    "quality",
                    [*args, "--threads", str(threads), "--save", f],
                    {"GI_PATHTRACER_KERNELS": kernels_env},
                )
                _add_curve(out, curves, f"ours {sampler}{suffix}", r, f, ref)
        for variant in VARIANTS:
            for sampler in mitsuba_samplers:
                f = os.path.join(tmp, f"{variant}-{sampler}.npz")
                r = mitsuba(variant, SCENE, runs, width, height, max_depth, seed=300, save=f, sampler=sampler)
                _add_curve(out, curves, f"{variant} {sampler}", r, f, ref)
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
            if f"ours {ours_best} (NumPy)" in times:
                ratios[f"{name} (ours NumPy)"] = times[f"ours {ours_best} (NumPy)"]["seconds"] / t["seconds"]
    out["ratios"] = ratios  # > 1: we need that many times the peer's time to reach the target
    for variant in VARIANTS:
        mine = {k: v for k, v in times.items() if k.startswith(variant)}
        if mine:
            best = min(mine, key=lambda k: mine[k]["seconds"])
            out[f"best_{variant}"] = {"sampler": best.split(" ", 1)[1], "ratio": ratios[best]}
    return out


def table(q: dict) -> list[str]:
    """The equal-quality table of one view: per curve, its seconds and RMSE at the target's spp,
    its seconds to the target RMSE and the ratio of our time to equal RMSE to that peer's."""
    if "error" in q:
        return [f"  {q['error']}"]
    at_spp = q.get("target_spp", TARGET_SPP)
    lines = [
        f"  target RMSE {q['target']['rmse']:.4f} ({q['target']['from']}); "
        f"ours: {q['ours_best']} with the compiled kernels",
        f"  {'renderer, sampler':36s} {'s @' + str(at_spp):>8s} {'RMSE @' + str(at_spp):>10s} "
        f"{'s to target':>12s} {'ours / theirs':>14s}",
    ]
    for name, pts in q["curves"].items():
        at = next((p for p in pts if p["spp"] == at_spp), pts[-1])
        tt = q["time_to_target"][name]
        ratio = q["ratios"].get(name)
        flag = "*" if tt["extrapolated"] else " "
        lines.append(
            f"  {name:36s} {at['seconds']:8.2f} {at['rmse']:10.4f} {tt['seconds']:11.2f}{flag}"
            f" {'-' if ratio is None else f'{ratio:.2f}':>14s}"
        )
    lines.append("  (* extrapolated: the target lies outside that curve)")
    return lines


def main() -> None:
    """One of our curves in this process (``python -m benchmarks.quality SAMPLER SPP,SPP,... W H
    DEPTH SEED --save FILE``): each render's seconds as JSON, the images into FILE (``run<i>``).
    `equal_quality` runs it once per sampler and build (``GI_PATHTRACER_KERNELS``)."""
    ap = argparse.ArgumentParser()
    for name in ("sampler", "spp"):
        ap.add_argument(name)
    for name in ("width", "height", "max_depth", "seed"):
        ap.add_argument(name, type=int)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--save", required=True)
    a = ap.parse_args()
    import gi_pathtracer as gp
    from gi_pathtracer import kernels

    scene = gp.load_scene(SCENE)
    cam = camera(scene, a.width, a.height)

    def render(n: int, seed: int):
        return gp.render(
            scene,
            spp=n,
            light_samples=1,
            max_depth=a.max_depth,
            resolution=(a.width, a.height),
            camera=cam,
            threads=a.threads,
            mode="physical",
            mis=True,
            adaptive=(n, 0.0),
            seed=seed,
            sampler=a.sampler,
        )

    kernels.warm_up()  # loaded before the clock, as a render that wants them does (a no-op if =0)
    render(1, 0)  # warm-up: imports, first-call costs
    runs, images = [], {}
    for i, n in enumerate(int(x) for x in a.spp.split(",")):
        r = render(n, a.seed + i)
        runs.append({"spp": n, "seconds": r.stats.seconds})
        images[f"run{i}"] = r.image
    np.savez(a.save, **images)
    print(json.dumps({"sampler": a.sampler, "kernels": kernels.ENABLED, "runs": runs}))


if __name__ == "__main__":
    main()
