"""The terminal progress bar of `gi-render` (tiles done, with tqdm's rate and ETA, on stderr), and
whether a render runs in a notebook."""

from __future__ import annotations

import sys


class TerminalBar:
    """A tqdm bar updated with (done, total) tiles, as `render(progress=...)` reports them."""

    def __init__(self) -> None:
        from tqdm import tqdm

        self._bar = tqdm(total=None, unit="tile", leave=False, file=sys.stderr)

    def update(self, done: int, total: int) -> None:
        if self._bar.total != total:
            self._bar.total = total
        self._bar.n = done
        self._bar.refresh()

    def close(self) -> None:
        self._bar.close()


def in_notebook() -> bool:
    """Is this a Jupyter kernel (where an image can be shown and updated)? Plain Python and the
    IPython terminal are not: `render(display=True)` falls back to `TerminalBar` there."""
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and getattr(shell, "kernel", None) is not None


def terminal_progress_bar(quiet: bool) -> TerminalBar | None:
    """A bar when run on an interactive terminal (and not `quiet`), None otherwise."""
    if quiet or not (sys.stdout.isatty() and sys.stderr.isatty()):
        return None
    return TerminalBar()
