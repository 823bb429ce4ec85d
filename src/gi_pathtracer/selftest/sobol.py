"""The Sobol' sampler (``--sampler sobol``): its points are what they claim, and the estimator
stays unbiased with them.

Randomized quasi-Monte Carlo samples of one pixel are *not* independent (that is the point: they
are stratified), so a per-sample standard error means nothing there. The unbiasedness checks
therefore use R independent scramblings (seeds): each replicate's mean is one unbiased,
independent estimate, and Student's t-test of the R means against the closed form is exact.
"""

from __future__ import annotations

import numpy as np

from .. import stats
from ..sampling import Purpose, light_sample_index, path_ids, stream_key
from ..sobol import SobolSampler, sobol_2d
from .estimator import furnace_value
from .lights import area_light_truths
from .power import detectable, half_heavier, joint_half_heavier, with_power
from .registry import check, exact
from .samplers import _chi2_joint, _chi2_uniform
from .scenes import box_enclosure, ceiling_lamp, plane_scene, samples_along, sphere_directions

REPLICATES = 2048  # 512 x 16 paths were too few for t at the 1e-5 tails (tests/test_stats_tails.py)
PATHS = 16  # per replicate: sample indices 0..15 of one pixel


def _is_net(u: np.ndarray, k: int) -> bool:
    """Is the set of 2^k points `u` (2^k, 2) a (0, k, 2)-net: one point in every elementary box
    of area 2^-k (every split of the k bits between the two axes)?"""
    for a in range(k + 1):
        cx = np.floor(u[:, 0] * (1 << a)).astype(np.int64)
        cy = np.floor(u[:, 1] * (1 << (k - a))).astype(np.int64)
        if np.unique(cx * (1 << (k - a)) + cy).size != 1 << k:
            return False
    return True


@check(
    "sampler: Sobol' points (--sampler sobol)",
    "both",
    "exact: scipy.stats.qmc.Sobol's points (Joe-Kuo); (0, m, 2)-nets per pixel and dimension; chi-square",
    max_bias=0.15,  # the chi-square across 50,000 pixels: a density 15 % off on one half (simulated)
)
def sobol_points():
    from scipy.stats import qmc

    out = []
    i = np.arange(1 << 12, dtype=np.uint32)
    ref = qmc.Sobol(2, scramble=False, bits=32).random_base2(12)  # Gray-code order
    out.append(
        exact("unscrambled points equal scipy's", float(np.array_equal(sobol_2d(i ^ (i >> 1)), ref)), 1.0)
    )
    s = SobolSampler(11)
    nets, total = 0, 0
    for pixel in (0, 7, 40_001):
        for k in (1, 3, 5, 8):
            pid = path_ids(np.full(1 << k, pixel), np.arange(1 << k))
            u = s.uniform(pid, stream_key(2, Purpose.BSDF), 3).astype(np.float64)
            # dims 0-1 a 2D net, dim 2 (the next pair's first coordinate) a 1D one
            nets += _is_net(u[:, :2], k) + (np.unique(np.floor(u[:, 2] * (1 << k))).size == 1 << k)
            total += 2
            # one vertex's 4 light samples are a net, and so are all 2^k x 4 of the pixel
            keys = stream_key(1, Purpose.LIGHT, light_sample_index(0, np.arange(4)))
            lu = s.uniform_samples(pid, keys, 2).astype(np.float64)
            nets += _is_net(lu, k + 2) + all(_is_net(lu[4 * j : 4 * j + 4], 2) for j in range(1 << k))
            total += 2
    out.append(exact("every pixel's first 2^k samples are (0, k, 2)-nets", nets / total, 1.0))
    pid = path_ids(np.arange(50_000), np.full(50_000, 5))
    one = s.uniform(pid, stream_key(0, Purpose.LIGHT, 3), 2)
    out.append(
        exact(
            "a set of one equals uniform()",
            float(np.array_equal(one, s.uniform_samples(pid, [stream_key(0, Purpose.LIGHT, 3)], 2))),
            1.0,
        )
    )
    # across pixels the points are independent uniforms: each dimension, and pairs of dimensions
    u = s.uniform(pid, stream_key(1, Purpose.BSDF), 3)
    v = s.uniform(pid, stream_key(1, Purpose.RR), 1)[:, 0]
    p = [_chi2_uniform(u[:, d]) for d in range(3)]
    p += [_chi2_joint(a, b) for a, b in ((u[:, 0], u[:, 1]), (u[:, 0], u[:, 2]), (u[:, 1], v))]
    r = stats.from_p_values("uniform and independent across pixels", p)
    n = pid.size
    one = detectable(_chi2_uniform, lambda size, rng: half_heavier(n, size, rng), len(p))
    two = detectable(lambda ab: _chi2_joint(*ab), lambda size, rng: joint_half_heavier(n, size, rng), len(p))
    out.append(with_power(r, *max(one, two)))  # the weaker of the two kinds of comparison
    return out


def _replicates(scene, origin, dirs: np.ndarray | None, mode: str, seed: int, **settings) -> np.ndarray:
    """(REPLICATES, 3) replicate means of PATHS Sobol' paths each. Replicate r is pixel r: its
    own scrambling, so the replicates are independent. `dirs`: the paths' directions (None:
    random ones). Few paths per replicate keep the quasi-Monte Carlo error (1e-5 to 1e-2 here)
    far above float32's 1e-7, so the t-test sees the estimator, not the rounding."""
    n = REPLICATES * PATHS
    if dirs is None:
        dirs = sphere_directions(n, seed)
    pid = path_ids(np.repeat(np.arange(REPLICATES), PATHS), np.tile(np.arange(PATHS), REPLICATES))
    L = samples_along(scene, origin, dirs, n, seed, mode=mode, sampler="sobol", path_id=pid, **settings)
    return L.reshape(REPLICATES, PATHS, 3).mean(axis=1)


@check(
    "sampler: Sobol' is unbiased (furnace and area light, both modes)",
    "both",
    "closed forms (Le sum a^k; form factor; CS184's quadrature): t-test of 2048 scramblings' means",
)
def sobol_unbiased():
    a, Le = 0.5, 1.0
    out = []
    furnace = box_enclosure(a, Le)
    for mode, hemi, mis in (("cs184", True, False), ("physical", False, True)):
        for m in (1, 2, 5):
            reps = _replicates(
                furnace,
                np.zeros(3),
                None,
                mode,
                50 * m,
                max_depth=m,
                light_samples=2,
                hemisphere=hemi,
                mis=mis,
            )
            what = "-H" if hemi else "MIS"
            out.append(
                stats.replicates_against_value(f"Sobol' furnace {mode} {what} m={m}", reps, furnace_value(m))
            )
    # a floor under a rectangular lamp: the -l 4 light samples of a vertex are one stratified set
    Le, h, wx, wz, albedo = 10.0, 1.5, 0.6, 0.8, 0.5
    scene = plane_scene(ceiling_lamp(Le, h, wx, wz), albedo)
    origin = np.array([0.3, 0.6, 1.0])
    view = -origin / np.linalg.norm(origin)
    physical, cs184 = area_light_truths(Le, h, wx, wz, albedo)
    for label, kw in (("light sampling", {}), ("MIS", {"mis": True})):
        reps = _replicates(scene, origin, view, "physical", 7, max_depth=1, light_samples=4, **kw)
        out.append(
            stats.replicates_against_value(f"Sobol' area light, physical, {label}, -l 4", reps, physical)
        )
    reps = _replicates(scene, origin, view, "cs184", 8, max_depth=1, light_samples=4)
    out.append(stats.replicates_against_value("Sobol' area light, cs184, light sampling, -l 4", reps, cs184))
    return out
