"""Global illumination: the recursive and wavefront estimators agree, and both are right.

All comparisons are z-tests on measured standard errors with fixed seeds (see stats.py), plus
closed-form cases: a furnace and a lit plane.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import SCENES
from stats import assert_z, mean_se, path_samples, z_scores, z_scores_pooled, z_vs_value

import gi_pathtracer as gp
from gi_pathtracer.camera import Camera
from gi_pathtracer.integrators import INTEGRATORS, make_context
from gi_pathtracer.modes import get_mode
from gi_pathtracer.scene.model import BSDFKind, CameraInfo, Light, LightKind, Material, MaterialTable, Scene
from gi_pathtracer.scene.normals import cs184_vertex_normals

N_RECURSIVE = 1500  # the recursive estimator runs ~2.5 ms per path
N_WAVEFRONT = 24000


@pytest.fixture(scope="module")
def cbox():
    return gp.load_scene(SCENES / "cbox_spheres.dae")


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


# --------------------------------------------------------------------------------------------
# closed forms


def box_enclosure(albedo: float, Le: float) -> Scene:
    """A furnace: a closed cube of six separate quads of a diffuse material that also emits Le.

    Each quad is wound outward, so CS184's boundary rule gives it a flat inward normal (as for
    the Cornell-box walls); flat normals make shading and geometric normals agree, so no sampled
    direction can slip out through the surface. A non-emitting point light is present because
    CS184 draws ``lights x l`` hemisphere samples: with no light at all, -H sees nothing.
    """
    quads = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, v = [(a) for a in range(3) if a != axis]
            corners = np.zeros((4, 3))
            corners[:, axis] = sign
            corners[:, u] = [-1, 1, 1, -1]
            corners[:, v] = [-1, -1, 1, 1]
            if np.dot(np.cross(corners[1] - corners[0], corners[2] - corners[0]), np.eye(3)[axis] * sign) < 0:
                corners = corners[::-1].copy()
            quads.append(corners)
    v = np.concatenate(quads)
    f = np.concatenate([np.array([[0, 1, 2], [0, 2, 3]]) + 4 * k for k in range(6)])
    n = np.concatenate([cs184_vertex_normals(q, np.array([[0, 1, 2], [0, 2, 3]])) for q in quads])
    assert np.allclose(np.einsum("ij,ij->i", n, -v), 1)  # flat and inward
    mat = Material("furnace", BSDFKind.DIFFUSE, reflectance=(albedo,) * 3, emission=(Le,) * 3)
    dark = Light(LightKind.POINT, np.zeros(3, np.float32), "dark", position=np.zeros(3, np.float32))
    return Scene(
        v.astype(np.float32),
        f.astype(np.int32),
        n,
        np.zeros(len(f), np.int32),
        np.zeros((0, 3), np.float32),
        np.zeros(0, np.float32),
        np.zeros(0, np.int32),
        MaterialTable.from_materials([mat]),
        [dark],
        CameraInfo(matrix=np.eye(4)),
        source="furnace",
        mesh_ranges=[(f"wall{k}", 2 * k, 2) for k in range(6)],
    )


def samples_along(scene, origins, dirs, n, seed, mode="cs184", **settings):
    ctx = make_context(scene, get_mode(mode), seed=seed, **settings)
    o = np.broadcast_to(np.asarray(origins, np.float32), (n, 3)).copy()
    d = np.broadcast_to(np.asarray(dirs, np.float32), (n, 3)).copy()
    return INTEGRATORS["wavefront"](ctx).Li(o, d, np.arange(n, dtype=np.uint64)).astype(np.float64)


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


def plane_scene(light: Light, albedo: float = 0.5) -> Scene:
    v = np.array([[-20, 0, -20], [20, 0, -20], [20, 0, 20], [-20, 0, 20]], np.float64)
    f = np.array([[0, 1, 2], [0, 2, 3]])  # wound downward: CS184's boundary rule gives +Y normals
    n = cs184_vertex_normals(v, f)
    assert np.allclose(n, (0, 1, 0))
    mat = Material("plane", BSDFKind.DIFFUSE, reflectance=(albedo,) * 3)
    return Scene(
        v.astype(np.float32),
        f.astype(np.int32),
        n,
        np.zeros(2, np.int32),
        np.zeros((0, 3), np.float32),
        np.zeros(0, np.float32),
        np.zeros(0, np.int32),
        MaterialTable.from_materials([mat]),
        [light],
        CameraInfo(matrix=np.eye(4)),
        source="plane",
        mesh_ranges=[("plane", 0, 2)],
    )


def rectangle_form_factor(w: float, l: float, h: float) -> float:
    """Form factor from a differential area to a parallel w x l rectangle at height h whose
    corner lies straight above it (the classic closed form)."""
    a, b = w / h, l / h
    sa, sb = math.sqrt(1 + a * a), math.sqrt(1 + b * b)
    return (a / sa * math.atan(b / sa) + b / sb * math.atan(a / sb)) / (2 * math.pi)


def test_lit_plane_matches_analytic_irradiance():
    """A diffuse plane under a 0.6 x 0.8 area light at height 1.5 (as over the CB floor):
    L = albedo x Le x F (physical); CS184's pdf quirk weights each light point by an extra
    `dist`: quadrature of that integral."""
    Le, albedo, h, wx, wz = 10.0, 0.5, 1.5, 0.6, 0.8
    light = Light(
        LightKind.AREA,
        np.full(3, Le, np.float32),
        "lamp",
        position=np.array([0, h, 0], np.float32),
        direction=np.array([0, -1, 0], np.float32),
        dim_x=np.array([wx, 0, 0], np.float32),
        dim_y=np.array([0, 0, wz], np.float32),
    )
    scene = plane_scene(light, albedo)
    F = 4 * rectangle_form_factor(wx / 2, wz / 2, h)
    # CS184: E = Le int cos cos' / r dA  (its pdf is dist / (A cos'), not dist^2 / (A cos')).
    k = 2000
    x = (np.arange(k) + 0.5) / k * wx - wx / 2
    z = (np.arange(k) + 0.5) / k * wz - wz / 2
    X, Z = np.meshgrid(x, z)
    r = np.sqrt(X**2 + Z**2 + h * h)
    E_cs184 = Le * np.sum((h / r) * (h / r) / r) * (wx / k) * (wz / k)
    origin, target = np.array([0.3, 0.6, 1.0]), np.zeros(3)
    d = (target - origin) / np.linalg.norm(target - origin)
    n = 40000
    for mode, hemisphere, expected in [
        ("physical", False, albedo * Le * F),
        ("physical", True, albedo * Le * F),
        ("cs184", False, albedo / math.pi * E_cs184),
    ]:
        L = samples_along(
            scene,
            origin,
            d,
            n,
            seed=7,
            mode=mode,
            max_ray_depth=1,
            ns_area_light=4,
            direct_hemisphere_sample=hemisphere,
        )
        assert_z(z_vs_value(L, expected), f"lit plane {mode} H={hemisphere}")
    assert albedo / math.pi * E_cs184 > 1.4 * albedo * Le * F  # the quirk: ~dist = 1.5 times brighter


def test_point_light_closed_form_and_falloff_quirk():
    I, albedo = 2.0, 0.5
    light = Light(
        LightKind.POINT, np.full(3, I, np.float32), "pt", position=np.array([0.2, 1.5, -0.1], np.float32)
    )
    scene = plane_scene(light, albedo)
    origin = np.array([0.0, 0.5, 1.0])
    d = -origin / np.linalg.norm(origin)
    to_light = light.position.astype(np.float64)
    dist = np.linalg.norm(to_light)
    cos = to_light[1] / dist
    for mode, expected in [
        ("physical", albedo / math.pi * I * cos / dist**2),
        ("cs184", albedo / math.pi * I * cos),
    ]:
        L = samples_along(scene, origin, d, 8, seed=1, mode=mode, max_ray_depth=1)
        np.testing.assert_allclose(L, expected, rtol=2e-5)  # a delta light: no noise at all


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


@pytest.mark.parametrize("m", [1, 5])
def test_hemisphere_and_importance_agree_in_physical_mode(cbox, m):
    imp = path_samples(cbox, N_WAVEFRONT, seed=50, mode="physical", max_ray_depth=m, ns_area_light=2)
    hem = path_samples(
        cbox,
        3 * N_WAVEFRONT,
        seed=51,
        mode="physical",
        max_ray_depth=m,
        ns_area_light=2,
        direct_hemisphere_sample=True,
    )
    assert_z(z_scores(hem, imp), f"hemisphere vs importance, physical, m={m}")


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


# --------------------------------------------------------------------------------------------
# the peer: Mitsuba 3 renders the physical scene to the same image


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


# --------------------------------------------------------------------------------------------
# CS184 3-2 materials: mirror, glass, microfacet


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


# --------------------------------------------------------------------------------------------
# MIS: same expectation as plain light sampling, less noise on glossy surfaces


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

    from gi_pathtracer.driver.tiles import with_environment
    from gi_pathtracer.lights.environment import EnvironmentMap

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
