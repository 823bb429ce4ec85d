"""A user's mesh renders right in both modes: its normals (the file's, or angle-weighted with a
crease angle; CS184's half-edge rule only for the course's COLLADA files) and no light through
closed surfaces whatever the shading normals (the geometric normal decides the side)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import gi_pathtracer as gp
from gi_pathtracer.scene.normals import crease_normals

MODES = ("cs184", "physical")


def _quad_scene(n: int = 1) -> gp.Scene:
    """An n x n grid floor of albedo 0.7 at y = 0 (wound counter-clockwise seen from above), lit by
    a directional light of irradiance 1 straight from above, a camera above looking down."""
    xs = np.linspace(-1, 1, n + 1)
    gx, gz = np.meshgrid(xs, xs)
    v = np.c_[gx.ravel(), np.zeros(gx.size), gz.ravel()]
    i = np.arange(n * (n + 1)).reshape(n, n + 1)[:, :n].ravel()
    faces = np.r_[np.c_[i, i + n + 1, i + 1], np.c_[i + 1, i + n + 1, i + n + 2]]
    b = gp.SceneBuilder()
    b.add_mesh((v, faces), gp.Material("floor", reflectance=(0.7, 0.7, 0.7)))
    b.add_light(kind="directional", color=(1, 1, 1), direction=(0, 1, 0))
    b.set_camera(eye=(0, 3, 0.001), target=(0, 0, 0), hfov=30)
    return b.build()


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("n", [1, 8])
def test_open_mesh_lit_from_its_front_shows_albedo_over_pi_everywhere(mode, n):
    # a directional light at normal incidence, m = 1: L = 0.7 / pi exactly, at every pixel
    r = gp.render(
        _quad_scene(n), spp=1, max_depth=1, resolution=(16, 12), mode=mode, camera="file", aovs=("normal",)
    )
    np.testing.assert_allclose(r.image, 0.7 / np.pi, rtol=1e-5)
    up = np.broadcast_to([0, 1, 0], r.aovs["normal"].shape)
    np.testing.assert_allclose(r.aovs["normal"], up, atol=1e-6)


def test_crease_angle_keeps_a_box_flat_and_a_sphere_smooth():
    box = trimesh.creation.box()
    v, f, n, _ = crease_normals(box.vertices, box.faces)
    assert len(v) == 24  # each corner split in three: one vertex per face it borders
    np.testing.assert_allclose(n[f].reshape(-1, 3), np.repeat(box.face_normals, 3, axis=0), atol=1e-6)
    sphere = trimesh.creation.icosphere(3)
    v, f, n, _ = crease_normals(sphere.vertices, sphere.faces)
    assert len(v) == len(sphere.vertices)  # nothing split
    cos = np.einsum("ij,ij->i", n, v / np.linalg.norm(v, axis=1, keepdims=True))
    assert np.degrees(np.arccos(cos.min())) < 0.5  # a tessellation's normals: within half a degree
    _, _, smooth, _ = crease_normals(box.vertices, box.faces, 180)
    assert np.allclose(np.abs(smooth), 1 / np.sqrt(3), atol=1e-6)  # corner averages


def test_add_mesh_normals_and_smooth_choose_the_shading_normals():
    box = trimesh.creation.box()
    flat = gp.SceneBuilder().add_mesh(box).build()
    smooth = gp.SceneBuilder().add_mesh(box, smooth=True).build()
    cs184 = gp.SceneBuilder().add_mesh(box, normals="cs184").build()
    given = gp.SceneBuilder().add_mesh((box.vertices, box.faces), normals=2 * box.vertices).build()
    assert flat.n_triangles == 12 and len(flat.vertices) == 24
    assert len(smooth.vertices) == 8 and np.allclose(np.abs(smooth.normals), 1 / np.sqrt(3), atol=1e-6)
    assert len(cs184.vertices) == 8
    radial = box.vertices / np.linalg.norm(box.vertices, axis=1)[:, None]
    np.testing.assert_allclose(given.normals, radial, atol=1e-6)
    with pytest.raises(ValueError, match="normals must be a finite"):
        gp.SceneBuilder().add_mesh((box.vertices, box.faces), normals=np.ones((3, 3)))
    with pytest.raises(ValueError, match="smooth must be True, False or a crease angle"):
        gp.SceneBuilder().add_mesh(box, smooth="yes")


def test_mesh_files_keep_their_own_normals(tmp_path):
    box = trimesh.creation.box()
    assert box.vertex_normals.shape == (8, 3)  # corner averages, as OBJ vn: the file asks for smooth
    box.export(tmp_path / "smooth.obj", include_normals=True)
    scene = gp.load_mesh(tmp_path / "smooth.obj", lights=[])
    assert len(scene.vertices) == 8 and np.allclose(np.abs(scene.normals), 1 / np.sqrt(3), atol=1e-6)
    plain = trimesh.creation.box()
    plain.export(tmp_path / "box.stl")  # STL has no vertex normals: computed, flat at the creases
    assert len(gp.load_mesh(tmp_path / "box.stl", lights=[]).vertices) == 24


def _sealed(box_kind: str, light_inside: bool = True) -> gp.Scene:
    """A closed box of albedo 0.8 with a point light and an emissive sphere inside (or both above
    it), on a floor, seen from outside."""
    box = trimesh.creation.box(extents=(1, 1, 1))
    box.apply_translation((0, 0.5, 0))
    b = gp.SceneBuilder()
    m = gp.Material("white", reflectance=(0.8, 0.8, 0.8))
    if box_kind == "flat":  # unwelded triangles, as trimesh's box after unmerge_vertices()
        box.unmerge_vertices()
        b.add_mesh(box, m)
    elif box_kind == "smooth":  # corner-averaged normals: up to 55 degrees off the faces
        b.add_mesh(box, m, smooth=True)
    elif box_kind == "inward":  # wound inside out, flat
        b.add_mesh((box.vertices, box.faces[:, ::-1]), m)
    b.add_mesh(trimesh.creation.box(extents=(6, 0.1, 6)).apply_translation((0, -0.05, 0)), m, name="floor")
    where = np.array((0.1, 0.45, -0.05) if light_inside else (0, 2, 2))
    b.add_light(kind="point", color=(3, 3, 3), position=where)
    b.add_sphere(where + (0, 0.25, 0), 0.1, gp.Material("lamp", "emission", emission=(4, 4, 4)))
    b.set_camera(eye=(2.2, 1.6, 2.8), target=(0, 0.4, 0), hfov=50)
    return b.build()


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("box_kind", ["flat", "smooth", "inward"])
@pytest.mark.parametrize("hemisphere", [False, True])
def test_no_light_leaves_a_sealed_box(mode, box_kind, hemisphere):
    kw = dict(spp=8, max_depth=3, resolution=(40, 30), mode=mode, camera="file", hemisphere=hemisphere)
    if hemisphere:
        kw["light_samples"] = 4
    with pytest.warns(gp.SceneWarning, match="renders black"):
        r = gp.render(_sealed(box_kind), **kw)
    assert float(r.image.max()) == 0.0
    lit = gp.render(_sealed(box_kind, light_inside=False), **kw)  # the control: the same paths see light
    assert float((lit.image.mean(axis=2) > 0).mean()) > (0.01 if hemisphere else 0.5)


@pytest.mark.parametrize("mode", MODES)
def test_the_recursive_integrator_keeps_the_box_sealed_too(mode):
    with pytest.warns(gp.SceneWarning):
        r = gp.render(
            _sealed("smooth"),
            spp=2,
            max_depth=3,
            resolution=(12, 9),
            mode=mode,
            camera="file",
            integrator="recursive",
        )
    assert float(r.image.max()) == 0.0


def test_a_box_with_the_crease_angle_renders_flat_faces():
    """Every pixel the box covers shows one of its six face normals in the normal AOV (flat
    shading); with smooth=True they vary across each face."""
    box = trimesh.creation.box()

    def normals(**kw) -> np.ndarray:
        b = gp.SceneBuilder().add_mesh(box, **kw)
        b.add_light(kind="directional", color=(1, 1, 1), direction=(0.3, 1, 0.5))
        b.set_camera(eye=(2.0, 1.7, 2.5), target=(0, 0, 0), hfov=40)
        r = gp.render(
            b.build(), spp=4, max_depth=1, resolution=(32, 24), camera="file", aovs=("normal", "coverage")
        )
        return r.aovs["normal"][r.aovs["coverage"] == 1]

    flat = normals()
    flat = flat[np.linalg.norm(flat, axis=1) > 1 - 1e-6]  # (not the pixels on an edge: means of two)
    distance = np.abs(flat[:, None, :] - box.face_normals[None, :, :]).max(axis=2).min(axis=1)
    assert len(flat) > 100 and distance.max() < 1e-5
    assert len(np.unique(np.round(flat, 4), axis=0)) == 3  # the three faces in view
    smooth = normals(smooth=True)
    assert len(np.unique(np.round(smooth, 4), axis=0)) > 50
