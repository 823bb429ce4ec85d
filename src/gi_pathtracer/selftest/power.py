"""The power of the self-test's chi-square checks, shown by simulation against a named alternative.

A chi-square test of uniformity states no bias of a mean, so its power is stated against an
alternative: **a density higher by a fraction `size` on one half of the domain** (of [0, 1) for
one dimension; of the pairs whose coordinates fall in the same half, for a joint test). The check
draws data sets of its own size from that alternative, applies its own test, and counts how often
one comparison is rejected at its Sidak-corrected level; the smallest of `SIZES` rejected in at
least `stats.POWER` (90 %) of `TRIALS` data sets is the check's stated power (its ``min_bias``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .. import stats

SIZES = (0.01, 0.02, 0.03, 0.05, 0.07, 0.1, 0.15, 0.2)
TRIALS = 100
ALTERNATIVE = "a density {:.0%} higher on one half"


def half_heavier(n: int, size: float, rng: np.random.Generator) -> np.ndarray:
    """n draws on [0, 1) with density proportional to 1 + size on [0, 1/2) and 1 on [1/2, 1)."""
    first = rng.uniform(size=n) < (1 + size) / (2 + size)
    return 0.5 * rng.uniform(size=n) + np.where(first, 0.0, 0.5)


def joint_half_heavier(n: int, size: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """n pairs of uniforms whose density is higher by `size` where both fall in the same half."""
    a = rng.uniform(size=n)
    same = rng.uniform(size=n) < (1 + size) / (2 + size)
    b_half = np.where(same, a >= 0.5, a < 0.5)
    return a, 0.5 * rng.uniform(size=n) + 0.5 * b_half


def detectable(
    p_value: Callable[[object], float],
    draw: Callable[[float, np.random.Generator], object],
    comparisons: int,
    seed: int = 0,
) -> tuple[float, float]:
    """The smallest alternative size of `SIZES` that `p_value` (a data set -> the test's p)
    rejects at the per-comparison Sidak level of `comparisons` in at least 90 % of `TRIALS`
    data sets drawn by ``draw(size, rng)``, and that detection rate (inf and the last rate if
    none reaches it)."""
    level = stats.sidak(stats.FAMILY_ALPHA, comparisons)
    rng = np.random.default_rng(seed)
    rate = 0.0
    allowed = int((1 - stats.POWER) * TRIALS)  # misses a size may have
    for size in SIZES:
        hits = misses = 0
        while hits + misses < TRIALS and misses <= allowed:  # stop once the size has failed
            if p_value(draw(size, rng)) < level:
                hits += 1
            else:
                misses += 1
        rate = hits / (hits + misses)
        if misses <= allowed:
            return size, rate
    return math.inf, rate


def with_power(result: stats.Result, size: float, rate: float) -> stats.Result:
    """`result` (a `stats.from_p_values` check) with its simulated power: ``min_bias`` is the
    alternative's size, and the alternative and its detection rate are in ``details``."""
    result.min_bias = size
    result.details["alternative"] = ALTERNATIVE.format(size) if math.isfinite(size) else "none of SIZES"
    result.details["power"] = rate
    return result
