"""Lights: hemisphere vs light sampling on the course box, and each non-delta light's sampler
against its pdf (chi-square, `support/chisquare.py`). Every light kind's closed-form ground
truth (lit floors in both modes) is the shipped self-test's (`gi_pathtracer.selftest.lights`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gi_pathtracer.integrators import make_context
from gi_pathtracer.modes import get_mode
from gi_pathtracer.scene.model import BSDFKind, CameraInfo, Light, LightKind, Material, MaterialTable, Scene
from gi_pathtracer.scene.normals import cs184_vertex_normals

from support.chisquare import ChiSquareTest, SphericalDomain, assert_passes
from support.scenes import plane_scene
from support.stats import assert_z, path_samples, z_scores

N_WAVEFRONT = 24000


@pytest.mark.parametrize("m", [1, 5])
def test_hemisphere_and_importance_agree_in_physical_mode(cbox, m):
    """On the course box, below the lamp (its pixels would dominate the mean). -H finds the small
    lamp rarely: this scene-level check detects about 5 %; the 2 % proofs of -H are the
    self-test's lit floors and the Mitsuba comparison."""
    below = tuple(a.ravel() for a in np.mgrid[0:480, 0:260])
    kw = dict(mode="physical", max_depth=m, light_samples=2, pixels=below)
    imp = path_samples(cbox, 4 * N_WAVEFRONT, seed=50, **kw)
    hem = path_samples(cbox, 16 * N_WAVEFRONT, seed=51, hemisphere=True, **kw)
    assert_z(z_scores(hem, imp), f"hemisphere vs importance, physical, m={m}", max_bias=0.06)


# --------------------------------------------------------------------------------------------
# each non-delta light's sampler against its own pdf (chi-square; delta lights have no density)


def light_emitter(scene, mode: str, kind: LightKind):
    """The emitter of the first light of `kind` in `scene` as `mode` prepares it."""
    ctx = make_context(scene, get_mode(mode))
    i = next(i for i, lt in enumerate(ctx.lights.lights) if lt.kind == kind)
    return ctx, ctx.lights.emitters[i]


def emitter_sampler(emitter, p: np.ndarray, seed: int):
    """`ChiSquareTest` sampler: directions from p, accepted where the sample carries light."""

    def sample(n):
        u = np.random.default_rng(seed).uniform(size=(n, emitter.dims)).astype(np.float32)
        L, wi, _, pdf = emitter.sample_L(np.broadcast_to(p, (n, 3)).astype(np.float32), u)
        return wi, (L.sum(axis=1) > 0) & (pdf > 0)

    return sample


LAMP = dict(
    position=np.array([0, 1.5, 0], np.float32),
    direction=np.array([0, -1, 0], np.float32),
    dim_x=np.array([0.6, 0, 0], np.float32),
    dim_y=np.array([0, 0, 0.8], np.float32),
)


@pytest.mark.parametrize("mode", ["physical", "cs184"])
def test_area_light_sampler_follows_its_pdf(mode):
    """Physical mode's area-light pdf is the density of its samples. CS184's is not a density
    (spec 4.1: too small by the distance), and the same test rejects it."""
    lamp = Light(LightKind.AREA, np.full(3, 10, np.float32), "lamp", **LAMP)
    _, emitter = light_emitter(plane_scene(lamp), mode, LightKind.AREA)
    p = np.array([0.5, 0.2, 0.3], np.float32)

    def pdf(dirs):  # intersect each direction with the lamp's rectangle, then ask the emitter
        t = (LAMP["position"][1] - p[1]) / np.where(dirs[:, 1] > 0, dirs[:, 1], np.inf)
        x = p + t[:, None] * dirs
        inside = (np.abs(x[:, 0]) <= 0.3) & (np.abs(x[:, 2]) <= 0.4) & (dirs[:, 1] > 0)
        n = np.broadcast_to(LAMP["direction"], x.shape)
        return np.where(inside, emitter.pdf_hit(np.broadcast_to(p, x.shape), x, n, dirs), 0)

    corners = np.array([[sx * 0.3, 1.5, sz * 0.4] for sx in (-1, 1) for sz in (-1, 1)]) - p
    axis = LAMP["position"] - p
    cap = max(math.acos(np.dot(c, axis) / np.linalg.norm(c) / np.linalg.norm(axis)) for c in corners) * 1.05
    test = ChiSquareTest(
        SphericalDomain(30, 60, axis=axis, theta_max=cap), emitter_sampler(emitter, p, 1), pdf
    )
    if mode == "physical":
        assert_passes(test, "area light, physical")
    else:
        assert not test.run().passed(), "CS184's area-light pdf should not be the samples' density"


def emissive_shapes_scene(sphere: bool = True) -> Scene:
    """A floor, an emissive tilted quad (two triangles of unequal area) and an emissive sphere
    (diffuse, if not `sphere`)."""
    floor = np.array([[-20, 0, -20], [20, 0, -20], [20, 0, 20], [-20, 0, 20]], np.float32)
    quad = np.array([[-0.8, 1.0, -0.5], [0.2, 1.3, -0.6], [0.3, 1.2, 0.1], [-0.9, 1.1, 0.4]], np.float32)
    v = np.concatenate([floor, quad])
    f = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]], np.int32)
    n = cs184_vertex_normals(v.astype(np.float64), f)
    mats = MaterialTable.from_materials(
        [Material("floor", BSDFKind.DIFFUSE), Material("glow", BSDFKind.DIFFUSE, emission=(3, 2, 1))]
    )
    return Scene(
        v,
        f,
        n,
        np.array([0, 0, 1, 1], np.int32),
        np.array([[0.9, 0.9, 0.2]], np.float32),
        np.array([0.35], np.float32),
        np.array([1 if sphere else 0], np.int32),
        mats,
        [],
        CameraInfo(matrix=np.eye(4)),
        source="emissive",
        mesh_ranges=[("floor", 0, 2), ("quad", 2, 2)],
    )


def ray_triangle(p: np.ndarray, d: np.ndarray, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Moller-Trumbore distance (inf on a miss) of rays (p, d) to triangle tri (3, 3), and its normal."""
    e1, e2 = tri[1] - tri[0], tri[2] - tri[0]
    h = np.cross(d, e2)
    a = h @ e1
    s = p - tri[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (h @ s) / a
        q = np.cross(s, e1)
        v = (d @ q) / a
        t = (e2 @ q) / a
    ok = (np.abs(a) > 1e-12) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    n = np.cross(e1, e2)
    return np.where(ok, t, np.inf), n / np.linalg.norm(n)


def test_emissive_triangles_sampler_follows_its_pdf():
    """Physical mode samples emissive triangles by area: the density of a direction is the area
    pdf ``dist^2 / (A_total |cos|)`` at the point it reaches, computed here from exact ray-triangle
    intersections, independently of the renderer's own pdf code."""
    scene = emissive_shapes_scene(sphere=False)
    _, emitter = light_emitter(scene, "physical", LightKind.MESH)
    p = np.array([0.1, 0.3, 0.2], np.float64)

    def pdf(dirs):
        d = dirs.astype(np.float64)
        density = np.zeros(len(d))
        for face in scene.faces[2:]:
            t, n = ray_triangle(p, d, scene.vertices[face].astype(np.float64))
            hit = np.isfinite(t)
            density[hit] += t[hit] ** 2 / (emitter.total_area * np.abs(d[hit] @ n))
        return density

    corners = scene.vertices[4:].astype(np.float64) - p
    axis = corners.mean(axis=0)
    cap = 1.05 * max(math.acos(c @ axis / np.linalg.norm(c) / np.linalg.norm(axis)) for c in corners)
    # The density jumps at the triangles' edges: 40 x 40 quadrature points a cell resolve them.
    test = ChiSquareTest(
        SphericalDomain(30, 60, axis=axis, theta_max=cap), emitter_sampler(emitter, p, 2), pdf, sub=40
    )
    assert_passes(test, "emissive triangles")


def test_emissive_sphere_is_sampled_uniformly_by_area():
    """The sphere's share of the samples is its share of the emitting area, and its points are
    uniform on it. (Directions toward a sphere have a density with an integrable 1/cos spike at
    the silhouette that a quadrature cannot resolve, so the points are tested on the sphere.)"""
    scene = emissive_shapes_scene(sphere=True)
    _, emitter = light_emitter(scene, "physical", LightKind.MESH)
    c, r = scene.sphere_center[0].astype(np.float64), float(scene.sphere_radius[0])
    p = np.array([0.1, 0.3, 0.2], np.float32)
    share = 4 * math.pi * r * r / emitter.total_area

    def sample(n):
        u = np.random.default_rng(4).uniform(size=(n, emitter.dims)).astype(np.float32)
        _, wi, dist, _ = emitter.sample_L(np.broadcast_to(p, (n, 3)), u)
        q = p + wi.astype(np.float64) * dist[:, None]
        normal = (q - c) / r
        return normal, np.abs(np.linalg.norm(q - c, axis=1) - r) < 1e-4  # points on the sphere

    test = ChiSquareTest(
        SphericalDomain(30, 60), sample, lambda dirs: np.full(len(dirs), share / (4 * math.pi))
    )
    assert_passes(test, "emissive sphere points")


def test_emissive_mesh_pdf_hit_is_the_area_pdf_at_the_point():
    """`pdf_hit` (what MIS uses) at the front point equals the closed form there."""
    scene = emissive_shapes_scene()
    _, emitter = light_emitter(scene, "physical", LightKind.MESH)
    p = np.array([[0.1, 0.3, 0.2]], np.float32)
    x = scene.sphere_center[:1] - np.array([[0, 0.35, 0]], np.float32)  # the sphere's lowest point
    wi = (x - p) / np.linalg.norm(x - p)
    n = np.array([[0, -1, 0]], np.float32)
    expected = np.sum((x - p) ** 2) / (emitter.total_area * abs(float((wi @ n[0])[0])))
    np.testing.assert_allclose(emitter.pdf_hit(p, x, n, wi), expected, rtol=1e-5)


def test_ambient_sky_sampler_follows_its_pdf():
    sky_light = Light(LightKind.AMBIENT, np.full(3, 0.5, np.float32), "sky")
    _, emitter = light_emitter(plane_scene(sky_light), "physical", LightKind.AMBIENT)
    sample = emitter_sampler(emitter, np.zeros(3, np.float32), 3)
    assert_passes(
        ChiSquareTest(SphericalDomain(30, 60, axis=(0, 1, 0)), sample, emitter.pdf_escaped), "ambient"
    )


@pytest.mark.parametrize(
    "kind, mode", [(LightKind.AREA, "cs184"), (LightKind.AREA, "physical"), (LightKind.MESH, "physical")]
)
def test_light_bounds_hold_every_sample(cbox, kind, mode):
    """`Emitter.bounds` is the ball the sphere cull of shadow rays relies on: every point
    `sample_L` picks (p + dist wi) lies inside it, and it is not needlessly large."""
    scene = cbox if kind == LightKind.AREA else emissive_shapes_scene()
    if kind == LightKind.MESH:
        ctx = make_context(scene, get_mode(mode))
        emitter = ctx.lights.emitters[0]
    else:
        _, emitter = light_emitter(scene, mode, kind)
    center, radius = emitter.bounds()
    n = 20_000
    rng = np.random.default_rng(5)
    p = np.broadcast_to(np.float32([0.1, 0.2, 0.3]), (n, 3)).astype(np.float32)
    _, wi, dist, _ = emitter.sample_L(p, rng.uniform(size=(n, emitter.dims)).astype(np.float32))
    r = np.linalg.norm(p + wi * dist[:, None] - center, axis=1)
    assert r.max() <= radius * (1 + 1e-5) + 1e-6
    assert r.max() >= 0.8 * radius  # samples reach near the ball's edge


def test_point_light_bounds_are_its_position_and_lights_at_infinity_have_none(cbox):
    from gi_pathtracer.lights import EMITTERS

    mode = get_mode("physical")
    at = np.float32([0.2, 1.0, 0.1])
    center, radius = EMITTERS[LightKind.POINT](
        Light(LightKind.POINT, np.ones(3, np.float32), position=at), cbox, mode
    ).bounds()
    assert radius == 0 and np.allclose(center, at)
    for kind in (LightKind.DIRECTIONAL, LightKind.AMBIENT):
        assert EMITTERS[kind](Light(kind, np.ones(3, np.float32)), cbox, mode).bounds() is None


def test_a_spot_light_lights_the_floor_as_its_closed_form_across_the_whole_cone():
    """Along a line of 81 floor points that crosses the whole cone and beyond, a tilted spot light
    (exponent 3) gives ``albedo / pi * I cos^e(angle to the axis) / d^2 * cos(at the floor)``
    inside the cone and 0 outside, exactly (a delta light: no noise), in physical mode; CS184's
    spot lights emit nothing (spec 4.2)."""
    from support.scenes import samples_along

    albedo, intensity, e, full_angle = 0.5, 3.0, 3.0, 60.0
    pos = np.array([0.3, 2.0, -0.2])
    axis = np.array([0.4, -1.0, 0.1]) / np.linalg.norm([0.4, -1.0, 0.1])
    spot = Light(
        LightKind.SPOT, np.full(3, intensity, np.float32), "spot", position=pos.astype(np.float32),
        direction=axis.astype(np.float32), falloff_angle=full_angle, falloff_exponent=e,
    )  # fmt: skip
    scene = plane_scene(spot, albedo)
    x = np.linspace(-3.0, 4.0, 81)
    floor = np.stack([x, np.zeros_like(x), 0.3 * x - 0.2], axis=1)
    v = floor - pos
    d = np.linalg.norm(v, axis=1)
    cos_axis = (v / d[:, None]) @ axis
    edge = math.cos(math.radians(full_angle / 2))
    keep = np.abs(cos_axis - edge) > 1e-3  # no point on the cone's edge itself
    expected = np.where(
        cos_axis > edge, albedo / math.pi * intensity * cos_axis**e / d**2 * (pos[1] / d), 0.0
    )
    assert 20 < np.sum(keep & (cos_axis > edge)) and 20 < np.sum(keep & (cos_axis < edge))
    eye = np.array([0.0, 3.0, 3.0])
    dirs = (floor - eye) / np.linalg.norm(floor - eye, axis=1)[:, None]
    for mode, want in (("physical", expected), ("cs184", np.zeros_like(expected))):
        L = samples_along(scene, eye, dirs, len(x), seed=3, mode=mode, max_depth=1, light_samples=1)
        np.testing.assert_allclose(L[keep], np.repeat(want[keep, None], 3, axis=1), rtol=2e-5, atol=1e-7)
