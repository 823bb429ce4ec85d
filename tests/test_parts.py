"""A render split by sample ranges (``--part I/N``) and merged equals the one long render, bit for bit."""

from __future__ import annotations

import subprocess
import sys
import threading

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.driver.parts import merge_range, sample_range
from gi_pathtracer.film import Film, merge
from gi_pathtracer.output import read_image

from support.paths import SCENES

# 8 passes of 16 samples, cut into 3 uneven parts; replicate and AOV sums ride along
KW = dict(resolution=(40, 30), spp=128, max_depth=4, adaptive=(16, 0.0), seed=11, aovs=("stderr", "albedo"))


def arrays(film: Film) -> dict[str, np.ndarray]:
    out = {k: getattr(film, k) for k in ("sum", "sum_illum", "sum_illum_sq", "count", "converged")}
    return {**out, **{f"aov_{k}": v for k, v in film.aov_sums.items()}}


def assert_same_film(a: Film, b: Film) -> None:
    fa, fb = arrays(a), arrays(b)
    assert sorted(fa) == sorted(fb)
    for k in fa:
        assert np.array_equal(fa[k], fb[k]), k  # bit for bit, not allclose


@pytest.fixture(scope="module")
def runs():
    scene = gp.load_scene(str(SCENES / "cbox_spheres.dae"))
    one = gp.render(scene, **KW)
    parts = [gp.render(scene, part=(i, 3), **KW) for i in (1, 2, 3)]
    return one, parts


def test_sample_ranges_tile_the_samples_at_pass_boundaries():
    for spp, size in ((128, 16), (100, 32), (7, 1), (1000, 32), (33, 32)):
        passes = -(-spp // size)
        for n in range(1, passes + 1):
            ranges = [sample_range(spp, size, (i, n)) for i in range(1, n + 1)]
            assert ranges[0][0] == 0 and ranges[-1][1] == spp
            for (a0, a1), (b0, _) in zip(ranges, ranges[1:], strict=False):
                assert a1 == b0 and a0 < a1 and a0 % size == 0
    assert sample_range(128, 16, None) == (0, 128)


def test_merged_parts_are_the_one_render_bit_for_bit(runs, tmp_path):
    one, parts = runs
    assert [p.film.meta["samples"] for p in parts] == [[0, 32], [32, 80], [80, 128]]
    assert not parts[0].film.passes and parts[2].film.passes["sum"].shape == (3, 30, 40, 3)
    merged = merge([parts[2].film, parts[0].film, parts[1].film])  # in any order
    assert_same_film(merged, one.film)
    assert np.array_equal(merged.image(), one.image) and np.array_equal(
        merged.aovs()["stderr"], one.aovs["stderr"]
    )
    # through checkpoints, and as a merge of a merge: parts 2 and 3 first (itself a part), then part 1
    paths = []
    for i, p in enumerate(parts):
        paths.append(p.film.save(tmp_path / f"p{i}.npz"))
    late = merge([Film.load(paths[1]), Film.load(paths[2])])
    assert late.meta["samples"] == [32, 128] and late.passes["sum"].shape[0] == 6
    late_ck = Film.load(late.save(tmp_path / "late.npz"))
    assert_same_film(merge([late_ck, Film.load(paths[0])]), one.film)
    assert_same_film(parts[1].film, Film.load(paths[1]))  # the films given are unchanged


def test_a_part_is_the_long_renders_own_samples(runs):
    one, parts = runs
    first = gp.render(gp.load_scene(str(SCENES / "cbox_spheres.dae")), **{**KW, "spp": 32})
    assert_same_film(parts[0].film, first.film)  # part 1 is the first 32 samples, nothing else
    assert not np.array_equal(parts[1].image, parts[0].image)


def test_the_merge_repeats_the_long_renders_additions():
    """Floating-point addition is not associative: adding a part's total to the earlier sums
    would differ in the last bit; the merge adds the part's pass sums one by one, as the long
    render did. Sums chosen so that the two orders differ."""
    tiny = 2.0**-53  # 1 + tiny rounds to 1; 1 + 2 tiny does not

    def film(start, end, total, passes=None):
        f = Film(1, 1)
        f.sum[...], f.sum_illum[...], f.count[...] = total, total[0], end - start
        f.meta = {"settings": {"seed": 0, "part": [1, 2]}, "samples": [start, end], "spp": 4}
        if passes is not None:
            f.passes = {
                "sum": np.array(passes, np.float64).reshape(-1, 1, 1, 1).repeat(3, axis=3),
                "sum_illum": np.array(passes, np.float64).reshape(-1, 1, 1),
                "sum_illum_sq": np.zeros((len(passes), 1, 1)),
            }
        return f

    a = film(0, 2, np.array([1.0, 1.0, 1.0]))
    b = film(2, 4, np.array([2 * tiny] * 3), passes=[tiny, tiny])
    m = merge_range([b, a])
    assert m.sum[0, 0, 0] == (1.0 + tiny) + tiny == 1.0  # the long render's order
    assert a.sum[0, 0, 0] + b.sum[0, 0, 0] != 1.0  # what adding the totals would give
    assert m.count[0, 0] == 4 and m.meta["samples"] == [0, 4]


def test_parts_that_do_not_make_one_render_are_refused(runs):
    one, parts = runs
    with pytest.raises(ValueError, match="samples 32-79 twice"):
        merge([parts[0].film, parts[1].film, merge([parts[1].film])])
    with pytest.raises(ValueError, match="samples 32-79 missing"):
        merge([parts[0].film, parts[2].film])
    with pytest.raises(ValueError, match="seed 11 appears twice"):
        merge([one.film, parts[1].film])  # a whole render and a part of the same seed
    other = gp.render(
        gp.load_scene(str(SCENES / "cbox_spheres.dae")), **{**KW, "part": (2, 3), "max_depth": 3}
    )
    with pytest.raises(ValueError, match="max_depth"):
        merge([parts[0].film, other.film])
    with pytest.raises(ValueError, match="needs adaptive sampling off"):
        gp.RenderSettings(spp=128, part=(1, 2)).validate()
    with pytest.raises(ValueError, match="fewer than 3 parts"):
        gp.RenderSettings(spp=32, adaptive=(16, 0.0), part=(1, 3)).validate()
    gp.RenderSettings(resolution=(4000, 3000), spp=100000, adaptive=(1, 0.0)).validate()  # fits
    with pytest.raises(ValueError, match="a larger -a BATCH"):  # its pass sums would not
        gp.RenderSettings(resolution=(4000, 3000), spp=100000, adaptive=(1, 0.0), part=(2, 2)).validate()
    with pytest.raises(ValueError, match="a part's -s is fixed"):
        gp.RenderSettings.from_checkpoint(parts[1].film, spp=256)


def test_an_interrupted_part_resumes_to_the_same_bits(runs):
    one, parts = runs
    scene = gp.load_scene(str(SCENES / "cbox_spheres.dae"))
    done = []

    def progress(i, n):  # stop after the first tile
        done.append(i)
        if i >= 1:
            stop.set()

    stop = threading.Event()
    cut = gp.render(scene, part=(2, 3), threads=1, progress=progress, stop=stop, **KW)
    assert cut.interrupted and cut.film.count.min() < 48
    again = gp.render(scene, gp.RenderSettings.from_checkpoint(cut.film), resume=cut.film)
    assert_same_film(again.film, parts[1].film)
    assert np.array_equal(again.film.passes["sum"], parts[1].film.passes["sum"])


def test_gi_render_part_and_merge(tmp_path):
    scene = str(SCENES / "cbox_spheres.dae")
    base = [sys.executable, "-m", "gi_pathtracer", scene, "-r", "24", "18", "-s", "64", "-a", "16", "0"]
    run = lambda *a: subprocess.run([*base, *a], capture_output=True, text=True, cwd=tmp_path)  # noqa: E731
    assert run("-f", "one.exr", "--checkpoint", "one.npz", "--quiet").returncode == 0
    for i in (1, 2):
        assert (
            run("--part", f"{i}/2", "-f", f"p{i}.png", "--checkpoint", f"p{i}.npz", "--quiet").returncode == 0
        )
    merged = subprocess.run(
        [sys.executable, "-m", "gi_pathtracer", "--merge", "p2.npz", "p1.npz", "-f", "m.exr"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert merged.returncode == 0 and "variance" not in merged.stderr  # one seed's parts lose nothing
    assert np.array_equal(read_image(str(tmp_path / "m.exr")), read_image(str(tmp_path / "one.exr")))
    bad = run("--part", "3/2")
    assert bad.returncode == 2 and "--part must be I/N" in bad.stderr and "Traceback" not in bad.stderr
