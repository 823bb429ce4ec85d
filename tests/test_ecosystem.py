"""Meeting users where they are: denoising with Open Image Denoise (beside the unbiased image,
never instead of it), AOVs from the render's own camera pass, plain meshes lit by default, a
warning for scenes that would render black, and the live display's rounds."""

from __future__ import annotations

import dataclasses

import numpy as np
import OpenImageIO as oiio
import pytest
import trimesh

import gi_pathtracer as gp

from support.paths import SCENES

SMALL = dict(resolution=(64, 48), threads=2, adaptive=(1, 0.0))


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a, np.float64) - b) ** 2)))


def test_denoise_brings_a_noisy_render_closer_to_the_reference(cbox):
    pytest.importorskip("pyoidn", reason="the 'denoise' extra (pyoidn) is not installed")
    ref = gp.render(cbox, spp=512, max_depth=3, seed=1, **SMALL).image
    noisy = gp.render(cbox, spp=8, max_depth=3, seed=2, aovs=("albedo", "normal"), **SMALL)
    den = gp.denoise(noisy)
    assert den.shape == noisy.image.shape and den.dtype == np.float32 and np.all(np.isfinite(den))
    assert rmse(den, ref) < 0.7 * rmse(noisy.image, ref)
    assert abs(den.mean() - ref.mean()) < 0.05 * ref.mean()  # biased a little, not darkened or brightened
    colour_only = gp.denoise(dataclasses.replace(noisy, aovs={}))
    assert colour_only.shape == den.shape


def test_gi_render_denoise_keeps_the_unbiased_image(tmp_path, capsys):
    pytest.importorskip("pyoidn", reason="the 'denoise' extra (pyoidn) is not installed")
    from gi_pathtracer.cli import main

    scene = str(SCENES / "cbox_spheres.dae")
    flags = ["-q", "-s", "4", "-m", "2", "-r", "40", "30", "--seed", "3", "-a", "4", "0"]
    assert main(flags + ["--denoise", "-f", str(tmp_path / "out.exr"), scene]) == 0
    assert main(flags + ["-f", str(tmp_path / "plain.exr"), scene]) == 0

    def px(name):
        return oiio.ImageBuf(str(tmp_path / name)).get_pixels(oiio.FLOAT)

    assert np.array_equal(px("out.exr"), px("plain.exr"))  # -f is the unbiased render, bit for bit
    assert (tmp_path / "out_denoised.exr").exists() and not np.array_equal(
        px("out_denoised.exr"), px("out.exr")
    )
    assert oiio.ImageInput.open(str(tmp_path / "out.exr")).spec().nchannels == 3  # no AOVs forced into it


def test_denoise_without_the_extra_is_a_clear_error(cbox, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pyoidn", None)
    r = gp.render(cbox, spp=1, max_depth=1, **SMALL)
    with pytest.raises(ValueError, match=r"pip install 'gi_pathtracer\[denoise\]'"):
        gp.denoise(r)


def test_aovs_come_from_the_camera_pass(cbox):
    """Asking for AOVs traces no extra rays (the camera rays' hits are reused) and changes no bit
    of the image."""
    plain = gp.render(cbox, spp=4, max_depth=2, seed=5, **SMALL)
    with_aovs = gp.render(cbox, spp=4, max_depth=2, seed=5, aovs="albedo,normal,depth,coverage", **SMALL)
    assert np.array_equal(plain.image, with_aovs.image)
    assert with_aovs.stats.rays == plain.stats.rays
    recursive = gp.render(
        cbox, spp=1, max_depth=1, seed=5, resolution=(8, 6), integrator="recursive", aovs="depth"
    )
    wavefront = gp.render(cbox, spp=1, max_depth=1, seed=5, resolution=(8, 6), aovs="depth")
    assert np.allclose(recursive.aovs["depth"], wavefront.aovs["depth"])


def test_a_plain_mesh_without_lights_is_lit_by_default(tmp_path, capsys):
    from gi_pathtracer.cli import main

    trimesh.creation.icosphere(subdivisions=2).export(tmp_path / "ball.obj")
    out = tmp_path / "ball.exr"
    argv = [
        "-s",
        "4",
        "-m",
        "2",
        "-r",
        "48",
        "36",
        "--aov",
        "coverage",
        "-f",
        str(out),
        str(tmp_path / "ball.obj"),
    ]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "ball.obj has no light: added a sky" in err and err.count("\n") == 1
    img = oiio.ImageBuf(str(out)).get_pixels(oiio.FLOAT)
    ball = img[img[..., 3] == 1][:, :3]  # (the sky is behind it: coverage tells the ball)
    assert 0.05 < len(ball) / (48 * 36) < 0.8  # the whole ball framed (--camera fit), not a crop
    assert 0.1 < ball.mean() and np.percentile(ball, 99) < 1.0  # lit, not clipped
    lit, shadowed = np.percentile(ball.mean(axis=1), [90, 10])
    assert lit > 2 * shadowed  # shaded by the key light, not flat


def test_a_dae_without_light_warns_that_it_will_be_black(tmp_path, capsys):
    from gi_pathtracer.cli import main

    from support import daegen

    dark = daegen.write(tmp_path, daegen.document(daegen.mesh_geometry(), daegen.geometry_node()), "dark.dae")
    assert main(["-q", "-s", "1", "-r", "16", "12", "-f", str(tmp_path / "d.png"), str(dark)]) == 0
    err = capsys.readouterr().err
    assert "dark.dae has no light and no environment map (-e): the image will be black" in err


def test_render_warns_for_a_scene_without_light():
    scene = gp.SceneBuilder().add_mesh(trimesh.creation.box()).build()
    with pytest.warns(gp.SceneWarning, match="the image will be black"):
        gp.render(scene, spp=1, max_depth=1, **SMALL)


def test_live_rounds_end_bit_identical_to_a_plain_render(cbox, monkeypatch):
    """The live display's rounds (each resuming the last) give the plain render's bits."""
    pytest.importorskip("IPython")
    from gi_pathtracer.driver import live

    shown = []
    monkeypatch.setattr("gi_pathtracer.progress.in_notebook", lambda: True)  # as in a Jupyter kernel
    monkeypatch.setattr(
        "IPython.display.display",
        lambda *a, **k: type("H", (), {"update": lambda self, x: shown.append(x)})(),
    )
    kw = dict(spp=64, max_depth=2, seed=9, resolution=(48, 36), adaptive=(8, 0.05))
    plain = gp.render(cbox, **kw)
    shown_result = gp.render(cbox, display=True, **kw)
    assert live.rounds(shown_result.settings) == [8, 16, 32, 64]
    assert len(shown) == 4 and not shown_result.interrupted
    assert np.array_equal(plain.image, shown_result.image) and np.array_equal(
        plain.counts, shown_result.counts
    )


def test_live_bar_is_tqdms_text_bar_without_ipywidgets(monkeypatch):
    """In a notebook without ipywidgets, ``tqdm.auto`` warns "IProgress not found" (notebook 07's
    page showed it); the live display picks the text bar there instead, the widget where it can."""
    import importlib.util

    import tqdm.notebook
    import tqdm.std

    from gi_pathtracer.driver import live

    real = importlib.util.find_spec
    for spec, bar in ((None, tqdm.std.tqdm), (object(), tqdm.notebook.tqdm)):
        monkeypatch.setattr(
            importlib.util, "find_spec", lambda n, *a, spec=spec: spec if n == "ipywidgets" else real(n, *a)
        )
        assert live._progress_bar() is bar
