"""Every kind of file the project reads besides scenes -- checkpoints, environment maps, camera
settings files, meshes, images to check -- either loads or gives one line naming the file and
the problem (`SceneError` from the API, exit 2 from the CLI, no output file written); fuzzed
inputs never give a traceback, a crash or a hang; checkpoints that do not belong together are
never combined; repeated SIGKILLs and resumes end bit-identical to an uninterrupted render."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import OpenImageIO as oiio
import pytest

import gi_pathtracer as gp
from gi_pathtracer.camera import Camera
from gi_pathtracer.cli import main
from gi_pathtracer.film import Film, merge
from gi_pathtracer.images import read_render
from gi_pathtracer.output import read_image, write_image

from support.fuzz import CAMERA_TEXT, KINDS, good_file
from support.paths import SCENES, TESTS

SCENE = str(SCENES / "cbox_spheres.dae")
FUZZ_EXAMPLES = int(os.environ.get("GI_FUZZ_EXAMPLES", "150"))


def one_line_error(call, *needles: str) -> str:
    with pytest.raises((gp.SceneError, ValueError)) as e:
        call()
    msg = str(e.value)
    assert "\n" not in msg and all(n in msg for n in needles), msg
    return msg


def cli_refuses(tmp_path, capsys, args: list[str], *needles: str) -> None:
    before = set(os.listdir(tmp_path))
    try:
        code = main(args)
    except SystemExit as e:
        code = e.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("gi-render: error:") and "Traceback" not in err, err
    assert all(n in err for n in needles), err
    assert set(os.listdir(tmp_path)) == before, "an output file was written"


def write_raw(path, pixels: np.ndarray, fmt: str, dtype=oiio.FLOAT, names=None) -> None:
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, dtype)
    if names:
        spec.channelnames = names
    out = oiio.ImageOutput.create(fmt)
    assert out.open(str(path), spec)
    out.write_image(pixels)
    out.close()


# --------------------------------------------------------------------------------------------
# checkpoints


def checkpoint_cases(tmp_path) -> dict[str, tuple[str, str]]:
    """name -> (path, expected message part) of broken checkpoints."""
    good = good_file("checkpoint", str(tmp_path))
    data = open(good, "rb").read()
    with np.load(good) as z:
        arrays = {k: z[k] for k in z.files}

    def npz(name: str, **changes) -> str:
        a = {**arrays, **changes}
        for k in [k for k, v in a.items() if v is None]:
            del a[k]
        p = str(tmp_path / f"{name}.npz")
        np.savez(p, **a)
        return p

    def raw(name: str, blob: bytes) -> str:
        p = tmp_path / f"{name}.npz"
        p.write_bytes(blob)
        return str(p)

    neg = arrays["count"].copy()
    neg[0, 0] = -1
    nan = arrays["sum"].copy()
    nan[1, 1, 1] = np.nan
    meta = json.loads(str(arrays["meta"]))
    return {
        "missing": (str(tmp_path / "absent.npz"), "no such checkpoint"),
        "a directory": (str(tmp_path), "is a directory"),
        "not a zip": (raw("text", b"hello, not a zip"), "not a gi_pathtracer checkpoint"),
        "truncated": (raw("half", data[: len(data) // 2]), "not a gi_pathtracer checkpoint"),
        "a bare .npy": (raw("bare", _npy_bytes()), "not a gi_pathtracer"),
        "no meta": (npz("nometa", meta=None), "no 'meta' record"),
        "meta not JSON": (npz("badjson", meta=np.array("{oops")), "not valid JSON"),
        "meta a list": (npz("metalist", meta=np.array("[1, 2]")), "not a JSON object"),
        "other version": (npz("v1", meta=np.array(json.dumps({**meta, "version": 1}))), "format version 1"),
        "missing array": (npz("nocount", count=None), "lacks the arrays count"),
        "extra array": (npz("extra", velocity=np.zeros(3)), "unknown arrays velocity"),
        "unknown AOV": (npz("aov", aov_motion=np.zeros((4, 6, 2))), "unknown arrays aov_motion"),
        "wrong shape": (npz("shape", sum=np.zeros((4, 6))), "'sum' has shape (4, 6)"),
        "count not 2-D": (npz("count1d", count=np.zeros(24, np.int64)), "'count' has shape"),
        "wrong dtype": (npz("dtype", count=arrays["count"].astype(np.float64)), "expected integer"),
        "NaN sums": (npz("nan", sum=nan), "NaN or infinite"),
        "negative counts": (npz("neg", count=neg), "negative sample counts"),
        "negative sums": (npz("negsum", sum_illum=-arrays["sum_illum"] - 1), "negative sums"),
        "sums without samples": (npz("nosamples", count=np.zeros_like(arrays["count"])), "without samples"),
        "pickled objects": (
            npz("pickle", sum=np.array([object()] * 72, dtype=object).reshape(4, 6, 3)),
            "pickled",
        ),
    }


def _npy_bytes() -> bytes:
    import io

    buf = io.BytesIO()
    np.save(buf, np.zeros(3))
    return buf.getvalue()


def _names(factory) -> list[str]:
    """The case names of a case factory (made in a scratch folder that is removed at once)."""
    import pathlib
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        return list(factory(pathlib.Path(d)))


CHECKPOINT_CASES = _names(checkpoint_cases)


@pytest.mark.parametrize("name", CHECKPOINT_CASES)
def test_bad_checkpoint(tmp_path, capsys, name):
    path, message = checkpoint_cases(tmp_path)[name]
    one_line_error(lambda: Film.load(path), message)
    out = str(tmp_path / "out.png")
    cli_refuses(
        tmp_path, capsys, ["-q", "--resume", path, "-s", "2", "-r", "6", "4", "-f", out, SCENE], message
    )
    cli_refuses(tmp_path, capsys, ["-q", "--merge", path, path, "-f", out], message)


def small_run(tmp_path, name: str, scene=SCENE, **flags) -> str:
    """A tiny checkpointed render; returns its checkpoint."""
    ck = str(tmp_path / f"{name}.npz")
    args = [
        "-q",
        "-s",
        "2",
        "-m",
        "2",
        "-r",
        "16",
        "12",
        "--checkpoint",
        ck,
        "-f",
        str(tmp_path / f"{name}.exr"),
    ]
    for k, v in flags.items():
        args += [f"--{k.replace('_', '-')}"] + ([] if v is True else [str(v)])
    assert main(args + [scene]) == 0
    return ck


def test_merge_refuses_checkpoints_that_do_not_belong_together(tmp_path, capsys):
    a = small_run(tmp_path, "a", seed=1)
    b = small_run(tmp_path, "b", seed=2)
    other_scene = small_run(tmp_path, "scene", scene=str(SCENES / "cbox_mesh.dae"), seed=3)
    deeper = small_run(tmp_path, "deeper", seed=4, max_depth=3)
    physical = small_run(tmp_path, "physical", seed=5, physical=True)
    capsys.readouterr()
    films = {k: Film.load(v) for k, v in dict(a=a, b=b, s=other_scene, d=deeper, p=physical).items()}
    assert merge([films["a"], films["b"]], check=True).count.sum() == 2 * films["a"].count.sum()
    one_line_error(lambda: merge([films["a"], films["s"]], check=True), "scene (content hash")
    one_line_error(lambda: merge([films["a"], films["d"]], check=True), "max_depth (2 vs 3)")
    one_line_error(lambda: merge([films["a"], films["p"]], check=True), "mode ('cs184' vs 'physical')")
    one_line_error(lambda: merge([films["a"], films["a"]], check=True), "seed 1 appears twice")
    # every reason at once
    one_line_error(
        lambda: merge([films["a"], films["s"], films["d"]], check=True), "checkpoint 2", "checkpoint 3"
    )
    out = str(tmp_path / "m.exr")
    cli_refuses(tmp_path, capsys, ["-q", "--merge", a, deeper, "-f", out], "max_depth")
    assert main(["-q", "--merge", a, b, "-f", out]) == 0


def test_resume_refuses_another_scene_and_lists_every_mismatch(tmp_path, capsys):
    ck = small_run(tmp_path, "a", seed=1)
    capsys.readouterr()
    out = str(tmp_path / "o.exr")
    args = ["-q", "--resume", ck, "-s", "4", "-m", "3", "--seed", "9", "-r", "16", "12", "-f", out]
    cli_refuses(
        tmp_path,
        capsys,
        args + [str(SCENES / "cbox_mesh.dae")],
        "another scene (content hash",
        "-m 2 (not 3)",
        "--seed 1",
    )


# --------------------------------------------------------------------------------------------
# environment maps, camera settings files, meshes, images to check


def envmap_cases(tmp_path) -> dict[str, tuple[str, str]]:
    sky = np.full((4, 8, 3), 0.5, np.float32)

    def exr(name: str, pixels: np.ndarray, names=None, fmt="openexr", dtype=oiio.FLOAT) -> str:
        p = tmp_path / f"{name}.{'exr' if fmt == 'openexr' else fmt}"
        write_raw(p, pixels, fmt, dtype, names)
        return str(p)

    nan, neg, inf = sky.copy(), sky.copy(), sky.copy()
    nan[0, 0, 0], neg[1, 1, 1], inf[2, 2, 2] = np.nan, -1, np.inf
    good = exr("good", sky)
    (tmp_path / "text.exr").write_text("not an image")
    (tmp_path / "trunc.exr").write_bytes(open(good, "rb").read()[:300])
    return {
        "missing": (str(tmp_path / "absent.exr"), "no such environment map"),
        "a directory": (str(tmp_path), "is a directory"),
        "not an image": (str(tmp_path / "text.exr"), "cannot read the environment map"),
        "truncated": (str(tmp_path / "trunc.exr"), "environment map"),
        "8-bit PNG": (exr("ldr", sky, fmt="png", dtype=oiio.UINT8), "must be linear OpenEXR"),
        "NaN texels": (exr("nan", nan), "NaN or infinite texels"),
        "infinite texels": (exr("inf", inf), "NaN or infinite texels"),
        "negative texels": (exr("neg", neg), "negative texels"),
        "5 channels": (exr("five", np.ones((4, 8, 5), np.float32), names=list("abcde")), "has 5 channels"),
    }


def camera_cases(tmp_path) -> dict[str, tuple[str, str]]:
    def text(name: str, body: str) -> str:
        p = tmp_path / f"{name}.txt"
        p.write_text(body)
        return str(p)

    nums = CAMERA_TEXT.split()
    (tmp_path / "binary.txt").write_bytes(bytes(range(256)))
    (tmp_path / "huge.txt").write_text("1 " * 600_000)
    return {
        "missing": (str(tmp_path / "absent.txt"), "no such camera settings file"),
        "a directory": (str(tmp_path), "is a directory"),
        "binary": (str(tmp_path / "binary.txt"), "cannot read camera settings"),
        "huge": (str(tmp_path / "huge.txt"), "over 1 MiB"),
        "a word": (text("word", CAMERA_TEXT.replace("49.1", "wide")), "non-number"),
        "too few numbers": (text("few", " ".join(nums[:20])), "needs at least 25"),
        "NaN": (text("nan", CAMERA_TEXT.replace("4.8\n0 0.75 0", "nan\n0 0.75 0")), "NaN or infinite"),
        "infinite": (text("inf", CAMERA_TEXT.replace("1000", "inf")), "NaN or infinite"),
        "field of view": (text("fov", CAMERA_TEXT.replace("49.1", "190")), "field of view"),
        "not a rotation": (
            text("rot", CAMERA_TEXT.replace("1 0 0 0 1 0 0 0 1", "2 0 0 0 1 0 0 0 1")),
            "not a rotation",
        ),
    }


def mesh_cases(tmp_path) -> dict[str, tuple[str, str]]:
    def write(name: str, blob: bytes) -> str:
        p = tmp_path / name
        p.write_bytes(blob)
        return str(p)

    good = open(good_file("stl", str(tmp_path)), "rb").read()
    return {
        "missing": (str(tmp_path / "absent.obj"), "no such file"),
        "empty OBJ": (write("empty.obj", b""), str(tmp_path / "empty.obj")),
        "garbage PLY": (write("junk.ply", b"ply\nformat nonsense\n"), "cannot load mesh"),
        "truncated STL": (write("half.stl", good[:100]), "half.stl"),
        "garbage GLB": (write("junk.glb", b"glTF\x02\x00\x00\x00junk"), "cannot load mesh"),
        "NaN vertices": (write("nan.obj", b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), "nan.obj"),
        "face out of range": (write("range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"), "range.obj"),
    }


def image_cases(tmp_path) -> dict[str, tuple[str, str]]:
    img = np.full((4, 8, 3), 0.5, np.float32)
    p16, small = tmp_path / "deep.png", tmp_path / "small.png"
    write_raw(p16, np.zeros((4, 8, 3), np.uint16), "png", oiio.UINT16)
    write_image(small, np.full((3, 8, 3), 0.5, np.float32))
    write_raw(tmp_path / "two.exr", np.zeros((4, 8, 2), np.float32), "openexr", names=["U", "V"])
    nan = img.copy()
    nan[0, 0, 0] = np.nan
    write_raw(tmp_path / "nan.exr", nan, "openexr")
    write_raw(tmp_path / "pic.tif", img, "tiff")
    good = tmp_path / "good.png"
    write_image(good, img)
    (tmp_path / "trunc.png").write_bytes(good.read_bytes()[:60])
    return {
        "missing": (str(tmp_path / "absent.png"), "no such image"),
        "wrong size": (str(small), "is 8x3, but the render is 8x4"),
        "16-bit PNG": (str(p16), "16-bit PNG"),
        "2 channels": (str(tmp_path / "two.exr"), "has 2 channels"),
        "NaN EXR": (str(tmp_path / "nan.exr"), "NaN"),
        "TIFF": (str(tmp_path / "pic.tif"), "a tiff image"),
        "truncated PNG": (str(tmp_path / "trunc.png"), "image"),
    }


ENV_CASES, CAMERA_CASES = _names(envmap_cases), _names(camera_cases)
MESH_CASES, IMAGE_CASES = _names(mesh_cases), _names(image_cases)


@pytest.mark.parametrize("name", ENV_CASES)
def test_bad_environment_map(tmp_path, capsys, name):
    path, message = envmap_cases(tmp_path)[name]
    one_line_error(lambda: gp.lights.environment.EnvironmentMap.load(path), message)
    cli_refuses(
        tmp_path, capsys, ["-q", "-e", path, "-r", "8", "6", "-f", str(tmp_path / "o.png"), SCENE], message
    )


def test_environment_map_layouts_that_load(tmp_path):
    EnvironmentMap = gp.lights.environment.EnvironmentMap
    for name, c, names in (("gray", 1, ["Y"]), ("rgba", 4, list("RGBA")), ("ya", 2, ["Y", "A"])):
        px = np.random.default_rng(c).uniform(0, 2, (4, 8, c)).astype(np.float32)
        write_raw(tmp_path / f"{name}.exr", px, "openexr", names=names)
        env = EnvironmentMap.load(tmp_path / f"{name}.exr")
        np.testing.assert_array_equal(
            env.image, px[..., [0, 1, 2]] if c >= 3 else np.repeat(px[..., :1], 3, axis=2)
        )
    write_raw(tmp_path / "sky.hdr", np.ones((4, 8, 3), np.float32), "hdr")
    assert EnvironmentMap.load(tmp_path / "sky.hdr").image.shape == (4, 8, 3)


def test_huge_environment_maps_are_refused_before_reading(tmp_path, monkeypatch):
    from gi_pathtracer import images

    write_raw(tmp_path / "big.exr", np.ones((4, 8, 3), np.float32), "openexr")
    monkeypatch.setattr(images, "MAX_PIXELS", 16)
    one_line_error(
        lambda: gp.lights.environment.EnvironmentMap.load(tmp_path / "big.exr"), "larger than the 16"
    )


@pytest.mark.parametrize("name", CAMERA_CASES)
def test_bad_camera_settings_file(tmp_path, capsys, name):
    path, message = camera_cases(tmp_path)[name]
    one_line_error(lambda: Camera.from_settings_file(path, 64, 48), message)
    cli_refuses(
        tmp_path, capsys, ["-q", "-c", path, "-r", "8", "6", "-f", str(tmp_path / "o.png"), SCENE], message
    )


def test_the_fuzzers_camera_file_is_valid(tmp_path):
    p = tmp_path / "cam.txt"
    p.write_text(CAMERA_TEXT)
    cam = Camera.from_settings_file(p, 64, 48)
    assert cam.hfov == pytest.approx(49.1) and np.allclose(cam.c2w, np.eye(3))


@pytest.mark.parametrize("name", MESH_CASES)
def test_bad_mesh_file(tmp_path, capsys, name):
    path, message = mesh_cases(tmp_path)[name]
    one_line_error(lambda: gp.load_mesh(path), message)
    cli_refuses(tmp_path, capsys, ["-q", "-r", "8", "6", "-f", str(tmp_path / "o.png"), path], message)


@pytest.mark.parametrize("name", IMAGE_CASES)
def test_bad_image_to_check(tmp_path, name):
    path, message = image_cases(tmp_path)[name]
    one_line_error(lambda: read_render(path, 8, 4), message)


def test_images_to_check_that_load(tmp_path):
    img = np.random.default_rng(1).uniform(0, 1, (4, 8, 3)).astype(np.float32)
    write_image(tmp_path / "lin.exr", img)
    got, is8 = read_render(tmp_path / "lin.exr", 8, 4)
    assert not is8 and np.array_equal(got, img)
    codes = np.arange(32, dtype=np.uint8).reshape(4, 8, 1) * 7
    write_raw(tmp_path / "gray.png", codes, "png", oiio.UINT8, ["Y"])  # CS184 writes gray PNGs with 1 channel
    got, is8 = read_render(tmp_path / "gray.png", 8, 4)
    assert is8 and np.array_equal(got, np.repeat(codes, 3, axis=2).astype(np.float32))


def test_the_suite_counts_its_cases():
    counts = dict(
        checkpoint=len(CHECKPOINT_CASES),
        envmap=len(ENV_CASES),
        camera=len(CAMERA_CASES),
        mesh=len(MESH_CASES),
        image=len(IMAGE_CASES),
    )
    print("bad-input cases per kind:", counts)
    assert sum(counts.values()) >= 50 and min(counts.values()) >= 7


# --------------------------------------------------------------------------------------------
# fuzzing, each kind in a worker process (crashes and hangs show as its exit status and timeout)


@pytest.mark.slow
@pytest.mark.parametrize("kind", KINDS)
def test_fuzzed_inputs_load_or_give_one_line(kind):
    r = subprocess.run(
        [sys.executable, "-m", "support.fuzz", kind, str(FUZZ_EXAMPLES)],
        cwd=TESTS,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, f"the fuzz worker died ({r.returncode}): {r.stderr[-1500:]}"
    report = json.loads(r.stdout.strip().splitlines()[-1])
    print(f"fuzz {kind}: {report['inputs']} inputs, {report['loaded']} loaded, {report['refused']} refused")
    assert report["failures"] == [], report["failures"]
    assert report["loaded"] >= 1 and report["refused"] > 100


# --------------------------------------------------------------------------------------------
# soak: SIGKILL at random moments (mid-pass, mid-checkpoint-write), resume, repeat


@pytest.mark.slow
def test_repeated_sigkill_and_resume_end_bit_identical(tmp_path):
    """Four SIGKILLs, each once the checkpoint holds a random share of the samples (then after a
    random 0-50 ms, so that some land during one of the 50 ms checkpoint writes); each run resumes
    the last; the final image equals an uninterrupted render bit for bit."""
    base = [
        "-q",
        "-s",
        "512",
        "-a",
        "32",
        "0",
        "-m",
        "3",
        "-l",
        "2",
        "-r",
        "128",
        "96",
        "-t",
        "2",
        "--seed",
        "4",
    ]
    total = 128 * 96 * 512
    ref = tmp_path / "ref.exr"
    assert main(base + ["-f", str(ref), SCENE]) == 0
    out, ck = tmp_path / "run.exr", tmp_path / "run.npz"
    rng = np.random.default_rng(77)
    targets = sorted(rng.uniform(0.1, 0.85, 4))
    kills = []
    for attempt in range(len(targets) + 1):
        flags = ["--resume", str(ck)] if ck.exists() else ["--checkpoint", str(ck)]
        cmd = [
            sys.executable,
            "-m",
            "gi_pathtracer",
            *base,
            "--checkpoint-every",
            "0.05",
            *flags,
            "-f",
            str(out),
            SCENE,
        ]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if attempt < len(targets):
            while proc.poll() is None:
                done = int(Film.load(ck).count.sum()) if ck.exists() else 0
                if done >= targets[attempt] * total:
                    time.sleep(float(rng.uniform(0, 0.05)))
                    proc.send_signal(signal.SIGKILL)
                    kills.append(done / total)
                    break
                time.sleep(0.02)
        _, err = proc.communicate(timeout=300)
        if attempt < len(targets):
            assert proc.returncode == -signal.SIGKILL, (proc.returncode, err)
            Film.load(ck)  # whatever moment the kill came, the checkpoint is complete
    assert proc.returncode == 0, err
    print("killed at", [f"{k:.0%}" for k in kills], "of the samples")
    assert len(kills) == 4
    assert np.array_equal(read_image(out), read_image(ref))
    assert not list(tmp_path.glob(".*.tmp")), "the finished run removes what killed writers left"


def test_stale_temporaries_are_removed_and_live_ones_kept(tmp_path):
    import time

    from gi_pathtracer.output import remove_stale_temporaries

    stale, live = tmp_path / ".run.npz.abc.tmp", tmp_path / ".run.npz.def.tmp"
    other = tmp_path / ".other.npz.abc.tmp"
    for f in (stale, live, other):
        f.write_bytes(b"partial")
    old = time.time() - 60
    os.utime(stale, (old, old))
    os.utime(other, (old, old))
    assert remove_stale_temporaries(str(tmp_path / "run.npz")) == 1
    assert not stale.exists() and live.exists() and other.exists()
