"""The `gi-render` command line: the CS184 flags, outputs and one-line errors."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.camera import Camera
from gi_pathtracer.cli import main
from gi_pathtracer.output import read_image

from support.paths import SCENES, shared_path


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "gi_pathtracer", *args], capture_output=True, text=True, timeout=600
    )


def test_zero_bounce_exr_is_exactly_the_visible_light_quad(tmp_path):
    """The issue's acceptance command: -m 0 -s 4 -r 480 360 on CBspheres_lambertian."""
    scene_path = shared_path("CBspheres_lambertian.dae")
    out = tmp_path / "out.exr"
    r = run("-m", "0", "-s", "4", "-r", "480", "360", "-f", str(out), str(scene_path))
    assert r.returncode == 0, r.stderr
    img = read_image(out)[..., :3]
    lit = np.any(img != 0, axis=2)
    assert np.all(img[lit] == img[lit][:, :1])  # gray
    values = img[lit][:, 0]
    # Interior pixels see only the quad: exactly 10; edge pixels are covered by 1-3 of 4 samples.
    assert set(np.unique(values).tolist()) <= {2.5, 5.0, 7.5, 10.0}
    # The lit pixels are the quad's projection: project its corners with the same camera.
    scene = gp.load_scene(scene_path)
    cam = Camera.cs184(scene, 480, 360)
    name, first, count = next(r for r in scene.mesh_ranges if r[0] == "light")
    corners = scene.vertices[np.unique(scene.faces[first : first + count])].astype(np.float64)
    local = (corners - cam.position) @ cam.c2w
    px = 240 + 875.0 * local[:, 0] / -local[:, 2]
    py_top = 180 - 875.0 * local[:, 1] / -local[:, 2]  # image rows from the top
    rows, cols = np.nonzero(lit)
    assert cols.min() >= np.floor(px.min()) and cols.max() <= np.ceil(px.max())
    assert rows.min() >= np.floor(py_top.min()) and rows.max() <= np.ceil(py_top.max())
    full = values == 10
    assert full.sum() > 0.8 * lit.sum()
    # ... and the light is near the top of the picture (PNG/EXR are written top row first).
    assert rows.max() < 100


def test_png_and_rate_image_and_python_dash_m(tmp_path):
    out = tmp_path / "spheres.png"
    r = run(
        "-s",
        "2",
        "-m",
        "1",
        "-r",
        "64",
        "48",
        "-a",
        "1",
        "0.5",
        "-f",
        str(out),
        str(SCENES / "cbox_spheres.dae"),
    )
    assert r.returncode == 0, r.stderr
    assert out.exists() and (tmp_path / "spheres_rate.png").exists()
    assert "Mrays/s" in r.stdout
    png = read_image(out)
    assert png.shape == (48, 64, 4)


def test_console_script_version_and_help():
    # The script is installed beside the interpreter running the tests (the venv's bin/).
    script = shutil.which("gi-render", path=os.path.dirname(sys.executable)) or shutil.which("gi-render")
    assert script, "the gi-render console script is not installed"
    r = subprocess.run([script, "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and "gi_pathtracer" in r.stdout
    r = subprocess.run([script, "--help"], capture_output=True, text=True)
    for flag in (
        "-s",
        "-l",
        "-t",
        "-m",
        "-o",
        "-e",
        "-b",
        "-d",
        "-f",
        "-r",
        "-p",
        "-c",
        "-a",
        "-H",
        "--physical",
    ):
        assert f" {flag}" in r.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (["-s", "-1"], "-s must be >= 1"),
        (["-s", "two"], "-s must be an integer"),
        (["-r", "0", "0"], "-r must be >= 1"),
        (["--bogus"], "unrecognized arguments"),
        (["-a", "x", "0.1"], "-a needs an integer"),
        (["-p", "0", "0", "900", "10"], "does not fit"),
        (["--rr", "1.5"], "--rr must be a probability"),
        (["-f", "out.gif"], "unknown image extension"),
        (["-f", "missing_folder/out.png"], "does not exist"),
    ],
)
def test_bad_flags_one_line_exit_2_no_output(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    scene = str(SCENES / "cbox_spheres.dae")
    with pytest.raises(SystemExit) as e:
        raise SystemExit(main([*args, scene]))
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "no such file"),
        ("<COLLADA", "malformed XML"),
    ],
)
def test_bad_scene_files_exit_2(tmp_path, content, message):
    path = tmp_path / "bad.dae"
    if content is not None:
        path.write_text(content)
    r = run("-f", str(tmp_path / "o.png"), str(path))
    assert r.returncode == 2
    assert message in r.stderr and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert not (tmp_path / "o.png").exists()


def test_region_render_writes_just_the_cell(tmp_path):
    out = tmp_path / "cell.exr"
    assert (
        main(
            [
                "-q",
                "-p",
                "10",
                "20",
                "16",
                "8",
                "-r",
                "64",
                "48",
                "-f",
                str(out),
                str(SCENES / "cbox_spheres.dae"),
            ]
        )
        == 0
    )
    assert read_image(out).shape == (8, 16, 3)
