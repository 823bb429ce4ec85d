"""The two modes: CS184's quirks show where they should, and physical mode agrees with Mitsuba 3
(`scalar_rgb`, `path`, max_depth = m + 1) on the same scenes, block by block."""

from __future__ import annotations

import numpy as np
import pytest

from gi_pathtracer.camera import Camera

from support.stats import assert_images_agree, mean_se, path_samples, physical_renders, z_scores

N_WAVEFRONT = 24000


def test_cs184_area_light_quirk_brightens_the_image(cbox):
    """Spec 4.1: CS184's area-light pdf is too small by `dist`, so its direct light is brighter
    than the physical one by a clear margin (the README's quirk table quotes the ratio)."""
    floor = np.mgrid[150:330, 0:60].reshape(2, -1)  # the floor in front of the spheres (rows from the bottom)
    cs = path_samples(cbox, N_WAVEFRONT, seed=52, max_depth=1, pixels=(floor[0], floor[1]))
    ph = path_samples(cbox, N_WAVEFRONT, seed=53, max_depth=1, mode="physical", pixels=(floor[0], floor[1]))
    assert np.all(z_scores(cs, ph).z > 8)
    assert np.all(mean_se(cs)[0] > 1.3 * mean_se(ph)[0])


def test_physical_mode_agrees_with_mitsuba(cbox):
    """The Cornell box at m = 5, the course's 480 x 360 view at a fifth of the resolution."""
    against_mitsuba("Cornell box, m = 5", cbox, 5, reps=24, camera=view(cbox, 96, 72))


def test_mirror_and_glass_agree_with_mitsuba(load):
    """Caustics through the glass make the per-pixel noise heavy-tailed: 12 x 12 blocks."""
    scene = load("cbox_mirror_glass.dae")
    against_mitsuba("mirror and glass, m = 6", scene, 6, reps=24, block=12, camera=view(scene, 96, 72))


# --------------------------------------------------------------------------------------------
# more physical-mode configurations against Mitsuba 3, block by block (Welch t on replicates,
# Sidak over the blocks: gi_pathtracer.stats)


def view(scene, w=64, h=48):
    v = Camera.cs184(scene, 480, 360)
    return Camera(v.position, v.c2w, v.hfov, v.vfov, w, h, v.znear, v.zfar)


def against_mitsuba(
    name, scene, m, reps=16, spp=8, block=8, only_bounce=False, camera=None, rows=None, **ours
):
    """Replicates of ours (physical, `ours` settings) and of Mitsuba (max_depth m + 1; for
    `only_bounce`, the difference of independent m and m - 1 renders), compared block by block,
    and as a whole (the image mean, or that of `rows`), which must detect a 2 % bias."""
    pytest.importorskip("mitsuba")
    from gi_pathtracer.interop import mitsuba as gm

    cam = camera or view(scene)
    mine = physical_renders(scene, cam, m, reps, spp, 500, accumulate=not only_bounce, **ours)
    theirs = np.array(
        [gm.render(scene, cam, max_depth=m, spp=spp, seed=600 + r) for r in range(reps)], np.float64
    )
    if only_bounce:
        theirs = theirs - np.array(
            [gm.render(scene, cam, max_depth=m - 1, spp=spp, seed=700 + r) for r in range(reps)], np.float64
        )
    assert_images_agree(name, mine, theirs, block, rows)


def test_hemisphere_sampling_agrees_with_mitsuba(cbox):
    against_mitsuba("-H vs Mitsuba", cbox, 3, light_samples=2, hemisphere=True, spp=32)


def test_only_the_mth_bounce_agrees_with_mitsuba(cbox):
    against_mitsuba("-o 0 (m = 1) vs Mitsuba m=1 minus m=0", cbox, 1, only_bounce=True, spp=96, reps=24)


def test_mis_agrees_with_mitsuba(load):
    against_mitsuba("--mis vs Mitsuba", load("cbox_microfacet.dae"), 4, mis=True, spp=32)


def test_point_light_agrees_with_mitsuba(load):
    """Direct light (m = 1): the bulb sits 1 cm below the ceiling, whose 1/r^2 hot spot makes
    every indirect bounce firefly-ridden in both renderers (m > 1 is checked against the
    recursive integrator); the whole-region comparison skips the ceiling's rows."""
    against_mitsuba("point light vs Mitsuba", load("cbox_point.dae"), 1, spp=16, rows=slice(12, None))


def test_microfacet_agrees_with_mitsuba(load):
    """Mitsuba's roughconductor (Beckmann, exact conductor Fresnel, Smith G); ours in physical mode."""
    against_mitsuba("microfacet vs Mitsuba", load("cbox_microfacet.dae"), 4, light_samples=2, spp=16)


def test_environment_map_agrees_with_mitsuba():
    """An environment map (exported with its orientation, `interop.mitsuba._envmap`) over a floor
    with a diffuse and a glossy sphere, seen directly too. The map varies along its columns only:
    Mitsuba places its rows' bilinear samples slightly differently from CS184's convention."""
    from gi_pathtracer.driver.tiles import with_environment
    from gi_pathtracer.lights.environment import EnvironmentMap
    from gi_pathtracer.scene.model import BSDFKind, Material

    from support.scenes import build, horizontal_quad

    h, w = 32, 64
    phi = (np.arange(w) + 0.5) / w * 2 * np.pi
    img = np.zeros((h, w, 3), np.float32)
    img[...] = np.stack([0.6 + 0.5 * np.sin(phi), 0.6 + 0.5 * np.cos(phi), 0.6 + 0.3 * np.sin(2 * phi)], -1)[
        None
    ]
    mats = [
        Material("floor", BSDFKind.DIFFUSE, reflectance=(0.5, 0.5, 0.5)),
        Material("ball", BSDFKind.DIFFUSE, reflectance=(0.7, 0.3, 0.2)),
        Material("metal", BSDFKind.MICROFACET, alpha=0.25, eta=(0.2, 0.9, 1.1), k=(3.9, 2.4, 2.2)),
    ]
    scene = build(
        [(horizontal_quad((0, 0, 0), 5, 5), 0)],
        mats,
        [],
        spheres=[((-0.5, 0.4, 0), 0.4, 1), ((0.5, 0.4, 0), 0.4, 2)],
    )
    scene = with_environment(scene, EnvironmentMap(img, "columns"))
    tilt = np.radians(-15)
    c2w = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
    vfov = np.degrees(2 * np.arctan(np.tan(np.radians(25)) * 48 / 64))  # Mitsuba derives it from hfov
    cam = Camera(np.array([0.0, 1.2, 3.5]), c2w, 50.0, vfov, 64, 48, 0.01, 100.0)
    against_mitsuba("environment map vs Mitsuba", scene, 3, mis=True, camera=cam)
