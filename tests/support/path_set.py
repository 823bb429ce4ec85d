"""A stored set of real path contributions, heavy-tailed, for `test_stats`'s false-alarm tests.

Two sets of 2^16 per-path radiance values (illuminance, float32), rendered once:

* ``furnace_light_m1``: the physical-mode furnace (walls of albedo 0.5 emitting 1) at m = 1 with
  plain light sampling of the walls: a wall sampled from a point near the edge it shares with
  another has a 1/r^2 weight, the heavy tail for which the self-test dropped this case;
* ``cbox_m5``: camera paths of the project's Cornell box (``cbox_spheres.dae``), cs184 mode, -m 5
  -l 1, through random pixels of its 480 x 360 view (the lamp's constant 10 among them).

The tests resample them (the empirical distribution is then the null, its mean the truth), so
these files never change what they test. Regenerate (from tests/)::

    python -m support.path_set --write
"""

from __future__ import annotations

import sys

import numpy as np

from .paths import SCENES, TESTS

PATH_SET = TESTS / "data" / "path_contributions.npz"
N = 1 << 16


def render_sets() -> dict[str, np.ndarray]:
    import gi_pathtracer as gp
    from gi_pathtracer.sampling import illum
    from gi_pathtracer.selftest.estimator import furnace
    from gi_pathtracer.teaching import path_samples

    furnace_L = furnace(N, 77, "physical", 1, direct_hemisphere_sample=False, mis=False)
    scene = gp.load_scene(SCENES / "cbox_spheres.dae")
    cbox_L = path_samples(scene, N, 78, max_ray_depth=5, ns_area_light=1)
    return {
        "furnace_light_m1": illum(furnace_L.astype(np.float32)),
        "cbox_m5": illum(cbox_L.astype(np.float32)),
    }


def load() -> dict[str, np.ndarray]:
    with np.load(PATH_SET) as z:
        return {k: z[k].astype(np.float64) for k in z.files}


if __name__ == "__main__":
    if "--write" not in sys.argv:
        sys.exit("usage (from tests/): python -m support.path_set --write")
    sets = render_sets()
    np.savez_compressed(PATH_SET, **sets)
    for k, v in sets.items():
        print(k, v.size, float(v.mean()), float(v.max()), float(((v - v.mean()) ** 4).mean() / v.var() ** 2))
