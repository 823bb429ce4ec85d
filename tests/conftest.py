"""Shared fixtures. Helpers the tests import (paths, statistics, scene builders) are in `support/`."""

from __future__ import annotations

import os

import pytest

from support.paths import SCENES, SHARED, SHARED_REASON


@pytest.fixture(scope="session")
def cbox_spheres():
    """The project's Cornell box with two diffuse spheres (`scenes/cbox_spheres.dae`)."""
    import gi_pathtracer as gp

    return gp.load_scene(SCENES / "cbox_spheres.dae")


@pytest.fixture(scope="session")
def cbox(cbox_spheres):
    """Short name for `cbox_spheres`, the scene most tests render."""
    return cbox_spheres


@pytest.fixture(scope="session")
def load():
    """Load a project scene by file name, once per session."""
    import gi_pathtracer as gp

    cache = {}

    def get(name: str):
        if name not in cache:
            cache[name] = gp.load_scene(SCENES / name)
        return cache[name]

    return get


def pytest_collection_modifyitems(config, items):
    """Mark the slow tests (`support.slow`: by measured durations), so that ``-m "not slow"`` is
    the fast tier."""
    from support.slow import is_slow

    for item in items:
        if is_slow(item):
            item.add_marker(pytest.mark.slow)


def pytest_report_header(config):
    shared = SHARED if SHARED.is_dir() else "absent (" + SHARED_REASON + ")"
    return f"CS184 course scenes: {shared}; cores: {os.cpu_count()}"


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels():
    """The compiled kernels loaded for every test in this process (a render loads them only when
    it is large enough to repay it; they give the same bits, so every test exercises them, and
    `test_kernels.py` compares them with the NumPy)."""
    from gi_pathtracer import kernels

    kernels.warm_up()
