"""Keep each teaching notebook as the test run executed it, outputs included.

The documentation site shows the notebooks with their figures; ``docs/conf.py`` takes them from
``build/executed-notebooks/`` when their cells match the committed ones, so CI executes every
notebook once (here, under nbmake) and not a second time for the docs. The committed ``.ipynb``
files stay without outputs.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbmake import pytest_items
from nbmake.nb_run import NotebookRun

EXECUTED = Path(__file__).resolve().parents[1] / "build" / "executed-notebooks"


class _KeepingRun(NotebookRun):
    """nbmake's run of one notebook, which also writes the executed notebook when it passed."""

    def execute(self):
        result = super().execute()
        if result.error is None:
            EXECUTED.mkdir(parents=True, exist_ok=True)
            target = EXECUTED / Path(self.filename).name
            tmp = target.with_suffix(".tmp")
            nbformat.write(result.nb, str(tmp))
            tmp.replace(target)  # never a half-written notebook for the docs build
        return result


pytest_items.NotebookRun = _KeepingRun


def pytest_collection_modifyitems(config, items):
    """Every notebook is `slow` (tests/support/slow.py): the fast tier leaves them out."""
    import pytest

    for item in items:
        if item.path.suffix == ".ipynb":
            item.add_marker(pytest.mark.slow)
