"""Sphinx configuration of the gi_pathtracer documentation site.

Build: ``pip install -e ".[docs]" && sphinx-build -W --keep-going -b html docs docs/_build/html``.

docs/api.md's example images are rendered by this file, from the scripts in ``docs/examples``
(the page shows each script beside its image), into ``docs/_generated``; a script runs again
when it changed.

The teaching notebooks are shown with their outputs. The committed notebooks carry none; the test
run (nbmake, ``notebooks/conftest.py``) keeps each executed notebook in ``build/executed-notebooks``,
and this file copies those into ``docs/_notebooks`` when their cells are the committed ones, so CI
executes every notebook once. A notebook without a matching executed copy is executed here.
"""

from __future__ import annotations

import os
import runpy
import shutil
import sys
import warnings
from pathlib import Path

import nbformat

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT / "src"))

import gi_pathtracer  # noqa: E402  (after the path, for a build from a plain clone)

project = "gi_pathtracer"
author = "the gi_pathtracer developers"
copyright = "2026, the gi_pathtracer developers"
release = version = gi_pathtracer.__version__

extensions = [
    "myst_nb",  # Markdown pages and the notebooks (includes myst_parser)
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",  # numpydoc-style docstrings
    "sphinx.ext.viewcode",
    "sphinxarg.ext",  # the CLI references, from the argument parsers
]
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
html_theme = "furo"
html_title = f"gi_pathtracer {release}"
myst_enable_extensions = ["colon_fence", "dollarmath"]
myst_heading_anchors = 3

napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
napoleon_use_ivar = True  # an "Attributes" section as fields: dataclass fields are documented once
# No intersphinx: the build runs without network (CI reaches package registries only).
suppress_warnings = ["mystnb.unknown_mime_type"]
nitpicky = False


# -- Notebooks: executed once, by the test run ------------------------------------------------
NOTEBOOKS = ROOT / "notebooks"
EXECUTED = ROOT / "build" / "executed-notebooks"
SHOWN = DOCS / "_notebooks"


def _cells(nb) -> list[tuple[str, str]]:
    return [(c.cell_type, c.source) for c in nb.cells]


def _stage_notebooks() -> list[str]:
    """Copy the notebooks into ``docs/_notebooks``; return the docnames that still need executing."""
    shutil.rmtree(SHOWN, ignore_errors=True)
    SHOWN.mkdir()
    to_execute = []
    for committed in sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")):
        executed = EXECUTED / committed.name
        source = committed
        if executed.exists():
            fresh = _cells(nbformat.read(str(executed), 4)) == _cells(nbformat.read(str(committed), 4))
            source = executed if fresh else committed
        if source is committed:
            to_execute.append(f"_notebooks/{committed.stem}")
        shutil.copyfile(source, SHOWN / committed.name)
    return to_execute


_to_execute = _stage_notebooks()
nb_execution_mode = "force" if _to_execute else "off"
nb_execution_excludepatterns = [
    f"_notebooks/{p.stem}.ipynb" for p in SHOWN.glob("*.ipynb") if f"_notebooks/{p.stem}" not in _to_execute
]
nb_execution_raise_on_error = True
nb_execution_timeout = 900
nb_execution_in_temp = False


# -- The example images of docs/api.md: rendered here from docs/examples/*.py ------------------
GENERATED = DOCS / "_generated"


def _render_examples() -> None:
    GENERATED.mkdir(exist_ok=True)
    for script in sorted((DOCS / "examples").glob("*.py")):
        done = GENERATED / f"{script.stem}.done"
        if done.exists() and done.stat().st_mtime >= script.stat().st_mtime:
            continue
        here = os.getcwd()
        os.chdir(GENERATED)
        try:
            with warnings.catch_warnings():  # (a plain mesh's note on its default lights)
                warnings.simplefilter("ignore", gi_pathtracer.SceneWarning)
                runpy.run_path(str(script), run_name="__main__")
        finally:
            os.chdir(here)
        done.touch()


_render_examples()
