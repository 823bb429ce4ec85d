"""Sphinx configuration of the gi_pathtracer documentation site.

Build: ``pip install -e ".[docs]" && sphinx-build -W --keep-going -b html docs docs/_build/html``.

Local extensions (``docs/_ext``): `notebook_staging` shows the teaching notebooks as the test run
executed them (executing here, in ``notebooks/``, those it did not); `examples` makes the example
outputs the pages show (a gi-check report, a screenshot of a figure page) by running the tools;
`site_checks` fails the build on a broken internal link and looks at the pages in a headless
browser when one is installed. Counts that the code defines (the catalogue of mistakes) come from
the code as substitutions, so the pages cannot drift from it.

docs/api.md's example images are rendered by this file, from the scripts in ``docs/examples``
(the page shows each script beside its image), into ``docs/_generated``; a script runs again
when it changed.
"""

from __future__ import annotations

import os
import runpy
import sys
import warnings
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(DOCS / "_ext"))

import gi_pathtracer  # noqa: E402  (after the path, for a build from a plain clone)
from gi_pathtracer.check.mistakes import CATALOGUE  # noqa: E402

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
    "notebook_staging",
    "examples",
    "site_checks",
]
exclude_patterns = ["_build", "_generated", "Thumbs.db", ".DS_Store"]
# site_checks: these pages are screenshot (where a headless Chromium is installed) and must not be empty
site_check_pages = ["index", "getting-started", "cli", "check", "figures", "notebooks"]
site_check_pages += ["_notebooks/06_mistake_gallery", "_notebooks/07_writeup_figures"]
site_check_screenshots = str(ROOT / "build" / "docs-screenshots")
html_static_path = ["_static"]
html_css_files = ["site.css"]
html_theme = "furo"
html_title = f"gi_pathtracer {release}"
myst_enable_extensions = ["colon_fence", "dollarmath", "substitution"]
myst_substitutions = {"n_mistakes": str(len(CATALOGUE))}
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


# -- Notebooks: executed once (by the test run, else by notebook_staging), never by MyST-NB ---
nb_execution_mode = "off"
nb_output_stderr = "remove"  # progress bars and their warnings are not part of a notebook's story


# -- The catalogue table of docs/check.md, from the catalogue itself ---------------------------
def _catalogue_table() -> str:
    rows = ["| mistake | part | what a student would recognise | size |", "|---|---|---|---|"]
    for m in sorted(CATALOGUE, key=lambda m: (m.part, CATALOGUE.index(m))):
        if m.sizes is None:
            size = "fixed"
        elif m.factor is not None:
            lo, hi = sorted((m.factor(m.sizes[0]), m.factor(m.sizes[1])))
            size = f"a factor fitted in [{lo:g}, {hi:g}]"
        else:
            size = f"fitted in [{m.sizes[0]:g}, {m.sizes[1]:g}]"
        rows.append(f"| `{m.name}` | {m.part} | {m.description.replace('|', '/')} | {size} |")
    return "\n".join(rows) + "\n"


(DOCS / "_generated").mkdir(exist_ok=True)
(DOCS / "_generated" / "catalogue.md").write_text(_catalogue_table(), encoding="utf-8")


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
