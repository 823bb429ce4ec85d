"""The two integrators are one estimator, and estimator choices keep its expectation.

Wavefront against recursive (the very same paths for the same random numbers, for every
setting), Russian-roulette rules, the bounce decomposition and MIS on the course scenes. The
closed-form ground truths (furnace, lit floors, ...) are the shipped self-test's
(`tests/test_selftest.py`). Comparisons are Sidak-corrected z-tests on measured standard errors
with fixed seeds, each asserting its power (`support/stats.py`).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.check.mistakes import BY_NAME, CATALOGUE, render_mistake
from gi_pathtracer.driver.tiles import with_environment
from gi_pathtracer.lights.environment import EnvironmentMap

from support.paths import SCENES
from support.scenes import sky
from support.stats import assert_z, mean_se, path_samples, z_scores

N = 96_000  # wavefront paths per sample set: detects about 2 % below the lamp
# the frame below the lamp (pixel columns, rows from the bottom at 480 x 360): the lamp's pixels
# (radiance 10) would dominate every whole-frame mean and hide biases elsewhere
BELOW_LAMP = tuple(a.ravel() for a in np.mgrid[0:480, 0:260])


# --------------------------------------------------------------------------------------------
# the two integrators are one estimator


SETTINGS = (
    [
        dict(max_depth=m, hemisphere=h, accumulate=o, mode=mode)
        for m in (0, 1, 2, 5)
        for h in (False, True)
        for o in (True, False)
        for mode in ("cs184", "physical")
    ]
    + [
        dict(max_depth=5, light_samples=3, mode="cs184"),
        dict(max_depth=3, light_samples=2, mode="physical", accumulate=False, rr="auto"),
        dict(max_depth=5, mode="cs184", rr="cs184"),
        dict(max_depth=5, mode="physical", rr=0.3, forced_first_bounce=False),
    ]
    + [  # the Sobol' sampler: its light and hemisphere sets are drawn as sets by both walks
        dict(max_depth=5, light_samples=4, mode="cs184", sampler="sobol"),
        dict(max_depth=3, light_samples=2, mode="cs184", hemisphere=True, sampler="sobol"),
        dict(max_depth=5, light_samples=3, mode="physical", mis=True, sampler="sobol"),
    ]
)


def _id(s: dict) -> str:
    return "-".join(f"{k.split('_')[-1]}={v}" for k, v in s.items())


@pytest.mark.parametrize("settings", SETTINGS, ids=[_id(s) for s in SETTINGS])
def test_wavefront_traces_the_recursive_paths(cbox, settings):
    """Both integrators draw each number from the same (path, bounce, purpose) stream, so with one
    seed they trace the very same paths: equal radiance per path, up to float rounding. For every
    depth, -H, -o and mode this is exact agreement of the two walks (a z-test of their means
    could only detect a bias of 10-80 %); whether the walk is *right* is the self-test's job."""
    s = {"light_samples": 1, **settings}
    rare = s.get("hemisphere") and not s.get("accumulate", True) and s["max_depth"] == 5
    n = 1500 if rare else 300  # light of exactly 5 bounces found by -H samples is rare
    rec = path_samples(cbox, n, seed=5, integrator="recursive", **s)
    wave = path_samples(cbox, n, seed=5, integrator="wavefront", **s)
    assert wave.sum() > 0  # the paths carry light: the comparison has something to compare
    np.testing.assert_allclose(wave, rec, rtol=1e-4, atol=1e-5)


def test_point_light_scene_matches_too():
    scene = gp.load_scene(SCENES / "cbox_point.dae")
    for mode in ("cs184", "physical"):
        s = dict(max_depth=3, light_samples=1, mode=mode)
        rec = path_samples(scene, 300, seed=21, integrator="recursive", **s)
        wave = path_samples(scene, 300, seed=21, **s)
        np.testing.assert_allclose(wave, rec, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("scene_name", ["cbox_mirror_glass.dae", "cbox_microfacet.dae"])
@pytest.mark.parametrize("mode", ["cs184", "physical"])
def test_materials_wavefront_matches_recursive(scene_name, mode):
    scene = gp.load_scene(SCENES / scene_name)
    s = dict(max_depth=5, light_samples=1, mode=mode)
    same_rec = path_samples(scene, 300, seed=9, integrator="recursive", **s)
    same_wave = path_samples(scene, 300, seed=9, **s)
    np.testing.assert_allclose(same_wave, same_rec, rtol=1e-4, atol=1e-5)  # the same paths, sample for sample


# --------------------------------------------------------------------------------------------
# estimator choices that must not change the expectation


@pytest.mark.parametrize("mode", ["cs184", "physical"])
def test_russian_roulette_rules_are_unbiased(cbox, mode):
    """Every rule against no roulette on the Cornell box (the closed-form proof is the self-test's
    furnace; this is the course scene, below the lamp)."""
    kw = dict(mode=mode, max_depth=5, pixels=BELOW_LAMP)
    base = path_samples(cbox, N, seed=40, rr=1.0, **kw)
    for i, rr in enumerate([0.3, 0.7, "auto", "cs184"]):
        other = path_samples(cbox, N, seed=41 + i, rr=rr, **kw)
        assert_z(z_scores(other, base), f"RR {rr} vs 1.0 ({mode})", max_bias=0.035)
    unforced = path_samples(cbox, N, seed=49, rr=0.3, forced_first_bounce=False, **kw)
    assert_z(z_scores(unforced, base), f"RR 0.3 without the forced first bounce ({mode})", max_bias=0.035)


def test_bounce_decomposition_sums_to_the_accumulated_image(cbox):
    """-o 0 for k = 0..m gives the light of exactly k bounces; their sum is -o 1 at m."""
    m = 3
    total = path_samples(cbox, N, seed=60, max_depth=m, pixels=BELOW_LAMP)
    parts = [
        path_samples(cbox, N, seed=61 + k, max_depth=k, accumulate=False, pixels=BELOW_LAMP)
        for k in range(m + 1)
    ]
    assert all(mean_se(p)[0].sum() > 0 for p in parts[1:])  # (no emitter below the lamp: bounce 0 is 0)
    # the k-th samples of independent runs, added, are samples of the sum of their expectations
    assert_z(z_scores(sum(parts), total), "sum of -o 0 bounces vs -o 1")  # measured 1.9 %


@pytest.mark.parametrize("scene_name", ["cbox_microfacet.dae", "cbox_spheres.dae", "cbox_mirror_glass.dae"])
def test_mis_agrees_with_plain_light_sampling(scene_name):
    scene = gp.load_scene(SCENES / scene_name)
    s = dict(max_depth=4, light_samples=2, mode="physical", pixels=BELOW_LAMP)
    plain = path_samples(scene, N, seed=81, **s)
    mis = path_samples(scene, N, seed=82, mis=True, **s)
    # glossy lobes and caustics make these scenes noisy: 6-8 % here; MIS's 2 % proofs are the
    # self-test's closed forms and the Mitsuba comparison (tests/test_modes.py)
    assert_z(z_scores(mis, plain), f"MIS vs light sampling on {scene_name}", max_bias=0.08)
    same_rec = path_samples(scene, 200, seed=83, integrator="recursive", mis=True, **s)
    same_wave = path_samples(scene, 200, seed=83, mis=True, **s)
    np.testing.assert_allclose(same_wave, same_rec, rtol=1e-4, atol=1e-5)


def test_mis_with_an_environment_and_less_noise_on_glossy_metal():
    scene = with_environment(gp.load_scene(SCENES / "cbox_microfacet.dae"), EnvironmentMap(sky()))
    s = dict(max_depth=3, light_samples=1, mode="physical")
    plain = path_samples(scene, N, seed=91, pixels=BELOW_LAMP, **s)
    mis = path_samples(scene, N, seed=92, mis=True, pixels=BELOW_LAMP, **s)
    assert_z(z_scores(mis, plain), "MIS vs light sampling with a sky", max_bias=0.1)  # measured 8.7 %
    # On the sharp aluminium sphere (alpha 0.05) light sampling is noisy; MIS is not.
    alu = np.mgrid[130:175, 95:150].reshape(2, -1)  # pixels on the aluminium sphere (rows from the bottom)
    p_plain = path_samples(scene, 8000, seed=93, pixels=(alu[0], alu[1]), **s)
    p_mis = path_samples(scene, 8000, seed=94, pixels=(alu[0], alu[1]), mis=True, **s)
    assert p_mis.var(axis=0).sum() < p_plain.var(axis=0).sum()


# --------------------------------------------------------------------------------------------
# a mistake overrides a shared term once and runs on either walk


def _mistake_settings(m) -> dict:
    s = dict(max_depth=4, light_samples=2, spp=2, resolution=(8, 6), camera="fit", seed=11, threads=1)
    if m.name == "hemisphere-pdf":
        s["hemisphere"] = True
    if m.name == "o0-accumulates":
        s["accumulate"] = False
    if m.name == "no-zero-bounce":
        s["resolution"] = (24, 18)  # large enough that a pixel sees the lamp
    return s


@pytest.mark.parametrize("name", [m.name for m in CATALOGUE if m.terms is not None])
def test_every_mistake_renders_through_both_walks(cbox, load, name):
    """Each catalogued mistake is one override of the shared estimator terms, so the recursion
    renders it too, and traces the very same paths as the wavefront (equal per pixel up to float
    rounding, which is stronger than equal in expectation). The override must reach both walks:
    the image also differs from the correct one, or the mistake was not rendered at all."""
    m = BY_NAME[name]
    s = _mistake_settings(m)
    if name in ("normals-not-interpolated", "barycentrics-swapped"):
        cbox = load("cbox_mesh.dae")  # only a smooth mesh shows how its normals are interpolated
    if name == "divided-by-light-count":
        cbox = cbox.replace(lights=list(cbox.lights) * 2)  # the lamp twice: two lights
    if name == "shadow-ray-reaches-light":  # it shows where the lamp's quad crosses the light's plane
        from gi_pathtracer.check.lamp import as_course_file

        cbox = as_course_file(cbox)
    with warnings.catch_warnings():  # a variant may render black (shadow rays past the lamp): its change
        warnings.simplefilter("ignore", gp.SceneWarning)
        wave = render_mistake(cbox, m, walk="wavefront", **s)
        rec = render_mistake(cbox, m, walk="recursive", **s)
    correct = gp.render(cbox, sampler="independent", integrator="recursive", **s).image
    np.testing.assert_allclose(rec, wave, rtol=1e-4, atol=1e-5)
    assert not np.allclose(rec, correct, rtol=1e-4, atol=1e-5), f"{name} left the recursive image unchanged"
