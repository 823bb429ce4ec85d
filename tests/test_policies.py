"""The three robustness policies (docs/cli.md, "Robustness") and the cases of issue 29 that broke
them: output paths (never lose a good file), input paths (regular files with byte limits, any
``os.fsencode``-able name) and scene numbers (finite in float32 and in range, the element named).

Every gi-render case runs as ``gi-render -r 16 12 -s 1 -m 1 ...`` in-process (`main`) and must
give one line on stderr, exit 2, no traceback, and leave the folder exactly as it was (same
files, same bytes)."""

from __future__ import annotations

import json
import os
import sys
import warnings

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.check.cli import main as check_main
from gi_pathtracer.cli import main
from gi_pathtracer.figures.cli import main as figures_main
from gi_pathtracer.film import Film
from gi_pathtracer.output import read_image, write_image

from support.daegen import cgl_effect, document, geometry_node, material, mesh_geometry
from support.fuzz import CAMERA_TEXT, good_file
from support.paths import SHARED

SCENE = str(SHARED / "CBspheres_lambertian.dae")
FAST = ["-q", "-r", "16", "12", "-s", "1", "-m", "1"]


def snapshot(folder) -> dict[str, bytes]:
    return {
        n: open(os.path.join(folder, n), "rb").read() for n in sorted(os.listdir(folder)) if _file(folder, n)
    }


def _file(folder, n) -> bool:
    return os.path.isfile(os.path.join(folder, n))


def refused(capsys, folder, run, args, *needles, prog="gi-render") -> str:
    before = snapshot(folder)
    try:
        code = run(args)
    except SystemExit as e:
        code = e.code
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if ": error:" in x]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith(f"{prog}: error:") and "Traceback" not in err, err
    assert all(n in lines[0] for n in needles), err
    assert snapshot(folder) == before, "a file was written, changed or removed"
    return err


@pytest.fixture
def files(tmp_path):
    """A folder with a good image, checkpoint and text file in it."""
    write_image(tmp_path / "good.png", np.full((4, 6, 3), 0.3, np.float32))
    write_image(tmp_path / "out.exr", np.full((4, 6, 3), 0.3, np.float32))
    (tmp_path / "notes.txt").write_text("my notes\n")
    good_file("checkpoint", str(tmp_path))  # good.npz
    return tmp_path


# --------------------------------------------------------------------------------------------
# outputs: never lose a good file


def test_checkpoint_with_an_image_extension_is_refused(files, capsys):
    args = FAST + ["--checkpoint", str(files / "good.png"), "-f", str(files / "o.png"), SCENE]
    refused(capsys, files, main, args, "--checkpoint", "good.png", ".npz")


def test_checkpoint_and_image_on_the_same_file_is_refused(files, capsys):
    out = str(files / "same.npz")
    refused(
        capsys, files, main, FAST + ["--checkpoint", out, "-f", str(files / "x.png"), "-f", out, SCENE], "-f"
    )
    out = str(files / "out.exr")
    refused(capsys, files, main, FAST + ["--checkpoint", out, "-f", out, SCENE], "--checkpoint")


def test_an_image_never_replaces_a_checkpoint_or_a_text_file(files, capsys):
    os.rename(files / "good.npz", files / "ck.exr")  # a checkpoint under an image's name
    refused(capsys, files, main, FAST + ["-f", str(files / "ck.exr"), SCENE], "holds a checkpoint")
    os.rename(files / "notes.txt", files / "notes.png")
    refused(capsys, files, main, FAST + ["-f", str(files / "notes.png"), SCENE], "another kind")


def test_an_existing_checkpoint_of_other_settings_is_not_overwritten(tmp_path, capsys):
    ck = str(tmp_path / "ck.npz")
    assert main(FAST + ["--checkpoint", ck, "-f", str(tmp_path / "a.png"), SCENE]) == 0
    capsys.readouterr()
    args = FAST + ["-m", "2", "--checkpoint", ck, "-f", str(tmp_path / "b.png"), SCENE]
    refused(capsys, tmp_path, main, args, "already holds", "max_depth (1 vs 2)", "--resume")
    # the same settings again: still its samples, so still refused; --resume continues it
    refused(
        capsys,
        tmp_path,
        main,
        FAST + ["--checkpoint", ck, "-f", str(tmp_path / "b.png"), SCENE],
        "this render",
    )
    assert main(["-q", "-s", "2", "--resume", ck, "-f", str(tmp_path / "b.png")]) == 0
    assert int(Film.load(ck).count.max()) == 2


def test_checkpoint_naming_a_folder_is_refused_before_rendering(tmp_path, capsys):
    (tmp_path / "ck.npz").mkdir()
    refused(
        capsys,
        tmp_path,
        main,
        FAST + ["--checkpoint", str(tmp_path / "ck.npz"), "-f", str(tmp_path / "o.png"), SCENE],
        "is a folder",
    )


def test_export_mitsuba_needs_an_xml_name(files, capsys):
    refused(capsys, files, main, FAST + ["--export-mitsuba", str(files / "x.png"), SCENE], ".xml")


def test_an_output_never_names_an_input(tmp_path, capsys):
    env = tmp_path / "env.exr"
    write_image(env, np.ones((4, 8, 3), np.float32))
    refused(capsys, tmp_path, main, FAST + ["-e", str(env), "-f", str(env), SCENE], "input of this run")
    link = tmp_path / "link.exr"  # another name of the same file
    link.symlink_to(env)
    refused(capsys, tmp_path, main, FAST + ["-e", str(env), "-f", str(link), SCENE], "input of this run")


def test_gi_check_report_and_json_extensions(files, capsys):
    png = str(files / "good.png")
    refused(
        capsys,
        files,
        check_main,
        [png, "-r", "6", "4", "--report", str(files / "r.txt"), SCENE],
        ".png",
        prog="gi-check",
    )
    refused(
        capsys,
        files,
        check_main,
        [png, "-r", "6", "4", "--json", str(files / "r.png"), SCENE],
        ".json",
        prog="gi-check",
    )
    refused(
        capsys,
        files,
        check_main,
        [png, "-r", "6", "4", "--report", png, SCENE],
        "input of this run",
        prog="gi-check",
    )
    refused(
        capsys,
        files,
        check_main,
        [png, "-r", "6", "4", "--json", str(files / "notes.txt"), SCENE],
        ".json",
        prog="gi-check",
    )


def test_gi_figures_folder_and_workers(files, capsys):
    refused(
        capsys,
        files,
        figures_main,
        ["--out", str(files / "notes.txt"), SCENE],
        "not a folder",
        prog="gi-figures",
    )
    refused(
        capsys,
        files,
        figures_main,
        ["--out", str(files / "a" / "b"), SCENE],
        "does not exist",
        prog="gi-figures",
    )
    refused(
        capsys,
        files,
        figures_main,
        ["--workers", "0", "--out", str(files / "f"), SCENE],
        "--workers must be >= 1",
        prog="gi-figures",
    )


# --------------------------------------------------------------------------------------------
# inputs: regular files, byte limits, any name


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
@pytest.mark.parametrize("flag", ["scene", "-c", "-e", "--resume"])
def test_a_device_file_as_input_is_refused(tmp_path, capsys, flag):
    z = tmp_path / ("z.dae" if flag == "scene" else {"-c": "z.txt", "-e": "z.exr", "--resume": "z.npz"}[flag])
    z.symlink_to("/dev/zero")
    args = [str(z)] if flag == "scene" else [flag, str(z), SCENE]
    refused(capsys, tmp_path, main, FAST + ["-f", str(tmp_path / "o.png")] + args, "not a regular file")


def test_a_fifo_as_input_is_refused(tmp_path, capsys):
    fifo = tmp_path / "cam.txt"
    os.mkfifo(fifo)
    refused(
        capsys,
        tmp_path,
        main,
        FAST + ["-c", str(fifo), "-f", str(tmp_path / "o.png"), SCENE],
        "not a regular file",
    )


@pytest.mark.skipif(sys.platform == "darwin", reason="macOS refuses non-UTF-8 file names")
@pytest.mark.parametrize("ext", [".png", ".exr"])
def test_non_utf8_file_names_work_everywhere(tmp_path, capsys, ext):
    d = os.fsencode(tmp_path)
    out = os.fsdecode(d + b"/o\xff" + ext.encode())
    assert main(FAST + ["-f", out, SCENE]) == 0
    assert read_image(out).shape[:2] == (12, 16)
    env = os.fsdecode(d + b"/e\xff.exr")
    write_image(env, np.full((4, 8, 3), 0.5, np.float32))
    merged = os.fsdecode(d + b"/m\xff.exr")
    ck = os.fsdecode(d + b"/c\xff.npz")
    assert main(FAST + ["-e", env, "--checkpoint", ck, "-f", os.fsdecode(d + b"/x.exr"), SCENE]) == 0
    assert main(["-q", "--merge", ck, "-f", merged]) == 0
    assert np.isfinite(read_image(merged)).all()
    capsys.readouterr()
    code = check_main([out, "-q", "-r", "16", "12", "-s", "1", "-m", "1", "--no-cache", SCENE])
    assert code in (0, 1), capsys.readouterr().err
    assert [n for n in os.listdir(d) if n.startswith(b".")] == []  # no temporary left behind


def test_rgba_png_is_read_unassociated_and_alpha_is_ignored(tmp_path):
    import OpenImageIO as oiio

    px = np.zeros((4, 8, 4), np.uint8)
    px[..., :3] = (200, 100, 50)
    spec = oiio.ImageSpec(8, 4, 4, oiio.UINT8)
    spec.channelnames = ("R", "G", "B", "A")
    spec.alpha_channel = 3
    out = oiio.ImageOutput.create("png")
    assert out.open(str(tmp_path / "a.png"), spec)
    out.write_image(px)
    out.close()
    from gi_pathtracer.images import read_render

    with pytest.warns(gp.SceneWarning, match="alpha channel is ignored"):
        img, is8 = read_render(tmp_path / "a.png", 8, 4)
    assert is8 and np.array_equal(img[0, 0], [200, 100, 50])


def test_gi_check_reads_e_and_c_before_rendering(tmp_path, capsys):
    png = str(tmp_path / "s.png")
    write_image(png, np.zeros((4, 6, 3), np.float32))
    (tmp_path / "bad.txt").write_text("1 2 3\n")
    for flag, path, needle in (
        ("-e", tmp_path / "text.exr", "environment map"),
        ("-c", tmp_path / "bad.txt", "25"),
    ):
        if flag == "-e":
            path.write_text("not an exr")
        err = refused(
            capsys,
            tmp_path,
            check_main,
            [png, "-r", "6", "4", flag, str(path), SCENE],
            needle,
            prog="gi-check",
        )
        assert "rendering" not in err


def test_a_missing_trimesh_dependency_is_named_as_such(tmp_path, monkeypatch):
    good = good_file("stl", str(tmp_path))
    data = open(good, "rb").read()
    (tmp_path / "t.stl").write_bytes(data[: len(data) // 2])  # binary STL cut short: trimesh tries ASCII
    monkeypatch.setitem(sys.modules, "charset_normalizer", None)
    with pytest.raises(gp.SceneError) as e:
        gp.load_scene(tmp_path / "t.stl")
    msg = str(e.value)
    assert "missing dependency 'charset_normalizer'" in msg, msg


def test_charset_normalizer_is_declared():
    import tomllib

    from support.paths import ROOT

    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    assert any(d.startswith("charset-normalizer") for d in deps)


# --------------------------------------------------------------------------------------------
# numbers: finite in float32, in range, the element named


def quad(
    positions: str = "-1 0 -1  1 0 -1  1 0 1  -1 0 1",
    matrix: str | None = None,
    body: str | None = None,
    lights: str = "",
) -> str:
    node = (
        geometry_node(matrix=matrix, material="mat" if body else None)
        if matrix
        else geometry_node(material="mat" if body else None)
    )
    return document(
        mesh_geometry(positions=positions),
        node + lights,
        effects=cgl_effect("eff", body) if body else "",
        materials=material("mat", "eff") if body else "",
    )


def sphere(radius: str) -> str:
    geo = f'<geometry id="ball"><extra><technique profile="CGL"><sphere><radius>{radius}</radius></sphere></technique></extra></geometry>'
    return document(geo, geometry_node("ball"))


CAM_ZERO = (
    '<node id="Camera"><matrix>0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 1</matrix><instance_camera url="#cam"/></node>'
)

NUMBER_CASES = {
    "vertex 1e300": (quad("-1 0 -1  1e300 0 -1  1 0 1  -1 0 1"), "mesh 'quad-node': vertex 1"),
    "vertex 1e39 (float32 overflow)": (quad("-1 0 -1  1e39 0 -1  1 0 1  -1 0 1"), "vertex 1"),
    "vertex 1e30 (squares overflow)": (quad("-1 0 -1  1e30 0 -1  1 0 1  -1 0 1"), "renderer's range"),
    "transform to 1e39": (quad(matrix="1e20 0 0 0 0 1e20 0 0 0 0 1e20 0 0 0 0 1"), "renderer's range"),
    "sphere radius 1e39": (sphere("1e39"), "sphere 'ball-node': radius"),
    "all-zero camera matrix": (document(mesh_geometry(), geometry_node(), camera_node=CAM_ZERO), "singular"),
    "emission 1e39": (
        quad(body="<emission><radiance>1e39 1 1</radiance></emission>"),
        "material 'mat': emission is inf",
    ),
    "reflectance 1e30": (
        quad(body="<mirror><reflectance>1e30 0.5 0.5</reflectance></mirror>"),
        "reflectance (1e+30, 0.5, 0.5) is above 1",
    ),
}


@pytest.mark.parametrize("name", list(NUMBER_CASES))
def test_unrepresentable_scene_numbers_are_refused_by_name(tmp_path, capsys, name):
    text, needle = NUMBER_CASES[name]
    (tmp_path / "a.dae").write_text(text)
    with pytest.raises(gp.SceneError) as e, warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # refused in one line, no numpy warning first
        gp.load_scene(tmp_path / "a.dae")
    msg = str(e.value)
    assert needle in msg and msg.startswith(str(tmp_path / "a.dae") + ": ") and "\n" not in msg, msg
    assert msg.count("a.dae") == 1, msg  # the file named once
    refused(capsys, tmp_path, main, FAST + ["-f", str(tmp_path / "o.png"), str(tmp_path / "a.dae")], needle)


@pytest.mark.parametrize(
    "numbers, needle",
    [
        ("0 0 1e308", "renderer's range"),
        ("0 0 4.8", "reflection"),  # with the mirrored matrix below
    ],
)
def test_camera_file_at_float32_limits_or_mirrored(tmp_path, capsys, numbers, needle):
    lines = CAMERA_TEXT.splitlines()
    lines[1] = numbers
    if needle == "reflection":
        lines[4] = "-1 0 0 0 1 0 0 0 1"
    (tmp_path / "c.txt").write_text("\n".join(lines) + "\n")
    refused(
        capsys,
        tmp_path,
        main,
        FAST + ["-c", str(tmp_path / "c.txt"), "-f", str(tmp_path / "o.png"), SCENE],
        needle,
    )


@pytest.mark.parametrize("ext", ["obj", "ply", "stl"])
def test_a_nan_vertex_in_a_mesh_file_is_refused(tmp_path, ext):
    import trimesh

    m = trimesh.creation.icosahedron()
    v = m.vertices.copy()
    v[3] = np.nan
    trimesh.Trimesh(v, m.faces, process=False).export(tmp_path / f"m.{ext}")
    with pytest.raises(gp.SceneError, match="not finite"):
        gp.load_scene(tmp_path / f"m.{ext}")


def test_a_mesh_of_only_zero_area_triangles_is_refused(tmp_path):
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], float)
    (tmp_path / "flat.obj").write_text("".join(f"v {a} {b} {c}\n" for a, b, c in v) + "f 1 2 3\nf 2 3 4\n")
    with pytest.raises(gp.SceneError, match="no renderable triangles"):
        gp.load_scene(tmp_path / "flat.obj")


def test_emissive_mesh_as_only_light_warns_in_cs184_mode(tmp_path, capsys):
    body = "<emission><radiance>5 5 5</radiance></emission>"
    (tmp_path / "glow.dae").write_text(quad(body=body))
    assert main(FAST + ["-f", str(tmp_path / "o.png"), str(tmp_path / "glow.dae")]) == 0
    err = capsys.readouterr().err
    assert "light nothing in cs184 mode" in err and "--physical" in err
    assert main(FAST + ["--physical", "-f", str(tmp_path / "p.png"), str(tmp_path / "glow.dae")]) == 0
    assert "light nothing" not in capsys.readouterr().err


# --------------------------------------------------------------------------------------------
# checkpoints whose arrays contradict their records; seeds


def _with(path, out, meta_changes=None, **arrays):
    with np.load(path) as z:
        a = {k: z[k] for k in z.files}
    meta = json.loads(str(a["meta"]))
    for k, v in (meta_changes or {}).items():
        if k.startswith("settings."):
            meta["settings"][k[9:]] = v
        else:
            meta[k] = v
    a["meta"] = np.array(json.dumps(meta))
    a.update(arrays)
    np.savez(out, **a)
    return str(out)


@pytest.mark.parametrize(
    "change, needle",
    [
        ({"spp": 4}, "more than its recorded -s 4"),
        ({"settings.resolution": "abc"}, "records resolution 'abc'"),
        ({"settings.resolution": [7, 4]}, "records resolution 7x4"),
        ({"settings.seed": 2**64}, "records seed"),
        ({"spp": "x"}, "records spp"),
    ],
)
def test_checkpoints_whose_arrays_contradict_their_records(tmp_path, capsys, change, needle):
    good = good_file("checkpoint", str(tmp_path))
    count = np.full((4, 6), 10**6, np.int64) if "spp" in change and change["spp"] == 4 else None
    extra = {"count": count} if count is not None else {}
    bad = _with(good, tmp_path / "bad.npz", change, **extra)
    with pytest.raises(gp.SceneError, match=needle.replace("(", r"\(").replace("'", "'")):
        Film.load(bad)
    refused(capsys, tmp_path, main, ["-q", "--resume", bad, "-f", str(tmp_path / "o.png"), SCENE], needle)


def test_seeds_beyond_the_samplers_key_are_refused(tmp_path, capsys):
    for seed in (2**32, 2**64):
        refused(
            capsys, tmp_path, main, FAST + ["--seed", str(seed), "-f", str(tmp_path / "o.png"), SCENE], "seed"
        )
    assert main(FAST + ["--seed", str(2**32 - 1), "-f", str(tmp_path / "o.png"), SCENE]) == 0


def test_negative_o_is_refused(tmp_path, capsys):
    refused(
        capsys, tmp_path, main, FAST + ["-o", "-3", "-f", str(tmp_path / "o.png"), SCENE], "-o must be >= 0"
    )


def test_a_light_error_names_the_file_once(tmp_path):
    spot = (
        '<light id="lt"><extra><technique profile="CGL"><spot><color>1 1 1</color>'
        "<constant_attenuation>1</constant_attenuation><linear_attenuation>0</linear_attenuation>"
        "<quadratic_attenuation>0</quadratic_attenuation><falloff_angle>nan</falloff_angle>"
        "<falloff_exponent>1</falloff_exponent></spot></technique></extra></light>"
    )
    node = '<node id="L"><matrix>1 0 0 0 0 1 0 1 0 0 1 0 0 0 0 1</matrix><instance_light url="#lt"/></node>'
    (tmp_path / "a.dae").write_text(document(mesh_geometry(), geometry_node() + node, lights=spot))
    with pytest.raises(gp.SceneError) as e:
        gp.load_scene(tmp_path / "a.dae")
    assert str(e.value).count("a.dae") == 1 and "NaN" in str(e.value), str(e.value)


def test_a_mesh_vertex_at_1e39_is_refused_naming_the_file(tmp_path):
    (tmp_path / "big.obj").write_text("v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(gp.SceneError) as e:
        gp.load_scene(tmp_path / "big.obj")
    msg = str(e.value)
    assert msg.startswith(str(tmp_path / "big.obj") + ": ") and "vertex 1" in msg and "look-at" not in msg, (
        msg
    )


# --------------------------------------------------------------------------------------------
# the command lines fuzzed in-process: every input kind and the output paths


CLI_FUZZ = int(os.environ.get("GI_CLI_FUZZ", "240"))


@pytest.mark.slow
def test_fuzzed_command_lines_give_no_traceback_lose_no_file_and_write_no_nan():
    """`support.fuzz_cli`: mutated scenes, meshes, camera files, environment maps, checkpoints
    and output paths through gi-render, gi-check and gi-figures' `main` (see docs/cli.md for the
    5,000-input run: ``GI_CLI_FUZZ=5000 python -m pytest tests/test_policies.py -k fuzzed``)."""
    from support.fuzz_cli import KINDS, run

    report = run(CLI_FUZZ, seed=29)
    print(f"CLI fuzz: {report['inputs']} inputs in {report['seconds']} s, {report['refused']} refused")
    assert report["failures"] == [], report["failures"]
    assert report["inputs"] == CLI_FUZZ and min(report["by_kind"].values()) >= CLI_FUZZ // len(KINDS)
    assert report["accepted"] > CLI_FUZZ // 20 and report["refused"] > CLI_FUZZ // 4  # both sides exercised


def test_a_fifo_an_obj_references_is_not_read(tmp_path):
    """The files a mesh names (its .mtl) go through the input policy too: a FIFO there would
    block the loader for ever (run in a subprocess, so that the failure on main is a timeout)."""
    import subprocess

    (tmp_path / "m.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n")
    os.mkfifo(tmp_path / "m.mtl")
    code = "import gi_pathtracer as gp, sys; print(gp.load_scene(sys.argv[1]).n_triangles)"
    r = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path / "m.obj")], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0 and r.stdout.strip() == "1", r.stderr[-500:]


def test_an_unknown_xml_encoding_is_one_line(tmp_path):
    """Found by the CLI fuzzer: encoding="utf-1" raised LookupError from the XML parser."""
    text = document(mesh_geometry(), geometry_node()).replace('encoding="utf-8"', 'encoding="utf-1"')
    (tmp_path / "a.dae").write_text(text)
    with pytest.raises(gp.SceneError, match="not a readable XML document"):
        gp.load_scene(tmp_path / "a.dae")


@pytest.mark.parametrize("texel", [3.4e38, 1e31])
def test_environment_texels_beyond_the_radiance_limit_are_refused(tmp_path, capsys, texel):
    """Found by the CLI fuzzer: a texel near the float32 limit gave discarded non-finite samples."""
    px = np.ones((4, 8, 3), np.float32)
    px[1, 2, 0] = texel
    write_image(tmp_path / "e.exr", px)
    args = FAST + ["-e", str(tmp_path / "e.exr"), "-f", str(tmp_path / "o.exr"), SCENE]
    refused(capsys, tmp_path, main, args, "radiance limit")
