"""What gi-render, gi-check and gi-figures share on the command line: an argument parser whose
errors are one line naming the command, and the one-line failure they all return (exit 2).

Only the standard library here, so that each command answers ``--help`` before NumPy loads."""

from __future__ import annotations

import argparse
import sys


class OneLineParser(argparse.ArgumentParser):
    """argparse, with a bad flag reported as ``<prog>: error: <message> (see <prog> --help)``
    and exit status 2, instead of the usage text."""

    def error(self, message: str) -> None:
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        raise SystemExit(2)


def fail(prog: str, msg: str) -> int:
    """Print ``<prog>: error: <msg>`` on stderr; returns the exit status 2."""
    sys.stderr.write(f"{prog}: error: {msg}\n")
    return 2
