"""The tests' statistics: thin wrappers over `gi_pathtracer.stats` that name a comparison once.

`z_scores`, `z_scores_pooled` and `z_vs_value` return a `gi_pathtracer.stats.Result`: its
comparisons' z with standard errors *measured* from the samples, a Sidak-corrected threshold
(family-wise false-alarm probability 1e-3 per call) and its power (`min_bias`, the relative bias
detected with 90 % probability). `assert_z` checks the threshold, prints the result (pytest -rP
shows it: the record of each test's z and power) and asserts the power it is given. Replicate
statistics (block means of independent renders) use `gi_pathtracer.stats.welch` (t, not z).
The seeds are fixed, so a passing test passes every time.
"""

from __future__ import annotations

import numpy as np

from gi_pathtracer import stats
from gi_pathtracer.teaching import mean_se, path_samples  # noqa: F401  (re-exported for the tests)


def z_scores(a: np.ndarray, b: np.ndarray, what: str = "") -> stats.Result:
    """Two independent sample sets (n, ...) have the same mean (per trailing element)."""
    return stats.two_sample(what, a, b)


def z_scores_pooled(a: np.ndarray, b: np.ndarray, what: str = "") -> stats.Result:
    """Two samples of one estimator under test (null: equal distributions), with the pooled
    variance: used for wavefront vs recursive, whose small recursive sample may hold few
    non-zero paths (rare light) while the cheap wavefront sample is large."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    na, nb = a.shape[0], b.shape[0]
    pooled = ((na - 1) * a.var(axis=0, ddof=1) + (nb - 1) * b.var(axis=0, ddof=1)) / (na + nb - 2)
    return stats.z_test(
        what, a.mean(axis=0) - b.mean(axis=0), np.sqrt(pooled * (1 / na + 1 / nb)), a.mean(axis=0)
    )


def z_vs_value(a: np.ndarray, expected, what: str = "") -> stats.Result:
    """Independent samples (n, ...) have mean `expected`."""
    return stats.against_value(what, a, expected)


def assert_z(result: stats.Result, what: str, max_bias: float = 0.02) -> None:
    """`result` passes its Sidak threshold, and detects a relative bias of `max_bias` (2 %
    unless a test asks for more) with 90 % probability."""
    result.name = what
    print(result)
    assert np.all(np.isfinite(result.z)), f"{what}: z not finite ({result.z})"
    assert result.passed, str(result)
    assert result.min_bias <= max_bias, f"{what}: too weak a test, {result}"


def physical_renders(scene, cam, m: int, reps: int, spp: int, seed0: int, **settings) -> np.ndarray:
    """`reps` independent physical-mode renders of `cam`'s view (seeds seed0, seed0 + 1, ...),
    without adaptive stopping, on one thread: (reps, H, W, 3) float64 replicates for a
    comparison with a peer renderer."""
    import gi_pathtracer as gp

    return np.array(
        [
            gp.render(
                scene,
                spp=spp,
                max_depth=m,
                mode="physical",
                adaptive=(spp, 0.0),
                seed=seed0 + r,
                resolution=(cam.width, cam.height),
                threads=1,
                camera=cam,
                **settings,
            ).image
            for r in range(reps)
        ],
        np.float64,
    )


def assert_images_agree(name: str, mine: np.ndarray, theirs: np.ndarray, block: int = 8, rows=None) -> None:
    """Replicates of two renderers agree block by block (Welch t on block means, Sidak over the
    blocks: `stats.welch`) and as a whole (the image mean, or that of `rows`), which must have
    the power to detect a 2 % bias."""
    res = stats.welch(name, stats.blocks(mine, block), stats.blocks(theirs, block))
    region = slice(None) if rows is None else rows
    whole = stats.welch(
        name + " (image mean)", mine[:, region].mean(axis=(1, 2)), theirs[:, region].mean(axis=(1, 2))
    )
    print(res, whole, sep="\n")
    assert res.passed, str(res)
    assert whole.passed and whole.min_bias <= 0.02, str(whole)
