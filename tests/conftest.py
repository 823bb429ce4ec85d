"""Shared fixtures: paths to the project's scenes and to the CS184 course scenes in ../shared."""

from __future__ import annotations

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"
SHARED = ROOT.parent / "shared" / "scenes" / "cs184"
SHARED_REASON = f"CS184 course scenes not available (expected them in {SHARED}; CI provides ../shared)"


def shared_path(name: str) -> pathlib.Path:
    """Path of a course scene; skips the test with a visible reason when ../shared is absent."""
    p = SHARED / name
    if not p.exists():
        pytest.skip(SHARED_REASON)
    return p


def shared_scenes() -> list[str]:
    return sorted(p.name for p in SHARED.glob("*.dae")) if SHARED.is_dir() else []


@pytest.fixture(scope="session")
def cbox_spheres():
    import gi_pathtracer as gp

    return gp.load_scene(SCENES / "cbox_spheres.dae")


def pytest_report_header(config):
    return f"CS184 course scenes: {SHARED if SHARED.is_dir() else 'absent (' + SHARED_REASON + ')'}; cores: {os.cpu_count()}"
