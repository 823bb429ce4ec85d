"""The Python API a researcher builds on: scenes from code, validated lights and materials,
cameras, AOVs fit for compositing, films and checkpoints that know what they hold, readable
objects and a clean namespace."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import trimesh

import gi_pathtracer as gp
from gi_pathtracer.camera import Camera
from gi_pathtracer.film import Film

SMALL = dict(resolution=(32, 24), threads=1, adaptive=(1, 0.0))


def lit_box_scene() -> gp.Scene:
    """A floor, a red sphere and an area light, built in code."""
    b = gp.SceneBuilder()
    floor = gp.Material("floor", reflectance=(0.5, 0.5, 0.5))
    red = gp.Material("red", "diffuse", reflectance=(0.7, 0.1, 0.1))
    b.add_mesh(trimesh.creation.box(extents=(4, 0.1, 4)), floor, name="floor")
    b.add_sphere((0, 0.55, 0), 0.5, red)
    b.add_light(
        kind="area",
        color=(6, 6, 6),
        position=(0, 2.5, 0),
        direction=(0, -1, 0),
        dim_x=(1, 0, 0),
        dim_y=(0, 0, 1),
    )
    b.set_camera(eye=(0, 1.5, 5), target=(0, 0.5, 0), hfov=40)
    return b.build()


# -- scenes from code ----------------------------------------------------------------------
def test_builder_makes_a_scene_that_renders():
    scene = lit_box_scene()
    assert (scene.n_triangles, scene.n_spheres, len(scene.materials), len(scene.lights)) == (12, 1, 2, 1)
    assert [name for name, _, _ in scene.mesh_ranges] == ["floor"]
    r = gp.render(scene, spp=4, max_depth=2, camera="file", **SMALL)
    assert r.image.mean() > 0.01
    centre = r.image[10:14, 14:18].mean(axis=(0, 1))  # the red sphere fills the view's centre
    assert centre[0] > 2 * centre[1]


def test_builder_shares_a_material_by_identity_and_accepts_arrays():
    m = gp.Material("m")
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    scene = gp.SceneBuilder().add_mesh((v, [[0, 1, 2]]), m).add_mesh((v + 2, [[0, 1, 2]]), m).build()
    assert len(scene.materials) == 1 and scene.n_triangles == 2
    assert scene.camera is not None  # a framing camera when none is set


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda b: b.add_mesh((np.zeros((3, 2)), [[0, 1, 2]])), r"vertices must be a finite \(V, 3\) array"),
        (lambda b: b.add_mesh((np.zeros((3, 3)), [[0, 1, 3]])), "face index is outside"),
        (lambda b: b.add_mesh("not a mesh"), "expected a trimesh object"),
        (lambda b: b.add_sphere((0, 0, 0), -1), "radius must be a number > 0"),
        (lambda b: b.add_sphere((0, 0), 1), "center must be 3 finite numbers"),
        (lambda b: b.add_light(kind="point", color=(1, 1)), "color must be 3 numbers"),
        (lambda b: b.set_camera((0, 0, 0), (0, 0, 0)), "must differ"),
        (lambda b: b.set_camera((0, 1, 0), (0, 0, 0)), "parallel to the view"),
        (lambda b: b.build(), "no meshes or spheres"),
    ],
)
def test_builder_refuses_bad_input_with_a_clear_error(call, message):
    with pytest.raises(ValueError, match=message):
        call(gp.SceneBuilder())


def test_light_converts_its_inputs_when_created():
    light = gp.Light(gp.LightKind.POINT, color=(5, 5, 5), position=(0, 3, 3))
    assert light.position.dtype == np.float32 and light.position.tolist() == [0, 3, 3]
    assert gp.Light("directional", (1, 1, 1), direction=(0, 2, 0)).direction.tolist() == [0, 1, 0]
    scene = gp.SceneBuilder().add_mesh(trimesh.creation.box()).add_light(light).build()
    assert gp.render(scene, spp=1, max_depth=1, **SMALL).image.max() > 0  # renders, no astype error


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: gp.Light("laser", (1, 1, 1)), "kind must be one of"),
        (lambda: gp.Light("point", (1, 1, 1), position=(0, np.nan, 0)), "position must be 3 finite"),
        (lambda: gp.Light("spot", (1, 1, 1), direction=(0, 0, 0)), "direction must not be"),
        (lambda: gp.Light("area", (1, 1, 1), direction=(0, -1, 0)), "edge vectors"),
        (lambda: gp.Material("x", kind="mirorr"), "kind must be one of"),
        (lambda: gp.Material("x", reflectance=(1, -1, 0)), "negative reflectance"),
        (lambda: gp.Material("x", reflectance=(1, 1)), "reflectance must be 3 finite numbers"),
        (lambda: gp.Material("x", "glass", ior=0), "ior must be > 0"),
        (lambda: gp.Material("x", "microfacet"), "alpha must be > 0"),
        (lambda: gp.Material("x", ior="1.5"), "ior must be a number"),
    ],
)
def test_lights_and_materials_refuse_bad_values_when_created(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_material_kind_by_name_any_case():
    assert gp.Material("x", kind="Mirror").kind == gp.BSDFKind.MIRROR
    assert gp.Material("x", kind=4).kind == gp.BSDFKind.GLASS


def test_load_mesh_takes_trimesh_objects_and_keeps_gltf_materials(tmp_path):
    red, blue = trimesh.creation.box(), trimesh.creation.icosphere()
    blue.apply_translation((3, 0, 0))
    pbr = trimesh.visual.material.PBRMaterial
    red.visual = trimesh.visual.TextureVisuals(
        material=pbr(baseColorFactor=[200, 20, 20, 255], metallicFactor=0.0)
    )
    blue.visual = trimesh.visual.TextureVisuals(
        material=pbr(baseColorFactor=[20, 20, 200, 255], metallicFactor=0.0, emissiveFactor=[0.5, 0.5, 0.5])
    )
    trimesh.Scene([red, blue]).export(tmp_path / "two.glb")
    for source in (tmp_path / "two.glb", trimesh.load(tmp_path / "two.glb")):
        scene = gp.load_mesh(source, lights=[])
        refl = {tuple(round(float(x), 3) for x in m) for m in scene.materials.reflectance}
        assert refl == {(0.784, 0.078, 0.078), (0.078, 0.078, 0.784)}, refl
        assert scene.materials.emission.max() == pytest.approx(0.5)
    one = gp.load_mesh(red, lights=[])
    assert one.n_triangles == 12 and one.materials.reflectance[0, 0] > 0.7
    metal = trimesh.creation.box()
    metal.visual = trimesh.visual.TextureVisuals(
        material=pbr(baseColorFactor=[230, 200, 150, 255], metallicFactor=1.0)
    )
    m = gp.load_mesh(metal, lights=[]).materials.material(0)
    assert m.kind == gp.BSDFKind.MICROFACET and m.alpha == pytest.approx(1.0)
    f0 = ((np.array(m.eta) - 1) / (np.array(m.eta) + 1)) ** 2
    assert np.allclose(
        f0, np.array([230, 200, 150]) / 255, atol=1e-6
    )  # Fresnel at normal incidence = base colour


def test_face_colours_become_materials(tmp_path):
    box = trimesh.creation.box()
    colours = np.tile([200, 30, 30, 255], (12, 1))
    colours[:6] = [30, 200, 30, 255]
    box.visual.face_colors = colours
    box.export(tmp_path / "two.ply")
    scene = gp.load_mesh(tmp_path / "two.ply", lights=[])
    assert len(scene.materials) == 2
    assert len(set(scene.face_material.tolist())) == 2


# -- cameras --------------------------------------------------------------------------------
def test_camera_look_at():
    cam = Camera.look_at((0, 0, 5), (0, 0, 0), fov=60, resolution=(40, 20))
    assert cam.hfov == pytest.approx(60)
    assert math.tan(math.radians(cam.vfov) / 2) == pytest.approx(math.tan(math.radians(30)) / 2)
    o, d = cam.generate_rays(np.array([20]), np.array([10]), np.array([[0.0, 0.0]]))
    assert np.allclose(d[0], [0, 0, -1], atol=1e-6) and np.allclose(o[0], [0, 0, 5])
    with pytest.raises(ValueError, match="fov must be in"):
        Camera.look_at((0, 0, 5), (0, 0, 0), fov=180)
    assert "Camera 40x20 at (0, 0, 5)" in repr(cam)


def test_camera_fit_shows_the_whole_800x600_framing_at_any_size(cbox):
    full = Camera.cs184(cbox, 800, 600)
    for w, h in ((160, 120), (200, 100), (90, 160)):
        fit = Camera.fit(cbox, w, h)
        assert np.allclose(fit.position, full.position) and np.allclose(fit.c2w, full.c2w)
        # the 800x600 frame's corners stay inside the fitted frame, touching it on one axis
        fx, fy = (math.tan(math.radians(a) / 2) for a in (fit.hfov, fit.vfov))
        gx, gy = (math.tan(math.radians(a) / 2) for a in (full.hfov, full.vfov))
        assert fx >= gx - 1e-12 and fy >= gy - 1e-12
        assert min(fx - gx, fy - gy) == pytest.approx(0, abs=1e-12)
        assert fx / fy == pytest.approx(w / h)
    assert (Camera.fit(cbox, 800, 600).hfov, Camera.fit(cbox, 800, 600).vfov) == (full.hfov, full.vfov)
    small = gp.render(cbox, spp=1, max_depth=0, resolution=(80, 60), camera="fit")
    assert small.image.mean() > 0  # the lamp is in view (CS184's 80x60 crop shows only the back wall)


def test_plain_mesh_file_camera_sees_the_object(tmp_path):
    trimesh.creation.icosphere().export(tmp_path / "ball.stl")
    sky = gp.Light("ambient", (1, 1, 1))
    scene = gp.load_mesh(tmp_path / "ball.stl", lights=[sky])
    lit = gp.render(scene, spp=2, max_depth=1, camera="file", aovs="coverage", **SMALL)
    assert np.allclose(Camera.literal(scene, 32, 24).position, Camera.cs184(scene, 32, 24).position)
    cov = lit.aovs["coverage"]
    assert cov[12, 16] == 1 and 0.05 < cov.mean() < 0.6  # the whole ball in view, not the camera inside it
    assert lit.image[12, 16].mean() > 0.1


def test_conflicting_camera_settings_are_refused(cbox, tmp_path):
    with pytest.raises(ValueError, match="both give the camera"):
        gp.RenderSettings(camera="file", camera_settings=str(tmp_path / "c.txt")).validate()
    cam = Camera.look_at((0, 0, 5), (0, 0, 0), resolution=(32, 24))
    with pytest.raises(ValueError, match="do not apply to a Camera object"):
        gp.RenderSettings(camera=cam, resolution=(32, 24), lens_radius=0.1).validate()


# -- AOVs -----------------------------------------------------------------------------------
def test_aovs_average_over_hits_with_coverage():
    """The sphere's silhouette against the empty background: coverage strictly between 0 and 1,
    normals of unit length where every sample hit, misses NaN / inf, depth the ray distance."""
    b = gp.SceneBuilder().add_sphere((0, 0, 0), 1.0).add_light(kind="ambient", color=(1, 1, 1))
    b.set_camera(eye=(0, 0, 4), target=(0, 0, 0), hfov=40)
    r = gp.render(b.build(), spp=16, max_depth=1, camera="file", aovs="coverage,normal,depth,albedo", **SMALL)
    cov, n, depth, albedo = (r.aovs[k] for k in ("coverage", "normal", "depth", "albedo"))
    full, empty, edge = cov == 1, cov == 0, (cov > 0) & (cov < 1)
    assert full.any() and empty.any() and edge.any()
    assert np.all(np.linalg.norm(n[full], axis=1) > 0.98)  # means of unit normals within a pixel
    assert np.isnan(n[empty]).all() and np.isinf(depth[empty]).all()
    assert np.all(np.isfinite(depth[edge])) and np.all(depth[edge] > 2.5)  # not pulled toward 0 by misses
    assert depth[12, 16] == pytest.approx(3.0, abs=0.02)  # distance from the eye to the sphere's front
    assert np.allclose(albedo[full], 0.5) and np.allclose(albedo[empty], 0)
    assert np.allclose(albedo[edge][:, 0], 0.5 * cov[edge], atol=1e-6)  # premultiplied by coverage


def test_albedo_is_defined_for_every_bsdf():
    from gi_pathtracer.driver.aovs import bsdf_albedo
    from gi_pathtracer.scene.model import MaterialTable

    mats = MaterialTable.from_materials(
        [
            gp.Material("d", reflectance=(0.2, 0.4, 0.6)),
            gp.Material("m", "mirror", reflectance=(0.9, 0.9, 0.9)),
            gp.Material("gold", "microfacet", alpha=0.3, eta=(0.2, 0.4, 1.4), k=(3.6, 2.4, 1.8)),
            gp.Material("r", "refraction", transmittance=(1, 1, 1), ior=1.5),
            gp.Material("g", "glass", reflectance=(1, 1, 1), transmittance=(0.5, 0.5, 0.5), ior=1.5),
            gp.Material("e", "emission", reflectance=(0, 0, 0), emission=(3, 3, 3)),
        ]
    )
    a = bsdf_albedo(mats)
    assert np.allclose(a[0], (0.2, 0.4, 0.6)) and np.allclose(a[1], 0.9) and np.allclose(a[3], 1)
    eta, k = np.array([0.2, 0.4, 1.4]), np.array([3.6, 2.4, 1.8])
    assert np.allclose(a[2], ((eta - 1) ** 2 + k**2) / ((eta + 1) ** 2 + k**2), atol=1e-6)
    assert np.all(a[2] > 0.3)  # not 0, as the reflectance field of a microfacet material is
    assert np.allclose(a[4], 0.04 + 0.96 * 0.5) and np.allclose(a[5], 0)


def test_region_exr_carries_its_data_window(cbox, tmp_path):
    import OpenImageIO as oiio

    r = gp.render(cbox, spp=1, max_depth=1, resolution=(40, 30), region=(4, 2, 10, 8), aovs=("coverage",))
    gp.save(r, tmp_path / "cell.exr")
    spec = oiio.ImageInput.open(str(tmp_path / "cell.exr")).spec()
    assert (spec.x, spec.y, spec.width, spec.height) == (4, 30 - 10, 10, 8)
    assert (spec.full_x, spec.full_y, spec.full_width, spec.full_height) == (0, 0, 40, 30)
    assert "A" in spec.channelnames and spec.alpha_channel >= 0


# -- films, checkpoints, objects ------------------------------------------------------------
def test_film_merge_returns_a_new_film_and_refuses_the_same_samples_twice(cbox):
    a = gp.render(cbox, spp=2, max_depth=1, seed=1, **SMALL).film
    b = gp.render(cbox, spp=2, max_depth=1, seed=2, **SMALL).film
    before = a.count.copy()
    m = a.merge(b)
    assert np.array_equal(a.count, before) and np.array_equal(m.count, 2 * before)
    with pytest.raises(ValueError, match="same film is given twice"):
        a.merge(a)
    with pytest.raises(ValueError, match="seed 1 appears twice"):
        a.merge(gp.render(cbox, spp=2, max_depth=1, seed=1, **SMALL).film)
    with pytest.raises(ValueError, match="max_depth"):
        a.merge(gp.render(cbox, spp=2, max_depth=2, seed=3, **SMALL).film)


def test_resume_reads_its_settings_from_the_checkpoint(cbox, tmp_path):
    ck = str(tmp_path / "run.npz")
    gp.render(cbox, spp=4, max_depth=2, light_samples=2, seed=5, mode="physical", checkpoint=ck, **SMALL)
    film = gp.load_checkpoint(ck)
    s = gp.RenderSettings.from_checkpoint(film, spp=8)
    assert (s.max_depth, s.light_samples, s.seed, s.mode, s.resolution) == (2, 2, 5, "physical", (32, 24))
    resumed = gp.render(cbox, s, resume=film)
    whole = gp.render(cbox, spp=8, max_depth=2, light_samples=2, seed=5, mode="physical", **SMALL)
    assert np.array_equal(resumed.image, whole.image)
    with pytest.raises(ValueError, match="cannot change on resume"):
        gp.RenderSettings.from_checkpoint(film, max_depth=3)
    with pytest.raises(ValueError, match="may only raise -s"):
        gp.RenderSettings.from_checkpoint(film, spp=2)


def test_checkpoint_records_the_camera(cbox, tmp_path):
    ck = str(tmp_path / "run.npz")
    gp.render(cbox, spp=1, max_depth=1, camera="fit", checkpoint=ck, **SMALL)
    with pytest.raises(gp.SceneError, match="camera"):
        gp.render(cbox, spp=2, max_depth=1, camera="cs184", resume=gp.load_checkpoint(ck), **SMALL)


def test_progress_reports_only_finished_tiles(cbox):
    import threading

    stop, seen = threading.Event(), []

    def progress(done, total):
        seen.append((done, total))
        stop.set()  # stop after the first finished tile

    r = gp.render(
        cbox, spp=64, max_depth=1, resolution=(64, 48), threads=1, batch=256, progress=progress, stop=stop
    )
    assert r.interrupted
    done, total = seen[-1]
    finished = 0
    from gi_pathtracer.driver.tiles import TileRenderer

    tiles = TileRenderer(cbox, r.settings).tiles()
    for x, y, w, h in tiles:
        cell = r.film.count[y : y + h, x : x + w] >= 64
        finished += bool(np.all(cell | r.film.converged[y : y + h, x : x + w]))
    assert done == finished < total


def test_objects_have_short_reprs(cbox):
    r = gp.render(cbox, spp=2, max_depth=1, aovs=("depth",), **SMALL)
    for obj in (cbox, r, r.film, r.settings.camera, cbox.materials, cbox.lights[0]):
        assert len(repr(obj)) < 200, repr(obj)
    assert repr(cbox).startswith("<Scene ") and "triangles" in repr(cbox)
    assert repr(r).startswith("<RenderResult 32x24") and "2 spp" in repr(r)
    assert "Film 32x24" in repr(r.film)


def test_aovs_accept_a_string_or_a_sequence():
    assert gp.RenderSettings(aovs="depth").validate().aovs == ("depth",)
    assert gp.RenderSettings(aovs="albedo, normal").validate().aovs == ("albedo", "normal")
    assert gp.RenderSettings(aovs=["spp"]).validate().aovs == ("spp",)
    with pytest.raises(ValueError, match="unknown AOV 'dpeth'"):
        gp.RenderSettings(aovs="dpeth").validate()


def test_public_namespace_is_clean_and_complete():
    names = dir(gp)
    assert "annotations" not in names and "importlib" not in names
    assert set(gp.__all__) <= set(names)
    for name in gp.__all__:
        obj = getattr(gp, name)
        if name != "__version__":
            assert (obj.__doc__ or "").strip(), f"gp.{name} has no docstring"


def test_public_functions_have_numpy_docstrings():
    """Every public function and class of the namespace documents its parameters."""
    for name in ("render", "load_scene", "load_mesh", "save", "merge", "load_checkpoint"):
        doc = getattr(gp, name).__doc__
        assert "Parameters" in doc and "Returns" in doc, name
    settings_doc = gp.RenderSettings.__doc__
    for f in gp.RenderSettings.__dataclass_fields__:
        assert f"    {f} :" in settings_doc, f"RenderSettings.{f} is not documented"


def test_envmap_must_be_hdr(tmp_path):
    from gi_pathtracer.lights.environment import EnvironmentMap

    (tmp_path / "sky.png").write_bytes(b"not really")
    with pytest.raises(gp.SceneError, match="must be linear OpenEXR"):
        EnvironmentMap.load(tmp_path / "sky.png")


def test_json_meta_of_a_checkpoint_is_readable(cbox, tmp_path):
    ck = str(tmp_path / "run.npz")
    gp.render(cbox, spp=1, max_depth=1, checkpoint=ck, **SMALL)
    with np.load(ck) as z:
        meta = json.loads(str(z["meta"]))
    assert meta["settings"]["camera"] == "cs184" and meta["scene"] == cbox.content_hash()
    assert isinstance(Film.load(ck), Film)


def test_the_documented_example_of_a_scene_from_code_runs(tmp_path, monkeypatch):
    """The "A scene from code" block of the documentation (docs/api.md), verbatim: builds, renders,
    writes its EXR."""
    from support.paths import ROOT

    text = (ROOT / "docs" / "api.md").read_text()
    block = text.split("## A scene from code, rendered, with its AOVs", 1)[1].split("```python\n", 1)[1]
    code = block.split("```", 1)[0]
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(code, "docs/api.md", "exec"), namespace)
    r = namespace["r"]
    assert (tmp_path / "glass.exr").exists() and r.image.shape == (240, 320, 3)
    assert np.isinf(r.aovs["depth"]).any() and (r.aovs["coverage"] == 1).any()


def test_cli_resume_needs_only_the_checkpoint_and_continues_exactly(tmp_path):
    import OpenImageIO as oiio

    from gi_pathtracer.cli import main

    from support.paths import SCENES

    scene = str(SCENES / "cbox_spheres.dae")
    flags = ["-q", "-m", "3", "-l", "2", "-r", "32", "24", "--seed", "4", "-a", "4", "0.05"]
    ck, half, resumed, whole = (
        str(tmp_path / n) for n in ("run.npz", "half.exr", "resumed.exr", "whole.exr")
    )
    assert main(flags + ["-s", "8", "--checkpoint", ck, "-f", half, scene]) == 0
    assert main(["-q", "--resume", ck, "-s", "16", "-t", "1", "-f", resumed]) == 0  # no scene, no flags
    assert main(flags + ["-s", "16", "-f", whole, scene]) == 0

    def pixels(p):
        return oiio.ImageBuf(p).get_pixels(oiio.FLOAT)

    assert np.array_equal(pixels(resumed), pixels(whole))


def test_every_public_method_of_the_public_classes_has_a_docstring():
    import inspect

    missing = []
    for name in gp.__all__:
        obj = getattr(gp, name)
        if not inspect.isclass(obj):
            continue
        for attr, member in inspect.getmembers(obj):
            fn = member.fget if isinstance(member, property) else member
            if attr.startswith("_") or not (inspect.isfunction(fn) or inspect.ismethod(fn)):
                continue
            if not (fn.__doc__ or "").strip():
                missing.append(f"{name}.{attr}")
    assert not missing, missing


def test_progress_false_is_silent_and_a_non_callable_is_refused(cbox, capsys):
    gp.render(cbox, spp=1, max_depth=1, resolution=(16, 12), progress=False)
    assert capsys.readouterr().err == ""
    with pytest.raises(TypeError, match="render: progress must be a callable"):
        gp.render(cbox, spp=1, resolution=(16, 12), progress=3)
