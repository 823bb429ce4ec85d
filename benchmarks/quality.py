"""Equal quality: RMSE against a high-spp reference as a function of render time, both renderers
in ``--physical`` mode on the same scene, view and depth.

gi_pathtracer renders with ``--physical --mis -l 1`` (one light sample and one BSDF sample per
vertex, combined by the power heuristic, as Mitsuba's ``path`` integrator does). The reference
is Mitsuba's own high-spp image (``llvm_ad_rgb`` if it runs, else ``scalar_rgb``) with a seed of
its own; our agreement with Mitsuba in expectation is a test (tests/test_modes.py).

For Monte Carlo, ``MSE x time`` tends to a constant c (the inverse efficiency) as spp grows, so
the time to reach any RMSE r is ``c / r^2``: the ratio of two renderers' constants is the ratio
of their times to equal RMSE. Per-pixel errors here are heavy-tailed (a bright lamp, many
bounces): one render's MSE moves by +-25 % with the seed, so c is the mean of ``MSE x time`` over
`repeats` renders at `fit_spp` with different seeds, for each renderer. The reference's own noise
(4096 spp) adds about 3 % to the MSE of a 128-spp image, alike for both. The RMSE-vs-time curve
(one render per spp) is reported alongside.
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
    """Mean of ``RMSE^2 x seconds`` over renders at the same spp."""
    return float(np.mean([p["rmse"] ** 2 * p["seconds"] for p in points]))


def equal_quality(
    width: int = 160,
    height: int = 120,
    max_depth: int = 5,
    spp=(4, 16, 64, 256),
    ref_spp: int = 4096,
    fit_spp: int = 128,
    repeats: int = 4,
    threads: int = 2,
) -> dict:
    import gi_pathtracer as gp

    scene = gp.load_scene(SCENE)
    cam = camera(scene, width, height)
    out: dict = {
        "resolution": [width, height],
        "max_depth": max_depth,
        "ref_spp": ref_spp,
        "fit_spp": fit_spp,
        "repeats": repeats,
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

        def ours(n: int, seed: int) -> dict:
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
            )
            return {"spp": n, "seconds": r.stats.seconds, "rmse": rmse(r.image, ref)}

        ours(1, 0)  # warm-up: imports, first-call costs
        fit = [ours(fit_spp, 500 + i) for i in range(repeats)]
        out["ours"] = {
            "points": [ours(n, 100 + i) for i, n in enumerate(spp)],
            "fit": fit,
            "efficiency": efficiency(fit),
        }

        for variant in ("scalar_rgb", "llvm_ad_rgb"):
            f = os.path.join(tmp, f"{variant}.npz")
            runs = list(spp) + [fit_spp] * repeats
            r = mitsuba(variant, SCENE, runs, width, height, max_depth, seed=300, save=f)
            if "error" in r:
                out[variant] = {"error": r["error"]}
                continue
            imgs = np.load(f)
            pts = [
                {"spp": run["spp"], "seconds": run["seconds"], "rmse": rmse(imgs[f"run{i}"], ref)}
                for i, run in enumerate(r["runs"])
            ]
            eff = efficiency(pts[len(spp) :])
            out[variant] = {
                "points": pts[: len(spp)],
                "fit": pts[len(spp) :],
                "efficiency": eff,
                # > 1: we need that many times Mitsuba's time to reach the same RMSE
                "time_ratio_ours_over_mitsuba": out["ours"]["efficiency"] / eff,
            }
    return out
