"""Every `gi-render` flag is wired: each in a successful run whose image is bit-identical to the
Python API's with the same settings and seed; `-p` equals the crop of the full frame, `-c` with a
rotated camera equals that camera set up through the API, and `-e` shows the map where the sky is
seen."""

from __future__ import annotations

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.camera import Camera
from gi_pathtracer.cli import main
from gi_pathtracer.lights.environment import EnvironmentMap
from gi_pathtracer.output import read_image, write_image
from gi_pathtracer.scene.default_lights import SKY_RADIANCE

from support.paths import SCENES

SCENE = SCENES / "cbox_spheres.dae"
BASE = ["-q", "-s", "4", "-m", "2", "-r", "32", "24", "-a", "32", "0"]
BASE_API = dict(spp=4, max_depth=2, resolution=(32, 24), adaptive=(32, 0.0))

# flag(s) -> the same settings as API keywords
FLAGS = {
    "-o 0": (["-o", "0"], dict(accumulate=False)),
    "-H": (["-H"], dict(hemisphere=True)),
    "-l 3": (["-l", "3"], dict(light_samples=3)),
    "-b -d": (["-b", "0.05", "-d", "4.5"], dict(lens_radius=0.05, focal_distance=4.5)),
    "--physical": (["--physical"], dict(mode="physical")),
    "--mode physical": (["--mode", "physical"], dict(mode="physical")),
    # at -m 2 roulette never decides anything in a diffuse scene (the first bounce is forced)
    "--rr auto": (["-m", "4", "--rr", "auto"], dict(max_depth=4, rr="auto")),
    "--rr 0.5": (["-m", "4", "--rr", "0.5"], dict(max_depth=4, rr=0.5)),
    "--mis": (["--physical", "--mis"], dict(mode="physical", mis=True)),
    "--roulette-first-bounce": (
        ["-m", "4", "--roulette-first-bounce"],
        dict(max_depth=4, forced_first_bounce=False),
    ),
    "--seed": (["--seed", "7"], dict(seed=7)),
    "--camera file": (["--camera", "file"], dict(camera="file")),
    "--batch": (["--batch", "1000"], dict(batch=1000)),
    "-t 1": (["-t", "1"], dict(threads=1)),
    "-a adaptive": (["-s", "16", "-a", "4", "0.1"], dict(spp=16, adaptive=(4, 0.1))),
}


def cli_image(tmp_path, args: list[str], scene=SCENE, name: str = "cli.exr") -> np.ndarray:
    out = tmp_path / name
    assert main([*args, "-f", str(out), str(scene)]) == 0
    return read_image(out)


def api_image(tmp_path, scene=SCENE, name: str = "api.exr", **kw) -> np.ndarray:
    out = tmp_path / name
    gp.save(gp.render(gp.load_scene(scene), **{**BASE_API, **kw}), out)
    return read_image(out)


@pytest.mark.parametrize("flag", list(FLAGS))
def test_flag_equals_the_api(tmp_path, flag):
    args, kw = FLAGS[flag]
    cli = cli_image(tmp_path, BASE + args)  # a later flag overrides an earlier one (argparse)
    api = api_image(tmp_path, **kw)
    assert np.array_equal(cli, api)
    plain = api_image(tmp_path, name="plain.exr", max_depth=kw.get("max_depth", 2))
    if flag not in ("--batch", "-t 1"):  # those must not change the image; every other flag does
        assert not np.array_equal(cli, plain), f"{flag} changed nothing"
    else:
        assert np.array_equal(cli, plain)


def test_integrator_recursive_equals_the_api(tmp_path):
    args = ["-q", "-s", "1", "-m", "2", "-r", "8", "6", "--integrator", "recursive"]
    cli = cli_image(tmp_path, args)
    api = api_image(tmp_path, spp=1, max_depth=2, resolution=(8, 6), integrator="recursive")
    assert np.array_equal(cli, api)


def test_tonemap_srgb_equals_the_api(tmp_path):
    out = tmp_path / "cli.png"
    assert main([*BASE, "--tonemap", "srgb", "-f", str(out), str(SCENE)]) == 0
    api = tmp_path / "api.png"
    gp.save(gp.render(gp.load_scene(SCENE), **BASE_API), api, tonemap="srgb")
    assert np.array_equal(read_image(out), read_image(api))
    cs184 = tmp_path / "cs184.png"
    gp.save(gp.render(gp.load_scene(SCENE), **BASE_API), cs184)
    assert not np.array_equal(read_image(out), read_image(cs184))


def test_region_equals_the_crop_of_the_full_frame(tmp_path):
    full = cli_image(tmp_path, BASE, name="full.exr")
    part = cli_image(tmp_path, BASE + ["-p", "5", "3", "12", "10"], name="part.exr")
    h = full.shape[0]
    assert part.shape == (10, 12, 3)
    assert np.array_equal(part, full[h - (3 + 10) : h - 3, 5 : 5 + 12])  # Y counts from the bottom


def test_camera_settings_file_with_a_rotation_equals_the_api_camera(tmp_path):
    yaw = np.radians(20)
    c2w = np.array([[np.cos(yaw), 0, np.sin(yaw)], [0, 1, 0], [-np.sin(yaw), 0, np.cos(yaw)]])
    pos = np.array([0.6, 0.8, 4.0])
    nums = [40.0, 30.0, 4 / 3, 0.01, 100.0, *pos, 0, 0.75, 0, 0.0, 0.0, 4.0, 0.1, 100.0, *c2w.ravel()]
    cam_file = tmp_path / "cam.txt"
    cam_file.write_text(" ".join(f"{x:.17g}" for x in nums))
    cli = cli_image(tmp_path, BASE + ["-c", str(cam_file)])
    cam = Camera(pos, c2w, 40.0, 30.0, 32, 24, 0.01, 100.0)
    api = api_image(tmp_path, camera=cam)
    assert np.array_equal(cli, api)
    assert not np.array_equal(cli, api_image(tmp_path, name="plain.exr"))


def test_envmap_shows_the_map_where_the_sky_is_seen(tmp_path):
    import trimesh

    obj = tmp_path / "ball.obj"
    trimesh.creation.icosphere(subdivisions=2, radius=0.2).export(obj)
    h, w = 16, 32
    sky = np.random.default_rng(3).uniform(0.1, 2.0, (h, w, 3)).astype(np.float32)
    exr = tmp_path / "sky.exr"
    write_image(exr, sky)
    # the mesh's literal camera (1 unit away on +Z): the CS184 framing would fill the frame
    args = ["-q", "-s", "1", "-m", "0", "-r", "32", "24", "--camera", "file", "-e", str(exr)]
    img = cli_image(tmp_path, args, scene=obj)
    scene = gp.load_mesh(obj)
    api = api_image(tmp_path, scene=obj, spp=1, max_depth=0, envmap=str(exr), camera="file")
    assert np.array_equal(img, api)
    # pixels that miss the ball see the map along their (pixel-centre) rays, exactly
    cam = Camera.literal(scene, 32, 24)
    py, px = np.mgrid[0:24, 0:32]
    o, d = cam.generate_rays(px.ravel(), py.ravel(), np.full((px.size, 2), 0.5, np.float32))
    expected = EnvironmentMap(sky).radiance(d).reshape(24, 32, 3)[::-1]  # files are top row first
    sky_px = np.all(img != 0, axis=2) & (np.abs(img - expected).max(axis=2) < 1e-5)
    assert sky_px.mean() > 0.5, "most of the frame should be sky"
    # without -e the plain mesh's default sky is seen there instead (`default_lights`: uniform)
    no_env = cli_image(tmp_path, args[:-2], scene=obj, name="noenv.exr")
    np.testing.assert_allclose(no_env[sky_px], SKY_RADIANCE, rtol=1e-6)


def test_lights_and_materials_refuse_negative_or_nan_values():
    with pytest.raises(ValueError, match="must be finite and >= 0"):
        gp.Light(gp.LightKind.AREA, np.array([-1.0, 1, 1]), "lamp")
    with pytest.raises(ValueError, match="must be finite and >= 0"):
        gp.Light(gp.LightKind.POINT, np.array([np.nan, 1, 1]), "bulb")
    with pytest.raises(ValueError, match="negative emission"):  # refused when the material is made
        gp.Material("glow", emission=(-2.0, 0, 0))


def test_one_flag_field_table_for_parser_settings_and_checkpoints():
    """`gi_pathtracer.flags.SETTINGS` is the one table: every entry is a RenderSettings field,
    each of its flags is gi-render's with the field's own name as destination, the checkpoint's
    record (RESUME_KEYS) and the integrators' settings are read from it, and every flag that
    sets a recorded setting is in it."""
    import dataclasses

    from gi_pathtracer.cli import build_parser
    from gi_pathtracer.driver.settings import ESTIMATOR_FIELDS, FLAGS, RESUME_KEYS, RenderSettings
    from gi_pathtracer.flags import SETTINGS
    from gi_pathtracer.integrators.common import Context

    fields = {f.name for f in dataclasses.fields(RenderSettings)}
    dests = {opt: a.dest for a in build_parser()._actions for opt in a.option_strings}
    for s in SETTINGS:
        assert s.field in fields, s.field
        for opt in s.flags:
            assert dests.get(opt) == s.field, (opt, dests.get(opt), s.field)
    assert set(RESUME_KEYS) >= {s.field for s in SETTINGS if s.recorded}
    assert FLAGS["max_depth"] == "-m" and FLAGS["envmap_digest"] == "-e (file content)"
    context_fields = {f.name for f in dataclasses.fields(Context)}
    assert set(ESTIMATOR_FIELDS) <= context_fields
    assert set(ESTIMATOR_FIELDS) == {
        "max_depth",
        "light_samples",
        "hemisphere",
        "accumulate",
        "rr",
        "mis",
        "forced_first_bounce",
    }
    assert set(RenderSettings().estimator_settings()) == set(ESTIMATOR_FIELDS)


def test_gi_check_reads_its_flags_from_the_same_table():
    """gi-check's flags are a subset of the table (`check.cli.CHECK_FIELDS`, each a field its
    parser sets by the field's own name) and become the same settings gi-render's would."""
    from gi_pathtracer.check import cli as check_cli
    from gi_pathtracer.cli import build_parser, settings_from_args
    from gi_pathtracer.flags import BY_FIELD

    parser = check_cli.build_parser()
    dests = {a.dest for a in parser._actions}
    assert set(check_cli.CHECK_FIELDS) <= set(BY_FIELD) and set(check_cli.CHECK_FIELDS) <= dests
    flags = ["-s", "64", "-l", "4", "-m", "5", "-r", "240", "180", "-H", "-a", "16", "0.02", "-o", "0"]
    flags += ["-p", "1", "2", "30", "20", "-b", "0.1", "-d", "3", "-t", "2", "--seed", "7"]
    mine = check_cli.settings_of(parser.parse_args(["a.png", "s.dae", *flags]))
    render = settings_from_args(build_parser().parse_args(["s.dae", *flags]))
    for f in check_cli.CHECK_FIELDS:
        assert getattr(mine, f) == getattr(render, f), f
    assert check_cli.settings_of(parser.parse_args(["a.png", "s.dae", "--physical"])).mode == "physical"
