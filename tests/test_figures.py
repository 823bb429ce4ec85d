"""gi-figures: the write-up's figure set is complete, every image was rendered with the settings
its caption states, and a resumed (or Dask-rendered) set equals an uninterrupted one bit for bit."""

from __future__ import annotations

import json
import os
import shlex
import threading

import numpy as np
import OpenImageIO as oiio
import pytest

import gi_pathtracer as gp
from gi_pathtracer.figures.plan import make_plan

from support.paths import SCENES

SCENE = str(SCENES / "cbox_spheres.dae")
RES = (40, 30)
LAMP = 10.0  # radiance of the scene's visible lamp quad (scenes/generate.py)


def pixels(path) -> np.ndarray:
    return oiio.ImageBuf(str(path)).get_pixels(oiio.FLOAT)


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    return gp.figures(SCENE, out, quality="draft", resolution=RES, seed=2)


def test_the_set_is_complete(whole):
    assert whole.complete and len(whole.records) == len(whole.figures)
    series = {(f.part, f.series) for f in whole.figures}
    assert {s for _, s in series} >= {
        "direct",
        "soft shadows",
        "global illumination",
        "direct and indirect",
        "bounces",
        "accumulated bounces",
        "russian roulette",
        "samples per pixel",
        "adaptive sampling",
    }
    page = open(whole.index).read()
    for f in whole.figures:
        files = whole.records[f.key]["files"]
        assert {f"{f.key}.exr", f"{f.key}.png"} <= set(files)
        for name in files:
            assert os.path.exists(os.path.join(whole.out, name)), name
            assert name.endswith(".exr") or name in page, name
    rate = [f for f in whole.figures if f.series == "adaptive sampling"]
    assert rate and all(f"{f.key}_rate.png" in whole.records[f.key]["files"] for f in rate)
    assert "plot-spp.png" in page and "plot-bounces.png" in page


def test_every_figure_was_rendered_with_the_settings_of_its_caption(whole):
    """Each caption's commands, read back by gi-render's own parser, name the settings the image's
    record holds: the gi-render one at the image's size with the course framing, the course
    renderer's one at the 480 x 360 of the view it shows (its -r would crop a smaller one)."""
    from gi_pathtracer.cli import build_parser

    for f in whole.figures:
        rec = whole.records[f.key]
        if f.derived:
            assert rec["derived"] == list(f.derived)
            continue
        s = rec["settings"]
        course, ours = shlex.split(rec["command"]), shlex.split(rec["gi_render"])
        assert course[0] == "./pathtracer" and ours[0] == "gi-render"
        assert course[-1] == ours[-1] == "cbox_spheres.dae" and "-t" not in course
        for words, size in ((course, [480, 360]), (ours, list(RES))):
            args = build_parser().parse_args(words[1:])
            assert (args.spp, args.light_samples, args.max_depth) == (
                rec["spp"],
                s["light_samples"],
                s["max_depth"],
            )
            assert (args.accumulate > 0) == s["accumulate"] and args.hemisphere == s["hemisphere"]
            assert [float(x) for x in args.adaptive] == [float(x) for x in s["adaptive"]]
            assert list(args.resolution) == size and args.seed == s["seed"] == 2
        assert build_parser().parse_args(ours[1:]).camera == s["camera"] == "course"
        assert (
            rec["ran_on"] == f"{build_parser().parse_args(ours[1:]).threads} threads"
            or "1 thread" in rec["ran_on"]
        )
        assert list(s["resolution"]) == list(RES)
        assert pixels(f"{whole.out}/{f.key}.exr").shape[:2] == (RES[1], RES[0])
        assert f.settings["spp"] == rec["spp"]


def test_a_captions_gi_render_command_reproduces_its_image_bit_for_bit(whole, tmp_path, monkeypatch):
    from gi_pathtracer.cli import main

    monkeypatch.chdir(tmp_path)
    for key in ("part3-hemisphere-cbox_spheres", "part4-bounce2-cbox_spheres"):
        words = shlex.split(whole.records[key]["gi_render"])
        words[-1] = SCENE
        assert main(["-q", *words[1:]]) == 0
        assert np.array_equal(pixels(tmp_path / f"{key}.png"), pixels(f"{whole.out}/{key}.png")), key


def test_part3_images_show_the_lamp_and_the_room_it_lights(whole):
    """Below course quality the set frames the course's whole 480 x 360 view scaled down: each
    Part 3 image shows the lamp (pixels at its emitted radiance near the top) and the floor and
    walls it lights. CS184's own -r rule would crop the middle of the box: no lamp, no floor."""
    for f in (f for f in whole.figures if f.part == "Part 3"):
        img = pixels(f"{whole.out}/{f.key}.exr")[..., :3].astype(np.float64)
        h = img.shape[0]
        top, floor = img[: h // 5].mean(axis=2), img[-h // 6 :].mean(axis=2)
        assert top.max() >= 0.9 * LAMP, (f.key, top.max())  # a whole pixel of lamp
        # the floor: its mean far above zero by its own standard error
        se = floor.std(ddof=1) / np.sqrt(floor.size)
        assert floor.mean() > 4 * se and floor.mean() > 0.02, (f.key, floor.mean(), se)
        # the red wall on the left, the blue one on the right
        left, right = img[:, : img.shape[1] // 8].reshape(-1, 3), img[:, -img.shape[1] // 8 :].reshape(-1, 3)
        assert left.mean(axis=0)[0] > left.mean(axis=0)[2] and right.mean(axis=0)[2] > right.mean(axis=0)[0]


def test_the_page_shows_rate_images_full_size_only_where_part_5_asks(whole):
    page = open(whole.index).read()
    for f in whole.figures:
        rate = f"{f.key}_rate.png"
        if rate not in whole.records[f.key]["files"]:
            continue
        full = f"<img src='{rate}'" in page
        assert full == (f.part == "Part 5"), f.key
        assert ("class='thumb'" in page.split(f"{f.key}.png")[1].split("</figure>")[0]) == (
            f.part != "Part 5"
        )
    assert "scaled" in page and "gi-figures --quality draft -r 40 30 --seed 2" in page


def test_the_indirect_image_is_the_difference_of_the_same_paths(whole):
    ind = [f for f in whole.figures if f.derived][0]
    assert whole.records[ind.key]["min"] > -1e-5  # same camera paths: never darker than the direct part
    a, b = (pixels(f"{whole.out}/{k}.exr") for k in ind.derived)
    assert np.allclose(pixels(f"{whole.out}/{ind.key}.exr"), a - b)


def test_a_resumed_set_equals_an_uninterrupted_one(whole, tmp_path):
    """Stopped after a few images, with one image half-rendered in its checkpoint, then rerun."""
    from gi_pathtracer.driver.settings import RenderSettings
    from gi_pathtracer.figures.run import figure_settings

    stop = threading.Event()
    first = gp.figures(
        SCENE,
        tmp_path,
        quality="draft",
        resolution=RES,
        seed=2,
        stop=stop,
        progress=lambda frac: stop.set() if frac > 0.3 else None,
    )
    assert not first.complete and 0 < len(first.records) < len(first.figures)
    pending = next(
        f for f in first.figures if f.key not in first.records and not f.derived and f.settings["spp"] >= 4
    )
    s = figure_settings(pending, RES, 2)
    half = RenderSettings(
        **{**s.__dict__, "spp": s.spp // 2, "checkpoint": str(tmp_path / ".partial" / f"{pending.key}.npz")}
    )
    gp.render(gp.load_scene(SCENE), half)  # a genuine half-finished image
    again = gp.figures(SCENE, tmp_path, quality="draft", resolution=RES, seed=2)
    assert again.complete and again.records[pending.key]["resumed"]
    for f in whole.figures:
        assert np.array_equal(pixels(f"{tmp_path}/{f.key}.exr"), pixels(f"{whole.out}/{f.key}.exr")), f.key
    assert not list((tmp_path / ".partial").glob("*.npz"))


def test_a_finished_set_is_skipped(whole, capsys):
    lines = []
    again = gp.figures(SCENE, whole.out, quality="draft", resolution=RES, seed=2, estimate=lines.append)
    assert again.complete and "0 to render" in lines[0]


def test_the_set_on_two_dask_workers_is_bit_identical(whole, tmp_path):
    pytest.importorskip("dask.distributed")
    dask_set = gp.figures(SCENE, tmp_path, quality="draft", resolution=RES, seed=2, workers=2)
    assert dask_set.complete
    for f in whole.figures:
        assert np.array_equal(pixels(f"{tmp_path}/{f.key}.exr"), pixels(f"{whole.out}/{f.key}.exr")), f.key


def test_plan_uses_the_course_scenes_where_it_names_them():
    figs = make_plan(["a/CBspheres_lambertian.dae", "b/CBbunny.dae"], "course")
    bounce = [f for f in figs if f.series == "bounces"]
    assert len(bounce) == 6 and all(f.scene == "b/CBbunny.dae" for f in bounce)
    assert [f.settings["max_depth"] for f in figs if f.series == "russian roulette"] == [0, 1, 2, 3, 4, 100]
    assert [f.settings["spp"] for f in figs if f.series == "samples per pixel"] == [1, 2, 4, 8, 16, 64, 1024]
    p5 = [f for f in figs if f.part == "Part 5"]
    assert [f.scene for f in p5] == ["b/CBbunny.dae", "a/CBspheres_lambertian.dae"]
    assert all(f.settings["spp"] == 2048 and f.settings["light_samples"] == 1 for f in p5)
    assert "-s 2048 -l 1 -m 5 -a 64 0.05 -r 480 360" in p5[0].command((480, 360))
    preview = make_plan(["x.dae"], "preview")
    assert max(f.settings.get("spp", 0) for f in preview) == 64


def test_gi_figures_refuses_bad_input(tmp_path, capsys):
    from gi_pathtracer.figures.cli import main

    assert main(["--out", str(tmp_path), str(tmp_path / "absent.dae")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gi-figures: error:") and "absent.dae" in err and err.count("\n") == 1
    with pytest.raises(SystemExit) as e:
        main(["--quality", "best", "--out", str(tmp_path), SCENE])
    assert e.value.code == 2


def test_records_are_json_with_timing(whole):
    rec = json.load(open(f"{whole.out}/part4-gi-cbox_spheres.json"))
    assert rec["seconds"] > 0 and rec["samples_per_second"] > 0 and rec["command"].startswith("./pathtracer")
    assert rec["gi_render"].startswith("gi-render -t ")


def test_the_plots_leave_a_notebooks_matplotlib_backend_alone(whole):
    """Notebook 07's plots vanished after gp.figures: the page's plots switched matplotlib to Agg
    under the notebook's inline backend. They are drawn on Figure objects now, without pyplot."""
    import matplotlib

    from gi_pathtracer.figures.page import series_plots

    before = matplotlib.get_backend()
    matplotlib.use("svg")
    try:
        plots = series_plots(whole.figures, whole.records, whole.out)
        assert plots and matplotlib.get_backend() == "svg"
    finally:
        matplotlib.use(before)
