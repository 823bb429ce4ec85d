"""Hostile and broken input, numerical safety, no lost work."""

from __future__ import annotations

import copy
import os
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gi_pathtracer as gp
from gi_pathtracer.cli import main
from gi_pathtracer.output import read_image
from gi_pathtracer.scene.collada import loads_collada

from support.daegen import cgl_effect, document, geometry_node, material, mesh_geometry
from support.paths import SCENES, SHARED

GOOD = document(mesh_geometry(), geometry_node())
ATT = "<constant_attenuation>1</constant_attenuation><linear_attenuation>0</linear_attenuation><quadratic_attenuation>0</quadratic_attenuation>"


def light(body: str, matrix: str = "1 0 0 0 0 1 0 1 0 0 1 0 0 0 0 1", common: bool = False) -> str:
    tech = (
        f"<technique_common>{body}</technique_common>"
        if common
        else f'<extra><technique profile="CGL">{body}</technique></extra>'
    )
    node = f'<node id="L"><matrix>{matrix}</matrix><instance_light url="#lt"/></node>'
    return document(mesh_geometry(), geometry_node() + node, lights=f'<light id="lt">{tech}</light>')


def sphere(radius: str) -> str:
    geo = f'<geometry id="ball"><extra><technique profile="CGL"><sphere><radius>{radius}</radius></sphere></technique></extra></geometry>'
    return document(geo, geometry_node("ball"))


def camera(persp: str) -> str:
    cam = f'<camera id="cam"><optics><technique_common>{persp}</technique_common></optics></camera>'
    return document(mesh_geometry(), geometry_node(), cameras=cam)


def with_material(body: str) -> str:
    return document(
        mesh_geometry(),
        geometry_node(material="mat"),
        effects=cgl_effect("eff", body),
        materials=material("mat", "eff"),
    )


BAD_SCENES = {
    "truncated XML": (GOOD[: len(GOOD) // 2], "malformed XML"),
    "not XML": ("\x00\x01binary\xff junk", "XML"),
    "empty file": ("", "malformed XML"),
    "entity bomb": (
        '<?xml version="1.0"?><!DOCTYPE c [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">'
        '<!ENTITY c "&b;&b;&b;&b;">]><COLLADA>&c;</COLLADA>',
        "unsafe XML",
    ),
    "external entity": (
        '<?xml version="1.0"?><!DOCTYPE c [<!ENTITY x SYSTEM "file:///etc/passwd">]><COLLADA>&x;</COLLADA>',
        "unsafe XML",
    ),
    "wrong root": ('<?xml version="1.0"?><scene/>', "root element is <scene>"),
    "no up_axis": (document(mesh_geometry(), geometry_node(), up_axis=""), "up_axis is missing"),
    "bad up_axis": (document(mesh_geometry(), geometry_node(), up_axis="W_UP"), "up_axis is 'W_UP'"),
    "no visual scene": (
        GOOD.replace('<scene><instance_visual_scene url="#Scene"/></scene>', ""),
        "no scene/instance_visual_scene",
    ),
    "visual scene missing": (GOOD.replace('url="#Scene"', 'url="#Nope"'), "missing id '#Nope'"),
    "geometry missing": (document(mesh_geometry(), geometry_node("ghost")), "missing id '#ghost'"),
    "material missing": (
        document(mesh_geometry(), geometry_node(material="ghost-mat")),
        "missing id '#ghost-mat'",
    ),
    "count too large": (document(mesh_geometry(pos_count=40), geometry_node()), "count=40"),
    "count not a number": (GOOD.replace('count="12"', 'count="twelve"'), "non-integer count"),
    "positions not triples": (
        document(mesh_geometry(positions="0 0 0 1 0 0 0 1", p="0 1 0", vcount="3"), geometry_node()),
        "not a multiple of 3",
    ),
    "index out of range": (document(mesh_geometry(p="0 1 9 0 2 3"), geometry_node()), "out of range"),
    "negative offset": (GOOD.replace('offset="0"', 'offset="-1"'), "negative input offset"),
    "p too short": (document(mesh_geometry(p="0 1 2 0"), geometry_node()), "<p> has 4 indices"),
    "vcount mismatch": (document(mesh_geometry(count=3), geometry_node()), "count=3"),
    "huge vcount (found by the fuzzer)": (
        document(mesh_geometry(vcount="99999999999999999999 3"), geometry_node()),
        "integer out of range",
    ),
    "non-numeric positions": (
        document(mesh_geometry(positions="0 0 0 1 0 zero 1 1 0 0 1 0"), geometry_node()),
        "non-numeric",
    ),
    "NaN vertex": (
        document(mesh_geometry(positions="0 0 0 1 0 nan 1 1 0 0 1 0"), geometry_node()),
        "NaN or infinite",
    ),
    "Inf vertex": (
        document(mesh_geometry(positions="0 0 0 1 0 1e999 1 1 0 0 1 0"), geometry_node()),
        "NaN or infinite",
    ),
    "degenerate triangle": (
        document(mesh_geometry(p="0 1 1 0 2 3"), geometry_node()),
        "degenerate polygon 0 repeats vertex 1",
    ),
    "zero-area light": (
        light("<area><color>1 1 1</color></area>", "0 0 0 0 0 1 0 1 0 0 1 0 0 0 0 1"),
        "zero area",
    ),
    "negative light": (light("<area><color>-1 1 1</color></area>"), "negative color"),
    "negative emission": (
        with_material("<emission><radiance>1 -2 1</radiance></emission>"),
        "negative emission",
    ),
    "sphere radius 0": (sphere("0"), "radius 0.0"),
    "sphere radius negative": (sphere("-0.3"), "radius -0.3"),
    "no camera": (document(mesh_geometry(), geometry_node(), cameras="", camera_node=""), "no camera"),
    "fov 0": (camera("<perspective><xfov>0</xfov><yfov>30</yfov></perspective>"), "xfov 0.0"),
    "fov 180": (camera("<perspective><xfov>180</xfov><yfov>30</yfov></perspective>"), "xfov 180.0"),
    "orthographic camera": (camera("<orthographic><xmag>1</xmag></orthographic>"), "only perspective"),
    "unknown light type": (light("<laser><color>1 1 1</color></laser>"), "unknown type <laser>"),
    "light without attenuation": (
        light("<point><color>1 1 1</color></point>", common=True),
        "constant_attenuation",
    ),
    "negative ior": (
        with_material(
            "<glass><reflectance>1 1 1</reflectance><transmittance>1 1 1</transmittance>"
            "<roughness>0</roughness><ior>-1.5</ior></glass>"
        ),
        "ior must be > 0",
    ),
    "microfacet alpha 0": (
        with_material("<microfacet><alpha>0</alpha><eta>1 1 1</eta><k>1 1 1</k></microfacet>"),
        "alpha must be > 0",
    ),
    "missing BSDF parameter": (with_material("<mirror></mirror>"), "missing <reflectance>"),
}


def run_cli(args, tmp_path, capsys):
    before = set(os.listdir(tmp_path))
    code = main(args)
    err = capsys.readouterr().err
    new = set(os.listdir(tmp_path)) - before
    return code, err, new


@pytest.mark.parametrize("name", list(BAD_SCENES))
def test_bad_scene_file(tmp_path, capsys, name):
    text, message = BAD_SCENES[name]
    path = tmp_path / "scene.dae"
    path.write_bytes(text.encode("latin-1"))
    with pytest.raises(gp.SceneError) as e:
        gp.load_scene(path)
    assert message in str(e.value) and str(path) in str(e.value) and "\n" not in str(e.value)
    code, err, new = run_cli(["-q", "-f", str(tmp_path / "out.png"), str(path)], tmp_path, capsys)
    assert code == 2
    assert (
        err.count("\n") == 1
        and err.startswith("gi-render: error:")
        and message in err
        and "Traceback" not in err
    )
    assert new == set(), f"files created: {new}"


def bad_flags(tmp_path):
    scene = str(SCENES / "cbox_spheres.dae")
    (tmp_path / "text.exr").write_text("this is not an EXR")
    (tmp_path / "junk.npz").write_bytes(b"PK junk")
    out = str(tmp_path / "out.png")
    return {
        "-e unreadable": (["-e", str(tmp_path / "absent.exr"), "-f", out, scene], "no such environment map"),
        "-e wrong format": (
            ["-e", str(tmp_path / "text.exr"), "-f", out, scene],
            "cannot read the environment map",
        ),
        "-r too large": (["-r", "65536", "65536", "-f", out, scene], "GiB for its film"),
        "-s 0": (["-s", "0", "-f", out, scene], "-s must be >= 1"),
        "-s negative": (["-s", "-3", "-f", out, scene], "-s must be >= 1"),
        "-s not an integer": (["-s", "2.5", "-f", out, scene], "-s must be an integer"),
        "-l 0": (["-l", "0", "-f", out, scene], "-l must be >= 1"),
        "-m negative": (["-m", "-1", "-f", out, scene], "-m must be >= 0"),
        "-t not an integer": (["-t", "two", "-f", out, scene], "-t must be an integer"),
        "-b negative": (["-b", "-0.1", "-f", out, scene], "-b must be >= 0"),
        "-d zero": (["-d", "0", "-f", out, scene], "-d must be > 0"),
        "-a bad": (["-a", "8", "lots", "-f", out, scene], "-a needs an integer"),
        "missing folder": (["-f", str(tmp_path / "nope" / "out.png"), scene], "does not exist"),
        "unknown extension": (["-f", str(tmp_path / "out.webp"), scene], "unknown image extension"),
        "--rr 0": (["--rr", "0", "-f", out, scene], "--rr must be a probability"),
        "--mis in cs184": (["--mis", "-f", out, scene], "--mis needs --physical"),
        "-p outside": (["-r", "64", "48", "-p", "60", "0", "10", "10", "-f", out, scene], "does not fit"),
        "--resume junk": (
            ["--resume", str(tmp_path / "junk.npz"), "-f", out, scene],
            "not a gi_pathtracer checkpoint",
        ),
        "--checkpoint missing folder": (
            ["--checkpoint", str(tmp_path / "no" / "c.npz"), "-f", out, scene],
            "does not exist",
        ),
        "--aov unknown": (["--aov", "velocity", "-f", str(tmp_path / "o.exr"), scene], "unknown AOV"),
        "--aov needs exr": (["--aov", "depth", "-f", out, scene], "--aov needs an .exr"),
        "no scene": (["-f", out], "the scene file is missing"),
        "scene is a folder": (["-f", out, str(tmp_path)], "is a directory"),
        "unknown scene format": (["-f", out, str(tmp_path / "text.exr")], "unknown scene format"),
    }


def _flag_case_names() -> list[str]:
    """The case names, from a scratch folder removed at once (collection writes nothing that stays)."""
    import pathlib
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        return list(bad_flags(pathlib.Path(d)))


FLAG_CASES = _flag_case_names()


@pytest.mark.parametrize("name", FLAG_CASES)
def test_bad_flags(tmp_path, capsys, name):
    args, message = bad_flags(tmp_path)[name]
    made = set(os.listdir(tmp_path))
    try:
        code = main(args)
    except SystemExit as e:  # argparse type errors
        code = e.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err, err
    assert set(os.listdir(tmp_path)) == made


def test_the_suite_has_at_least_thirty_cases():
    assert len(BAD_SCENES) + len(FLAG_CASES) >= 30


# --------------------------------------------------------------------------------------------
# fuzzing: a mutated scene either loads or raises SceneError -- nothing else


FUZZ_FILES = [SCENES / f for f in ("cbox_spheres.dae", "cbox_point.dae", "cbox_mirror_glass.dae")] + [
    SHARED / f
    for f in ("CBspheres_lambertian.dae", "CBempty.dae", "cube.dae", "plane.dae")
    if (SHARED / f).exists()
]
TREES = [ET.fromstring(p.read_bytes()) for p in FUZZ_FILES]
GARBAGE = [
    "",
    "nan",
    "inf",
    "-1",
    "1e999",
    "abc",
    "0",
    "#missing",
    "3 3 3",
    "-0",
    "1 2",
    "99999999999999999999",
]


@st.composite
def mutations(draw):
    tree = copy.deepcopy(TREES[draw(st.integers(0, len(TREES) - 1))])
    elements = list(tree.iter())
    for _ in range(draw(st.integers(1, 3))):
        el = elements[draw(st.integers(0, len(elements) - 1))]
        op = draw(st.sampled_from(["drop", "duplicate", "text", "attr", "numbers"]))
        parent = next((p for p in elements if el in list(p)), None)
        if op == "drop" and parent is not None:
            parent.remove(el)
        elif op == "duplicate" and parent is not None:
            parent.insert(list(parent).index(el), copy.deepcopy(el))
        elif op == "text":
            el.text = draw(st.sampled_from(GARBAGE))
        elif op == "attr" and el.attrib:
            key = draw(st.sampled_from(sorted(el.attrib)))
            el.set(key, draw(st.sampled_from(GARBAGE)))
        elif op == "numbers" and el.text and el.text.split():
            words = el.text.split()
            i = draw(st.integers(0, len(words) - 1))
            words[i] = draw(st.sampled_from(GARBAGE + ["7", "-3", "0.5"]))
            if draw(st.booleans()):
                words = words[: draw(st.integers(0, len(words)))]
            el.text = " ".join(words)
    return ET.tostring(tree)


@pytest.mark.filterwarnings("ignore::gi_pathtracer.errors.SceneWarning")  # leniencies are expected here
@settings(
    max_examples=2500,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,
    database=None,
)
@given(mutations())
def test_fuzzed_scenes_load_or_raise_scene_error(data):
    try:
        scene = loads_collada(data, "fuzzed.dae")
    except gp.SceneError as e:
        assert "\n" not in str(e)
        return
    assert np.all(np.isfinite(scene.vertices)) and np.all(np.isfinite(scene.normals))
    assert scene.faces.size == 0 or (scene.faces.min() >= 0 and scene.faces.max() < len(scene.vertices))


# --------------------------------------------------------------------------------------------
# numerical safety


def provoking_scenes():
    """Grazing rays, tiny triangles, a camera inside a sphere, coincident surfaces."""
    base = gp.load_scene(SCENES / "cbox_spheres.dae")
    v = base.vertices
    # coincident: every wall twice (z-fighting), plus a sliver triangle of 1e-7 under the lamp
    tiny = np.array([[0, 1.3, 0], [1e-7, 1.3, 0], [0, 1.3, 1e-7]], np.float32)
    faces = np.concatenate([base.faces, base.faces, np.array([[len(v), len(v) + 1, len(v) + 2]])]).astype(
        np.int32
    )
    coincident = base.replace(
        vertices=np.concatenate([v, tiny]),
        normals=np.concatenate([base.normals, np.tile([[0, -1, 0]], (3, 1))]).astype(np.float32),
        faces=faces,
        face_material=np.concatenate([base.face_material, base.face_material, [0]]).astype(np.int32),
    )
    # a camera inside a sphere: a sphere around the camera position
    inside = base.replace(
        sphere_center=np.concatenate([base.sphere_center, [[0, 0.75, 4.8023]]]).astype(np.float32),
        sphere_radius=np.concatenate([base.sphere_radius, [0.5]]).astype(np.float32),
        sphere_material=np.concatenate([base.sphere_material, [base.sphere_material[0]]]).astype(np.int32),
    )
    return {
        "coincident and tiny": coincident,
        "camera inside a sphere": inside,
        "mirror and glass": gp.load_scene(SCENES / "cbox_mirror_glass.dae"),
        "microfacet": gp.load_scene(SCENES / "cbox_microfacet.dae"),
    }


@pytest.mark.parametrize("name", list(provoking_scenes()))
# a camera inside a closed sphere sees no light in physical mode (the lamp is outside): black, rightly
@pytest.mark.filterwarnings("ignore:.*the image renders black:gi_pathtracer.errors.SceneWarning")
@pytest.mark.parametrize(
    "mode, extra",
    [("cs184", {}), ("physical", {}), ("physical", {"mis": True}), ("cs184", {"hemisphere": True})],
)
def test_no_nan_or_inf_pixels(name, mode, extra):
    scene = provoking_scenes()[name]
    from gi_pathtracer.camera import Camera

    v = Camera.cs184(gp.load_scene(SCENES / "cbox_spheres.dae"), 480, 360)
    # A grazing view too: the camera at floor height, looking along the floor.
    grazing = Camera(np.array([0, 1e-4, 0.99]), v.c2w, 60.0, 45.0, 40, 30, 1e-5, 100)
    for cam in (Camera(v.position, v.c2w, v.hfov, v.vfov, 40, 30, v.znear, v.zfar), grazing):
        r = gp.render(
            scene,
            spp=4,
            max_depth=4,
            light_samples=2,
            mode=mode,
            resolution=(40, 30),
            camera=cam,
            adaptive=(4, 0.0),
            seed=3,
            **extra,
        )
        assert np.all(np.isfinite(r.image)) and np.all(r.image >= 0)
        assert r.stats.discarded == 0, f"{r.stats.discarded} samples had to be discarded"


def test_discarded_samples_are_counted_and_reported(monkeypatch):
    from gi_pathtracer.integrators.wavefront import WavefrontIntegrator

    real = WavefrontIntegrator.Li

    def poisoned(self, o, d, pid, first_hit=None):
        L = real(self, o, d, pid, first_hit)
        L[::7] = np.nan
        return L

    monkeypatch.setattr(WavefrontIntegrator, "Li", poisoned)
    r = gp.render(gp.load_scene(SCENES / "cbox_spheres.dae"), spp=7, resolution=(8, 6), adaptive=(7, 0.0))
    assert r.stats.discarded == 8 * 6 and np.all(np.isfinite(r.image))
    assert "48 non-finite samples discarded" in r.stats.line()


# --------------------------------------------------------------------------------------------
# no lost work: signals at random moments leave complete files or none


def test_random_interruptions_leave_complete_files_or_none(tmp_path):
    """SIGINT or SIGTERM at a random moment of a render far longer than the wait: every run is
    really interrupted (exit 128 + signal once the handlers are installed, or killed by the
    signal's default action during start-up), and leaves a complete image and checkpoint or none."""
    rng = np.random.default_rng(2026)
    handled = 0
    for k in range(6):
        sig = (signal.SIGINT, signal.SIGTERM)[k % 2]
        out, ck = tmp_path / f"r{k}.exr", tmp_path / f"r{k}.npz"
        cmd = [
            sys.executable,
            "-m",
            "gi_pathtracer",
            "-s",
            "100000",
            "-a",
            "32",
            "0",
            "-m",
            "2",
            "-r",
            "64",
            "48",
            "--checkpoint",
            str(ck),
            "--checkpoint-every",
            "0.3",
            "-f",
            str(out),
            str(SCENES / "cbox_spheres.dae"),
        ]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(float(rng.uniform(0.0, 4.0)))  # any moment: start-up, mid-render, mid-checkpoint
        assert proc.poll() is None, "the render finished before the signal: the test would prove nothing"
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
        assert "Traceback" not in err, err
        assert proc.returncode in (128 + sig, -sig), (proc.returncode, err)
        if proc.returncode == 128 + sig:
            handled += 1
            assert ("interrupted by" in err) and (out.exists() or "before any sample" in err), err
        if out.exists():
            img = read_image(out)
            assert img.shape == (48, 64, 3) and np.all(np.isfinite(img))
        if ck.exists():
            gp.film.Film.load(ck)  # complete and readable
    assert handled >= 3, "most signals should reach the render's own handler"
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")], "temporary files left behind"
