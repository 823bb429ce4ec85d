"""The random numbers: each dimension of every stream is uniform, and streams are independent
across purposes, bounces, light-sample indices, dimensions, neighbouring paths and seeds
(chi-square of histograms and of 2-D joint histograms, and Pearson correlations)."""

from __future__ import annotations

import numpy as np

from .. import stats
from ..sampling import Purpose, Sampler, light_sample_index, stream_key
from .power import detectable, half_heavier, joint_half_heavier, with_power
from .registry import check

N = 200_000


def _chi2_uniform(u: np.ndarray, bins: int = 64) -> float:
    from scipy import stats as st

    return float(st.chisquare(np.histogram(u, bins=bins, range=(0, 1))[0]).pvalue)


def _chi2_joint(a: np.ndarray, b: np.ndarray, bins: int = 16) -> float:
    from scipy import stats as st

    return float(st.chisquare(np.histogram2d(a, b, bins=bins, range=((0, 1), (0, 1)))[0].ravel()).pvalue)


def _corr_p(a: np.ndarray, b: np.ndarray) -> float:
    from scipy import stats as st

    return float(st.pearsonr(a, b).pvalue)


@check(
    "sampler: uniform dimensions",
    "both",
    "chi-square of 64-bin histograms (scipy.stats)",
    max_bias=0.05,  # detects a density 5 % off on one half (simulated); 2 % would take 6x the samples
)
def sampler_uniformity():
    s = Sampler(7)
    pid = np.arange(N, dtype=np.uint64) * np.uint64(1 << 24) + np.uint64(3)
    p, labels = [], []
    for purpose in Purpose:
        for bounce in (0, 3):
            u = s.uniform(pid, stream_key(bounce, purpose, 1), 3)
            for d in range(3):
                p.append(_chi2_uniform(u[:, d]))
                labels.append(f"{purpose.name} bounce {bounce} dim {d}")
    r = stats.from_p_values("uniformity of every purpose, bounce and dimension", p, labels)
    return [with_power(r, *detectable(_chi2_uniform, lambda size, rng: half_heavier(N, size, rng), len(p)))]


@check(
    "sampler: independent streams",
    "both",
    "chi-square of 16 x 16 joint histograms and Pearson correlation",
    max_bias=0.07,  # the joint chi-square detects pairs 7 % likelier in the same half (simulated)
)
def sampler_independence():
    s = Sampler(7)
    pid = np.arange(N, dtype=np.uint64) * np.uint64(1 << 24)
    bsdf0 = s.uniform(pid, stream_key(0, Purpose.BSDF), 3)
    pairs = {
        "pixel vs BSDF": (s.uniform(pid, stream_key(0, Purpose.PIXEL), 2)[:, 0], bsdf0[:, 0]),
        "BSDF bounce 0 vs 1": (bsdf0[:, 0], s.uniform(pid, stream_key(1, Purpose.BSDF), 3)[:, 0]),
        "BSDF vs RR": (bsdf0[:, 1], s.uniform(pid, stream_key(0, Purpose.RR), 1)[:, 0]),
        "dimension 0 vs 1": (bsdf0[:, 0], bsdf0[:, 1]),
        "dimension 1 vs 2": (bsdf0[:, 1], bsdf0[:, 2]),
        "light sample 0 vs 1": tuple(
            s.uniform(pid, stream_key(0, Purpose.LIGHT, light_sample_index(0, k)), 2)[:, 0] for k in (0, 1)
        ),
        "light 0 vs light 1": tuple(
            s.uniform(pid, stream_key(0, Purpose.LIGHT, light_sample_index(i, 0)), 2)[:, 0] for i in (0, 1)
        ),
        "neighbouring samples of a pixel": (
            bsdf0[:-1, 0],
            s.uniform(pid[:-1] + np.uint64(1), stream_key(0, Purpose.BSDF), 3)[:, 0],
        ),
        "neighbouring pixels": (
            bsdf0[:-1, 0],
            s.uniform(pid[:-1] + np.uint64(1 << 24), stream_key(0, Purpose.BSDF), 3)[:, 0],
        ),
        "seed 7 vs 8": (bsdf0[:, 0], Sampler(8).uniform(pid, stream_key(0, Purpose.BSDF), 3)[:, 0]),
    }
    batched = s.uniform_samples(
        pid[:1000], stream_key(0, Purpose.LIGHT, light_sample_index(0, np.arange(4))), 2
    )
    single = s.uniform(
        np.repeat(pid[:1000], 4),
        stream_key(0, Purpose.LIGHT, np.tile(light_sample_index(0, np.arange(4)), 1000)),
        2,
    )
    p, labels = [], []
    for name, (a, b) in pairs.items():
        p += [_chi2_joint(a, b), _corr_p(a, b)]
        labels += [f"{name} (joint chi-square)", f"{name} (correlation)"]
    r = stats.from_p_values(
        "independence across purposes, bounces, indices, dimensions, paths and seeds", p, labels
    )
    draw = lambda size, rng: joint_half_heavier(N, size, rng)  # noqa: E731
    out = [with_power(r, *detectable(lambda ab: _chi2_joint(*ab), draw, len(p)))]
    from .registry import exact

    out.append(
        exact("uniform_samples equals uniform on repeated paths", float(np.array_equal(batched, single)), 1.0)
    )
    return out
