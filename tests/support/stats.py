"""Statistics for Monte Carlo tests: means, standard errors, z-scores.

Every comparison here is ``|mean_a - mean_b| < Z_MAX * sqrt(SE_a^2 + SE_b^2)`` with standard
errors *measured* from the samples (or from independent replicates), never a hand-tuned
tolerance. With Z_MAX = 4 a correct estimator fails a single comparison with probability
6e-5; the seeds are fixed, so a passing test passes every time.
"""

from __future__ import annotations

import numpy as np

from gi_pathtracer.teaching import mean_se, path_samples  # noqa: F401  (re-exported for the tests)

Z_MAX = 4.0


def z_scores(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of the difference of the means of two independent sample sets (per channel)."""
    ma, sa = mean_se(a)
    mb, sb = mean_se(b)
    return (ma - mb) / np.sqrt(sa**2 + sb**2)


def z_scores_pooled(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of the difference of means when both samples come from one estimator under test (the
    null hypothesis is that their distributions are equal), with the pooled variance.

    Used for wavefront vs recursive: the cheap wavefront sample is large, so the pooled variance
    is reliable even when the small recursive sample has few non-zero paths (rare light).
    """
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    na, nb = a.shape[0], b.shape[0]
    pooled = ((na - 1) * a.var(axis=0, ddof=1) + (nb - 1) * b.var(axis=0, ddof=1)) / (na + nb - 2)
    return (a.mean(axis=0) - b.mean(axis=0)) / np.sqrt(pooled * (1 / na + 1 / nb))


def z_vs_value(a: np.ndarray, expected) -> np.ndarray:
    m, s = mean_se(a)
    return (m - np.asarray(expected, np.float64)) / s


def assert_z(z: np.ndarray, what: str) -> None:
    z = np.atleast_1d(z)
    assert np.all(np.isfinite(z)), f"{what}: z not finite ({z})"
    assert np.all(np.abs(z) < Z_MAX), (
        f"{what}: |z| = {np.abs(z).max():.2f} >= {Z_MAX} (z per channel {np.round(z, 2)})"
    )
