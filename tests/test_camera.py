"""CS184 camera framing (spec 3.1-3.3) and ray generation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.camera import Camera, cs184_fov

from support.paths import SCENES, shared_path
from support.stats import assert_z, z_vs_value


@pytest.mark.parametrize(
    "name, target, r, pos, right",
    [
        ("CBspheres_lambertian.dae", (0, 0.75, 0), 4.8023, (0, 0.75, 4.8023), (1, 0, 0)),
        ("CBempty.dae", (0, 0.75, 0), 4.8023, (0, 0.75, 4.8023), (1, 0, 0)),
        ("CBbunny.dae", (0, 0.75, 0), 4.8023, (0, 0.75, -4.8023), (-1, 0, 0)),
        ("cube.dae", (-0.1298, 0.0216, -2.5714), 1.1148, (-0.1298, 0.0216, -1.4566), (1, 0, 0)),
        ("plane.dae", (0, 0.25, -0.9957), 3.75, (0, 0.25, 2.7543), (1, 0, 0)),
    ],
)
def test_cs184_framing_worked_values(name, target, r, pos, right):
    scene = gp.load_scene(shared_path(name))
    cam = Camera.cs184(scene, 800, 600)
    np.testing.assert_allclose(cam.position, pos, atol=2e-4)
    np.testing.assert_allclose(cam.c2w[:, 0], right, atol=1e-4)
    # the view direction -back points at the target
    to_target = np.asarray(target) - cam.position
    np.testing.assert_allclose(-cam.c2w[:, 2], to_target / np.linalg.norm(to_target), atol=1e-4)
    assert np.linalg.norm(to_target) == pytest.approx(r, abs=2e-4)


def test_fov_after_800x600_configuration():
    # Blender's 49.13434 deg lens: screenDist 875 px, so -r changes the view (a centred crop).
    vfov = math.degrees(2 * math.atan(math.tan(math.radians(49.13434) / 2) / 1.333333))
    for (w, h), (hf, vf) in {
        (800, 600): (49.134, 37.849),
        (480, 360): (30.676, 23.249),
        (480, 480): (30.676, 30.676),
        (640, 480): (40.176, 30.676),
    }.items():
        got = cs184_fov(49.13434, vfov, w, h)
        assert got == pytest.approx((hf, vf), abs=1e-3)
    # A 16:9 file camera (CBempty) gets the same 875 px focal length.
    cbempty_v = math.degrees(2 * math.atan(math.tan(math.radians(49.13434) / 2) / (16 / 9)))
    assert cs184_fov(49.13434, cbempty_v, 480, 360) == pytest.approx((30.676, 23.249), abs=1e-3)


def test_ray_generation_bottom_left_origin_and_centre(cbox_spheres):
    cam = Camera.cs184(cbox_spheres, 480, 360)
    assert cam.screen_distance == pytest.approx(875.0, abs=0.05)
    o, d = cam.generate_rays(np.array([240]), np.array([180]), np.array([[0.0, 0.0]]))
    np.testing.assert_allclose(d[0], (0, 0, -1), atol=1e-6)  # the image centre looks at the target
    _, d = cam.generate_rays(np.array([0, 479]), np.array([0, 359]), np.zeros((2, 2)))
    assert d[0, 0] < 0 and d[0, 1] < 0  # pixel (0, 0) is bottom-left
    assert d[1, 0] > 0 and d[1, 1] > 0
    # Pixel-space mapping: ((px - W/2)/screenDist, (py - H/2)/screenDist, -1).
    px, py = np.array([10]), np.array([300])
    _, d = cam.generate_rays(px, py, np.array([[0.25, 0.75]]))
    x, y = (10.25 - 240) / 875.0, (300.75 - 180) / 875.0
    expected = np.array([x, y, -1]) / np.linalg.norm([x, y, -1])
    np.testing.assert_allclose(d[0], expected, atol=1e-5)


def test_thin_lens_rays_converge_on_the_focal_plane(cbox_spheres):
    cam = Camera.cs184(cbox_spheres, 100, 100, lens_radius=0.2, focal_distance=3.0)
    rng = np.random.default_rng(0)
    n = 256
    o, d = cam.generate_rays(np.full(n, 30), np.full(n, 70), np.full((n, 2), 0.5), rng.uniform(size=(n, 2)))
    # Every ray passes through the same focus point at camera-space depth -3.
    local_o = (o - cam.position) @ cam.c2w
    local_d = d @ cam.c2w
    t = (-3.0 - local_o[:, 2]) / local_d[:, 2]
    focus = local_o + t[:, None] * local_d
    np.testing.assert_allclose(focus, np.broadcast_to(focus[0], focus.shape), atol=1e-4)
    assert np.ptp(local_o[:, 0]) > 0.1  # the origins really spread over the lens


def test_literal_camera_and_settings_file(tmp_path):
    scene = gp.load_scene(SCENES / "cbox_spheres.dae")
    cam = Camera.literal(scene, 400, 300)
    np.testing.assert_allclose(cam.position, (0, 0, 4.8), atol=1e-6)
    np.testing.assert_allclose(-cam.c2w[:, 2], (0, 0, -1), atol=1e-6)
    settings = tmp_path / "cam.txt"
    settings.write_text(
        "40 30 1.333 0.1 100\n1 2 3 0 0 0\n0 0 5 1 10\n1 0 0 0 1 0 0 0 1\n800 600 875\n4.7 0\n"
    )
    cam = Camera.from_settings_file(settings, 320, 240)
    assert (cam.hfov, cam.vfov) == (40, 30)
    np.testing.assert_allclose(cam.position, (1, 2, 3))
    settings.write_text("40 30 nonsense")
    with pytest.raises(gp.SceneError, match="non-number"):
        Camera.from_settings_file(settings, 320, 240)


def test_course_camera_is_the_480x360_view_scaled(cbox_spheres):
    """``--camera course``: at 480 x 360 CS184's framing exactly; at 240 x 180 the same view scaled
    (the frame's corner rays agree), where CS184's own rule crops the centre."""
    full, course = Camera.cs184(cbox_spheres, 480, 360), Camera.course(cbox_spheres, 480, 360)
    assert (full.hfov, full.vfov) == (course.hfov, course.vfov)
    small = Camera.course(cbox_spheres, 240, 180)
    assert (small.hfov, small.vfov) == (full.hfov, full.vfov) and (small.width, small.height) == (240, 180)
    crop = Camera.cs184(cbox_spheres, 240, 180)
    assert crop.hfov < 0.6 * full.hfov  # CS184's own rule at 240 x 180: the centre only
    # the frame's corners: the same directions at both sizes
    corner = np.array([[0.0, 0.0]], np.float32)
    _, d_small = small.generate_rays(np.array([0]), np.array([0]), corner)
    _, d_full = full.generate_rays(np.array([0]), np.array([0]), corner)
    np.testing.assert_allclose(d_small, d_full, atol=1e-6)
    s = gp.RenderSettings(spp=2, resolution=(48, 36), camera="course", threads=1, adaptive=(2, 0.0))
    a = gp.render(cbox_spheres, s)
    b = gp.render(cbox_spheres, dataclasses.replace(s, camera=Camera.course(cbox_spheres, 48, 36)))
    assert np.array_equal(a.image, b.image)


@pytest.mark.parametrize("distance", [1.5, 3.0, 6.0])
def test_a_thin_lens_blurs_a_small_lamp_by_its_circle_of_confusion(distance):
    """Radiance through a thin lens (radius R, focused at f): the centre pixel sees a small glowing
    square (half-side s, radiance Le) at distance D along the axis through the lens points l with
    ``|l_x|, |l_y| <= s / |1 - D / f|`` (the ray from l through the focal point meets the lamp's
    plane at ``l (1 - D / f)``), so its expected radiance is ``Le (2 s / |1 - D / f|)^2 / (pi R^2)``
    while that square lies inside the lens disk, and Le in focus (D = f). Lens points drawn
    uniformly, both modes; a z-test of the mean."""
    from support.scenes import build, glow, samples_along

    R, f, Le = 0.2, 3.0, 2.0
    k = abs(1 - distance / f)
    s = 0.1 * k if k else 0.05  # its square of lens points: half-side 0.1, inside the lens disk
    lamp = np.array([[-s, -s, -distance], [s, -s, -distance], [s, s, -distance], [-s, s, -distance]])
    scene = build([(lamp, 0)], [glow(Le)], [], name="lamp")
    cam = Camera(np.zeros(3), np.eye(3), 30.0, 30.0, 65, 49, 0.0, np.inf, lens_radius=R, focal_distance=f)
    n = 200_000
    lens_u = np.random.default_rng(int(distance * 10)).uniform(size=(n, 2)).astype(np.float32)
    o, d = cam.generate_rays(np.full(n, 32), np.full(n, 24), np.full((n, 2), 0.5, np.float32), lens_u)
    assert k == 0 or s / k < R / np.sqrt(2)  # the lamp's square of lens points lies inside the disk
    expected = Le if k == 0 else Le * (2 * s / k) ** 2 / (np.pi * R**2)
    for mode in ("cs184", "physical"):
        L = samples_along(scene, o, d, n, seed=1, mode=mode, max_depth=0)
        if k == 0:
            np.testing.assert_allclose(L, Le, rtol=1e-6)  # in focus: every lens point sees the lamp
        else:
            assert_z(z_vs_value(L, expected), f"thin lens, D = {distance}, {mode}", max_bias=0.02)
