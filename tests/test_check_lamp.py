"""gi-check's model of shadow rays that end exactly on a light sample (`check.lamp`): the course
scene's double-precision lamp quad, closed-form blocked fractions, and a real build's render."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy import stats

import gi_pathtracer as gp
from gi_pathtracer.check import lamp
from gi_pathtracer.check.compare import code_radiance, luminance, to_code_space
from gi_pathtracer.check.mistakes import CATALOGUE, render_mistake
from gi_pathtracer.images import read_render

from support.paths import TESTS, shared_path

ENDS_ON_LIGHT = next(m for m in CATALOGUE if m.name == "shadow-ray-reaches-light")


@pytest.fixture(scope="module")
def spheres():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gp.SceneWarning)
        return gp.load_scene(shared_path("CBspheres_lambertian.dae"))


def _grid(k: int) -> np.ndarray:
    """k x k uniforms at the cells' centres: the light's area sampled evenly."""
    c = (np.arange(k) + 0.5) / k
    return np.stack(np.meshgrid(c, c), -1).reshape(-1, 2)


def _blocked_fraction(scene, k: int = 400) -> float:
    triangles, frame = lamp.lamp_quad(scene, 0, 1e-4)
    x = lamp.sample_points(frame, _grid(k))
    p = np.broadcast_to(np.array([0.0, 0.5, 0.0]), x.shape)  # below the lamp's centre
    return float(lamp.crosses_before_end(p, x, triangles).mean())


def test_the_course_quad_is_tilted_off_the_light_plane_in_double_only(spheres):
    triangles, (position, dim_x, dim_y) = lamp.lamp_quad(spheres, 0, 1e-4)
    assert triangles.shape == (2, 3, 3)
    assert position[1] == 1.49  # the light's frame: the file's doubles
    height = triangles[..., 1] - 1.49
    assert 3e-8 < np.abs(height).max() < 1e-7  # the transform's rounding tilts it
    assert height.min() < 0 < height.max()  # ... across the plane
    assert np.all(spheres.vertices[spheres.faces[2:4]][..., 1] == np.float32(1.49))  # float32: flat


def test_blocked_fraction_is_the_part_of_the_lamp_where_the_quad_lies_before_the_sample(spheres):
    """Closed form: the quad's height is linear in z; the rays ending on samples where it lies
    below the plane (between the floor and the sample) are blocked, the others are not."""
    triangles, (position, dim_x, dim_y) = lamp.lamp_quad(spheres, 0, 1e-4)
    v = triangles.reshape(-1, 3)
    slope = np.polyfit(v[:, 2], v[:, 1] - position[1], 1)  # height = slope[0] z + slope[1]
    z0 = -slope[1] / slope[0]
    z_half = abs(dim_y[2]) / 2  # the light spans z in [-z_half, z_half]; the quad's x covers its x
    below = (min(v[:, 2].max(), z_half) - z0) if slope[0] < 0 else (z0 - max(v[:, 2].min(), -z_half))
    expected = below / (2 * z_half)
    assert 0.25 < expected < 0.35
    assert _blocked_fraction(spheres) == pytest.approx(expected, abs=1.5 / 400)


def test_without_the_course_doubles_a_quad_in_the_plane_blocks_every_sample_on_it(spheres):
    flat = spheres.replace(course_doubles=None)
    triangles, _ = lamp.lamp_quad(flat, 0, 1e-4)
    v = triangles.reshape(-1, 3)
    z_half = 0.4
    on_quad = (min(v[:, 2].max(), z_half) - max(v[:, 2].min(), -z_half)) / (2 * z_half)
    assert _blocked_fraction(flat) == pytest.approx(on_quad, abs=1.5 / 400)


def test_a_real_build_that_ends_its_shadow_rays_on_the_light_renders_the_model(spheres):
    """b01 (tests/data/calibration: its shadow rays start EPS_F along wi and stop EPS_F short)
    against the model at its own settings: the lit blocks' mean ratio is 1 within 4 standard
    errors, while the same test tells it from the correct estimator (28 % brighter there) and
    from a quad in the light's plane that blocks every sample on it (float32 geometry). The
    renders use the default seed (fixed); over the 177 lit blocks the mean ratio's standard
    error is 0.056 %, so the 4-sigma threshold catches a bias of the model of 0.23 % or more."""
    codes, _ = read_render(TESTS / "data/calibration/images/b01_spheres_direct.png", 240, 180)
    student = luminance(code_radiance(codes))
    settings = dict(spp=32, light_samples=4, max_depth=1, resolution=(240, 180), adaptive=(1, 0.0))
    model = luminance(to_code_space(render_mistake(spheres, ENDS_ON_LIGHT, **settings)))
    correct = luminance(to_code_space(gp.render(spheres, **settings).image))
    flat = spheres.replace(course_doubles=None)
    in_plane = luminance(to_code_space(render_mistake(flat, ENDS_ON_LIGHT, **settings)))

    def t_of_ratio(other):
        b = 15
        blocks = lambda x: x.reshape(180 // b, b, 240 // b, b).mean((1, 3))  # noqa: E731
        s, o = blocks(student), blocks(other)
        lit = (blocks(np.minimum(codes.min(-1), 255 - codes.max(-1)) > 0) == 1) & (o > 0.02)
        r = s[lit] / o[lit] - 1
        return r.mean() / (r.std(ddof=1) / np.sqrt(r.size)), r.size

    t_model, n = t_of_ratio(model)
    assert n > 80
    threshold = stats.t.ppf(1 - 3.2e-5, n - 1)  # 4 sigma, two-sided
    assert abs(t_model) < threshold
    assert t_of_ratio(correct)[0] < -threshold  # the student's image is darker
    assert t_of_ratio(in_plane)[0] > threshold  # ... but not as dark as every sample on the quad blocked


def test_the_projects_box_hides_the_slip_and_as_course_file_shows_it(cbox):
    """scenes/ put the quad 1e-8 above the light's plane (C-float positions, double frame): no
    ray that ends on the light reaches it. Tilted as the course's files are, through the
    light's centre, it blocks the samples on the half of the lamp where it lies below."""
    assert _blocked_fraction(cbox) == 0
    tilted = lamp.as_course_file(cbox)
    assert _blocked_fraction(tilted) == pytest.approx(0.5, abs=1.5 / 400)
    assert np.array_equal(tilted.vertices, cbox.vertices)  # the float32 scene is unchanged


def test_the_check_cache_tells_the_tilted_lamp_from_the_plain_one(cbox):
    """The tilt is in no render's input (not in `content_hash`) but in a catalogue entry's: the
    reference cache, which holds the entries' renders, must not mix the two scenes."""
    from gi_pathtracer.check.reference import cache_key

    s = gp.RenderSettings(spp=4, max_depth=1, resolution=(8, 6)).validate()
    assert cbox.content_hash() == lamp.as_course_file(cbox).content_hash()
    assert cache_key(cbox, s) != cache_key(lamp.as_course_file(cbox), s)
