"""Statistics for Monte Carlo comparisons: z- and t-tests with measured standard errors,
family-wise error control across many comparisons (Sidak), and each test's power.

Every comparison of this module is a two-sided test of "the two sides have the same
expectation". A *check* usually makes many comparisons at once (image blocks, RGB channels);
its per-comparison threshold is Sidak-corrected so that the whole check raises a false alarm
with probability `FAMILY_ALPHA` (1e-3) when the estimator is right. Standard errors are always
measured: from per-sample variances (`mean_se`, a film's per-pixel sums: independent samples
only) or from the scatter of independent replicates (`replicate_blocks` for a film rendered
with replicates, the right SE under the default Sobol' sampler), whose statistics follow
Student's / Welch's t (not the normal).
Distributions and quantiles come from `scipy.stats`.

A test is only as good as its power, so every result also carries the smallest bias it would
detect with probability 90 % (``min_bias``, relative to the tested quantity).

Used by the test suite, ``python -m gi_pathtracer.selftest`` and `gi-check` (`gi_pathtracer.check`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: False-alarm probability of one check (all of its comparisons together).
FAMILY_ALPHA = 1e-3
#: Detection probability at which a check's power (its smallest detectable bias) is stated.
POWER = 0.9


def _stats():
    from scipy import stats  # imported on use: rendering never needs SciPy

    return stats


def sidak(alpha: float, m: int) -> float:
    """Per-comparison significance such that m independent comparisons have family-wise
    false-alarm probability `alpha`: ``1 - (1 - alpha)^(1/m)``."""
    return -math.expm1(math.log1p(-alpha) / max(int(m), 1))


def z_threshold(alpha: float = FAMILY_ALPHA, m: int = 1) -> float:
    """Two-sided normal threshold |z| for m comparisons at family-wise level `alpha`."""
    return float(_stats().norm.isf(sidak(alpha, m) / 2))


def t_threshold(dof: float, alpha: float = FAMILY_ALPHA, m: int = 1) -> float:
    """Two-sided Student t threshold for m comparisons at family-wise level `alpha`."""
    return float(_stats().t.isf(sidak(alpha, m) / 2, dof))


def mean_se(samples: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error of the mean along `axis` (sample variance, ddof = 1)."""
    x = np.asarray(samples, np.float64)
    n = x.shape[axis]
    return x.mean(axis=axis), x.std(axis=axis, ddof=1) / math.sqrt(n)


@dataclass
class Result:
    """The outcome of one check: many comparisons, one verdict.

    `z` holds each comparison's statistic (z, or t for replicate tests), `threshold` the
    Sidak-corrected bound on |z|, `p` the smallest per-comparison p-value adjusted to the family
    (the probability of so large a deviation anywhere if the estimator is right), and
    `min_bias` the relative bias the check detects with probability `POWER`.
    """

    name: str
    z: np.ndarray
    threshold: float
    p: float
    min_bias: float  # relative (0.01 = 1 %) smallest bias detected with probability POWER
    n: int  # comparisons
    details: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return bool(np.all(np.isfinite(self.z)) and np.all(np.abs(self.z) <= self.threshold))

    @property
    def z_max(self) -> float:
        return float(np.max(np.abs(self.z))) if self.z.size else 0.0

    def __str__(self) -> str:
        verdict = "ok  " if self.passed else "FAIL"
        if "alternative" in self.details:  # a chi-square check: its power against a named alternative
            power = f"detects {self.details['alternative']} ({self.details['power']:.0%} of simulations)"
        elif math.isinf(self.min_bias):  # a test of a distribution's shape states no bias
            power = "a test of shape"
        else:
            power = f"detects a {100 * self.min_bias:.2g} % bias"
        return (
            f"{verdict} {self.name}: |z|max {self.z_max:.2f} <= {self.threshold:.2f} ({self.n} comparisons), "
            f"p {self.p:.3g}, {power}"
        )


def _family_p(z: np.ndarray, dof: np.ndarray | float | None = None) -> float:
    """The smallest two-sided p-value of the comparisons, Sidak-adjusted to the family."""
    st = _stats()
    if z.size == 0:
        return 1.0
    p = 2 * (st.norm.sf(np.abs(z)) if dof is None else st.t.sf(np.abs(z), dof))
    return family_p(p)


def family_p(p_values) -> float:
    """Sidak adjustment of the smallest of m p-values: ``1 - (1 - p_min)^m``."""
    p = np.asarray(p_values, np.float64)
    if p.size == 0:
        return 1.0
    return float(-math.expm1(p.size * math.log1p(-min(float(p.min()), 1 - 1e-16))))


def one_sample_t(x: np.ndarray) -> tuple[float, float, float, float]:
    """Student's t-test of "the independent values `x` have mean 0": ``(mean, se, p, z)`` with
    the two-sided p-value and its signed normal equivalent z (comparable across sample sizes).
    Values that are all equal give p = 1 when they are 0 and p = 0 otherwise (no scatter: any
    difference is certain); fewer than two values give p = 1 with an infinite SE."""
    x = np.asarray(x, np.float64).ravel()
    n = x.size
    if n < 2:
        return 0.0, math.inf, 1.0, 0.0
    mean, var = float(x.mean()), float(x.var(ddof=1))
    if var <= 0:
        return (mean, 0.0, 1.0, 0.0) if mean == 0 else (mean, 0.0, 0.0, math.copysign(math.inf, mean))
    st = _stats()
    se = math.sqrt(var / n)
    t = mean / se
    p = float(2 * st.t.sf(abs(t), n - 1))
    z = float(st.norm.isf(p / 2)) if p > 0 else math.inf
    return mean, se, p, math.copysign(z, t)


def _min_bias(se: np.ndarray, expected: np.ndarray, threshold: float) -> float:
    """The relative bias that every comparison of a check detects with probability POWER (the
    least sensitive comparison's): ``(threshold + z_POWER) SE / |expected|``."""
    z_power = float(_stats().norm.isf(1 - POWER))
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = (threshold + z_power) * np.asarray(se, np.float64) / np.abs(np.asarray(expected, np.float64))
    rel = rel[np.isfinite(rel)]
    return float(np.max(rel)) if rel.size else math.inf


def z_test(
    name: str, diff, se, reference, alpha: float = FAMILY_ALPHA, details: dict | None = None
) -> Result:
    """The z-test of differences `diff` with measured standard errors `se` (elementwise), the
    tested quantity being `reference` (for the power). A zero SE counts as agreement only
    where the difference is exactly zero."""
    d, e = (
        np.atleast_1d(np.asarray(diff, np.float64)).ravel(),
        np.atleast_1d(np.asarray(se, np.float64)).ravel(),
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(e > 0, d / e, np.where(d == 0, 0.0, np.inf))
    thr = z_threshold(alpha, z.size)
    ref = np.broadcast_to(np.asarray(reference, np.float64), np.shape(diff)).ravel()
    return Result(name, z, thr, _family_p(z), _min_bias(e, ref, thr), z.size, details or {})


def from_p_values(
    name: str, p_values, labels: list[str] | None = None, alpha: float = FAMILY_ALPHA
) -> Result:
    """A check made of tests that give p-values (chi-square, correlation): shown as the
    equivalent two-sided z, Sidak-corrected. Such tests state no bias of a mean: `min_bias` is
    inf until the check states its power against a named alternative, by simulation
    (`selftest.power.with_power`)."""
    p = np.clip(np.atleast_1d(np.asarray(p_values, np.float64)), 1e-300, 1)
    z = _stats().norm.isf(p / 2)
    return Result(
        name, z, z_threshold(alpha, p.size), family_p(p), math.inf, p.size, {"labels": labels or [], "p": p}
    )


def against_value(name: str, samples: np.ndarray, expected, alpha: float = FAMILY_ALPHA) -> Result:
    """Do independent samples (n, ...) have mean `expected` (broadcast to the trailing shape)?
    z = (mean - expected) / SE per trailing element (e.g. RGB channel)."""
    m, se = mean_se(samples)
    exp = np.broadcast_to(np.asarray(expected, np.float64), m.shape)
    details = {"mean": np.atleast_1d(m), "se": np.atleast_1d(se), "expected": np.atleast_1d(exp)}
    return z_test(name, m - exp, se, exp, alpha, details)


def replicates_against_value(name: str, reps: np.ndarray, expected, alpha: float = FAMILY_ALPHA) -> Result:
    """Do independent replicate estimates (R, ...) -- e.g. the means of R randomized
    quasi-Monte Carlo runs, whose own samples are not independent -- have mean `expected`?
    Student's t per trailing element, shown as the equivalent z, Sidak-corrected."""
    r = np.asarray(reps, np.float64)
    r = r.reshape(r.shape[0], -1)
    exp = np.broadcast_to(np.asarray(expected, np.float64), reps.shape[1:]).ravel()
    tests = [one_sample_t(r[:, c] - exp[c]) for c in range(r.shape[1])]
    z = np.array([t[3] for t in tests])
    se = np.array([t[1] for t in tests])
    thr = z_threshold(alpha, z.size)
    details = {"mean": r.mean(axis=0), "se": se, "expected": exp, "replicates": r.shape[0]}
    return Result(name, z, thr, family_p([t[2] for t in tests]), _min_bias(se, exp, thr), z.size, details)


def two_sample(name: str, a: np.ndarray, b: np.ndarray, alpha: float = FAMILY_ALPHA) -> Result:
    """Do two independent sample sets (n_a, ...) and (n_b, ...) have the same mean? z per
    trailing element with the SEs of both."""
    ma, sa = mean_se(a)
    mb, sb = mean_se(b)
    se = np.sqrt(sa**2 + sb**2)
    details = {"mean_a": np.atleast_1d(ma), "mean_b": np.atleast_1d(mb), "se": np.atleast_1d(se)}
    return z_test(name, ma - mb, se, mb, alpha, details)


def welch(name: str, reps_a: np.ndarray, reps_b: np.ndarray, alpha: float = FAMILY_ALPHA) -> Result:
    """Replicate test: (R_a, ...) and (R_b, ...) independent replicates (e.g. block means of
    independent renders); Welch's t per trailing element with Welch-Satterthwaite degrees of
    freedom. Elements equal and constant on both sides (blocks that are black in every
    replicate) count as agreeing."""
    a, b = np.asarray(reps_a, np.float64), np.asarray(reps_b, np.float64)
    na, nb = a.shape[0], b.shape[0]
    va, vb = a.var(axis=0, ddof=1) / na, b.var(axis=0, ddof=1) / nb
    se = np.sqrt(va + vb)
    ma, mb = a.mean(axis=0), b.mean(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        dof = (va + vb) ** 2 / (va**2 / (na - 1) + vb**2 / (nb - 1))
        t = np.where(se > 0, (ma - mb) / se, np.where(ma == mb, 0.0, np.inf))
    t, dof = np.atleast_1d(t).ravel(), np.atleast_1d(np.where(np.isfinite(dof), dof, na + nb - 2)).ravel()
    m = t.size
    # each comparison has its own dof, hence its own threshold; `scaled` puts them on the largest
    # one, so that |scaled| <= max(per) exactly when |t| <= its own threshold
    dofs = np.round(dof, 1)
    table = {d: t_threshold(d, alpha, m) for d in np.unique(dofs)}
    per = np.array([table[d] for d in dofs])
    scaled = t / per * per.max()
    p = _family_p(t, dof)
    return Result(
        name,
        scaled,
        float(per.max()),
        p,
        _min_bias(se.ravel(), mb.ravel(), float(per.max())),
        m,
        {"mean_a": ma, "mean_b": mb, "se": se, "dof": dof},
    )


def blocks(img: np.ndarray, size: int) -> np.ndarray:
    """Means of `size` x `size` pixel blocks of images (..., H, W[, C]): (..., H/size, W/size[, C])
    (the edges that do not fill a block are dropped)."""
    a = np.asarray(img, np.float64)
    color = a.ndim >= 3 and a.shape[-1] in (1, 3) and a.shape[-3] != 1
    h, w = (a.shape[-3], a.shape[-2]) if color else (a.shape[-2], a.shape[-1])
    bh, bw = h // size, w // size
    if color:
        a = a[..., : bh * size, : bw * size, :]
        return a.reshape(*a.shape[:-3], bh, size, bw, size, a.shape[-1]).mean(axis=(-4, -2))
    a = a[..., : bh * size, : bw * size]
    return a.reshape(*a.shape[:-2], bh, size, bw, size).mean(axis=(-3, -1))


def film_blocks(
    sum_x: np.ndarray, sum_x2: np.ndarray, count: np.ndarray, size: int
) -> tuple[np.ndarray, np.ndarray]:
    """Block means of a per-pixel estimate and their standard errors, from a film's per-pixel
    sums of a scalar (illuminance) and of its square and the sample counts (each pixel's mean is
    an independent estimate; the block mean weights pixels equally)."""
    n = count.astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        mean = np.where(n > 0, sum_x / n, 0.0)
        var = np.where(n > 1, np.maximum(sum_x2 - sum_x**2 / n, 0) / (n - 1), 0.0)
        se2 = np.where(n > 0, var / n, 0.0)
    k = size * size
    return blocks(mean, size), np.sqrt(blocks(se2, size) / k)


def replicate_blocks(replicate_sums: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Block means of a film's mean illuminance and their standard errors from its per-pixel
    replicate sums (``film.aov_sums["stderr"]``, `gi_pathtracer.replicates`): right for the
    Sobol' sampler, whose per-sample variances (`film_blocks`) overstate the error."""
    from .replicates import illum_se

    mean, se = illum_se(replicate_sums)
    return blocks(mean, size), np.sqrt(blocks(se**2, size) / (size * size))


def compare_blocks(
    name: str, mean_a, se_a, mean_b, se_b=None, mask=None, alpha: float = FAMILY_ALPHA
) -> Result:
    """z-test of two block images (or a block image against a reference with `se_b` None = exact)
    with measured SEs, over the blocks where `mask` is true (default all)."""
    ma, sa, mb = (np.asarray(x, np.float64) for x in (mean_a, se_a, mean_b))
    sb = np.zeros_like(mb) if se_b is None else np.asarray(se_b, np.float64)
    sel = np.ones(ma.shape, bool) if mask is None else np.broadcast_to(mask, ma.shape)
    return z_test(name, (ma - mb)[sel], np.sqrt(sa**2 + sb**2)[sel], mb[sel], alpha)
