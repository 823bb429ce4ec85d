"""Equal quality: RMSE against a high-spp reference as a function of render time, both renderers
in ``--physical`` mode on the same scene, view and depth.

gi_pathtracer renders with ``--physical --mis -l 1`` (one light sample and one BSDF sample per
vertex, combined by the power heuristic, as Mitsuba's ``path`` integrator does). The reference
is Mitsuba's own high-spp image (``llvm_ad_rgb`` if it runs, else ``scalar_rgb``) with a seed of
its own; our agreement with Mitsuba in expectation is a test (tests/test_gi.py).

For Monte Carlo, ``RMSE^2 x time`` tends to a constant (the inverse efficiency) as spp grows, so
the time to reach any RMSE r is ``c / r^2``: the ratio of two renderers' constants is the ratio
of their times to equal RMSE. We fit c on the two highest-spp runs of each renderer (64 and 256
spp by default), where fixed per-render costs matter least; the reference's own noise (4096 spp)
adds at most 1/16 to the MSE of a 256-spp image, alike for both renderers.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

from .common import SCENE, camera
from .peers import mitsuba


def rmse(img: np.ndarray, ref: np.ndarray) -> float:
    return float(np.sqrt(np.mean((np.asarray(img, np.float64) - ref) ** 2)))


def efficiency(points: list[dict]) -> float:
    """``RMSE^2 x seconds`` fitted on the two highest-spp points."""
    top = sorted(points, key=lambda p: p["spp"])[-2:]
    return float(np.mean([p["rmse"] ** 2 * p["seconds"] for p in top]))


def equal_quality(width: int = 160, height: int = 120, max_depth: int = 5, spp=(4, 16, 64, 256),
                  ref_spp: int = 4096, threads: int = 2) -> dict:
    import gi_pathtracer as gp

    scene = gp.load_scene(SCENE)
    cam = camera(scene, width, height)
    out: dict = {"resolution": [width, height], "max_depth": max_depth, "ref_spp": ref_spp}
    with tempfile.TemporaryDirectory() as tmp:
        ref_file = os.path.join(tmp, "ref.npz")
        ref = None
        for variant in ("llvm_ad_rgb", "scalar_rgb"):
            r = mitsuba(variant, SCENE, [ref_spp], width, height, max_depth, seed=7777, save=ref_file)
            if "error" not in r:
                ref = np.load(ref_file)[f"spp{ref_spp}"].astype(np.float64)
                out["reference"] = {"variant": variant, "seconds": r["runs"][0]["seconds"]}
                break
            out.setdefault("reference_errors", {})[variant] = r["error"]
        if ref is None:
            out["error"] = "no Mitsuba variant could render the reference"
            return out

        gp.render(scene, spp=1, max_depth=max_depth, resolution=(width, height), camera=cam, threads=threads,
                  mode="physical", mis=True)  # warm-up: imports, first-call costs
        ours = []
        for i, n in enumerate(spp):
            r = gp.render(scene, spp=n, light_samples=1, max_depth=max_depth, resolution=(width, height), camera=cam,
                          threads=threads, mode="physical", mis=True, adaptive=(n, 0.0), seed=100 + i)
            ours.append({"spp": n, "seconds": r.stats.seconds, "rmse": rmse(r.image, ref)})
        out["ours"] = {"points": ours, "efficiency": efficiency(ours)}

        for variant in ("scalar_rgb", "llvm_ad_rgb"):
            f = os.path.join(tmp, f"{variant}.npz")
            r = mitsuba(variant, SCENE, list(spp), width, height, max_depth, seed=300, save=f)
            if "error" in r:
                out[variant] = {"error": r["error"]}
                continue
            imgs = np.load(f)
            pts = [{"spp": run["spp"], "seconds": run["seconds"], "rmse": rmse(imgs[f"spp{run['spp']}"], ref)}
                   for run in r["runs"]]
            eff = efficiency(pts)
            out[variant] = {"points": pts, "efficiency": eff,
                            # > 1: we need that many times Mitsuba's time to reach the same RMSE
                            "time_ratio_ours_over_mitsuba": out["ours"]["efficiency"] / eff}
    return out
