"""Environment maps: mapping, bilinear look-ups, an importance sampler whose pdf is a density."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import SCENES
from stats import assert_z, z_scores, z_vs_value
from test_gi import plane_scene, samples_along

import gi_pathtracer as gp
from gi_pathtracer.driver.tiles import with_environment
from gi_pathtracer.lights.environment import EnvironmentMap
from gi_pathtracer.output import write_image


def sky(h: int = 32, w: int = 64, seed: int = 0) -> np.ndarray:
    """A bright 'sun' blob plus a gradient sky, with a fully black band: a hard map to sample."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:h, 0:w]
    img = np.zeros((h, w, 3), np.float32)
    img[...] = (0.2 + 0.8 * (1 - y / h))[..., None] * np.array([0.4, 0.6, 1.0])
    img[(y - 6) ** 2 + (x - 40) ** 2 < 6] = (50, 45, 40)
    img[20:24] = 0  # black texels next to lit ones: bilinear look-ups still glow there
    img *= rng.uniform(0.8, 1.2, (h, w, 1))
    return img.astype(np.float32)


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
            20000,
            seed=5,
            mode=mode,
            max_ray_depth=1,
            ns_area_light=2,
            direct_hemisphere_sample=H,
        )
        assert_z(z_vs_value(L, albedo * E), f"constant sky {mode} H={H}")


def test_physical_hemisphere_and_importance_agree_under_a_sky():
    scene = gp.load_scene(SCENES / "cbox_spheres.dae")
    env = EnvironmentMap(sky())
    scene = with_environment(scene, env)
    from stats import path_samples

    imp = path_samples(scene, 20000, seed=7, mode="physical", max_ray_depth=2, ns_area_light=2)
    hem = path_samples(
        scene, 60000, seed=8, mode="physical", max_ray_depth=2, ns_area_light=2, direct_hemisphere_sample=True
    )
    assert_z(z_scores(hem, imp), "sky + area light, hemisphere vs importance")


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
