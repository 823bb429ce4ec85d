"""The CS184 COLLADA loader (scene-format.md sections 1-2) and the trimesh importer."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.scene.model import BSDFKind, LightKind
from gi_pathtracer.scene.normals import cs184_vertex_normals, face_normals

from support.daegen import cgl_effect, document, geometry_node, material, mesh_geometry, phong_effect, write
from support.paths import SCENES, shared_path, shared_scenes


def load(tmp_path, text):
    return gp.load_scene(write(tmp_path, text))


# --------------------------------------------------------------------------------------------
# the course files and our own


@pytest.mark.parametrize("name", shared_scenes() or ["<none>"])
def test_every_course_scene_loads(name):
    scene = gp.load_scene(shared_path(name))
    assert scene.camera is not None
    assert scene.n_triangles > 0
    assert np.all(np.isfinite(scene.vertices)) and np.all(np.isfinite(scene.normals))
    assert np.allclose(np.linalg.norm(scene.normals[np.unique(scene.faces)], axis=1), 1, atol=1e-5)


@pytest.mark.parametrize("name", sorted(p.name for p in SCENES.glob("*.dae")))
def test_project_scenes_load(name):
    scene = gp.load_scene(SCENES / name)
    assert scene.camera is not None and scene.lights


def test_cbspheres_lambertian_worked_values():
    s = gp.load_scene(shared_path("CBspheres_lambertian.dae"))
    (light,) = s.lights
    assert light.kind == LightKind.AREA
    np.testing.assert_allclose(light.position, (0, 1.49, 0), atol=1e-6)
    np.testing.assert_allclose(light.direction, (0, -1, 0), atol=1e-6)
    np.testing.assert_allclose(light.dim_x, (0.6, 0, 0), atol=1e-6)
    np.testing.assert_allclose(light.dim_y, (0, 0, 0.8), atol=1e-6)
    assert light.area == pytest.approx(0.48)
    np.testing.assert_allclose(light.color, 10)
    # Spheres: both instances of Sphere1-data, at the world centres of the spec table.
    order = np.argsort(s.sphere_center[:, 0])
    np.testing.assert_allclose(s.sphere_center[order], [(-0.4, 0.3, -0.3), (0.4, 0.3, 0.3)], atol=1e-6)
    np.testing.assert_allclose(s.sphere_radius, 0.3, atol=1e-7)
    names = [s.materials.names[m] for m in s.sphere_material[order]]
    assert names == ["lambertian", "refract"]
    # The "refract" material is plain phong here: diffuse 0.8.
    for m in s.sphere_material:
        assert s.materials.kind[m] == BSDFKind.DIFFUSE
        np.testing.assert_allclose(s.materials.reflectance[m], 0.8)
    np.testing.assert_allclose(s.camera.c_dir, (0, 0, 1), atol=1e-6)
    lo, hi = s.bounds()
    np.testing.assert_allclose((lo + hi) / 2, (0, 0.75, 0), atol=1e-5)
    assert 1.5 * np.linalg.norm(hi - lo) == pytest.approx(4.8023, abs=1e-4)


def test_cb_wall_normals_point_into_the_room():
    """Spec 1.5: the half-edge rule flips the outward-wound walls; the lamp quad gets +Y."""
    s = gp.load_scene(shared_path("CBspheres_lambertian.dae"))
    expected = {
        "ceiling": (0, -1, 0),
        "floor": (0, 1, 0),
        "leftWall": (1, 0, 0),
        "rightWall": (-1, 0, 0),
        "backWall": (0, 0, 1),
        "light": (0, 1, 0),
    }
    for name, first, count in s.mesh_ranges:
        verts = np.unique(s.faces[first : first + count])
        np.testing.assert_allclose(
            s.normals[verts], np.broadcast_to(expected[name], (verts.size, 3)), atol=1e-5
        )


def test_cbbunny_mirrored_box_and_smooth_bunny():
    s = gp.load_scene(shared_path("CBbunny.dae"))
    np.testing.assert_allclose(s.camera.c_dir, (0, 0, -1), atol=1e-6)
    center = np.array([0, 0.75, 0])
    for name, first, count in s.mesh_ranges:
        verts = np.unique(s.faces[first : first + count])
        n = s.normals[verts]
        p = s.vertices[verts]
        if name == "light":  # the lamp quad gets +Y (away from the room), spec 1.5
            np.testing.assert_allclose(n, np.broadcast_to((0, 1, 0), n.shape), atol=1e-5)
        elif count <= 2:  # walls: normals point into the room
            assert np.all(np.einsum("ij,ij->i", n, center - p) > 0), name
        else:  # the bunny: smooth normals agree with the winding normal of every face around
            faces = s.faces[first : first + count]
            fn = face_normals(s.vertices, faces)
            agree = np.einsum("ij,ij->i", s.normals[faces].reshape(-1, 3), np.repeat(fn, 3, axis=0))
            assert np.all(agree > 0), name


def test_cbempty_point_light_and_cube_default_material():
    s = gp.load_scene(shared_path("CBempty.dae"))
    (light,) = s.lights
    assert light.kind == LightKind.POINT
    np.testing.assert_allclose(light.color, 5)
    np.testing.assert_allclose(light.position, (0, 1.49, 0.0043), atol=1e-4)
    cube = gp.load_scene(shared_path("cube.dae"))
    assert cube.materials.names == ["default-diffuse-0.5"]
    np.testing.assert_allclose(cube.materials.reflectance[0], 0.5)
    lo, hi = cube.bounds()
    np.testing.assert_allclose((lo + hi) / 2, (-0.1298, 0.0216, -2.5714), atol=1e-4)
    assert 1.5 * np.linalg.norm(hi - lo) == pytest.approx(1.1148, abs=1e-4)


# --------------------------------------------------------------------------------------------
# normals: the vectorized rule against a literal transcription of spec 1.5


def _normals_literal(p: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Spec 1.5 transcribed loop by loop (slow and obvious)."""
    edges = {(int(f[i]), int(f[(i + 1) % 3])) for f in faces for i in range(3)}
    pred = {}
    for a, b in edges:
        if (b, a) not in edges:
            pred[b] = a
    out = np.zeros((len(p), 3))
    for v in range(len(p)):
        total = np.zeros(3)
        if v in pred:
            u = pred[v]
            for a, q in edges:
                if a == u:
                    total += np.cross(p[u] - p[v], p[q] - p[v])
            if u in pred:
                total += np.cross(p[u] - p[v], p[pred[u]] - p[v])
        else:
            for f in faces:
                f = list(map(int, f))
                if v in f:
                    i = f.index(v)
                    b, c = f[(i + 1) % 3], f[(i + 2) % 3]
                    total += np.cross(p[b] - p[v], p[c] - p[v])
        out[v] = total / np.linalg.norm(total)
    return out


def test_boundary_rule_matches_literal_transcription():
    rng = np.random.default_rng(1)
    n = 5  # an open, bumpy 5x5 grid: boundary and interior vertices
    xs, zs = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float))
    p = np.stack([xs.ravel(), rng.normal(0, 0.2, n * n), zs.ravel()], axis=1)
    faces = []
    for i in range(n - 1):
        for j in range(n - 1):
            a, b, c, d = i * n + j, i * n + j + 1, (i + 1) * n + j + 1, (i + 1) * n + j
            faces += [(a, b, c), (a, c, d)]
    faces = np.array(faces)
    np.testing.assert_allclose(cs184_vertex_normals(p, faces), _normals_literal(p, faces), atol=1e-5)


def test_flat_quad_gets_negated_winding_normal_and_closed_mesh_outward():
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    n = cs184_vertex_normals(quad, np.array([[0, 1, 2], [0, 2, 3]]))
    np.testing.assert_allclose(n, np.broadcast_to((0, 0, -1), (4, 3)), atol=1e-6)
    tet = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)
    faces = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    n = cs184_vertex_normals(tet, faces)
    np.testing.assert_allclose(n, tet / np.linalg.norm(tet, axis=1, keepdims=True), atol=1e-6)


# --------------------------------------------------------------------------------------------
# structure: up axis, transforms, primitives


@pytest.mark.parametrize("up, expected", [("Y_UP", (1, 2, 3)), ("Z_UP", (-1, 3, 2)), ("X_UP", (2, 1, -3))])
def test_up_axis_entry_matrix(tmp_path, up, expected):
    s = load(
        tmp_path,
        document(
            mesh_geometry(positions="1 2 3  2 2 3  1 3 3", p="0 1 2", vcount="3"), geometry_node(), up_axis=up
        ),
    )
    np.testing.assert_allclose(s.vertices[0], expected, atol=1e-6)


def test_matrix_is_row_major_and_nodes_compose(tmp_path):
    nodes = (
        '<node id="parent"><matrix>1 0 0 10 0 1 0 0 0 0 1 0 0 0 0 1</matrix>'
        + geometry_node(matrix="2 0 0 0 0 2 0 5 0 0 2 0 0 0 0 1")
        + "</node>"
    )
    s = load(tmp_path, document(mesh_geometry(positions="1 1 1  2 1 1  1 2 1", p="0 1 2", vcount="3"), nodes))
    np.testing.assert_allclose(s.vertices[0], (12, 7, 2), atol=1e-6)


def test_short_matrix_zero_filled_with_warning(tmp_path):
    node = geometry_node(matrix="1 0 0 0 0 1 0 0 0 0 1 0 0 0 1")  # 15 numbers
    with pytest.warns(gp.SceneWarning) as caught:  # every warning caught: none leaks into the run's summary
        load(tmp_path, document(mesh_geometry(), node))
    messages = [str(w.message) for w in caught]
    assert any("15 numbers" in m for m in messages), messages
    # the zero-filled last row flattens the mesh, which the loader reports too
    assert all("15 numbers" in m or "zero-area triangles" in m for m in messages), messages


def test_translate_rotate_scale_follow_collada(tmp_path):
    xf = "<translate>1 2 3</translate><rotate>0 0 1 90</rotate><scale>2 2 2</scale>"
    s = load(
        tmp_path,
        document(
            mesh_geometry(positions="1 0 0  0 1 0  0 0 1", p="0 1 2", vcount="3"),
            geometry_node(transforms=xf),
        ),
    )
    # M = T R S: (1,0,0) -> scale (2,0,0) -> rotate 90 about z (0,2,0) -> translate (1,4,3)
    np.testing.assert_allclose(s.vertices[0], (1, 4, 3), atol=1e-6)


def test_polylist_with_several_inputs_and_offsets(tmp_path):
    normals = (
        '<input semantic="NORMAL" source="#n" offset="1"/><input semantic="TEXCOORD" source="#t" offset="2"/>'
    )
    # stride 3: (v, n, t) per corner; only the VERTEX index (offset 0) matters.
    p = "0 9 9  1 9 9  2 9 9   0 9 9  2 9 9  3 9 9"
    s = load(tmp_path, document(mesh_geometry(extra_inputs=normals, stride_p=p), geometry_node()))
    np.testing.assert_array_equal(s.faces, [[0, 1, 2], [0, 2, 3]])


def test_triangles_element_and_polygon_fan(tmp_path):
    s = load(tmp_path, document(mesh_geometry(prim="triangles", count=2), geometry_node()))
    assert s.n_triangles == 2
    with pytest.warns(gp.SceneWarning, match="fan-triangulated"):
        s = load(tmp_path, document(mesh_geometry(p="0 1 2 3", vcount="4"), geometry_node()))
    np.testing.assert_array_equal(s.faces, [[0, 1, 2], [0, 2, 3]])


def test_sphere_radius_scaled_by_node(tmp_path):
    geo = '<geometry id="ball"><extra><technique profile="CGL"><sphere><radius>0.5</radius></sphere></technique></extra></geometry>'
    s = load(tmp_path, document(geo, geometry_node("ball", matrix="3 0 0 1 0 3 0 2 0 0 3 3 0 0 0 1")))
    np.testing.assert_allclose(s.sphere_center[0], (1, 2, 3))
    assert s.sphere_radius[0] == pytest.approx(1.5)


# --------------------------------------------------------------------------------------------
# materials


BSDF_BODIES = {
    "emission": (
        "<emission><radiance>1 2 3</radiance></emission>",
        BSDFKind.EMISSION,
        {"emission": (1, 2, 3)},
    ),
    "mirror": (
        "<mirror><reflectance>0.9 0.8 0.7</reflectance></mirror>",
        BSDFKind.MIRROR,
        {"reflectance": (0.9, 0.8, 0.7)},
    ),
    "refraction": (
        "<refraction><transmittance>1 1 1</transmittance><roughness>0</roughness><ior>1.5</ior></refraction>",
        BSDFKind.REFRACTION,
        {"transmittance": (1, 1, 1), "ior": 1.5},
    ),
    "glass": (
        "<glass><reflectance>1 1 1</reflectance><transmittance>0.5 0.5 0.5</transmittance><roughness>0</roughness>"
        "<ior>1.45</ior></glass>",
        BSDFKind.GLASS,
        {"reflectance": (1, 1, 1), "transmittance": (0.5, 0.5, 0.5), "ior": 1.45},
    ),
    "microfacet": (
        "<microfacet><alpha>0.25</alpha><eta>0.059 0.060 0.047</eta><k>4.13 3.59 2.81</k></microfacet>",
        BSDFKind.MICROFACET,
        {"alpha": 0.25, "eta": (0.059, 0.060, 0.047), "k": (4.13, 3.59, 2.81)},
    ),
}


@pytest.mark.parametrize("name", list(BSDF_BODIES))
def test_every_cgl_bsdf_kept_in_material_table(tmp_path, name):
    body, kind, params = BSDF_BODIES[name]
    s = load(
        tmp_path,
        document(
            mesh_geometry(),
            geometry_node(material="mat"),
            effects=cgl_effect("eff", body),
            materials=material("mat", "eff"),
        ),
    )
    m = s.materials.material(0)
    assert m.kind == kind
    for key, value in params.items():
        np.testing.assert_allclose(getattr(m, key), value, rtol=1e-6)


def test_last_cgl_bsdf_wins_and_phong_ignored(tmp_path):
    body = BSDF_BODIES["mirror"][0] + BSDF_BODIES["emission"][0]
    eff = (
        '<effect id="eff"><profile_COMMON><technique sid="common"><phong><diffuse><color>0.1 0.2 0.3 1</color>'
        f'</diffuse></phong></technique></profile_COMMON><extra><technique profile="CGL">{body}</technique></extra></effect>'
    )
    s = load(
        tmp_path,
        document(
            mesh_geometry(), geometry_node(material="mat"), effects=eff, materials=material("mat", "eff")
        ),
    )
    assert s.materials.material(0).kind == BSDFKind.EMISSION


@pytest.mark.parametrize("shader", ["phong", "lambert"])
def test_common_profile_diffuse(tmp_path, shader):
    s = load(
        tmp_path,
        document(
            mesh_geometry(),
            geometry_node(material="mat"),
            effects=phong_effect("eff", "0.1 0.2 0.3 1", shader),
            materials=material("mat", "eff"),
        ),
    )
    np.testing.assert_allclose(s.materials.reflectance[0], (0.1, 0.2, 0.3), rtol=1e-6)


def test_missing_material_target_is_an_error(tmp_path):
    with pytest.raises(gp.SceneError, match="missing id '#nowhere'"):
        load(tmp_path, document(mesh_geometry(), geometry_node(material="nowhere")))


def test_unknown_cgl_element_warns_with_name_and_file(tmp_path):
    path = write(
        tmp_path,
        document(
            mesh_geometry(),
            geometry_node(material="mat"),
            effects=cgl_effect("eff", "<velvet><sheen>1</sheen></velvet>"),
            materials=material("mat", "eff"),
        ),
    )
    with pytest.warns(gp.SceneWarning, match=r"scene\.dae.*<velvet>"):
        gp.load_scene(path)


# --------------------------------------------------------------------------------------------
# lights and cameras


def light_doc(body: str, common: bool = False, matrix: str = "1 0 0 0 0 1 0 2 0 0 1 0 0 0 0 1") -> str:
    tech = (
        f"<technique_common>{body}</technique_common>"
        if common
        else f'<extra><technique profile="CGL">{body}</technique></extra>'
    )
    node = f'<node id="L"><matrix>{matrix}</matrix><instance_light url="#lt"/></node>'
    return document(mesh_geometry(), geometry_node() + node, lights=f'<light id="lt">{tech}</light>')


ATT = "<constant_attenuation>1</constant_attenuation><linear_attenuation>0</linear_attenuation><quadratic_attenuation>0</quadratic_attenuation>"


def test_lights_of_every_kind(tmp_path):
    s = load(tmp_path, light_doc(f"<point><color>1 2 3</color>{ATT}</point>", common=True))
    assert s.lights[0].kind == LightKind.POINT and s.lights[0].is_delta
    np.testing.assert_allclose(s.lights[0].position, (0, 2, 0))
    s = load(tmp_path, light_doc("<ambient><color>0.5 0.5 0.5</color></ambient>"))
    assert s.lights[0].kind == LightKind.AMBIENT and not s.lights[0].is_delta
    s = load(
        tmp_path, light_doc("<area><color>4 4 4</color></area>", matrix="2 0 0 0 0 3 0 1 0 0 1 0 0 0 0 1")
    )
    lt = s.lights[0]
    assert lt.kind == LightKind.AREA and lt.area == pytest.approx(6)
    np.testing.assert_allclose(lt.direction, (0, 0, -1))
    s = load(
        tmp_path,
        light_doc(
            f"<spot><color>1 1 1</color><falloff_angle>45</falloff_angle>"
            f"<falloff_exponent>2</falloff_exponent>{ATT}</spot>"
        ),
    )
    assert s.lights[0].kind == LightKind.SPOT and s.lights[0].falloff_angle == 45


def test_directional_light_keeps_cs184_and_true_direction(tmp_path):
    s = load(
        tmp_path,
        light_doc(
            "<directional><color>1 1 1</color></directional>", matrix="1 0 0 3 0 1 0 0 0 0 1 0 0 0 0 1"
        ),
    )
    lt = s.lights[0]
    np.testing.assert_allclose(lt.direction, (0, 0, 1), atol=1e-6)  # toward the light: -(-Z axis)
    np.testing.assert_allclose(lt.direction_cs184, np.array([3, 0, -1]) / math.sqrt(10), atol=1e-6)


def test_cgl_light_wins_over_common_and_missing_attenuation_rejected(tmp_path):
    both = (
        f'<light id="lt"><technique_common><point><color>1 1 1</color>{ATT}</point></technique_common>'
        '<extra><technique profile="CGL"><area><color>2 2 2</color></area></technique></extra></light>'
    )
    node = '<node id="L"><matrix>1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1</matrix><instance_light url="#lt"/></node>'
    s = load(tmp_path, document(mesh_geometry(), geometry_node() + node, lights=both))
    assert s.lights[0].kind == LightKind.AREA
    with pytest.raises(gp.SceneError, match="constant_attenuation"):
        load(tmp_path, light_doc("<point><color>1 1 1</color></point>", common=True))
    with pytest.raises(gp.SceneError, match="unknown type <laser>"):
        load(tmp_path, light_doc("<laser><color>1 1 1</color></laser>"))


def camera_doc(persp: str, extra_cam: str = "") -> str:
    cam = f'<camera id="cam"><optics><technique_common><perspective>{persp}</perspective></technique_common></optics></camera>'
    return document(
        mesh_geometry(),
        geometry_node() + extra_cam,
        cameras=cam + '<camera id="cam2"><optics><technique_common>'
        "<perspective><xfov>30</xfov><yfov>20</yfov></perspective></technique_common></optics></camera>",
    )


def test_camera_fov_rules(tmp_path):
    s = load(tmp_path, camera_doc("<xfov>60</xfov><yfov>40</yfov>"))
    assert (s.camera.hfov, s.camera.vfov) == (60, 40)
    assert (s.camera.znear, s.camera.zfar) == (0.001, 1000)
    s = load(tmp_path, camera_doc("<xfov>90</xfov><aspect_ratio>2</aspect_ratio>"))
    assert s.camera.vfov == pytest.approx(math.degrees(2 * math.atan(0.5)))
    with pytest.raises(gp.SceneError, match="neither <yfov> nor <aspect_ratio>"):
        load(tmp_path, camera_doc("<xfov>60</xfov>"))
    with pytest.raises(gp.SceneError, match="xfov 180"):
        load(tmp_path, camera_doc("<xfov>180</xfov><yfov>40</yfov>"))
    second = (
        '<node id="C2"><matrix>1 0 0 0 0 1 0 0 0 0 1 5 0 0 0 1</matrix><instance_camera url="#cam2"/></node>'
    )
    s = load(tmp_path, camera_doc("<xfov>60</xfov><yfov>40</yfov>", second))
    assert s.camera.name == "cam2"  # the last camera in node order wins


# --------------------------------------------------------------------------------------------
# bad input: one line naming the file and the problem


@pytest.mark.parametrize(
    "text, message",
    [
        ("<COLLADA><asset>", "malformed XML"),
        ("this is not xml", "malformed XML"),
        ('<?xml version="1.0"?><root/>', "root element is <root>"),
        (document(mesh_geometry(), geometry_node(), up_axis=""), "up_axis is missing"),
        (document(mesh_geometry(), geometry_node("nothere")), "missing id '#nothere'"),
        (document(mesh_geometry(), geometry_node(), cameras="", camera_node=""), "no camera"),
        (document(mesh_geometry(p="0 1 7", vcount="3"), geometry_node()), "vertex index 7 out of range"),
        (document(mesh_geometry(positions="0 0 0 1 x 0 0 1 0"), geometry_node()), "non-numeric"),
        (document(mesh_geometry(pos_count=99), geometry_node()), "count=99"),
        (document(mesh_geometry(count=5), geometry_node()), "count=5"),
        (
            '<?xml version="1.0"?><!DOCTYPE c [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;">]><COLLADA>&b;</COLLADA>',
            "unsafe XML",
        ),
    ],
)
def test_bad_files_raise_one_line_scene_error(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(gp.SceneError) as err:
        gp.load_scene(path)
    assert message in str(err.value)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_missing_file(tmp_path):
    with pytest.raises(gp.SceneError, match="no such file"):
        gp.load_scene(tmp_path / "absent.dae")


# --------------------------------------------------------------------------------------------
# plain meshes through trimesh


def test_load_mesh_formats(tmp_path):
    import trimesh

    box = trimesh.creation.box()
    for ext in ("obj", "ply", "stl", "glb"):
        path = tmp_path / f"box.{ext}"
        box.export(path)
        s = gp.load_scene(path, lights=[])
        assert s.n_triangles == 12, ext
        assert s.camera is not None
        # A closed box gets outward normals (the file's, or flat ones at its 90-degree creases).
        p = s.vertices
        assert np.all(np.einsum("ij,ij->i", s.normals, p - p.mean(axis=0)) > 0), ext
    with pytest.raises(gp.SceneError, match="no such file"):
        gp.load_mesh(tmp_path / "missing.obj")
    (tmp_path / "junk.ply").write_bytes(b"\x00garbage")
    with pytest.raises(gp.SceneError):
        gp.load_mesh(tmp_path / "junk.ply")
