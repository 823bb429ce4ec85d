"""The wavefront walk: `recursive.py`'s estimator over whole batches of paths.

The recursion is unrolled into a loop over the bounce index. The live paths of a batch travel
as one `PathState` (their batch index, path id, current hit, incoming direction and
`throughput`, the product of ``f cos / (pdf p_continue)`` so far). Each step,
`at_least_one_bounce_step`, shades all live paths at once, in the recursion's order and with
the same terms (`terms.EstimatorTerms`): emitter sampling (every shadow ray of every light in
one `occluded` call), BSDF sampling, the Russian-roulette mask, one `intersect` call for all
continuing rays, the light they find on arrival, and compaction of the live set
(`PathState.take`). Read it side by side with `RecursiveIntegrator.at_least_one_bounce_radiance`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import bsdfs, kernels
from ..accel import Hits
from ..vec import rows_where, scale, take
from .common import shading_point
from .terms import EstimatorTerms


@dataclass
class PathState:
    """The live paths of a batch at one vertex (all at their current hit)."""

    index: np.ndarray  # (K,) position in the batch: where the path's radiance is added
    path_id: np.ndarray  # (K,) uint64: names the camera sample; all its random numbers derive from it
    isect: Hits  # (K) the current hit
    d: np.ndarray  # (K, 3) world direction of the ray that arrived there
    throughput: np.ndarray  # (K, 3) product of f cos / (pdf p_continue) along the path so far
    bounce: int  # bounces made before this vertex (0: the camera ray's hit), the same for all

    def __len__(self) -> int:
        return self.index.size

    def take(self, idx: np.ndarray) -> PathState:
        """The paths `idx` (compaction: paths that ended leave the wavefront)."""
        return PathState(
            self.index[idx],
            self.path_id[idx],
            self.isect.take(idx),
            take(self.d, idx),
            take(self.throughput, idx),
            self.bounce,
        )


class WavefrontIntegrator(EstimatorTerms):
    """The batched path tracer."""

    def Li(
        self, origins: np.ndarray, dirs: np.ndarray, path_ids: np.ndarray, first_hit: dict | None = None
    ) -> np.ndarray:
        """Radiance of each camera ray, (N, 3) float32: CS184's ``est_radiance_global_illumination``
        over a batch. `first_hit`, when given, receives the camera rays' intersections
        (``"isect"``), from which the AOVs are read without tracing the camera rays again."""
        ctx = self.ctx
        n = origins.shape[0]
        L = np.zeros((3, n), np.float32)  # per channel: adding rows at indices is then three fast 1-D ops
        isect = self.trace_camera(origins, dirs)
        if first_hit is not None:
            first_hit["isect"] = isect
        miss = ~isect.hit
        if np.any(miss) and ctx.keeps(0):  # the sky seen directly: zero bounces
            add_rows(L, np.nonzero(miss)[0], self.camera_miss_radiance(take(dirs, miss)))

        live = np.nonzero(isect.hit)[0]
        paths = PathState(
            live,
            path_ids[live],
            isect.take(live),
            take(dirs, live),
            np.ones((live.size, 3), np.float32),
            bounce=0,
        )
        if ctx.keeps(0):  # the hits' emission: zero bounces
            add_rows(L, paths.index, self.emitted_toward_camera(paths.isect, paths.d))
        while paths.bounce < ctx.max_depth and len(paths):  # at_least_one_bounce_radiance, unrolled
            paths = self.at_least_one_bounce_step(paths, L)
        return np.ascontiguousarray(L.T)

    def at_least_one_bounce_step(self, paths: PathState, L: np.ndarray) -> PathState:
        """One vertex of every live path: adds the light found there (times each path's
        throughput) to `L` (3, N) and returns the paths that go on, at their next hit.

        The recursion returns ``L_out + weight * L_next / p_continue``; here ``L_next`` of the
        next vertex is added with the next vertex's throughput, which already holds
        ``weight / p_continue``.
        """
        ctx = self.ctx
        sp = shading_point(paths.isect, paths.d, ctx.mode, ctx.scene.materials, paths.path_id, paths.bounce)
        is_delta = bsdfs.is_delta(ctx.scene.materials, sp.isect.material)
        count_here = ctx.keeps(sp.bounce + 1)  # light leaving this vertex has made bounce + 1 bounces

        # -- emitter sampling: direct light, except at delta vertices
        if count_here:
            lit, n_lit = rows_where(~is_delta)
            if n_lit:
                add_rows(
                    L, paths.index[lit], take(paths.throughput, lit) * self.one_bounce_radiance(sp.take(lit))
                )

        # -- BSDF sampling
        w_in, pdf, f, weight, ok = self.sample_bsdf(sp)

        # -- Russian roulette, with the forced first bounce of the camera ray's hit (spec 5.5)
        p_continue, survive = self.russian_roulette(sp, f, weight, paths.throughput, ok)
        survive &= self.continues(sp, is_delta)

        # -- next intersection
        keep = np.nonzero(survive)[0]
        if keep.size == 0:
            return paths.take(keep)
        wi = sp.frame.take(keep).to_world(take(w_in, keep))
        throughput = scale(
            take(paths.throughput, keep) * take(weight, keep), self.roulette_weight(p_continue[keep])
        )
        p_prev = take(sp.isect.p, keep)
        origin = ctx.accel.spawn(p_prev, take(sp.ng, keep), wi)
        next_isect = self.trace_bounce(origin, wi, sp, keep)

        # -- the light the BSDF sample found on arrival (the recursion adds it to L_next here).
        # After a delta bounce the recursion adds it only once the next call has returned
        # (`L_next + Le`); the wavefront adds it now, before the next vertex is shaded, with the
        # throughput that reaches that hit. The terms are the same; only the order of the float
        # additions differs.
        index = paths.index[keep]
        if count_here:
            rows, Le = self.emission_on_arrival(next_isect, wi, is_delta[keep], p_prev, pdf[keep])
            if rows.size:
                add_rows(L, index[rows], take(throughput, rows) * Le)

        # -- compaction: rays that missed everything leave the wavefront
        following = PathState(index, paths.path_id[keep], next_isect, wi, throughput, sp.bounce + 1)
        return following.take(np.nonzero(next_isect.hit)[0])


def add_rows(L: np.ndarray, idx: np.ndarray, x: np.ndarray) -> None:
    """``L[:, idx] += x.T`` for distinct indices `idx` (live paths are distinct, so no add.at),
    channel by channel: 1-D fancy indexing is several times faster than on (N, 3) rows (or all
    three in one pass by `kernels.add_rows`: the same additions)."""
    if (
        kernels.ENABLED
        and idx.size >= kernels.MIN_ROWS
        and idx.dtype == np.int64
        and x.dtype == L.dtype == np.float32
        and x.shape == (idx.size, 3)
        and x.flags.c_contiguous
        and L.flags.c_contiguous
    ):
        if not kernels.add_rows(L, idx, x):
            raise IndexError(f"index out of bounds for axis 1 with size {L.shape[1]}")
        return
    for c in range(3):
        L[c, idx] += x[:, c]
