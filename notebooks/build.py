"""Write the teaching notebooks' ``.ipynb`` files from their sources (run: ``python notebooks/build.py``).

Each notebook's source is the jupytext percent-format ``NN_name.py`` beside it: plain Python with
``# %%`` cell markers and Markdown cells as comments, so it diffs and reviews like code. The
``.ipynb`` (committed, without outputs, for readers who open it directly) is generated from it;
``tests/test_notebooks.py`` fails if the two drift apart. Each notebook runs top to bottom in
well under two minutes on 2 cores; the test command runs them with nbmake.
"""

from __future__ import annotations

import pathlib

import jupytext

HERE = pathlib.Path(__file__).resolve().parent


def sources() -> list[pathlib.Path]:
    """The notebook sources, in order."""
    return sorted(HERE.glob("[0-9][0-9]_*.py"))


def main() -> None:
    for src in sources():
        nb = jupytext.read(src)
        for i, cell in enumerate(nb.cells):
            cell.id = f"cell-{i:02d}"  # stable ids (nbformat's are random): rebuilding changes nothing
        jupytext.write(nb, src.with_suffix(".ipynb"))
        print(f"wrote {src.with_suffix('.ipynb').name}")


if __name__ == "__main__":
    main()
