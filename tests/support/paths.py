"""Where the project's scenes and the CS184 course scenes (``../shared``, given by CI) are."""

from __future__ import annotations

import os
import pathlib

import pytest

TESTS = pathlib.Path(__file__).resolve().parents[1]
ROOT = TESTS.parent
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
    """File names of the course scenes (empty when ../shared is absent)."""
    return sorted(p.name for p in SHARED.glob("*.dae")) if SHARED.is_dir() else []


def check_cache(tmp_path_factory) -> pathlib.Path:
    """gi-check's cache folder for the test session (never the user's), one for all pytest-xdist
    workers (their base folders share a parent): a reference one renders, the others read
    (entries are keyed by content and written atomically)."""
    base = tmp_path_factory.getbasetemp()
    return (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "gi-check-cache"
