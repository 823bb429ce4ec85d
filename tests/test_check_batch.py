"""`gi-check --batch` for course staff: one line per image, the CSV, the HTML page (loaded in a
real headless browser: every image loads, every link resolves inside the page's folder, no
console error), Gradescope's results.json from a render list, and bad batch input.

The class: four tiny submissions (80 x 60, -s 8 -m 1, the scene's own camera): alice renders
correctly, bob makes a catalogued mistake (`render_mistake`), carol hands in an image of the
wrong size, and "dan & eve <2>" (a folder name to escape) hand in alice's image. The
references are cached in the session's own cache folder.
"""

from __future__ import annotations

import csv
import json
import os
import pathlib
import shutil
import subprocess
import sys
import urllib.parse

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.check.mistakes import BY_NAME, render_mistake
from gi_pathtracer.output import write_image

from support.browser import inspect_page
from support.paths import SCENES, check_cache

SCENE = SCENES / "CBspheres_lambertian.dae"
SIZE = (80, 60)
STUDENT = dict(resolution=SIZE, spp=8, max_depth=1, sampler="independent", threads=2, rr=0.7)
FLAGS = ["-t", 2, "-s", 8, "-m", 1, "-r", *SIZE]
MISTAKE = "no-cosine-direct"


def gi_check(*args, cwd=None, env=None):
    return subprocess.run(
        [sys.executable, "-m", "gi_pathtracer.check", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
    )


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    """The subprocesses' environment: a cache folder of the session's own (never the user's)."""
    return {**os.environ, "XDG_CACHE_HOME": str(check_cache(tmp_path_factory))}


@pytest.fixture(scope="module")
def cls(tmp_path_factory, env):
    """The class's submissions under sub/, checked once with --batch into out/."""
    root = tmp_path_factory.mktemp("class")
    scene = gp.load_scene(SCENE)
    for who in ("alice", "bob", "carol"):
        (root / "sub" / who).mkdir(parents=True)
    write_image(str(root / "sub/alice/spheres.png"), gp.render(scene, seed=11, **STUDENT).image)
    bob = render_mistake(scene, BY_NAME[MISTAKE], seed=12, **STUDENT)
    write_image(str(root / "sub/bob/spheres.png"), bob)
    write_image(str(root / "sub/carol/spheres.png"), np.full((30, 40, 3), 0.3, np.float32))
    odd = root / "sub" / "dan & eve <2>"  # a name the page must escape and its links must quote
    odd.mkdir()
    shutil.copy(root / "sub/alice/spheres.png", odd / "spheres.png")
    (root / "sub/notes.txt").write_text("not an image: skipped")
    run = gi_check("--batch", "sub", *FLAGS, "--out", "out", SCENE, cwd=root, env=env)
    return root, run


def test_batch_prints_one_line_per_image(cls):
    root, run = cls
    assert run.returncode == 1, run.stderr  # one differs
    lines = run.stdout.splitlines()
    assert len(lines) == 5, run.stdout
    assert lines[0].startswith("gi-check: alice/spheres.png: match: consistent")
    assert lines[1].startswith("gi-check: bob/spheres.png: differs:") and f"'{MISTAKE}'" in lines[1]
    assert lines[2].startswith("gi-check: carol/spheres.png: unreadable:") and "40x30" in lines[2]
    assert lines[3].startswith("gi-check: dan & eve <2>/spheres.png: match:")
    assert lines[4].startswith("gi-check: 4 images: 2 match, 1 differs, 1 unreadable; summary in out")


def test_batch_csv_has_a_row_per_image_with_its_report(cls):
    root, _ = cls
    with open(root / "out/summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    names = ["alice/spheres.png", "bob/spheres.png", "carol/spheres.png", "dan & eve <2>/spheres.png"]
    assert [r["image"] for r in rows] == names
    assert [r["verdict"] for r in rows] == ["match", "differs", "unreadable", "match"]
    assert rows[1]["mistakes"] == MISTAKE
    assert rows[0]["command"] == "-s 8 -l 1 -m 1 -r 80 60 CBspheres_lambertian.dae"
    for r in rows[:2] + rows[3:]:
        assert (root / "out" / r["report"]).stat().st_size > 5000
        assert json.loads((root / "out" / r["json"]).read_text())["verdict"] == r["verdict"]
    assert rows[2]["report"] == "" and rows[2]["json"] == ""


def test_batch_page_loads_in_a_real_browser(cls):
    root, _ = cls
    out = (root / "out").resolve()
    page = inspect_page(out / "index.html")
    assert page["errors"] == []
    assert page["title"] == "gi-check: 4 images"
    assert "dan & eve <2>/spheres.png" in page["text"]  # escaped in the HTML, shown as it is
    assert len(page["images"]) == 3  # the reports (carol's image could not be read)
    for img in page["images"]:
        assert img["complete"] and img["width"] > 0, img
    targets = [pathlib.Path(urllib.parse.unquote(urllib.parse.urlparse(u).path)) for u in page["links"]]
    assert len(targets) == 1 + 3 * 2  # the CSV, then each report's PNG and JSON
    for t in targets:
        assert t.is_file(), t
        assert out in t.parents, f"{t} is outside the page's folder"
    assert page["screenshot"][:8] == b"\x89PNG\r\n\x1a\n" and len(page["screenshot"]) > 10000


def test_the_browser_check_sees_a_broken_page(tmp_path):
    """The harness itself: a missing image, a dead link and a console error are all seen."""
    (tmp_path / "index.html").write_text(
        '<!DOCTYPE html><html><head><meta charset="utf-8"><title>t</title></head><body>'
        '<img src="gone.png"><a href="gone.csv">x</a><script>console.error("boom")</script></body></html>'
    )
    page = inspect_page(tmp_path / "index.html")
    assert [i["width"] for i in page["images"]] == [0]
    assert not pathlib.Path(urllib.parse.urlparse(page["links"][0]).path).exists()
    assert any("gone.png" in e for e in page["errors"]) and any("boom" in e for e in page["errors"])


def test_a_render_list_gives_gradescope_one_test_per_required_render(cls, env, monkeypatch, capsys):
    """One submission (alice's folder, as Gradescope hands it over) and the assignment's render
    list: spheres.png is there and right, bunny.png is missing. The first line's scene is
    relative to the list's folder (not to the working directory)."""
    root, _ = cls
    (root / "lists").mkdir()
    renders = root / "lists" / "renders.txt"
    renders.write_text(
        "# the required renders, as the write-up gives them\n"
        f"./pathtracer -t 2 -s 8 -m 1 -r 80 60 -f spheres.png {os.path.relpath(SCENE, renders.parent)}\n"
        "\n"
        f"./pathtracer -s 8 -m 1 -r 80 60 -f bunny.png {SCENE}  # the scene for the test only\n"
    )
    results = root / "gs" / "results.json"
    results.parent.mkdir()
    from gi_pathtracer.check.cli import main

    monkeypatch.chdir(root)
    monkeypatch.setenv("XDG_CACHE_HOME", env["XDG_CACHE_HOME"])
    args = ["--batch", "sub/alice", "--renders", renders, "--out", "gs/page", "--gradescope", results, "-q"]
    assert main([str(a) for a in args]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[1].startswith("gi-check: bunny.png: missing: no bunny.png")
    data = json.loads(results.read_text())
    assert set(data) <= {"score", "execution_time", "output", "visibility", "stdout_visibility", "tests"}
    tests = data["tests"]
    assert [t["status"] for t in tests] == ["passed", "failed"]
    assert [(t["score"], t["max_score"]) for t in tests] == [(1.0, 1.0), (0.0, 1.0)]
    assert tests[0]["name"].startswith("spheres.png (./pathtracer -t 2 -s 8")
    assert tests[0]["output"].startswith("match:") and "render it with" in tests[1]["output"]
    for t in tests:
        assert isinstance(t["name"], str) and isinstance(t["output"], str)
    assert "1 of 2" in data["output"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--batch", "nowhere", "-r", 80, 60, "{scene}"], "--batch nowhere: no such folder"),
        (["--batch", "sub", "-r", 80, 60], "needs the SCENE"),
        (["--batch", "sub", "--renders", "{list}"], "line 2: argument -s: -s must be an integer"),
        (["--batch", "sub", "--renders", "{nof}"], "line 1: no -f naming the image"),
        (["--batch", "sub", "--renders", "{out}"], "line 1: --out is an option of the whole batch"),
        (["--renders", "{list}"], "--renders needs --batch DIR"),
        (["--batch", "sub", "--report", "r.png", "{scene}"], "--report names one file"),
        (["--batch", "sub", "--out", "no/such/out", "{scene}"], "does not exist"),
        (["--batch", "empty", "{scene}"], "no .png, .exr or .hdr image"),
        (["--batch", "sub", "{bad}"], "bad.dae"),
    ],
)
def test_bad_batch_input_exits_2_before_anything(tmp_path, monkeypatch, capsys, args, message):
    from gi_pathtracer.check.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    (tmp_path / "empty").mkdir()
    write_image(str(tmp_path / "sub/a.png"), np.zeros((60, 80, 3), np.float32))
    (tmp_path / "list.txt").write_text(f"-f a.png {SCENE}\n-s eight -f a.png {SCENE}\n")
    (tmp_path / "nof.txt").write_text(f"-s 8 {SCENE}\n")
    (tmp_path / "out.txt").write_text(f"-f a.png --out elsewhere {SCENE}\n")
    (tmp_path / "bad.dae").write_text("<COLLADA>not a scene")
    subs = {"{scene}": SCENE, "{bad}": "bad.dae"} | {f"{{{n}}}": f"{n}.txt" for n in ("list", "nof", "out")}
    assert main([str(subs.get(a, a)) for a in args]) == 2
    err = capsys.readouterr()
    assert err.err.startswith("gi-check: error:") and message in err.err, err.err
    assert len(err.err.strip().splitlines()) == 1 and err.out == ""
    assert not (tmp_path / "gi-check-batch").exists()


def test_several_images_on_the_command_line(cls, env, monkeypatch, capsys):
    """`gi-check A -flags B SCENE`: the same flags for each image, flags between them."""
    from gi_pathtracer.check.cli import main

    root, _ = cls
    monkeypatch.chdir(root)
    monkeypatch.setenv("XDG_CACHE_HOME", env["XDG_CACHE_HOME"])
    args = ["sub/alice/spheres.png", *FLAGS, "sub/carol/spheres.png", "-q", "--out", "several", SCENE]
    assert main([str(a) for a in args]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("gi-check: sub/alice/spheres.png: match:")
    assert lines[1].startswith("gi-check: sub/carol/spheres.png: unreadable:")
    assert (root / "several/index.html").is_file() and len(list((root / "several/reports").iterdir())) == 2


def test_an_interrupted_batch_writes_no_summary(tmp_path, monkeypatch, capsys):
    """Ctrl-C (the stop event set) between images: exit 130, one line, no CSV or page."""
    import threading

    from gi_pathtracer.check import batch, cli

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))  # never the user's
    (tmp_path / "sub").mkdir()
    write_image(str(tmp_path / "sub/a.png"), np.zeros((60, 80, 3), np.float32))
    parser = cli.build_parser()
    args = parser.parse_intermixed_args(["--batch", "sub", "-r", "80", "60", "--out", "o", str(SCENE)])
    stop = threading.Event()
    stop.set()
    assert batch.main(args, parser, cli.settings_of, stop) == 130
    err = capsys.readouterr().err
    assert err == "gi-check: interrupted after 0 of 1 images; no summary written\n"
    assert not (tmp_path / "o" / "index.html").exists() and not (tmp_path / "o" / "summary.csv").exists()
