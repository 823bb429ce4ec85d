"""Embree + analytic sphere intersection against brute-force NumPy on thousands of random rays."""

from __future__ import annotations

import numpy as np
import pytest

from gi_pathtracer.accel import Accel
from gi_pathtracer.scene.model import Material, MaterialTable, Scene
from gi_pathtracer.scene.normals import cs184_vertex_normals


def random_scene(seed: int = 0, n_tri: int = 200, n_sph: int = 5) -> Scene:
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-2, 2, (n_tri, 1, 3))
    tri = (centers + rng.normal(0, 0.4, (n_tri, 3, 3))).reshape(-1, 3)
    faces = np.arange(3 * n_tri).reshape(-1, 3)
    mats = MaterialTable.from_materials([Material("a"), Material("b"), Material("c")])
    return Scene(
        vertices=tri.astype(np.float32),
        faces=faces.astype(np.int32),
        normals=cs184_vertex_normals(tri, faces),
        face_material=rng.integers(0, 2, n_tri).astype(np.int32),
        sphere_center=rng.uniform(-2, 2, (n_sph, 3)).astype(np.float32),
        sphere_radius=rng.uniform(0.1, 0.6, n_sph).astype(np.float32),
        sphere_material=np.full(n_sph, 2, np.int32),
        materials=mats,
        lights=[],
        camera=None,
    )


def brute_force(scene: Scene, o: np.ndarray, d: np.ndarray, t_min: float, t_max: float):
    """Nearest hit by Moller-Trumbore over every triangle and exact sphere roots (float64)."""
    o, d = o.astype(np.float64), d.astype(np.float64)
    v = scene.vertices.astype(np.float64)[scene.faces]
    e1, e2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    pvec = np.cross(d[:, None], e2[None])
    det = np.einsum("tk,ntk->nt", e1, pvec)
    inv = 1 / np.where(np.abs(det) > 1e-12, det, np.nan)
    tvec = o[:, None] - v[None, :, 0]
    u = np.einsum("ntk,ntk->nt", tvec, pvec) * inv
    qvec = np.cross(tvec, e1[None])
    w = np.einsum("nk,ntk->nt", d, qvec) * inv
    t = np.einsum("tk,ntk->nt", e2, qvec) * inv
    ok = (u >= 0) & (w >= 0) & (u + w <= 1) & (t >= t_min) & (t <= t_max)
    t_tri = np.where(ok, t, np.inf)
    oc = o[:, None] - scene.sphere_center.astype(np.float64)[None]
    b = np.einsum("nk,nsk->ns", d, oc)
    c = np.einsum("nsk,nsk->ns", oc, oc) - scene.sphere_radius.astype(np.float64) ** 2
    disc = b * b - c
    sq = np.sqrt(np.maximum(disc, 0))
    r0, r1 = -b - sq, -b + sq
    root = np.where(r0 >= t_min, r0, r1)
    t_sph = np.where((disc >= 0) & (root >= t_min) & (root <= t_max), root, np.inf)
    all_t = np.concatenate([t_tri, t_sph], axis=1)
    prim = np.argmin(all_t, axis=1)
    best = all_t[np.arange(len(o)), prim]
    return np.isfinite(best), best, np.where(np.isfinite(best), prim, -1), all_t


def random_rays(n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    o = rng.uniform(-3, 3, (n, 3)).astype(np.float32)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return o, d.astype(np.float32)


def test_intersect_matches_brute_force():
    scene = random_scene()
    accel = Accel(scene)
    o, d = random_rays(4000)
    h = accel.intersect(o, d, 0.0, np.inf)
    hit, t, prim, all_t = brute_force(scene, o, d, 0.0, np.inf)
    # Rays grazing an edge within float32 precision may legitimately disagree: exclude near-ties.
    sorted_t = np.sort(all_t, axis=1)
    with np.errstate(invalid="ignore"):  # inf - inf where a ray misses everything
        clear = ~((sorted_t[:, 1] - sorted_t[:, 0]) < 1e-4)
    assert hit.sum() > 800 and (~hit).sum() > 800  # both outcomes well represented
    assert np.mean(h.hit[clear] == hit[clear]) > 0.999
    both = clear & hit & h.hit
    np.testing.assert_allclose(h.t[both], t[both], rtol=1e-4, atol=1e-4)
    assert np.mean(h.prim[both] == prim[both]) > 0.999
    # Materials, normals and hit points are consistent with the primitive.
    n_tri = scene.n_triangles
    mats = np.where(h.prim < n_tri, scene.face_material[np.minimum(h.prim, n_tri - 1)], 2)
    np.testing.assert_array_equal(h.material[h.hit], mats[h.hit])
    np.testing.assert_allclose(np.linalg.norm(h.ng[h.hit], axis=1), 1, atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(h.ns[h.hit], axis=1), 1, atol=1e-5)
    np.testing.assert_allclose(h.p[h.hit], (o + h.t[:, None] * d)[h.hit], atol=1e-4)
    assert np.all(h.material[~h.hit] == -1) and np.all(np.isinf(h.t[~h.hit]))


@pytest.mark.parametrize("t_min, t_max", [(0.5, 3.0), (1.0, np.inf), (0.0, 0.8)])
def test_segments_respect_t_min_and_t_max(t_min, t_max):
    scene = random_scene(seed=2)
    accel = Accel(scene)
    o, d = random_rays(3000, seed=3)
    h = accel.intersect(o, d, t_min, t_max)
    hit, t, _, all_t = brute_force(scene, o, d, t_min, t_max)
    with np.errstate(invalid="ignore"):
        near = np.any(np.abs(all_t - t_min) < 1e-3, axis=1) | np.any(np.abs(all_t - t_max) < 1e-3, axis=1)
    assert np.mean(h.hit[~near] == hit[~near]) > 0.999
    ok = ~near & hit & h.hit
    np.testing.assert_allclose(h.t[ok], t[ok], rtol=1e-4, atol=1e-4)
    assert np.all(h.t[h.hit] >= t_min - 1e-4) and np.all(h.t[h.hit] <= t_max + 1e-4)


def test_occluded_matches_brute_force():
    scene = random_scene(seed=4)
    accel = Accel(scene)
    o, d = random_rays(4000, seed=5)
    t_max = np.random.default_rng(6).uniform(0.1, 4, len(o)).astype(np.float32)
    blocked = accel.occluded(o, d, t_max)
    _, _, _, all_t = brute_force(scene, o, d, 0.0, np.inf)
    expected = np.any(all_t <= t_max[:, None], axis=1)
    near = np.any(np.abs(all_t - t_max[:, None]) < 1e-3, axis=1)
    assert expected.sum() > 500 and (~expected).sum() > 500
    assert np.mean(blocked[~near] == expected[~near]) > 0.999


def test_sphere_inside_takes_far_root_and_spawn_avoids_self_hits():
    mats = MaterialTable.from_materials([Material("a")])
    scene = Scene(
        np.zeros((0, 3), np.float32),
        np.zeros((0, 3), np.int32),
        np.zeros((0, 3), np.float32),
        np.zeros(0, np.int32),
        np.array([[0, 0, 0]], np.float32),
        np.array([1.0], np.float32),
        np.zeros(1, np.int32),
        mats,
        [],
        None,
    )
    accel = Accel(scene)
    o, d = np.zeros((1, 3), np.float32), np.array([[0, 0, 1]], np.float32)
    h = accel.intersect(o, d)
    assert h.hit[0] and h.t[0] == pytest.approx(1.0)
    # Rays leaving the outside of the sphere in the outer hemisphere never hit it again,
    # rays leaving the inside toward the inside always do (at the far side).
    rng = np.random.default_rng(0)
    n = rng.normal(size=(2000, 3)).astype(np.float32)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    p = n.copy()
    w = rng.normal(size=(2000, 3)).astype(np.float32)
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    w = np.where(np.einsum("ij,ij->i", w, n)[:, None] > 0, w, -w)
    assert not accel.intersect(accel.spawn(p, n, w), w).hit.any()
    h = accel.intersect(accel.spawn(p, n, -w), -w)
    assert h.hit.all() and np.all(h.t > 1e-3)


def test_spawned_rays_do_not_hit_their_own_triangle():
    scene = random_scene(seed=7, n_sph=0)
    accel = Accel(scene)
    rng = np.random.default_rng(8)
    f = rng.integers(0, scene.n_triangles, 5000)
    b = rng.dirichlet((1, 1, 1), 5000).astype(np.float32)
    v = scene.vertices[scene.faces[f]]
    p = np.einsum("ij,ijk->ik", b, v)
    ng = accel.face_ng[f]
    w = rng.normal(size=(5000, 3)).astype(np.float32)
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    h = accel.intersect(accel.spawn(p, ng, w), w)
    assert not np.any(h.prim == f)


def test_sphere_cull_of_shadow_rays_is_conservative():
    """`spheres_near_segments` may keep spheres a ray misses but never drops one it hits: with
    the cull, `occluded` answers exactly as with every ray tested against every sphere. The rays
    run from points near p (pushed off by up to epsilon, as `spawn` does) to points of a ball."""
    scene = random_scene(3, n_tri=20, n_sph=12)
    accel = Accel(scene)
    rng = np.random.default_rng(11)
    k, n = 4000, 8
    p = rng.uniform(-3, 3, (k, 3)).astype(np.float32)
    center, radius = np.array([0.3, 2.5, -0.2]), 0.7
    ends = center + radius * rng.uniform(-1, 1, (k * n, 3)) / np.sqrt(3)  # inside the ball
    push = accel.epsilon * rng.uniform(-1, 1, (k * n, 3)) / np.sqrt(3)
    o = (np.repeat(p, n, axis=0) + push).astype(np.float32)
    d = (ends - o).astype(np.float32)
    t_max = np.float32(1 - 1e-4)
    near = accel.spheres_near_segments(p, center, radius)
    assert near.shape == (12, k)
    culled = accel.occluded(o, d, t_max, sphere_candidates=np.repeat(near, n, axis=1))
    plain = accel.occluded(o, d, t_max)
    np.testing.assert_array_equal(culled, plain)
    # and it culls: most (point, sphere) pairs are dropped, some sphere blocks some ray
    assert near.mean() < 0.5 and plain.any()
    per_ray = np.repeat(near, n, axis=1)
    hit_any = False
    zeros, ends_t = np.zeros(k * n, np.float32), np.full(k * n, t_max)
    for s in range(12):  # each ray that hits sphere s is a candidate for sphere s
        hits = np.isfinite(accel._sphere_roots(o, d, s, zeros, ends_t))
        assert np.all(per_ray[s, hits])
        hit_any |= hits.any()
    assert hit_any
