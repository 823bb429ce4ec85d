"""`gi_pathtracer.stats` does what it says: its false-alarm rate is the one stated, its power
(`min_bias`) is what it detects 90 % of the time, and its block helpers are exact."""

from __future__ import annotations

import numpy as np
import pytest

from gi_pathtracer import stats


def test_sidak_and_thresholds():
    assert stats.sidak(1e-3, 1) == pytest.approx(1e-3)
    assert 1 - (1 - stats.sidak(1e-3, 50)) ** 50 == pytest.approx(1e-3)
    assert stats.z_threshold(0.05) == pytest.approx(1.959964, abs=1e-5)
    assert stats.t_threshold(10, 0.05) == pytest.approx(2.228139, abs=1e-5)
    assert stats.z_threshold(1e-3, 100) > stats.z_threshold(1e-3, 1)


@pytest.mark.parametrize("test", ["against_value", "two_sample", "welch"])
def test_false_alarm_rate_is_as_stated(test):
    """2000 checks of 3 comparisons each on data with no bias, at family level 5 %: the rate of
    checks that fail is 5 % within its binomial error (4 sigma). Skewed (exponential) samples need
    thousands per comparison before the mean is normal enough (at 200 the rate was 8 %); the
    self-test's checks use 60 000 or more."""
    rng = np.random.default_rng(1)
    alpha, trials, fails = 0.05, 2000, 0
    for _ in range(trials):
        if test == "against_value":
            r = stats.against_value("x", rng.exponential(1.0, (5000, 3)), 1.0, alpha)
        elif test == "two_sample":
            r = stats.two_sample("x", rng.exponential(1.0, (5000, 3)), rng.exponential(1.0, (4000, 3)), alpha)
        else:
            r = stats.welch("x", rng.normal(1, 0.2, (12, 3)), rng.normal(1, 0.5, (9, 3)), alpha)
        fails += not r.passed
    se = np.sqrt(alpha * (1 - alpha) / trials)
    assert abs(fails / trials - alpha) < 4 * se, fails / trials


def test_power_is_as_stated():
    """A bias equal to the stated min_bias is detected in about 90 % of the checks."""
    rng = np.random.default_rng(2)
    n, trials = 400, 1000
    bias = stats.against_value("x", rng.normal(1, 1, (n, 1)), 1.0).min_bias
    hits = sum(
        not stats.against_value("x", rng.normal(1 + bias, 1, (n, 1)), 1.0).passed for _ in range(trials)
    )
    assert 0.86 < hits / trials < 0.94, hits / trials


def test_blocks_and_film_blocks():
    img = np.arange(4 * 6 * 3, dtype=float).reshape(4, 6, 3)
    b = stats.blocks(img, 2)
    assert b.shape == (2, 3, 3) and b[0, 0, 0] == img[:2, :2, 0].mean()
    reps = np.stack([img, 2 * img])
    assert stats.blocks(reps, 2).shape == (2, 2, 3, 3)
    rng = np.random.default_rng(3)
    x = rng.exponential(2.0, (4, 4, 500))  # 500 samples per pixel
    mean, se = stats.film_blocks(x.sum(-1), (x * x).sum(-1), np.full((4, 4), 500), 2)
    np.testing.assert_allclose(mean, stats.blocks(x.mean(-1), 2))
    per_pixel_se = x.std(-1, ddof=1) / np.sqrt(500)
    np.testing.assert_allclose(se, np.sqrt(stats.blocks(per_pixel_se**2, 2) / 4))


def test_compare_blocks_masks_and_catches_a_local_bias():
    rng = np.random.default_rng(4)
    truth = np.full((6, 8), 2.0)
    se = np.full((6, 8), 0.01)
    est = truth + rng.normal(0, 0.01, truth.shape)
    assert stats.compare_blocks("ok", est, se, truth).passed
    est[2, 3] *= 1.1  # one block 10 % off
    assert not stats.compare_blocks("local", est, se, truth).passed
    mask = np.ones_like(truth, bool)
    mask[2, 3] = False  # tested separately (e.g. an emitter's pixels)
    assert stats.compare_blocks("masked", est, se, truth, mask=mask).passed


def test_an_unstated_power_never_passes():
    import math

    from gi_pathtracer.selftest.registry import power_ok

    chi2 = stats.from_p_values("x", [0.5])
    assert math.isinf(chi2.min_bias) and not power_ok(chi2, 0.02)
    assert power_ok(stats.z_test("y", 0.0, 0.001, 1.0), 0.02)


def test_chi_square_power_is_shown_by_simulation():
    from scipy import stats as st

    from gi_pathtracer.selftest import power

    rng = np.random.default_rng(5)
    u = power.half_heavier(200_000, 0.1, rng)
    assert abs((u < 0.5).mean() - 1.1 / 2.1) < 4 * np.sqrt(0.25 / u.size)  # density 1.1 : 1
    a, b = power.joint_half_heavier(200_000, 0.1, rng)
    assert abs(((a < 0.5) == (b < 0.5)).mean() - 1.1 / 2.1) < 4 * np.sqrt(0.25 / a.size)
    assert abs((b < 0.5).mean() - 0.5) < 4 * np.sqrt(0.25 / b.size)  # the marginals stay uniform

    def p(x):
        return float(st.chisquare(np.histogram(x, bins=16, range=(0, 1))[0]).pvalue)

    size, rate = power.detectable(p, lambda s, g: power.half_heavier(20_000, s, g), 1)
    assert size in power.SIZES and rate >= 0.9
    # the next smaller size is detected less often than 90 %: the stated size is the smallest
    smaller = power.SIZES[power.SIZES.index(size) - 1]
    level = stats.sidak(stats.FAMILY_ALPHA, 1)
    hits = np.mean([p(power.half_heavier(20_000, smaller, rng)) < level for _ in range(200)])
    assert hits < 0.9, (size, hits)
