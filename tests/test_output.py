"""Tone maps, image files and atomic writes."""

from __future__ import annotations

import os

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.output import cs184_tonemap, rate_image, read_image, srgb_tonemap, write_image


def test_cs184_tonemap_reference_points():
    c = np.array([0.01, 0.05, 0.1, 0.25, 0.5, 0.7071, 1 / np.sqrt(2) + 1e-9, 5.0, -1.0, np.nan])
    assert cs184_tonemap(c).tolist() == [36, 76, 104, 158, 217, 254, 255, 255, 0, 0]


def test_srgb_tonemap_known_values():
    assert srgb_tonemap(np.array([0.0, 0.0031308, 0.5, 1.0, 2.0])).tolist() == [
        0,
        10,
        188,
        255,
        255,
    ]  # 12.92 x 0.0031308 x 255 = 10.3


def test_png_is_rgba_top_row_first_and_exr_is_linear(tmp_path):
    img = np.zeros((4, 6, 3), np.float32)
    img[0] = 0.5  # top row
    img[-1, :, 1] = 3.25
    write_image(tmp_path / "a.png", img)
    png = read_image(tmp_path / "a.png")
    assert png.shape == (4, 6, 4)
    np.testing.assert_allclose(png[0, :, :3] * 255, 217, atol=1e-3)
    np.testing.assert_allclose(png[..., 3], 1.0)
    write_image(tmp_path / "a.exr", img)
    np.testing.assert_array_equal(read_image(tmp_path / "a.exr"), img)


def test_failed_write_leaves_no_file(tmp_path, monkeypatch):
    import gi_pathtracer.output as out

    def boom(*a, **k):
        raise RuntimeError("disk on fire")

    target = tmp_path / "x.png"
    monkeypatch.setattr(np, "ascontiguousarray", boom)
    with pytest.raises(RuntimeError):
        out.write_image(target, np.zeros((2, 2, 3), np.float32))
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    "name, message", [("x.gif", "unknown image extension"), ("nodir/x.png", "does not exist")]
)
def test_bad_output_paths(tmp_path, name, message):
    with pytest.raises(gp.SceneError, match=message):
        write_image(tmp_path / name, np.zeros((2, 2, 3), np.float32))


def test_rate_ramp():
    rgb = rate_image(np.array([[0, 16, 32]]), 32)
    assert rgb[0].tolist() == [[0, 0, 255], [0, 255, 0], [255, 0, 0]]


@pytest.mark.parametrize("ext", [".hdr", ".tif"])
def test_other_float_formats_round_trip(tmp_path, ext):
    img = np.random.default_rng(0).uniform(0, 4, (5, 7, 3)).astype(np.float32)
    write_image(tmp_path / f"a{ext}", img)
    back = read_image(tmp_path / f"a{ext}")[..., :3]
    if ext == ".tif":
        np.testing.assert_array_equal(back, img)
    else:  # RGBE: one shared 8-bit exponent, so the error is relative to the pixel's largest channel
        assert np.all(np.abs(back - img) <= img.max(axis=2, keepdims=True) / 128)


def test_repr_png_for_jupyter():
    scene = gp.load_scene(os.path.join(os.path.dirname(__file__), "..", "scenes", "cbox_spheres.dae"))
    r = gp.render(scene, resolution=(32, 24), max_depth=1)  # CS184's crop hides the lamp: -m 0 is black
    png = r._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
