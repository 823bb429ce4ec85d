"""Environment maps: mapping, bilinear look-ups, an importance sampler whose pdf is a density."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.driver.tiles import with_environment
from gi_pathtracer.lights.environment import EnvironmentEmitter, EnvironmentMap
from gi_pathtracer.modes import get_mode
from gi_pathtracer.output import write_image
from gi_pathtracer.scene.model import Light, LightKind

from support.chisquare import ChiSquareTest, SphericalDomain, assert_passes
from support.paths import SCENES
from support.scenes import build, horizontal_quad, plane_scene, samples_along, sky
from support.stats import assert_z, path_samples, z_scores, z_vs_value


def sphere_grid(n: int):
    th = (np.arange(n) + 0.5) * math.pi / n
    ph = (np.arange(2 * n) + 0.5) * math.pi / n
    T, P = np.meshgrid(th, ph, indexing="ij")
    d = np.stack([np.sin(T) * np.cos(P), np.cos(T), np.sin(T) * np.sin(P)], axis=-1).reshape(-1, 3)
    dw = (np.sin(T) * (math.pi / n) ** 2).ravel()
    return d.astype(np.float32), dw


def test_mapping_round_trip_and_conventions():
    env = EnvironmentMap(sky())
    rng = np.random.default_rng(1)
    d = rng.normal(size=(1000, 3)).astype(np.float32)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    x, y = env.to_pixel(d)
    np.testing.assert_allclose(env.to_direction(x, y), d, atol=1e-5)
    _, y_up = env.to_pixel(np.array([[0, 1, 0]], np.float32))
    assert y_up[0] == pytest.approx(0)  # +Y is image row 0
    # the texel centre of (i, j) looks up exactly that texel
    img = env.image
    xc, yc = np.array([10.5]), np.array([7.5])
    np.testing.assert_allclose(env.radiance(env.to_direction(xc, yc)), img[7:8, 10], rtol=1e-5)


def test_pdf_integrates_to_one_and_covers_every_glowing_direction():
    env = EnvironmentMap(sky())
    d, dw = sphere_grid(32 * 12)  # aligned with the 32 x 64 texels: exact for a piecewise density
    pdf = env.pdf(d).astype(np.float64)
    assert (pdf * dw).sum() == pytest.approx(1.0, abs=1e-6)
    L = env.radiance(d).sum(axis=1)
    assert np.all(pdf[L > 0] > 0), "a direction with radiance has pdf 0 (biased sampling)"


def test_sampled_directions_follow_the_pdf():
    """The sampler's pdf equals `pdf` at its samples, and E[L / pdf] over its samples equals the
    integral of L over the sphere (computed by quadrature)."""
    env = EnvironmentMap(sky())
    u = np.random.default_rng(2).uniform(size=(200_000, 2)).astype(np.float32)
    wi, pdf = env.sample(u)
    assert np.all(pdf > 0)
    assert np.mean(np.isclose(pdf, env.pdf(wi), rtol=1e-3)) > 0.999  # all but texel-boundary round trips
    est = env.radiance(wi).astype(np.float64) / pdf[:, None]
    d, dw = sphere_grid(600)
    exact = (env.radiance(d).astype(np.float64) * dw[:, None]).sum(axis=0)
    assert_z(z_vs_value(est, exact), "importance-sampled integral of the environment")


def test_environment_sampler_passes_chi_square():
    """The map's importance sampler against its pdf, on cells about +Y (the map's pole)."""
    emitter = EnvironmentEmitter(
        Light(LightKind.ENVIRONMENT, np.zeros(3, np.float32), envmap=EnvironmentMap(sky())),
        None,
        get_mode("physical"),
    )

    def sample(n):
        u = np.random.default_rng(6).uniform(size=(n, 2)).astype(np.float32)
        _, wi, _, pdf = emitter.sample_L(np.zeros((n, 3), np.float32), u)
        return wi, pdf > 0

    # 64 x 128 cells: 2 x 2 per texel, so the piecewise-constant density jumps only at cell edges
    # in theta; in phi the domain's origin differs from the map's and sub = 16 resolves the jumps.
    test = ChiSquareTest(
        SphericalDomain(64, 128, axis=(0, 1, 0)), sample, emitter.pdf_escaped, n_samples=1_000_000
    )
    assert_passes(test, "environment map")


def test_constant_environment_lights_a_plane_like_a_furnace():
    """Under a uniform sky of radiance E, an unoccluded diffuse plane reflects albedo x E."""
    E, albedo = 0.7, 0.5
    scene = plane_scene(gp.Light(gp.LightKind.POINT, np.zeros(3, np.float32), "dark"), albedo)
    scene = with_environment(scene, EnvironmentMap(np.full((16, 32, 3), E, np.float32)))
    origin = np.array([0.0, 1.0, 1.0])
    d = -origin / np.linalg.norm(origin)
    for mode, H in [("cs184", False), ("physical", False), ("physical", True)]:
        L = samples_along(
            scene,
            origin,
            d,
            60000,
            seed=5,
            mode=mode,
            max_depth=1,
            light_samples=2,
            hemisphere=H,
        )
        assert_z(z_vs_value(L, albedo * E), f"constant sky {mode} H={H}")


def test_a_map_varying_along_both_axes_lights_a_plane_as_its_quadrature():
    """Under a map that varies along both axes (random pixels), an unoccluded diffuse plane tilted
    about two axes (so that neither a mirrored azimuth nor a flipped elevation leaves its cosine
    lobe's integral unchanged: they change it by 3.1 % and 3.4 % in a channel, a quarter turn of
    the azimuth by 5.2 %, each above the 1.7 % this test detects) reflects
    ``albedo / pi * integral of L(w) max(0, w . n) dw``. The integral is a midpoint quadrature of
    the map's own look-ups on 2 M directions, which no sampler enters: it checks the importance
    sampler's pdf and weights, and the hemisphere estimator, in both modes (the sky is no quirk)."""
    albedo = 0.5
    env = EnvironmentMap(np.random.default_rng(11).uniform(0.1, 2.0, (16, 32, 3)).astype(np.float32))
    a, b = math.radians(40), math.radians(25)  # about X, then about Y
    rot = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    rot = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]]) @ rot
    corners = horizontal_quad((0, 0, 0), 20, 20) @ rot.T
    normal = rot @ np.array([0.0, 1.0, 0.0])
    mats = [gp.Material("plane", gp.BSDFKind.DIFFUSE, reflectance=(albedo,) * 3)]
    dark = gp.Light(gp.LightKind.POINT, np.zeros(3, np.float32), "dark")
    scene = with_environment(build([(corners, 0)], mats, [dark], name="tilted"), env)
    d, dw = sphere_grid(1024)
    cos = np.maximum(d @ normal, 0)
    lit = cos > 0
    expected = albedo / math.pi * (env.radiance(d[lit]) * (cos[lit] * dw[lit])[:, None]).sum(axis=0)
    origin = normal + np.array([0.2, 0.0, 0.3])  # above the plane, looking at its centre
    for mode, H, seed in [("cs184", False, 21), ("physical", False, 22), ("physical", True, 23)]:
        L = samples_along(
            scene, origin, -origin / np.linalg.norm(origin), 80000, seed=seed, mode=mode,
            max_depth=1, light_samples=2, hemisphere=H,
        )  # fmt: skip
        assert_z(z_vs_value(L, expected), f"two-axis map on a tilted plane, {mode} H={H}", max_bias=0.02)


def test_physical_hemisphere_and_importance_agree_under_a_sky():
    scene = gp.load_scene(SCENES / "cbox_spheres.dae")
    env = EnvironmentMap(sky())
    scene = with_environment(scene, env)
    below = tuple(a.ravel() for a in np.mgrid[0:480, 0:260])  # the lamp's pixels would dominate
    kw = dict(mode="physical", max_depth=2, light_samples=2, pixels=below)
    imp = path_samples(scene, 80000, seed=7, **kw)
    hem = path_samples(scene, 320000, seed=8, hemisphere=True, **kw)
    assert_z(z_scores(hem, imp), "sky + area light, hemisphere vs importance", max_bias=0.06)


def test_cli_environment_map(tmp_path):
    from gi_pathtracer.cli import main

    exr = tmp_path / "sky.exr"
    write_image(exr, sky())
    out = tmp_path / "o.exr"
    assert (
        main(
            [
                "-q",
                "-e",
                str(exr),
                "-m",
                "1",
                "-r",
                "32",
                "24",
                "-f",
                str(out),
                str(SCENES / "cbox_point.dae"),
            ]
        )
        == 0
    )
    (tmp_path / "bad.exr").write_text("not an image")
    assert main(["-q", "-e", str(tmp_path / "bad.exr"), "-f", str(out), str(SCENES / "cbox_point.dae")]) == 2
    assert (
        main(["-q", "-e", str(tmp_path / "missing.exr"), "-f", str(out), str(SCENES / "cbox_point.dae")]) == 2
    )
