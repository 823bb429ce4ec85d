"""Production rendering: reproducibility, adaptive sampling, checkpoints, interruption, AOVs, memory."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import tracemalloc

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.film import Film, merge
from gi_pathtracer.output import read_image

from support.paths import SCENES

SMALL = dict(resolution=(64, 48), max_depth=3, light_samples=2)


@pytest.mark.parametrize("sampler", ["sobol", "independent"])
def test_same_seed_is_bit_identical_for_any_threads_and_batch(cbox, monkeypatch, sampler):
    from gi_pathtracer.driver import cores

    monkeypatch.setattr(cores, "usable_cores", lambda: 64)  # really run 3 threads on a 2-core machine
    kw = dict(spp=40, seed=7, adaptive=(8, 0.05), sampler=sampler, **SMALL)
    a = gp.render(cbox, threads=1, batch=1 << 16, **kw)
    b = gp.render(cbox, threads=2, batch=777, **kw)
    c = gp.render(cbox, threads=3, batch=333, **kw)
    assert np.array_equal(a.image, b.image) and np.array_equal(a.image, c.image)
    assert np.array_equal(a.counts, b.counts) and np.array_equal(a.counts, c.counts)
    assert (a.stats.threads, b.stats.threads, c.stats.threads) == (1, 2, 3)
    d = gp.render(cbox, threads=2, **{**kw, "seed": 8})
    assert not np.array_equal(a.image, d.image)


def test_tiling_never_changes_the_image(cbox):
    from gi_pathtracer.driver.settings import RenderSettings
    from gi_pathtracer.driver.tiles import TileRenderer

    kw = dict(resolution=(256, 192), max_depth=2, light_samples=2, spp=8, seed=3, adaptive=(4, 0.05))
    big, small = (TileRenderer(cbox, RenderSettings(batch=b, **kw).validate()) for b in (0, 1000))
    assert big.tile == (64, 64) and small.tile == (32, 32)  # auto batch: a pass of a tile fills it
    a = gp.render(cbox, threads=2, batch=0, **kw)
    b = gp.render(cbox, threads=2, batch=1000, **kw)
    assert np.array_equal(a.image, b.image) and np.array_equal(a.counts, b.counts)


def test_tile_shape_and_auto_batch_rules(cbox):
    from gi_pathtracer.driver.settings import RenderSettings
    from gi_pathtracer.driver.tiles import TileRenderer, tile_shape

    # the largest tile whose pass fits the batch, keeping at least 8 tiles
    assert tile_shape((480, 360), 32, 32768) == (32, 32)
    assert tile_shape((480, 360), 32, 65536) == (64, 32)
    assert tile_shape((480, 360), 1, 1 << 18) == (128, 128)  # 256 x 128 would leave 6 tiles
    assert tile_shape((4000, 3000), 1, 1 << 18) == (256, 256)
    assert tile_shape((64, 48), 1, 1 << 18) == (32, 32)
    # about 2^20 rays per bounce: a bounce ray plus -l shadow rays per path (one area light here)
    for n_light, paths in ((1, 1 << 18), (16, 1 << 15), (64, 1 << 14), (1000, 1 << 14)):
        tr = TileRenderer(cbox, RenderSettings(light_samples=n_light, resolution=(480, 360)).validate())
        assert tr.batch == paths, n_light


def small_view(scene, w=64, h=48):
    """The course's 480 x 360 view (lamp, walls, spheres) at a lower resolution."""
    from gi_pathtracer.camera import Camera

    v = Camera.cs184(scene, 480, 360)
    return Camera(v.position, v.c2w, v.hfov, v.vfov, w, h, v.znear, v.zfar)


def test_adaptive_sampling_stops_flat_regions_early_and_keeps_the_mean(cbox):
    cam = small_view(cbox)
    full = gp.render(cbox, spp=256, seed=1, adaptive=(32, 0.0), camera=cam, **SMALL)
    adaptive = gp.render(cbox, spp=256, seed=2, adaptive=(32, 0.05), camera=cam, **SMALL)
    assert np.all(full.counts == 256)
    counts = adaptive.counts
    assert counts.min() == 32 and counts.max() == 256
    assert counts.mean() < 0.9 * 256  # real savings (measured: 82 % of the samples)
    # The lamp (constant radiance 10) has zero variance: it stops at the first check.
    lamp = np.all(full.image > 9.9, axis=2)
    assert lamp.sum() > 0 and np.all(counts[lamp] == 32)
    # The image means: an adaptive film's own SEs understate its error (stopping selects pixels
    # whose SE estimate happens to be low), so the SE comes from the spread of the per-pixel
    # differences: pixels are independent, and that spread also holds any spread of their
    # biases, so it is conservative.
    y = np.array([0.2126, 0.7152, 0.0722])
    d = (adaptive.image - full.image).astype(np.float64) @ y
    mf = float((full.image.astype(np.float64) @ y).mean())
    se = d.std(ddof=1) / np.sqrt(d.size)
    assert abs(d.mean()) < 4 * se, f"adaptive vs full image mean: z = {d.mean() / se:.2f}"
    # the bias it detects with 90 % probability (measured 0.62 %; docs/statistics.md: the bias,
    # measured with enough seeds to see it, is about -0.08 % here)
    assert (4 + 1.2816) * se / mf < 0.0075
    # CS184: a batch larger than -s, or tolerance 0, turns early stopping off.
    off = gp.render(cbox, spp=16, seed=2, adaptive=(32, 0.05), camera=cam, **SMALL)
    assert np.all(off.counts == 16)


def test_checkpoint_and_resume_continue_exactly(cbox, tmp_path):
    ck = tmp_path / "run.npz"
    whole = gp.render(cbox, spp=64, seed=3, adaptive=(16, 0.05), **SMALL)
    half = gp.render(cbox, spp=32, seed=3, adaptive=(16, 0.05), checkpoint=str(ck), **SMALL)
    assert ck.exists() and half.counts.max() == 32
    resumed = gp.render(cbox, spp=64, seed=3, adaptive=(16, 0.05), resume=Film.load(ck), **SMALL)
    assert np.array_equal(resumed.image, whole.image)
    assert np.array_equal(resumed.counts, whole.counts)
    assert resumed.stats.camera_samples == int(whole.counts.sum() - half.counts.sum())
    with pytest.raises(gp.SceneError, match="seed"):
        gp.render(cbox, spp=64, seed=4, adaptive=(16, 0.05), resume=Film.load(ck), **SMALL)
    (tmp_path / "junk.npz").write_bytes(b"nope")
    with pytest.raises(gp.SceneError, match="not a gi_pathtracer checkpoint"):
        Film.load(tmp_path / "junk.npz")


def test_merging_independent_runs_is_exact(cbox, tmp_path):
    runs = [gp.render(cbox, spp=8, seed=s, adaptive=(8, 0.0), **SMALL) for s in (10, 11, 12)]
    merged = merge([r.film for r in runs])
    total = sum(r.film.sum for r in runs)
    count = sum(r.film.count for r in runs)
    np.testing.assert_array_equal(merged.image(), (total / count[..., None])[::-1].astype(np.float32))
    assert merged.counts().min() == 24
    # ... and from the command line.
    paths = []
    for i, r in enumerate(runs):
        paths.append(str(tmp_path / f"r{i}.npz"))
        r.film.save(paths[-1])
    out = tmp_path / "merged.exr"
    proc = subprocess.run(
        [sys.executable, "-m", "gi_pathtracer", "--merge", *paths, "-f", str(out)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    np.testing.assert_array_equal(read_image(out), merged.image())
    # different-seed Sobol' runs: the merge says that it costs variance
    assert "note: merging 3 Sobol' runs of different seeds" in proc.stderr


def test_only_merges_that_lose_the_samplers_gain_say_so(cbox):
    from gi_pathtracer.film import merge_variance_note

    kw = dict(spp=2, max_depth=1, resolution=(8, 6), adaptive=(2, 0.0))
    sobol = [gp.render(cbox, seed=s, **kw).film for s in (1, 2)]
    indep = [gp.render(cbox, seed=s, sampler="independent", **kw).film for s in (1, 2)]
    assert "more variance" in merge_variance_note(sobol)
    assert merge_variance_note(indep) is None and merge_variance_note(sobol[:1]) is None


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_saves_the_samples_so_far(tmp_path, sig):
    out, ck = tmp_path / "out.exr", tmp_path / "ck.npz"
    cmd = [
        sys.executable,
        "-m",
        "gi_pathtracer",
        "-s",
        "4096",
        "-a",
        "32",
        "0",
        "-m",
        "3",
        "-r",
        "96",
        "72",
        "-t",
        "2",
        "--checkpoint",
        str(ck),
        "--checkpoint-every",
        "0.5",
        "-f",
        str(out),
        str(SCENES / "cbox_spheres.dae"),
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not ck.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)  # the first checkpoint proves the render is under way
    assert ck.exists() and proc.poll() is None, "the render did not start (or finished) before the signal"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig, err
    assert f"interrupted by {sig.name}" in err and "Traceback" not in err
    saved = int(err.split("saved ")[1].split(" of ")[0])
    assert saved > 0
    img = read_image(out)
    assert img.shape == (72, 96, 3) and np.all(np.isfinite(img)) and img.max() > 0
    film = Film.load(ck)  # the checkpoint holds exactly the samples reported
    assert int(film.count.sum()) == saved
    assert sorted(os.listdir(tmp_path)) == [
        "ck.npz",
        "out.exr",
    ]  # no temporary files (no rate image: -a 32 0)


def test_aovs_in_exr(cbox, tmp_path):
    r = gp.render(
        cbox,
        spp=4,
        seed=1,
        aovs=("albedo", "normal", "depth", "spp"),
        adaptive=(4, 0.0),
        camera=small_view(cbox),
        **SMALL,
    )
    assert set(r.aovs) == {"albedo", "normal", "depth", "spp"}
    h, w = r.image.shape[:2]
    centre = (h // 2, w // 2)  # the back wall: white 0.6, normal +z, ~5.8 away
    np.testing.assert_allclose(r.aovs["albedo"][centre], 0.6, atol=1e-6)
    np.testing.assert_allclose(r.aovs["normal"][centre], (0, 0, 1), atol=1e-5)
    assert 5.5 < r.aovs["depth"][centre] < 6.0
    assert np.all(r.aovs["spp"] == 4)
    path = tmp_path / "aov.exr"
    gp.save(r, path)
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    names = list(inp.spec().channelnames)
    inp.close()
    assert names[:3] == ["R", "G", "B"]
    assert {
        "albedo.R",
        "albedo.G",
        "albedo.B",
        "normal.X",
        "normal.Y",
        "normal.Z",
        "depth.Y",
        "spp.Y",
    } <= set(names)


def test_memory_is_bounded_by_the_batch_not_the_samples(cbox):
    """Peak NumPy memory of a render does not grow with spp (passes are sequential)."""

    def peak(spp: int) -> int:
        tracemalloc.start()
        gp.render(cbox, spp=spp, threads=1, batch=4096, adaptive=(16, 0.0), resolution=(64, 48), max_depth=2)
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return top

    small, large = peak(16), peak(128)
    assert large < 1.2 * small, f"peak {small} B at 16 spp but {large} B at 128 spp"


def test_progress_callback_and_region(cbox):
    calls = []
    r = gp.render(
        cbox,
        spp=1,
        progress=lambda done, total: calls.append((done, total)),
        resolution=(100, 70),
        region=(10, 5, 40, 40),
        max_depth=1,
    )
    assert calls[-1] == (4, 4)  # a 40 x 40 region: 2 x 2 tiles
    assert (
        0 < r.stats.intersect_seconds < r.stats.seconds * (os.cpu_count() or 1)
    )  # the time split is counted
    assert r.region_image.shape == (40, 40, 3)
    outside = r.counts.copy()
    outside[70 - 45 : 70 - 5, 10:50] = 0
    assert outside.max() == 0 and r.counts[70 - 45 : 70 - 5, 10:50].min() == 1


def test_camera_settings_file_on_the_command_line(tmp_path):
    cam = tmp_path / "cam.txt"
    cam.write_text(
        "30.676 23.249 1.333 0.1 100\n0 0.75 4.8023 0 0.75 0\n0 1.5708 4.8 1 10\n"
        "1 0 0 0 1 0 0 0 1\n480 360 875\n4.7 0\n"
    )
    out_c = tmp_path / "c.exr"
    common = [sys.executable, "-m", "gi_pathtracer", "-q", "-m", "0", "-r", "48", "36", "-s", "1"]
    scene = str(SCENES / "cbox_spheres.dae")
    assert subprocess.run(common + ["-c", str(cam), "-f", str(out_c), scene]).returncode == 0
    # The file reproduces the CS184 view of a 480 x 360 frame, scaled to 48 x 36.
    default = gp.render(
        gp.load_scene(scene),
        resolution=(48, 36),
        max_depth=0,
        camera=gp.camera.Camera.from_settings_file(cam, 48, 36),
    )
    np.testing.assert_array_equal(read_image(out_c), default.image)


@pytest.mark.parametrize("sampler", ["sobol", "independent"])
def test_adaptive_sampling_bias_is_below_a_tenth_of_a_percent_in_the_furnace(sampler):
    # Adaptive stopping is a biased rule (docs/statistics.md: about -0.08 % on the course box at
    # its tolerance, +0.023 % here with the independent sampler over 40 seeds). This bounds it:
    # the furnace image (closed form Le (1 + a + a^2 + a^3)) agrees, by a test that detects a
    # 0.1 % bias (measured: 0.057 % Sobol', 0.085 % independent; the means were -0.014 % and
    # +0.027 % off). Pixels are independent with one expectation: their spread gives the SE.
    from gi_pathtracer.camera import Camera
    from gi_pathtracer.selftest.scenes import box_enclosure

    cam = Camera(np.zeros(3), np.eye(3), 90.0, 73.74, 72, 54, 0.0, np.inf)
    kw = dict(spp=256, max_depth=3, hemisphere=True, light_samples=2, adaptive=(16, 0.02))
    r = gp.render(box_enclosure(0.5, 1.0), resolution=(72, 54), camera=cam, seed=5, sampler=sampler, **kw)
    f = r.film
    assert (f.count < 256).mean() > 0.5  # adaptive stopping did stop pixels
    pixel = f.sum_illum / f.count
    truth = 1 + 0.5 + 0.25 + 0.125
    se = pixel.std(ddof=1) / np.sqrt(pixel.size)
    assert abs(pixel.mean() - truth) < 4 * se, (pixel.mean() / truth - 1, se / truth)
    assert (4 + 1.2816) * se / truth < 0.001


def test_a_region_cell_has_the_full_frames_expectation(cbox):
    """A ``-p`` cell rendered alone (other seeds) has the expectation of the full frame's same
    pixels, not only its crop's bits: Welch's t on the cell's mean radiance (per channel) over
    independent replicates, with the power it states."""
    from gi_pathtracer import stats
    from gi_pathtracer.driver.result import crop

    region = (6, 4, 12, 9)  # x, y from the bottom, width, height
    kw = dict(spp=32, max_depth=3, light_samples=1, resolution=(32, 24), camera="fit", sampler="independent")

    def blocks(img):  # (9, 12, 3) -> the cell's mean, per channel
        return img.reshape(-1, 3).mean(axis=0)

    full = np.array([blocks(crop(gp.render(cbox, seed=s, **kw).image, region)) for s in range(1, 13)])
    cell = np.array(
        [blocks(gp.render(cbox, seed=100 + s, region=region, **kw).region_image) for s in range(1, 13)]
    )
    res = stats.welch("a -p cell vs the full frame's pixels", full, cell)
    print(res)
    assert res.passed, str(res)
    assert res.min_bias <= 0.03, str(res)  # measured 2.2 %
