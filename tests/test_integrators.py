"""The two integrators are one estimator, and estimator choices keep its expectation.

Wavefront against recursive (same paths for the same random numbers; z-tests otherwise), the
white furnace in closed form, Russian-roulette rules, the bounce decomposition, MIS. All
comparisons are z-tests on measured standard errors with fixed seeds (`support/stats.py`).
"""

from __future__ import annotations

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.driver.tiles import with_environment
from gi_pathtracer.lights.environment import EnvironmentMap

from support.paths import SCENES
from support.scenes import box_enclosure, samples_along
from support.stats import assert_z, mean_se, path_samples, z_scores, z_scores_pooled, z_vs_value

N_RECURSIVE = 1500  # the recursive estimator runs ~2.5 ms per path
N_WAVEFRONT = 24000


# --------------------------------------------------------------------------------------------
# the two integrators are one estimator


@pytest.mark.parametrize("mode", ["cs184", "physical"])
@pytest.mark.parametrize("accumulate", [True, False], ids=["o1", "o0"])
@pytest.mark.parametrize("hemisphere", [False, True], ids=["importance", "H"])
@pytest.mark.parametrize("m", [0, 1, 2, 5])
def test_wavefront_matches_recursive_in_expectation(cbox, m, hemisphere, accumulate, mode):
    settings = dict(
        max_ray_depth=m,
        ns_area_light=1,
        direct_hemisphere_sample=hemisphere,
        accumulate_bounces=accumulate,
        mode=mode,
    )
    rec = path_samples(cbox, N_RECURSIVE, seed=11, integrator="recursive", **settings)
    wave = path_samples(cbox, N_WAVEFRONT, seed=12, integrator="wavefront", **settings)
    assert mean_se(wave)[0].sum() > 0.001  # the region is lit: the test has something to compare
    assert_z(
        z_scores_pooled(wave, rec), f"wavefront vs recursive, m={m} H={hemisphere} o={int(accumulate)} {mode}"
    )


@pytest.mark.parametrize(
    "settings",
    [
        dict(max_ray_depth=5, ns_area_light=3, mode="cs184"),
        dict(max_ray_depth=4, ns_area_light=2, mode="physical", direct_hemisphere_sample=True),
        dict(max_ray_depth=3, ns_area_light=2, mode="physical", accumulate_bounces=False, rr="auto"),
        dict(max_ray_depth=5, ns_area_light=1, mode="cs184", rr="cs184"),
    ],
    ids=["cs184", "physical-H", "physical-o0-auto", "cs184-rr"],
)
def test_same_random_numbers_give_the_same_paths(cbox, settings):
    """Both integrators draw each number from the same (path, bounce, purpose) stream, so with one
    seed they trace the very same paths: equal radiance per path, up to float rounding."""
    rec = path_samples(cbox, 300, seed=5, integrator="recursive", **settings)
    wave = path_samples(cbox, 300, seed=5, integrator="wavefront", **settings)
    np.testing.assert_allclose(wave, rec, rtol=1e-4, atol=1e-5)


def test_point_light_scene_matches_too():
    scene = gp.load_scene(SCENES / "cbox_point.dae")
    for mode in ("cs184", "physical"):
        s = dict(max_ray_depth=3, ns_area_light=1, mode=mode)
        rec = path_samples(scene, N_RECURSIVE, seed=21, integrator="recursive", **s)
        wave = path_samples(scene, N_WAVEFRONT, seed=22, **s)
        assert_z(z_scores_pooled(wave, rec), f"cbox_point {mode}")


@pytest.mark.parametrize("scene_name", ["cbox_mirror_glass.dae", "cbox_microfacet.dae"])
@pytest.mark.parametrize("mode", ["cs184", "physical"])
def test_materials_wavefront_matches_recursive(scene_name, mode):
    scene = gp.load_scene(SCENES / scene_name)
    s = dict(max_ray_depth=5, ns_area_light=1, mode=mode)
    same_rec = path_samples(scene, 200, seed=9, integrator="recursive", **s)
    same_wave = path_samples(scene, 200, seed=9, **s)
    np.testing.assert_allclose(same_wave, same_rec, rtol=1e-4, atol=1e-5)  # the same paths, sample for sample
    rec = path_samples(scene, N_RECURSIVE, seed=71, integrator="recursive", **s)
    wave = path_samples(scene, N_WAVEFRONT, seed=72, **s)
    assert_z(z_scores_pooled(wave, rec), f"{scene_name} {mode}")


# --------------------------------------------------------------------------------------------
# closed form: the white furnace


@pytest.mark.parametrize("mode, hemisphere", [("cs184", True), ("physical", True), ("physical", False)])
@pytest.mark.parametrize("m", [0, 1, 2, 5])
def test_furnace(mode, hemisphere, m):
    a, Le = 0.5, 1.0
    scene = box_enclosure(a, Le)
    rng = np.random.default_rng(m)
    n = 20000
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    L = samples_along(
        scene,
        np.zeros(3),
        d,
        n,
        seed=3 + m,
        mode=mode,
        max_ray_depth=m,
        ns_area_light=2,
        direct_hemisphere_sample=hemisphere,
    )
    expected = Le * sum(a**k for k in range(m + 1))
    if m == 0:
        np.testing.assert_allclose(L, expected)  # emission only: no randomness at all
    else:
        assert_z(z_vs_value(L, expected), f"furnace {mode} H={hemisphere} m={m}")
    only_m = samples_along(
        scene,
        np.zeros(3),
        d,
        n,
        seed=30 + m,
        mode=mode,
        max_ray_depth=m,
        ns_area_light=2,
        direct_hemisphere_sample=hemisphere,
        accumulate_bounces=False,
    )
    if m == 0:
        np.testing.assert_allclose(only_m, Le)
    else:
        assert_z(z_vs_value(only_m, Le * a**m), f"furnace -o 0 {mode} H={hemisphere} m={m}")


# --------------------------------------------------------------------------------------------
# estimator choices that must not change the expectation


@pytest.mark.parametrize("mode", ["cs184", "physical"])
def test_russian_roulette_rules_are_unbiased(cbox, mode):
    base = path_samples(cbox, N_WAVEFRONT, seed=40, mode=mode, max_ray_depth=5, rr=1.0)
    for i, rr in enumerate([0.3, 0.7, "auto", "cs184"]):
        other = path_samples(cbox, N_WAVEFRONT, seed=41 + i, mode=mode, max_ray_depth=5, rr=rr)
        assert_z(z_scores(other, base), f"RR {rr} vs 1.0 ({mode})")
    unforced = path_samples(
        cbox, N_WAVEFRONT, seed=49, mode=mode, max_ray_depth=5, rr=0.3, forced_first_bounce=False
    )
    assert_z(z_scores(unforced, base), f"RR 0.3 without the forced first bounce ({mode})")


def test_bounce_decomposition_sums_to_the_accumulated_image(cbox):
    """-o 0 for k = 0..m gives the light of exactly k bounces; their sum is -o 1 at m."""
    m = 3
    total = path_samples(cbox, N_WAVEFRONT, seed=60, max_ray_depth=m)
    parts = [
        path_samples(cbox, N_WAVEFRONT, seed=61 + k, max_ray_depth=k, accumulate_bounces=False)
        for k in range(m + 1)
    ]
    mt, st = mean_se(total)
    ms = [mean_se(p) for p in parts]
    z = (mt - sum(a for a, _ in ms)) / np.sqrt(st**2 + sum(b**2 for _, b in ms))
    assert_z(z, "sum of -o 0 bounces vs -o 1")
    assert all(mean_se(p)[0].sum() > 0 for p in parts)


@pytest.mark.parametrize("scene_name", ["cbox_microfacet.dae", "cbox_spheres.dae", "cbox_mirror_glass.dae"])
def test_mis_agrees_with_plain_light_sampling(scene_name):
    scene = gp.load_scene(SCENES / scene_name)
    s = dict(max_ray_depth=4, ns_area_light=2, mode="physical")
    plain = path_samples(scene, N_WAVEFRONT, seed=81, **s)
    mis = path_samples(scene, N_WAVEFRONT, seed=82, mis=True, **s)
    assert_z(z_scores(mis, plain), f"MIS vs light sampling on {scene_name}")
    same_rec = path_samples(scene, 200, seed=83, integrator="recursive", mis=True, **s)
    same_wave = path_samples(scene, 200, seed=83, mis=True, **s)
    np.testing.assert_allclose(same_wave, same_rec, rtol=1e-4, atol=1e-5)


def test_mis_with_an_environment_and_less_noise_on_glossy_metal():
    from test_environment import sky

    scene = with_environment(gp.load_scene(SCENES / "cbox_microfacet.dae"), EnvironmentMap(sky()))
    s = dict(max_ray_depth=3, ns_area_light=1, mode="physical")
    plain = path_samples(scene, N_WAVEFRONT, seed=91, **s)
    mis = path_samples(scene, N_WAVEFRONT, seed=92, mis=True, **s)
    assert_z(z_scores(mis, plain), "MIS vs light sampling with a sky")
    # On the sharp aluminium sphere (alpha 0.05) light sampling is noisy; MIS is not.
    alu = np.mgrid[130:175, 95:150].reshape(2, -1)  # pixels on the aluminium sphere (rows from the bottom)
    p_plain = path_samples(scene, 8000, seed=93, pixels=(alu[0], alu[1]), **s)
    p_mis = path_samples(scene, 8000, seed=94, pixels=(alu[0], alu[1]), mis=True, **s)
    assert p_mis.var(axis=0).sum() < p_plain.var(axis=0).sum()
