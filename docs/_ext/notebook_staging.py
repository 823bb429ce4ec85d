"""The teaching notebooks on the site, with their outputs, each executed once.

The committed notebooks carry no outputs. The test run (nbmake, ``notebooks/conftest.py``) keeps
each executed notebook in ``build/executed-notebooks``; at ``builder-inited`` this copies those into
``docs/_notebooks`` when their cells are the committed ones, so CI executes every notebook once.
A notebook without a matching executed copy (a fresh checkout, an edited notebook) is executed
here first, as nbmake runs it: in ``notebooks/``, where its relative paths resolve, and kept in
``build/executed-notebooks`` like the test run's. A failing notebook stops the build with one
message naming the notebook and its error. MyST-NB itself executes nothing
(``nb_execution_mode = "off"``).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import nbformat

DOCS = Path(__file__).resolve().parents[1]
ROOT = DOCS.parent
NOTEBOOKS = ROOT / "notebooks"
EXECUTED = ROOT / "build" / "executed-notebooks"
SHOWN = DOCS / "_notebooks"
TIMEOUT = 900


def _cells(nb) -> list[tuple[str, str]]:
    return [(c.cell_type, c.source) for c in nb.cells]


def fresh_copy(committed: Path) -> Path | None:
    """The executed copy of `committed` in ``build/executed-notebooks`` if its cells match."""
    executed = EXECUTED / committed.name
    if not executed.exists():
        return None
    same = _cells(nbformat.read(str(executed), 4)) == _cells(nbformat.read(str(committed), 4))
    return executed if same else None


def execute(committed: Path) -> Path:
    """Run `committed` in ``notebooks/`` (as nbmake does) and keep it in ``build/executed-notebooks``."""
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError
    from sphinx.errors import ExtensionError

    nb = nbformat.read(str(committed), 4)
    client = NotebookClient(
        nb, timeout=TIMEOUT, kernel_name="python3", resources={"metadata": {"path": str(committed.parent)}}
    )
    try:
        client.execute()
    except CellExecutionError as e:
        raise ExtensionError(f"notebook {committed.name} failed: {e.ename}: {e.evalue}") from None
    EXECUTED.mkdir(parents=True, exist_ok=True)
    target = EXECUTED / committed.name
    tmp = target.with_suffix(".tmp")
    nbformat.write(nb, str(tmp))
    tmp.replace(target)  # never a half-written notebook
    return target


def stage(app=None) -> list[str]:
    """Fill ``docs/_notebooks`` with executed notebooks; returns the names executed here."""
    from sphinx.util import logging

    log = logging.getLogger(__name__)
    shutil.rmtree(SHOWN, ignore_errors=True)
    SHOWN.mkdir()
    ran = []
    for committed in sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")):
        source = fresh_copy(committed)
        if source is None:
            log.info(
                f"notebooks: executing {committed.name} in notebooks/ (no executed copy from the test run)"
            )
            source = execute(committed)
            ran.append(committed.name)
        shutil.copyfile(source, SHOWN / committed.name)
    return ran


def setup(app):
    app.connect("builder-inited", stage)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
