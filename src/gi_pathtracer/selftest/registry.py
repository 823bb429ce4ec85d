"""The self-test's registry of checks: each an independent ground truth for one row of the
configuration table (docs/statistics.md, "The unbiasedness suite")."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..stats import Result


@dataclass
class Check:
    """One check: `run()` returns its `Result`s; each must pass and, where it has an expected
    value, detect a relative bias of `max_bias` with 90 % probability."""

    name: str
    row: str  # the configuration it covers
    modes: str  # "cs184", "physical" or "both"
    truth: str  # what it compares against
    run: Callable[[], list[Result]]
    max_bias: float = 0.02


CHECKS: list[Check] = []


def check(row: str, modes: str, truth: str, max_bias: float = 0.02):
    """Register the decorated function (returning a list of `Result`s) as a check."""

    def wrap(fn: Callable[[], list[Result]]) -> Callable[[], list[Result]]:
        CHECKS.append(Check(fn.__name__, row, modes, truth, fn, max_bias))
        return fn

    return wrap


def exact(name: str, got, expected, rtol: float = 2e-5, atol: float = 1e-7) -> Result:
    """A deterministic comparison (no noise: delta lights, delta BSDFs, emission only):
    |got - expected| <= rtol |expected| + atol elementwise."""
    g, e = (
        np.atleast_1d(np.asarray(got, np.float64)),
        np.broadcast_to(np.asarray(expected, np.float64), np.shape(got)),
    )
    z = np.abs(g - np.atleast_1d(e)).ravel() / (rtol * np.abs(np.atleast_1d(e)).ravel() + atol)
    return Result(name, z, 1.0, 0.0 if np.any(z > 1) else 1.0, rtol, z.size, {"got": g, "expected": e})


def power_ok(result: Result, max_bias: float) -> bool:
    """A result meets the power requirement: the bias it detects (for an exact comparison its
    tolerance, for a chi-square check the size of its named alternative) is at most `max_bias`.
    An infinite `min_bias` (a power nobody stated) never passes."""
    return result.min_bias <= max_bias
