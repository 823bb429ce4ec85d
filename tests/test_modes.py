"""The two modes: CS184's quirks show where they should, and physical mode agrees with Mitsuba 3
(`scalar_rgb`, `path`, max_depth = m + 1) on the same scenes, block by block."""

from __future__ import annotations

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.camera import Camera

from support.paths import SCENES
from support.stats import assert_z, mean_se, path_samples, z_scores

N_WAVEFRONT = 24000


def test_cs184_area_light_quirk_brightens_the_image(cbox):
    """Spec 4.1: CS184's area-light pdf is too small by `dist`, so its direct light is brighter
    than the physical one by a clear margin (the README's quirk table quotes the ratio)."""
    floor = np.mgrid[150:330, 0:60].reshape(2, -1)  # the floor in front of the spheres (rows from the bottom)
    cs = path_samples(cbox, N_WAVEFRONT, seed=52, max_ray_depth=1, pixels=(floor[0], floor[1]))
    ph = path_samples(
        cbox, N_WAVEFRONT, seed=53, max_ray_depth=1, mode="physical", pixels=(floor[0], floor[1])
    )
    assert np.all(z_scores(cs, ph) > 8)
    assert np.all(mean_se(cs)[0] > 1.3 * mean_se(ph)[0])


def test_physical_mode_agrees_with_mitsuba(cbox):
    mi = pytest.importorskip("mitsuba")
    from gi_pathtracer.interop import mitsuba as gm

    m, w, h, reps, spp = 5, 96, 72, 24, 8
    view = Camera.cs184(cbox, 480, 360)  # the course's 480 x 360 view, at a fifth of the resolution
    cam = Camera(view.position, view.c2w, view.hfov, view.vfov, w, h, view.znear, view.zfar)
    ours, theirs = [], []
    for r in range(reps):
        theirs.append(gm.render(cbox, cam, max_depth=m, spp=spp, seed=100 + r))
        res = gp.render(
            cbox,
            spp=spp,
            max_depth=m,
            mode="physical",
            adaptive=(spp, 0.0),
            seed=200 + r,
            resolution=(w, h),
            threads=1,
            camera=cam,
        )
        ours.append(res.image)
    ours, theirs = np.array(ours, np.float64), np.array(theirs, np.float64)
    assert mi.variant() == "scalar_rgb"
    # Per-channel mean radiance within 2 percent...
    mo, mt = ours.mean(axis=(0, 1, 2)), theirs.mean(axis=(0, 1, 2))
    np.testing.assert_allclose(mo, mt, rtol=0.02)

    # ... and 8 x 8-pixel blocks agree by a z-test on the replicate-to-replicate scatter.
    def blocks(x):
        return x.reshape(reps, h // 8, 8, w // 8, 8, 3).mean(axis=(2, 4)).reshape(reps, -1, 3)

    bo, bt = blocks(ours), blocks(theirs)
    # Blocks outside the open box are black in every replicate of both: equal, with no scatter.
    constant = (bo.std(axis=0) == 0) & (bt.std(axis=0) == 0)
    np.testing.assert_array_equal(bo[0][constant], bt[0][constant])
    assert (~constant).sum() > 0.9 * constant.size
    assert_z(z_scores(bo, bt)[~constant], "per-block physical vs Mitsuba")


def test_mirror_and_glass_agree_with_mitsuba():
    pytest.importorskip("mitsuba")
    from gi_pathtracer.interop import mitsuba as gm

    scene = gp.load_scene(SCENES / "cbox_mirror_glass.dae")
    m, w, h, reps, spp = 6, 96, 72, 24, 8
    view = Camera.cs184(scene, 480, 360)
    cam = Camera(view.position, view.c2w, view.hfov, view.vfov, w, h, view.znear, view.zfar)
    theirs = np.array(
        [gm.render(scene, cam, max_depth=m, spp=spp, seed=300 + r) for r in range(reps)], np.float64
    )
    ours = np.array(
        [
            gp.render(
                scene,
                spp=spp,
                max_depth=m,
                mode="physical",
                adaptive=(spp, 0.0),
                seed=400 + r,
                resolution=(w, h),
                threads=1,
                camera=cam,
            ).image
            for r in range(reps)
        ],
        np.float64,
    )

    # Caustics through the glass make the per-pixel noise heavy-tailed: compare 12 x 12 blocks.
    def blocks(x):
        return x.reshape(reps, h // 12, 12, w // 12, 12, 3).mean(axis=(2, 4)).reshape(reps, -1, 3)

    bo, bt = blocks(ours), blocks(theirs)
    assert_z(z_scores(bo.mean(axis=1), bt.mean(axis=1)), "mirror+glass image mean vs Mitsuba")
    assert_z(z_scores(bo, bt).ravel(), "mirror+glass per-block vs Mitsuba")
