"""The committed teaching notebooks are exactly what their jupytext sources generate, with no
stale outputs (nbmake runs the .ipynb files themselves as part of the test command)."""

from __future__ import annotations

import pathlib

import jupytext
import nbformat
import pytest

NOTEBOOKS = pathlib.Path(__file__).resolve().parents[1] / "notebooks"
SOURCES = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py"))


def cells(nb) -> list[tuple[str, str]]:
    return [(c.cell_type, c.source) for c in nb.cells]


def test_every_notebook_has_a_source_and_the_reverse():
    assert SOURCES, "no notebook sources found"
    assert {p.stem for p in SOURCES} == {p.stem for p in NOTEBOOKS.glob("*.ipynb")}


@pytest.mark.parametrize("src", SOURCES, ids=[p.stem for p in SOURCES])
def test_ipynb_is_generated_from_its_source(src):
    committed = nbformat.read(src.with_suffix(".ipynb"), as_version=4)
    assert cells(committed) == cells(jupytext.read(src)), (
        f"{src.name} and its .ipynb differ: run python notebooks/build.py"
    )
    stale = [
        i for i, c in enumerate(committed.cells) if c.cell_type == "code" and (c.outputs or c.execution_count)
    ]
    assert not stale, f"{src.with_suffix('.ipynb').name}: cells {stale} carry outputs"
