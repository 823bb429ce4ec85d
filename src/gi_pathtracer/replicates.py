"""Per-pixel standard errors that hold for the default sampler: the replicate design.

The samples of one pixel under Owen-scrambled Sobol' points (`sobol.SobolSampler`) are not
independent, so the sample variance of a pixel (``sum_illum_sq``) overstates its error, by
about 6x on the course's Cornell box at 64 spp. A run that needs an error estimate (adaptive
sampling, the ``stderr`` AOV) therefore renders each pixel as ``REPLICATES`` = K independently
scrambled, interleaved sequences: camera sample ``s`` is sample ``s // K`` of replicate
``s % K`` (`SobolSampler(seed, replicates=K)`). The K replicate means are independent unbiased
estimates of the pixel, so their spread gives its standard error, with Student's t on K - 1
degrees of freedom. With the independent sampler the same groups (``s % K``) are formed; its
samples are independent anyway, so the design is valid for both samplers.

The film keeps, per pixel and replicate, the RGB sums and the sample count: ``(H, W, 4 K)``
float64 under the AOV name ``stderr``, laid out ``[R, G, B, n]`` per replicate. Counts are
stored rather than derived so that resumed and merged films stay exact.

The standard error of the pixel mean ``mu = sum_r S_r / n`` from replicates of ``n_r`` samples
and means ``m_r`` is the linearization estimate ``K / (K - 1) sum_r (n_r / n)^2 (m_r - mu)^2``;
with equal counts (every adaptive test, every render whose spp is a multiple of K) it is
exactly the variance of the mean of K independent replicate means, ``s^2 / K``.
"""

from __future__ import annotations

import numpy as np

#: Replicates per pixel: 8 gives 7 degrees of freedom (a t quantile of 2.36 instead of 1.96)
#: at an RMSE cost measured in docs/statistics.md.
REPLICATES = 8
#: Student's t 97.5 % quantile with REPLICATES - 1 degrees of freedom (scipy.stats.t.ppf(0.975, 7);
#: a test checks it): the 95 % half-width of adaptive sampling's test.
T975 = 2.364624251592784
#: Rec. 709 luminance weights (`sampling.illum`), in float64 for replicate sums.
_ILLUM = np.array([0.2126, 0.7152, 0.0722])


def replicate_of(sample: np.ndarray, k: int = REPLICATES) -> np.ndarray:
    """The replicate (0..k-1) of each camera-sample index of a pixel."""
    return (np.asarray(sample) % k).astype(np.int64)


def pass_sums(
    owner: np.ndarray, replicate: np.ndarray, L64: np.ndarray, npx: int, k: int = REPLICATES
) -> np.ndarray:
    """One pass's per-pixel replicate sums (npx, 4 k): sample i goes to pixel ``owner[i]``,
    replicate ``replicate[i]`` (`np.bincount` sums in sample order, so the sums are
    bit-reproducible); the film adds them to its running sums."""
    bins = owner * k + replicate
    cells = npx * k
    per = np.stack(
        [np.bincount(bins, L64[:, c], cells) for c in range(3)] + [np.bincount(bins, None, cells)], axis=1
    )
    return per.reshape(npx, 4 * k)


def _split(sums: np.ndarray, k: int = REPLICATES) -> tuple[np.ndarray, np.ndarray]:
    """RGB sums (..., k, 3) and counts (..., k) of replicate sums (..., 4 k)."""
    s = np.asarray(sums, np.float64).reshape(*np.shape(sums)[:-1], k, 4)
    return s[..., :3], s[..., 3]


def _linearized_se(rep_sum: np.ndarray, n_r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error (..., C) from replicate sums (..., k, C) and counts (..., k);
    the mean is 0 without samples, the SE NaN where a replicate has none."""
    k = n_r.shape[-1]
    n = n_r.sum(axis=-1)
    nr = n_r[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = rep_sum.sum(axis=-2) / n[..., None]
        dev = (nr / n[..., None, None]) * (rep_sum / nr - mu[..., None, :])
        var = k / (k - 1) * np.sum(dev**2, axis=-2)
    ok = np.all(n_r > 0, axis=-1)[..., None]
    return np.where(n[..., None] > 0, mu, 0.0), np.where(ok, np.sqrt(np.where(ok, var, 0.0)), np.nan)


def pixel_se(sums: np.ndarray, k: int = REPLICATES) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel mean radiance and its standard error (..., 3) from replicate sums (..., 4 k):
    the ``stderr`` AOV. NaN where some replicate has no sample yet (fewer than k samples)."""
    rgb, n_r = _split(sums, k)
    return _linearized_se(rgb, n_r)


def illum_se(sums: np.ndarray, k: int = REPLICATES) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel mean illuminance and its standard error (...) from replicate sums (..., 4 k)."""
    rgb, n_r = _split(sums, k)
    mean, se = _linearized_se((rgb @ _ILLUM)[..., None], n_r)
    return mean[..., 0], se[..., 0]


def converged(sums: np.ndarray, tol: float, k: int = REPLICATES) -> np.ndarray:
    """Adaptive sampling's test on replicates: the 95 % confidence half-width of the mean
    illuminance, ``t(0.975, k - 1) SE``, is at most `tol` times the mean. Tested only when every
    replicate of the pixel has the same number of samples (a batch not a multiple of k is
    tested every few batches), where the SE is the exact replicate formula."""
    _, n_r = _split(sums, k)
    mean, se = illum_se(sums, k)
    equal = np.all(n_r == n_r[..., :1], axis=-1) & (n_r[..., 0] > 1)
    return equal & (T975 * se <= tol * mean)
