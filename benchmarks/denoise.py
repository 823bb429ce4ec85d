"""The denoiser's worth: RMSE against a high-spp reference of a denoised N-spp render against a raw
render given the same wall time (render + denoise), on two scenes; and the denoiser's own time at
480 x 360 and 3840 x 2160.

``python -m benchmarks.denoise [--quick]`` prints a table and JSON. The equal-time raw spp is
measured, not assumed: the raw render's spp is the denoised run's total time divided by the time
per spp of the same render.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from .common import ROOT, camera

SCENES = ("CBspheres_lambertian.dae", "cbox_mirror_glass.dae")


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a, np.float64) - b) ** 2)))


def rmse_display(a, b) -> float:
    """RMSE of the displayed values (CS184's tone map, before 8-bit rounding): the lamp's HDR edge
    pixels, which a blur moves by tens of units, no longer outweigh the whole image."""

    def shown(x):
        return np.clip((np.maximum(np.asarray(x, np.float64), 0) * np.sqrt(2.0)) ** (1 / 2.2), 0, 1)

    return rmse(shown(a), shown(b))


def equal_time(scene_file: str, w: int, h: int, spp: int, ref_spp: int, seed: int = 1) -> dict:
    import gi_pathtracer as gp

    scene = gp.load_scene(os.path.join(ROOT, "scenes", scene_file))
    cam = camera(scene, w, h)
    kw = dict(camera=cam, resolution=(w, h), max_depth=5, light_samples=4, adaptive=(32, 0.0), threads=2)
    ref = gp.render(scene, spp=ref_spp, seed=seed + 100, **kw).image
    gp.render(scene, spp=1, seed=0, **kw)  # warm-up
    t0 = time.perf_counter()
    noisy = gp.render(scene, spp=spp, seed=seed, aovs=("albedo", "normal"), **kw)
    t_render = time.perf_counter() - t0
    t0 = time.perf_counter()
    den = gp.denoise(noisy)
    t_denoise = time.perf_counter() - t0
    raw_spp = max(spp, round(spp * (t_render + t_denoise) / t_render))
    t0 = time.perf_counter()
    raw = gp.render(scene, spp=raw_spp, seed=seed + 1, **kw)
    t_raw = time.perf_counter() - t0
    return {
        "scene": scene_file,
        "size": f"{w}x{h}",
        "denoised_spp": spp,
        "denoised_seconds": round(t_render + t_denoise, 3),
        "denoiser_seconds": round(t_denoise, 3),
        "rmse_denoised": rmse(den, ref),
        "raw_spp_equal_time": raw_spp,
        "raw_seconds": round(t_raw, 3),
        "rmse_raw": rmse(raw.image, ref),
        "rmse_noisy_input": rmse(noisy.image, ref),
        "gain": rmse(raw.image, ref) / max(rmse(den, ref), 1e-12),
        "display_rmse_denoised": rmse_display(den, ref),
        "display_rmse_raw": rmse_display(raw.image, ref),
        "display_gain": rmse_display(raw.image, ref) / max(rmse_display(den, ref), 1e-12),
    }


def denoiser_time(w: int, h: int, reps: int = 3) -> float:
    """Seconds OIDN takes on a w x h image with albedo and normal (median of `reps`)."""
    import pyoidn

    rng = np.random.default_rng(0)
    color = rng.random((h, w, 3), dtype=np.float32)
    albedo = rng.random((h, w, 3), dtype=np.float32)
    normal = (rng.random((h, w, 3), dtype=np.float32) * 2 - 1).astype(np.float32)
    pyoidn.denoise(color[:64, :64].copy(), albedo[:64, :64].copy(), normal[:64, :64].copy(), hdr=True)
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        pyoidn.denoise(color, albedo, normal, hdr=True)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="small images and reference (a smoke run)")
    ap.add_argument("--json", help="write the results here")
    a = ap.parse_args()
    w, h, spp, ref_spp = (80, 60, 4, 64) if a.quick else (160, 120, 8, 1024)
    rows = [equal_time(s, w, h, spp, ref_spp) for s in SCENES]
    sizes = [(480, 360)] + ([] if a.quick else [(3840, 2160)])
    oidn = {f"{sw}x{sh}": round(denoiser_time(sw, sh, 1 if a.quick else 3), 3) for sw, sh in sizes}
    head = (
        "scene",
        "den spp",
        "time s",
        "RMSE den",
        "raw spp",
        "RMSE raw",
        "gain",
        "disp den",
        "disp raw",
        "disp gain",
    )
    print(f"{head[0]:28} " + " ".join(f"{x:>9}" for x in head[1:]))
    for r in rows:
        print(
            f"{r['scene']:28} {r['denoised_spp']:9d} {r['denoised_seconds']:9.2f} {r['rmse_denoised']:9.4f} "
            f"{r['raw_spp_equal_time']:9d} {r['rmse_raw']:9.4f} {r['gain']:9.2f} "
            f"{r['display_rmse_denoised']:9.4f} {r['display_rmse_raw']:9.4f} {r['display_gain']:9.2f}"
        )
    print("OIDN time (albedo + normal, 2 cores):", ", ".join(f"{k}: {v:.3f} s" for k, v in oidn.items()))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"equal_time": rows, "oidn_seconds": oidn}, fh, indent=1)


if __name__ == "__main__":
    main()
