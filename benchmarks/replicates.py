"""What the replicate design costs and whether its standard errors are right.

Per-pixel standard errors under the default sampler need independent replicates
(`gi_pathtracer.replicates`: 8 independently scrambled interleaved sequences per pixel). This
measures, on the course's Cornell box (CBspheres_lambertian, the course's view):

* the RMSE of today's Sobol' sampler (one sequence per pixel), of the replicate design and of
  the independent sampler at each spp (16 and 64 by default). All three are unbiased, so a
  pixel's MSE is its variance across seeds: the RMSE is ``sqrt(mean over pixels of the
  across-seed variance)``, with `seeds` renders per design;
* the standard error each run reports (the ``stderr`` AOV, replicate design, for both
  samplers) against the spread across seeds: ``sqrt(mean SE^2) / sqrt(mean variance)``, which
  should be 1 (the film's per-sample ``sum_illum_sq`` estimate, shown for contrast, is not,
  under Sobol').

Run: ``python -m benchmarks.replicates [--quick]``; it writes and prints its JSON.
"""

from __future__ import annotations

import numpy as np

from .common import SCENE, camera, seeded_args, write_results

DESIGNS = (
    ("sobol", dict(sampler="sobol")),  # today's default: one sequence per pixel
    ("sobol replicates", dict(sampler="sobol", aovs=("stderr",))),
    ("independent", dict(sampler="independent", aovs=("stderr",))),
)


def per_sample_se(film) -> np.ndarray:
    """The film's per-sample (CS184) SE of each pixel's illuminance, top row first."""
    n = film.count.astype(np.float64)
    var = np.maximum(film.sum_illum_sq - film.sum_illum**2 / n, 0) / np.maximum(n - 1, 1)
    return np.sqrt(var / n)[::-1]


def measure(
    scene_path: str, spp=(16, 64), seeds: int = 16, width: int = 64, height: int = 48, threads: int = 2
) -> dict:
    """RMSE of each design and the ratio of reported SE to the spread across seeds (module doc)."""
    import gi_pathtracer as gp
    from gi_pathtracer.sampling import illum

    scene = gp.load_scene(scene_path)
    cam = camera(scene, width, height)
    rows = []
    for n in spp:
        row: dict = {"spp": n, "seeds": seeds}
        for label, kw in DESIGNS:
            imgs, se2, se2_sample = [], [], []
            for seed in range(seeds):
                r = gp.render(
                    scene,
                    spp=n,
                    max_depth=5,
                    light_samples=1,
                    resolution=(width, height),
                    camera=cam,
                    adaptive=(n, 0.0),
                    seed=1000 + seed,
                    threads=threads,
                    **kw,
                )
                imgs.append(r.image.astype(np.float64))
                se2_sample.append(per_sample_se(r.film) ** 2)
                if "stderr" in r.aovs:
                    se2.append(r.aovs["stderr"].astype(np.float64) ** 2)
            imgs = np.stack(imgs)
            var = imgs.var(axis=0, ddof=1)  # (H, W, 3) across seeds: the MSE of an unbiased render
            entry = {"rmse": float(np.sqrt(var.mean()))}
            var_y = illum(imgs.astype(np.float32)).astype(np.float64).var(axis=0, ddof=1)
            entry["per_sample_se_ratio"] = float(np.sqrt(np.mean(se2_sample) / var_y.mean()))
            if se2:
                entry["stderr_ratio"] = float(np.sqrt(np.mean(se2) / var.mean()))
            row[label] = entry
        row["replicate_rmse_cost"] = row["sobol replicates"]["rmse"] / row["sobol"]["rmse"] - 1
        rows.append(row)
    return {"scene": scene_path, "resolution": [width, height], "max_depth": 5, "rows": rows}


def main() -> None:
    a = seeded_args(__doc__, "replicates", 16)
    if a.quick:
        out = measure(SCENE, spp=(8,), seeds=3, width=16, height=12)
    else:
        out = measure(SCENE, seeds=a.seeds)
    write_results(out, a.json)


if __name__ == "__main__":
    main()
