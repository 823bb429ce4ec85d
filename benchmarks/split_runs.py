"""What splitting one render across runs costs: merged seeds against merged parts.

A render of N samples per pixel split into two runs, measured on the course's Cornell box
(CBspheres_lambertian, the course's view), for both samplers:

* **seeds**: two runs of N/2 samples with different seeds, merged (``--merge``): each pixel then
  holds two independent sequences;
* **parts**: ``--part 1/2`` and ``--part 2/2`` of one seed, merged: one sequence, and the film
  of the one render bit for bit (checked here on every seed).

All are unbiased, so a pixel's MSE is its variance across seeds; the figure is the ratio of the
mean per-pixel variance to that of one render of N samples. Also the part's extra memory: its
pass sums (bytes per pixel).

Run: ``python -m benchmarks.split_runs [--quick]``; it writes and prints its JSON.
"""

from __future__ import annotations

import numpy as np

from .common import SCENE, camera, seeded_args, write_results


def measure(scene_path: str, spp: int = 32, seeds: int = 16, width: int = 64, height: int = 48) -> dict:
    """Variance ratios of the split designs to one render, per sampler (module doc)."""
    import gi_pathtracer as gp

    scene = gp.load_scene(scene_path)
    kw = dict(
        max_depth=5,
        light_samples=1,
        resolution=(width, height),
        camera=camera(scene, width, height),
        threads=2,
    )
    half = spp // 2
    out: dict = {"scene": scene_path, "spp": spp, "seeds": seeds, "resolution": [width, height]}
    for sampler in ("sobol", "independent"):
        one, by_seeds, by_parts, exact, extra = [], [], [], True, 0
        for s in range(seeds):
            seed = 2000 + 2 * s
            base = dict(kw, sampler=sampler, adaptive=(half, 0.0))
            whole = gp.render(scene, spp=spp, seed=seed, **base)
            a = gp.render(scene, spp=half, seed=seed, **base)
            b = gp.render(scene, spp=half, seed=seed + 1, **base)
            parts = [gp.render(scene, spp=spp, seed=seed, part=(i, 2), **base) for i in (1, 2)]
            joined = gp.merge([p.film for p in parts])
            exact &= bool(
                np.array_equal(joined.sum, whole.film.sum) and np.array_equal(joined.image(), whole.image)
            )
            extra = sum(v.nbytes for v in parts[1].film.passes.values()) / (width * height)
            one.append(whole.image.astype(np.float64))
            by_seeds.append(gp.merge([a.film, b.film]).image().astype(np.float64))
            by_parts.append(joined.image().astype(np.float64))
        var = {
            k: float(np.stack(v).var(axis=0, ddof=1).mean())
            for k, v in (("one", one), ("seeds", by_seeds), ("parts", by_parts))
        }
        out[sampler] = {
            "variance_one": var["one"],
            "seeds_over_one": var["seeds"] / var["one"],
            "parts_over_one": var["parts"] / var["one"],
            "parts_bit_identical": exact,
            "part_pass_bytes_per_pixel": extra,
        }
    return out


def main() -> None:
    a = seeded_args(__doc__, "split_runs", 16)
    out = measure(SCENE, spp=4, seeds=3, width=16, height=12) if a.quick else measure(SCENE, seeds=a.seeds)
    write_results(out, a.json)


if __name__ == "__main__":
    main()
