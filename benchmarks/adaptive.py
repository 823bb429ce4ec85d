"""Adaptive sampling under both samplers: its bias, its cost and its error at one tolerance.

On the course's Cornell box (CBspheres_lambertian, the course's view at `width` x `height`,
``-m 3 -l 2 -s 256 -a 32 0.05``: the course's adaptive batch and tolerance), for the Sobol'
sampler (whose adaptive test uses 8 replicates per pixel, `gi_pathtracer.replicates`) and the
independent one (CS184's per-sample rule), `seeds` adaptive renders each give:

* the **bias** of the image mean: adaptive stopping is a biased rule (a pixel stops when its
  running estimate looks converged, which correlates with the estimate). Measured against
  non-adaptive Sobol' renders of the same spp (`ref_seeds` of them, unbiased) as the mean
  difference of image means over the seeds, relative, with its standard error (Welch);
* the **cost**: mean samples per pixel and seconds per render;
* the **error**: RMSE of the image against the mean of the reference renders (their own noise
  subtracted: ``E (x - ref)^2 = MSE(x) + Var(ref)``).

Run: ``python -m benchmarks.adaptive [--quick] [--seeds N]``; it writes and prints its JSON.
"""

from __future__ import annotations

import math

import numpy as np

from .common import SCENE, camera, seeded_args, write_results


def measure(
    scene_path: str,
    seeds: int = 12,
    ref_seeds: int = 6,
    width: int = 64,
    height: int = 48,
    spp: int = 256,
    adaptive=(32, 0.05),
    threads: int = 2,
) -> dict:
    """Bias, samples per pixel, seconds and RMSE of adaptive renders under both samplers."""
    import gi_pathtracer as gp

    scene = gp.load_scene(scene_path)
    cam = camera(scene, width, height)
    kw = dict(max_depth=3, light_samples=2, resolution=(width, height), camera=cam, threads=threads, spp=spp)
    refs = [
        gp.render(scene, seed=5000 + s, adaptive=(32, 0.0), **kw).image.astype(np.float64)
        for s in range(ref_seeds)
    ]
    refs = np.stack(refs)
    ref = refs.mean(axis=0)
    ref_var = float(refs.var(axis=0, ddof=1).mean() / ref_seeds)  # per-value variance of `ref`
    ref_means = refs.mean(axis=(1, 2, 3))
    out = {"scene": scene_path, "resolution": [width, height], "spp": spp, "adaptive": list(adaptive)}
    out["reference"] = {"seeds": ref_seeds, "image_mean": float(ref_means.mean())}
    for sampler in ("sobol", "independent"):
        means, spps, secs, mses = [], [], [], []
        for s in range(seeds):
            r = gp.render(scene, seed=100 + s, adaptive=adaptive, sampler=sampler, **kw)
            img = r.image.astype(np.float64)
            means.append(img.mean())
            spps.append(float(r.counts.mean()))
            secs.append(r.stats.seconds)
            mses.append(float(np.mean((img - ref) ** 2)) - ref_var)
        means = np.array(means)
        diff = means.mean() - ref_means.mean()
        se = math.sqrt(means.var(ddof=1) / seeds + ref_means.var(ddof=1) / ref_seeds)
        base = ref_means.mean()
        out[sampler] = {
            "seeds": seeds,
            "bias_rel": float(diff / base),
            "bias_rel_se": float(se / base),
            "spp_mean": float(np.mean(spps)),
            "seconds": float(np.mean(secs)),
            "rmse": float(math.sqrt(max(np.mean(mses), 0.0))),
        }
    return out


def main() -> None:
    a = seeded_args(__doc__, "adaptive", 12)
    if a.quick:
        out = measure(SCENE, seeds=2, ref_seeds=2, width=16, height=12, spp=16, adaptive=(8, 0.05))
    else:
        out = measure(SCENE, seeds=a.seeds)
    write_results(out, a.json)


if __name__ == "__main__":
    main()
