"""`-t N` never runs more threads than the usable cores (a CPU-bound render gains nothing from
more, and on 2 cores -t 8 was 1.4x slower than -t 2), and the image does not depend on it."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.driver import cores

from support.paths import SCENES

SMALL = dict(resolution=(64, 48), max_depth=3, light_samples=2, spp=8, seed=2, adaptive=(8, 0.0))


@pytest.mark.parametrize("requested", [0, 1, 2, 3, 8, 64, 4096])
def test_worker_threads_never_exceed_the_usable_cores(requested):
    n = cores.worker_threads(requested)
    assert 1 <= n <= cores.usable_cores()
    assert n == (cores.usable_cores() if requested == 0 else min(requested, cores.usable_cores()))


def test_usable_cores_follow_the_affinity_mask():
    assert cores.usable_cores() <= len(os.sched_getaffinity(0))


def test_render_runs_at_most_the_cores_and_the_image_is_the_same(cbox, monkeypatch):
    many = gp.render(cbox, threads=64, **SMALL)
    assert many.stats.threads == cores.usable_cores()
    monkeypatch.setattr(cores, "usable_cores", lambda: 1)
    capped = gp.render(cbox, threads=8, **SMALL)
    assert capped.stats.threads == 1
    assert np.array_equal(capped.image, many.image)


@pytest.mark.parametrize(
    "files, expected",
    [
        ({"cpu.max": "max 100000\n"}, None),
        ({"cpu.max": "150000 100000\n"}, 1.5),
        ({"cpu.max": "garbage"}, None),
        ({"cpu/cpu.cfs_quota_us": "300000", "cpu/cpu.cfs_period_us": "100000"}, 3.0),
        ({"cpu/cpu.cfs_quota_us": "-1", "cpu/cpu.cfs_period_us": "100000"}, None),
        ({}, None),
    ],
)
def test_cgroup_cpu_quota(tmp_path, files, expected):
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    assert cores.cgroup_cpu_quota(str(tmp_path)) == expected


def test_a_quota_caps_the_cores(monkeypatch):
    monkeypatch.setattr(cores, "cgroup_cpu_quota", lambda root="": 0.5)
    assert cores.usable_cores() == 1
    monkeypatch.setattr(cores, "cgroup_cpu_quota", lambda root="": 1.5)
    assert cores.usable_cores() == min(2, len(os.sched_getaffinity(0)))


def cli(*args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "gi_pathtracer", "-s", "2", "-m", "1", "-r", "32", "24", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def test_cli_says_once_when_it_runs_fewer_threads_than_asked(tmp_path):
    n = cores.usable_cores()
    r = cli("-t", str(n + 6), "-f", str(tmp_path / "a.png"), str(SCENES / "cbox_spheres.dae"))
    assert r.returncode == 0, r.stderr
    assert r.stderr.count(f"-t {n + 6}: using {n} threads, the cores available") == 1
    r = cli("-t", str(n), "-f", str(tmp_path / "b.png"), str(SCENES / "cbox_spheres.dae"))
    assert r.returncode == 0 and "threads" not in r.stderr
