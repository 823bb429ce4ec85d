"""`gi_pathtracer.stats` at the tails its checks use: family-wise alpha 1e-3, up to hundreds of
comparisons, heavy-tailed samples.

Each test simulates 20,000 families of one kind of check on NumPy draws resampled from a stored
set of real path contributions (`support.path_set`: camera paths of the Cornell box, and the
physical furnace's plain light sampling with its 1/r^2 tail), and counts the families that raise a
false alarm. Resampling makes the null exact: the set's empirical distribution is the truth, its
mean the expected value. Sums of many draws come from pools of partial sums (each pool entry a
sum of independent draws from the set), so a family of 60,000-sample means costs microseconds.
A stated rate of 1e-3 over 20,000 families is 20 false alarms, 7 to 36 in its 99.9 % binomial
interval.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as st

from gi_pathtracer import stats

from support.path_set import load

FAMILIES = 20_000
ALPHA = stats.FAMILY_ALPHA


@pytest.fixture(scope="module")
def path_set():
    return load()


def pool(x: np.ndarray, per: int, size: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """`size` independent sums of `per` draws from `x`, and the sums of their squares."""
    s, s2 = np.empty(size), np.empty(size)
    chunk = max(1, (1 << 22) // per)
    for i in range(0, size, chunk):
        v = x[rng.integers(0, x.size, (min(chunk, size - i), per))]
        s[i : i + chunk], s2[i : i + chunk] = v.sum(axis=1), (v * v).sum(axis=1)
    return s, s2


def binomial_interval() -> tuple[float, float]:
    return st.binom.interval(0.999, FAMILIES, ALPHA)


def against_value_false_alarms(x, rng, n_pool=1000, groups=60, m=3) -> int:
    """Families of `stats.against_value` as the self-test uses it: m comparisons, each the mean
    of ``n_pool x groups`` (60,000) independent samples against the truth, SE from the samples."""
    s, s2 = pool(x, n_pool, 1 << 14, rng)
    mu = s.sum() / (n_pool * s.size)
    n = n_pool * groups
    thr = stats.z_threshold(ALPHA, m)
    fails = 0
    for _ in range(0, FAMILIES, 2000):
        idx = rng.integers(0, s.size, (2000, m, groups))
        S, S2 = s[idx].sum(axis=-1), s2[idx].sum(axis=-1)
        z = (S / n - mu) / np.sqrt((S2 - S * S / n) / (n - 1) / n)
        fails += int((np.abs(z).max(axis=-1) > thr).sum())
    return fails


def test_against_value_holds_its_rate_on_camera_paths(path_set):
    fails = against_value_false_alarms(path_set["cbox_m5"], np.random.default_rng(11))
    print(f"against_value, camera paths: {fails} false alarms in {FAMILIES} families")
    lo, hi = binomial_interval()
    assert lo <= fails <= hi, fails


def test_against_value_fails_on_the_furnace_tail_that_the_self_test_avoids(path_set):
    # kurtosis 8300: 60,000 samples are far from normal at the 1e-5 tails Sidak asks for, so the
    # self-test tests this case through MIS instead (selftest/estimator.py, furnace_depths)
    fails = against_value_false_alarms(path_set["furnace_light_m1"], np.random.default_rng(12))
    print(f"against_value, furnace light sampling: {fails} false alarms in {FAMILIES} families")
    assert fails > 5 * binomial_interval()[1], fails


def test_welch_holds_its_rate_over_hundreds_of_blocks(path_set):
    """Families of `stats.welch` as the Mitsuba and sampler comparisons use it: 300 blocks, 8
    replicate renders on each side, each replicate's block mean over 1024 samples (4 x 4 pixels
    at 64 spp)."""
    rng = np.random.default_rng(13)
    s, _ = pool(path_set["cbox_m5"], 1024, 1 << 15, rng)
    blocks = s / 1024
    m, r = 300, 8
    # each comparison's own threshold (Welch-Satterthwaite dof, rounded to 0.1 as stats.welch
    # rounds them), looked up in a table of t_threshold over every dof that can occur
    dofs = np.arange(r - 1, 2 * r - 2 + 0.05, 0.1).round(1)
    table = np.array([stats.t_threshold(d, ALPHA, m) for d in dofs])
    fails = 0
    for _ in range(0, FAMILIES, 1000):
        a = blocks[rng.integers(0, blocks.size, (2, 1000, m, r))]
        mean = a.mean(axis=-1)
        v = a.var(axis=-1, ddof=1) / r
        t = (mean[0] - mean[1]) / np.sqrt(v[0] + v[1])
        dof = (v[0] + v[1]) ** 2 / (v[0] ** 2 + v[1] ** 2) * (r - 1)
        thr = table[np.rint((np.round(dof, 1) - dofs[0]) * 10).astype(int)]
        fails += int((np.abs(t) > thr).any(axis=-1).sum())
    print(f"welch, 300 blocks: {fails} false alarms in {FAMILIES} families")
    lo, hi = binomial_interval()
    assert lo <= fails <= hi, fails


def test_replicate_t_holds_its_rate_as_the_sobol_check_uses_it(path_set):
    """Families of `stats.replicates_against_value` as `sobol_unbiased` uses it: 3 comparisons,
    each Student's t over 2048 replicate means of 16 samples (here independent draws). With 512
    (8192 paths) the rate was 2.3e-3 and with 1024 1.9e-3: the skew of a mean of so few
    heavy-tailed paths, not the replicates' size (128 x 64 gave the same as 512 x 16), bends
    Student's t at the 1e-5 tails."""
    rng = np.random.default_rng(15)
    s, _ = pool(path_set["cbox_m5"], 16, 1 << 18, rng)
    reps = s / 16
    mu = reps.mean()  # the truth of draws from the pool
    m, r = 3, 2048
    thr = stats.t_threshold(r - 1, ALPHA, m)
    fails = 0
    for _ in range(0, FAMILIES, 1000):
        a = reps[rng.integers(0, reps.size, (1000, m, r))]
        t = (a.mean(axis=-1) - mu) / (a.std(axis=-1, ddof=1) / np.sqrt(r))
        fails += int((np.abs(t) > thr).any(axis=-1).sum())
    print(f"replicates_against_value, 2048 x 16: {fails} false alarms in {FAMILIES} families")
    lo, hi = binomial_interval()
    assert lo <= fails <= hi, fails


def test_the_family_helper_is_what_the_simulation_computes(path_set):
    # the vectorized statistics above are stats.against_value's and stats.welch's own
    rng = np.random.default_rng(14)
    x = path_set["cbox_m5"][rng.integers(0, 65536, (600, 3))]
    r = stats.against_value("x", x, 0.37)
    z = (x.mean(axis=0) - 0.37) / (x.std(axis=0, ddof=1) / np.sqrt(600))
    np.testing.assert_allclose(r.z, z)
    a, b = x[:8], x[8:16]
    w = stats.welch("w", a, b)
    va, vb = a.var(axis=0, ddof=1) / 8, b.var(axis=0, ddof=1) / 8
    t = (a.mean(axis=0) - b.mean(axis=0)) / np.sqrt(va + vb)
    per = np.array([stats.t_threshold(d, ALPHA, 3) for d in np.round(w.details["dof"], 1)])
    np.testing.assert_allclose(w.z / w.threshold, t / per)
