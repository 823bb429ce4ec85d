"""The API a researcher meets: one set of plain-mesh defaults for Python and gi-render, a soft
full sky behind them, checked merges, a display that works outside Jupyter, and wrong arguments
refused with the parameter's name (issue 28; issue 33 item 5)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import trimesh

import gi_pathtracer as gp

SMALL = dict(resolution=(32, 24), threads=1, adaptive=(1, 0.0))


@pytest.fixture(scope="module")
def torus_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("mesh") / "torus.obj"
    trimesh.creation.torus(1.0, 0.4).export(path)
    return path


def test_load_scene_of_a_plain_mesh_gets_gi_renders_lights_and_framing(torus_file, tmp_path, capsys):
    with pytest.warns(gp.SceneWarning, match="torus.obj has no light: added a sky"):
        scene = gp.load_scene(torus_file)
    assert [lt.name for lt in scene.lights] == ["default-sky", "default-key"]
    r = gp.render(scene, spp=2, max_depth=2, aovs=("coverage",), **SMALL)
    assert r.settings.camera == "fit"
    coverage = float(r.aovs["coverage"].mean())
    assert 0.1 < coverage < 0.6  # the whole torus framed (the cs184 crop at 32 x 24 shows ~0 %)
    # gi-render renders the very same image from the file
    from gi_pathtracer.cli import main

    out = tmp_path / "t.exr"
    assert (
        main(["-q", "-s", "2", "-m", "2", "-r", "32", "24", "-t", "1", "-f", str(out), str(torus_file)]) == 0
    )
    assert "torus.obj has no light: added a sky" in capsys.readouterr().err
    import OpenImageIO as oiio

    cli = oiio.ImageBuf(str(out)).get_pixels(oiio.FLOAT)[..., :3]
    np.testing.assert_array_equal(cli, r.image)


def test_explicit_arguments_turn_the_defaults_off(torus_file):
    with warnings.catch_warnings():
        warnings.simplefilter("error", gp.SceneWarning)
        dark = gp.load_scene(torus_file, lights=[])
    assert dark.lights == []
    key = gp.Light("directional", color=(1, 1, 1), direction=(0, 1, 0))
    own = gp.load_scene(torus_file, lights=[key])
    assert own.lights == [key]
    with pytest.warns(gp.SceneWarning):
        r = gp.render(gp.load_scene(torus_file), camera="cs184", spp=1, max_depth=1, **SMALL)
    assert r.settings.camera == "cs184"


@pytest.mark.parametrize("mode", ["cs184", "physical"])
def test_the_default_sky_is_a_soft_full_sky_behind_the_object(torus_file, mode):
    """Rays that miss see the sky's radiance in both modes, above and below the horizon alike
    (cs184 mode showed black, physical mode a hard horizon at the frame's middle)."""
    with pytest.warns(gp.SceneWarning):
        scene = gp.load_scene(torus_file)
    from gi_pathtracer.scene.default_lights import SKY_RADIANCE

    r = gp.render(scene, spp=1, max_depth=1, mode=mode, aovs=("coverage",), **SMALL)
    background = r.image[r.aovs["coverage"] == 0]
    assert background.size > 0
    np.testing.assert_allclose(background, SKY_RADIANCE, rtol=1e-5)
    h = r.image.shape[0]
    top, bottom = r.image[: h // 4], r.image[-h // 4 :]
    np.testing.assert_allclose(top.mean(), bottom.mean(), rtol=0.2)  # no half-black frame


def test_merge_checks_by_default_and_accepts_resume(cbox, tmp_path):
    a = gp.render(cbox, spp=2, max_depth=1, seed=1, **SMALL)
    b = gp.render(cbox, spp=2, max_depth=2, seed=2, **SMALL)
    for films, why in [
        ([a.film, a.film], "the same film is given twice"),
        ([a.film, gp.render(cbox, spp=2, max_depth=1, seed=1, **SMALL).film], "seed 1 appears twice"),
        ([a.film, b.film], "max_depth"),
    ]:
        with pytest.raises(ValueError, match=why):
            gp.merge(films)
    assert gp.merge([a.film, b.film], check=False).counts().min() == 4  # the expert's way
    small = gp.render(cbox, spp=1, max_depth=1, seed=3, resolution=(16, 12), threads=1)
    with pytest.raises(ValueError, match=r"^cannot merge: film 2 is 16x12, film 1 32x24$"):
        gp.merge([a.film, small.film])
    # resume merges its checkpoint internally: still accepted
    ck = tmp_path / "c.npz"
    gp.render(cbox, spp=2, max_depth=1, seed=4, checkpoint=str(ck), **SMALL)
    resumed = gp.render(cbox, spp=4, max_depth=1, seed=4, resume=gp.load_checkpoint(ck), **SMALL)
    assert resumed.counts.min() == 4


def test_display_outside_a_notebook_falls_back_to_a_progress_bar(cbox, capsys):
    r = gp.render(cbox, spp=2, max_depth=1, display=True, **SMALL)
    assert r.counts.min() == 2 and not r.interrupted
    assert "tile" in capsys.readouterr().err  # tqdm's bar on stderr
    png = r.show()
    assert isinstance(png, bytes) and png.startswith(b"\x89PNG")


def test_progress_is_called_before_a_one_tile_render_ends(cbox):
    seen = []
    gp.render(cbox, spp=1, max_depth=1, progress=lambda done, total: seen.append((done, total)), **SMALL)
    assert seen[0] == (0, 1) and seen[-1] == (1, 1)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: gp.render("x.dae"), r"render: scene must be a Scene .*got str 'x.dae'"),
        (lambda: gp.render(None), r"render: scene must be a Scene .*got None"),
        (lambda: gp.render(trimesh.creation.box()), r"render: scene must be a Scene .*got a trimesh.Trimesh"),
        (lambda: gp.denoise(np.zeros((4, 4, 3))), r"denoise: result must be a RenderResult .*got a numpy"),
        (lambda: gp.save(np.zeros((4, 4, 3)), "x.png"), r"save: result must be a RenderResult"),
        (lambda: gp.merge(gp.Film(2, 2)), r"merge: films must be a list of Film"),
        (lambda: gp.merge([np.zeros(3)]), r"merge: films\[0\] must be a Film"),
        (
            lambda: gp.load_scene(trimesh.creation.box()),
            r"load_scene: path must be a file name.*SceneBuilder",
        ),
        (lambda: gp.load_checkpoint(None), r"load_checkpoint: path must be a file name"),
        (
            lambda: gp.render(gp.SceneBuilder().add_sphere((0, 0, 0), 1).build(), settings=5),
            "settings must be",
        ),
    ],
)
def test_wrong_types_are_refused_with_the_parameters_name(call, message):
    with pytest.raises(TypeError, match=message) as info:
        call()
    assert isinstance(info.value, ValueError)  # code catching bad input as ValueError keeps working


def test_the_smaller_findings(cbox, tmp_path):
    with pytest.raises(ValueError, match=r"spp \(-s\) must be an integer"):
        gp.RenderSettings(spp=-5)
    with pytest.raises(ValueError, match=r"eye \(0, 0, 0\) and target \(0, 0, 0\) must differ"):
        gp.SceneBuilder().set_camera((0, 0, 0), (0, 0, 0))
    (tmp_path / "c1.exr").write_bytes(b"v/1\x01" + bytes(64))
    with pytest.raises(gp.SceneError, match=r"c1.exr: not a gi_pathtracer checkpoint \(an OpenEXR image"):
        gp.load_checkpoint(tmp_path / "c1.exr")
    with pytest.raises(ValueError, match="reflectance .* is above 1"):
        gp.Material("bright", reflectance=(2, 2, 2))  # a scene with it is refused too (numbers.py)
    r = gp.render(cbox, spp=2, max_depth=1, aovs=("depth",), **SMALL)
    with pytest.warns(gp.SceneWarning, match="the AOVs \\(depth\\) need an .exr"):
        gp.save(r, tmp_path / "x.png")
    r.counts[0, 0] = 1  # as a stopped (interrupted) non-adaptive render leaves it
    r.interrupted = True
    assert "(stopped early)" in repr(r) and "adaptive" not in repr(r)
    from gi_pathtracer.cli import build_parser

    assert "coverage" in build_parser().format_help()


def test_a_camera_that_sees_nothing_warns(cbox):
    with pytest.warns(gp.SceneWarning, match="renders black"):
        gp.render(
            cbox,
            camera=gp.Camera.look_at(eye=(0, 50, 0), target=(0, 50, -10), fov=10, resolution=(32, 24)),
            spp=1,
            max_depth=1,
            **SMALL,
        )


def test_a_chi_square_row_of_the_self_test_states_no_bias_percentage():
    from gi_pathtracer.stats import Result

    row = str(Result("shape", np.zeros(3), 3.0, 0.5, float("inf"), 3))
    assert "inf %" not in row and "a test of shape" in row
    assert "detects a 1.5 % bias" in str(Result("mean", np.zeros(3), 3.0, 0.5, 0.015, 3))
