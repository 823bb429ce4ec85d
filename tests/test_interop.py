"""Mitsuba 3 interop both ways worth using: the XML a Mitsuba user opens renders what physical
mode renders, for the lights and BSDFs that used to have no conversion (ambient, environment
map, CS184's pure refraction), and ``gi-render --export-mitsuba`` writes it."""

from __future__ import annotations

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer import stats
from gi_pathtracer.camera import Camera

from support.paths import SCENES
from support.stats import assert_images_agree, physical_renders

mi = pytest.importorskip("mitsuba")


def refraction_scene(ambient: bool = True) -> gp.Scene:
    """A floor, a pure-refraction ball and a diffuse ball under an ambient sky and a point light."""
    import trimesh

    b = gp.SceneBuilder("refraction-test")
    b.add_mesh(trimesh.creation.box(extents=(6, 0.1, 6)), gp.Material("floor", reflectance=(0.6, 0.6, 0.6)))
    b.add_sphere(
        (-0.6, 0.6, 0), 0.55, gp.Material("ball", "refraction", transmittance=(0.9, 0.9, 1.0), ior=1.45)
    )
    b.add_sphere((0.7, 0.45, -0.3), 0.4, gp.Material("clay", reflectance=(0.7, 0.3, 0.2)))
    b.add_light(kind="point", color=(6, 6, 6), position=(0.5, 3, 1.5))
    if ambient:
        b.add_light(kind="ambient", color=(0.4, 0.5, 0.6))
    return b.build()


def xml_renders(path: str, reps: int, spp: int) -> np.ndarray:
    from gi_pathtracer.interop import mitsuba as gm

    mi.set_variant("scalar_rgb")
    gm.register_plugins()
    scene = mi.load_file(path)
    return np.array(
        [np.asarray(mi.render(scene, spp=spp, seed=900 + r))[..., :3] for r in range(reps)], np.float64
    )


def ours(scene, cam, m, reps, spp) -> np.ndarray:
    return physical_renders(scene, cam, m, reps, spp, 300)


def test_exported_xml_with_refraction_and_ambient_renders_like_physical_mode(tmp_path):
    from gi_pathtracer.interop.mitsuba_xml import write_xml

    scene = refraction_scene()
    cam = Camera.look_at((0, 1.6, 4.5), (0, 0.5, 0), fov=45, resolution=(48, 36))
    files = write_xml(scene, tmp_path / "scene.xml", cam, max_depth=4, spp=16)
    text = open(files[0]).read()
    assert 'type="gi_refraction"' in text and 'type="envmap"' in text and "scene_assets/" in text
    assert_images_agree(
        "XML: refraction + ambient + point", ours(scene, cam, 4, 16, 16), xml_renders(files[0], 16, 16)
    )


def test_exported_xml_with_an_environment_map_and_glass(tmp_path):
    from gi_pathtracer.driver.tiles import with_environment
    from gi_pathtracer.interop.mitsuba_xml import write_xml
    from gi_pathtracer.lights.environment import EnvironmentMap

    h, w = 32, 64
    phi = (np.arange(w) + 0.5) / w * 2 * np.pi
    img = np.zeros((h, w, 3), np.float32)
    img[...] = np.stack([0.6 + 0.5 * np.sin(phi), 0.6 + 0.5 * np.cos(phi), 0.6 + 0.3 * np.sin(2 * phi)], -1)[
        None
    ]
    import trimesh

    b = gp.SceneBuilder("env-test")
    b.add_mesh(trimesh.creation.box(extents=(6, 0.1, 6)), gp.Material("floor", reflectance=(0.5, 0.5, 0.5)))
    glass = gp.Material("glass", "glass", reflectance=(1, 1, 1), transmittance=(1, 1, 1), ior=1.5)
    b.add_sphere((-0.5, 0.5, 0), 0.45, glass)
    b.add_sphere((0.6, 0.4, -0.2), 0.35, gp.Material("mirror", "mirror", reflectance=(0.9, 0.8, 0.7)))
    scene = with_environment(b.build(), EnvironmentMap(img, "bands"))
    cam = Camera.look_at((0, 1.0, 3.5), (0, 0.6, 0), fov=50, resolution=(48, 36))
    files = write_xml(scene, tmp_path / "env.xml", cam, max_depth=3, spp=16)
    assert_images_agree(
        "XML: envmap + mirror/glass", ours(scene, cam, 3, 16, 16), xml_renders(files[0], 16, 16), block=12
    )


def test_gi_render_export_mitsuba_writes_a_loadable_scene(tmp_path, capsys):
    from gi_pathtracer.cli import main
    from gi_pathtracer.output import write_image

    xml, sky = tmp_path / "cbox.xml", tmp_path / "sky.exr"
    write_image(sky, np.full((8, 16, 3), 0.3, np.float32))
    scene = str(SCENES / "cbox_spheres.dae")
    rc = main(["-s", "4", "-m", "2", "-r", "32", "24", "-e", str(sky), "--export-mitsuba", str(xml), scene])
    assert rc == 0 and xml.exists() and "wrote" in capsys.readouterr().out
    assert 'type="envmap"' in xml.read_text()  # -e is exported, not dropped
    mi.set_variant("scalar_rgb")
    img = np.asarray(mi.render(mi.load_file(str(xml)), spp=4))
    assert img.shape == (24, 32, 3) and img.mean() > 0.05
    assert not list(tmp_path.glob("*.png"))  # exported, not rendered


def test_refraction_as_a_plain_dielectric_opens_without_the_plugin_and_is_darker(tmp_path):
    """The approximation loses the Fresnel-reflected light through the ball: the same test that
    passes with the plugin detects it (the comparison has the power to see the difference)."""
    from gi_pathtracer.interop.mitsuba_xml import write_xml

    scene = refraction_scene()
    cam = Camera.look_at(
        (-0.6, 0.9, 3.0), (-0.6, 0.6, 0), fov=20, resolution=(24, 18)
    )  # the ball fills the view
    files = write_xml(scene, tmp_path / "plain.xml", cam, 4, 16, refraction="dielectric")
    assert "gi_refraction" not in open(files[0]).read()
    mine, theirs = ours(scene, cam, 4, 12, 16), xml_renders(files[0], 12, 16)
    whole = stats.welch("plain dielectric", mine.mean(axis=(1, 2)), theirs.mean(axis=(1, 2)))
    assert not whole.passed and theirs.mean() < mine.mean(), str(whole)
