"""What gi-render, gi-check and gi-figures share on the command line: an argument parser whose
errors are one line naming the command, the one-line failure they all return (exit 2), the
argument types that name their flag, the ``-a`` pair, and the signal handlers that turn Ctrl-C
into a clean stop.

Only the standard library here, so that each command answers ``--help`` before NumPy loads."""

from __future__ import annotations

import argparse
import functools
import os
import signal
import sys
import threading
from collections.abc import Callable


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


def failer(prog: str) -> Callable[[str], int]:
    """`fail` bound to one command's name: ``_fail = failer("gi-render")``."""
    return functools.partial(fail, prog)


def int_arg(name: str, lo: int) -> Callable[[str], int]:
    """An argparse type: an integer >= lo, with a message naming the flag."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got '{text}'") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"{name} must be >= {lo}, got {v}")
        return v

    return parse


def float_arg(name: str, lo: float | None = None, strict: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number >= lo (> lo if `strict`), with a message naming the flag."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got '{text}'") from None
        if v != v or v in (float("inf"), float("-inf")):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got '{text}'")
        if lo is not None and (v < lo or (strict and v == lo)):
            raise argparse.ArgumentTypeError(f"{name} must be {'>' if strict else '>='} {lo}, got {v}")
        return v

    return parse


def part_arg(text: str) -> tuple[int, int]:
    """An argparse type: ``--part I/N`` as (I, N), two positive integers."""
    i, sep, n = text.partition("/")
    if not (sep and i.strip().isdigit() and n.strip().isdigit() and 1 <= int(i) <= int(n)):
        raise argparse.ArgumentTypeError(f"--part must be I/N with 1 <= I <= N (e.g. 2/4), got '{text}'")
    return int(i), int(n)


def settings_values(args: argparse.Namespace, fields: tuple[str, ...] | None = None) -> dict:
    """The `RenderSettings` values of the parsed flags, each read from its destination (the
    field's own name, `flags.SETTINGS`) and converted where a flag's text is not yet the field's
    value: every field of the table (gi-render's parser has them all), or only `fields` (the
    subset another command's parser has: gi-check's)."""
    from .flags import SETTINGS

    convert = {
        "accumulate": lambda v: v > 0,
        "resolution": tuple,
        "region": lambda v: tuple(v) if v else None,
        "adaptive": adaptive_pair,
        "aovs": lambda v: tuple(a for a in v.split(",") if a),
    }
    have = [s.field for s in SETTINGS] if fields is None else fields
    return {f: convert[f](getattr(args, f)) if f in convert else getattr(args, f) for f in have}


def adaptive_pair(texts: list[str]) -> tuple[int, float]:
    """``-a BATCH TOL`` as (int, float); a ValueError with the one-line message otherwise."""
    try:
        return int(texts[0]), float(texts[1])
    except ValueError:
        raise ValueError(
            f"-a needs an integer batch and a number tolerance, got '{' '.join(texts)}'"
        ) from None


def install_signal_handlers(hard_exit: bool = True) -> tuple[threading.Event, list[int]]:
    """SIGINT and SIGTERM ask the work to stop after the passes in flight (the image of the
    samples taken so far is then saved); a second signal ends the process at once (`os._exit`,
    or ``SystemExit`` where cleanup must run: gi-figures' Dask cluster). Returns the stop event
    and the list of signals received."""
    stop = threading.Event()
    received: list[int] = []

    def handler(signum, frame):
        if stop.is_set():
            if not hard_exit:
                raise SystemExit(128 + signum)
            os._exit(128 + signum)
        received.append(signum)
        stop.set()

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, handler)
        signal.signal(signal.SIGTERM, handler)
    return stop, received
