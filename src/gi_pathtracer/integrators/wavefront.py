"""The wavefront integrator: `recursive.py`'s estimator over whole batches of paths.

The recursion is unrolled into a loop over the remaining depth. The live paths of a batch travel
as one `PathState` (their batch index, path id, current hit, incoming direction and
`throughput`, the product of ``f cos / (pdf p_continue)`` so far). Each step,
`at_least_one_bounce_radiance`, shades all live paths at once, in the recursion's order: emitter
sampling (every shadow ray of every light in one `occluded` call), BSDF sampling, the
Russian-roulette mask, one `intersect` call for all continuing rays, and compaction of the live
set (`PathState.take`). Read it side by side with `RecursiveIntegrator.at_least_one_bounce_radiance`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import bsdfs
from ..accel import Hits
from ..sampling import UNIFORM_HEMISPHERE_PDF, Purpose, light_sample_index, stream_key, uniform_hemisphere
from ..vec import channel_sum, dot, repeat_rows, scale, take
from .common import (
    Context,
    ShadingPoint,
    continuation_probability,
    on_viewer_side,
    power_heuristic,
    shading_point,
    shadow_ray,
    zero_bounce_radiance,
)


@dataclass
class PathState:
    """The live paths of a batch at one depth (all at their current hit)."""

    index: np.ndarray  # (K,) position in the batch: where the path's radiance is added
    path_id: np.ndarray  # (K,) uint64: names the camera sample; all its random numbers derive from it
    isect: Hits  # (K) the current hit
    d: np.ndarray  # (K, 3) world direction of the ray that arrived there
    throughput: np.ndarray  # (K, 3) product of f cos / (pdf p_continue) along the path so far
    depth: int  # remaining bounces (the recursion's ray depth), the same for every live path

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
            self.depth,
        )


class WavefrontIntegrator:
    """The batched path tracer."""

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx
        self.max_ray_depth = ctx.max_ray_depth

    def Li(
        self, origins: np.ndarray, dirs: np.ndarray, path_ids: np.ndarray, first_hit: dict | None = None
    ) -> np.ndarray:
        """Radiance of each camera ray, (N, 3) float32: `est_radiance_global_illumination`.
        `first_hit`, when given, receives the camera rays' intersections (``"isect"``), from
        which the AOVs are read without tracing the camera rays again."""
        ctx = self.ctx
        m = self.max_ray_depth
        n = origins.shape[0]
        L = np.zeros((3, n), np.float32)  # per channel: adding rows at indices is then three fast 1-D ops
        isect = ctx.accel.intersect(origins, dirs, ctx.znear, ctx.zfar)
        if first_hit is not None:
            first_hit["isect"] = isect
        miss = ~isect.hit
        if np.any(miss) and (ctx.accumulate_bounces or m == 0):  # the sky seen directly: zero bounces
            add_rows(L, np.nonzero(miss)[0], ctx.lights.camera_background(take(dirs, miss)))

        live = np.nonzero(isect.hit)[0]
        state = PathState(
            live,
            path_ids[live],
            isect.take(live),
            take(dirs, live),
            np.ones((live.size, 3), np.float32),
            depth=m,
        )
        self.est_radiance_global_illumination(state, L)
        return np.ascontiguousarray(L.T)

    def est_radiance_global_illumination(self, state: PathState, L: np.ndarray) -> None:
        """Adds the light of the camera rays' hits `state` to `L` (3, N): their emission
        (zero bounces) and then, vertex by vertex, `at_least_one_bounce_radiance`."""
        if self.ctx.accumulate_bounces or self.max_ray_depth == 0:
            add_rows(L, state.index, self.zero_bounce_radiance(state.isect, state.d))
        while state.depth > 0 and len(state):
            state = self.at_least_one_bounce_radiance(state, L)

    def at_least_one_bounce_radiance(self, state: PathState, L: np.ndarray) -> PathState:
        """One vertex of every live path: adds the light found there (times each path's
        throughput) to `L` (3, N) and returns the paths that go on, at their next hit.

        The recursion returns ``L_out + weight * L_next / p_continue``; here ``L_next`` of the
        next call is added with the next vertex's throughput, which already holds
        ``weight / p_continue``.
        """
        ctx = self.ctx
        mats = ctx.scene.materials
        sp = shading_point(
            state.isect, state.d, ctx.mode, mats, state.path_id, self.max_ray_depth - state.depth
        )
        is_delta = bsdfs.is_delta(mats, sp.isect.material)
        last_bounce = state.depth == 1  # -o 0 keeps only light that made exactly max_ray_depth bounces
        count_here = ctx.accumulate_bounces or last_bounce

        # -- emitter sampling: direct light, except at delta vertices
        if count_here:
            lit = np.nonzero(~is_delta)[0]
            if lit.size:
                add_rows(
                    L, state.index[lit], take(state.throughput, lit) * self.one_bounce_radiance(sp.take(lit))
                )

        # -- BSDF sampling
        u = ctx.sampler.uniform(sp.path_id, stream_key(sp.bounce, Purpose.BSDF), bsdfs.SAMPLE_DIMS)
        w_in, pdf, f = bsdfs.sample_f(mats, sp.isect.material, sp.wo, u, exact=ctx.mode.physical)
        cos_theta = np.abs(w_in[:, 2])
        ok = (pdf > 0) & (channel_sum(f) > 0)  # f >= 0
        ok &= on_viewer_side(ctx, sp.ng, w_in, sp.isect.material, frame=sp.frame)  # not through it
        weight = scale(
            f, np.where(ok, self.bsdf_sample_weight(cos_theta, np.where(ok, pdf, 1)), 0).astype(np.float32)
        )

        # -- Russian roulette, with the forced first bounce of the camera ray's hit (spec 5.5)
        forced = ctx.forced_first_bounce and self.max_ray_depth > 1 and state.depth == self.max_ray_depth
        if forced:
            p_continue = np.ones(len(state), np.float32)
            survive = ok
        else:
            p_continue = continuation_probability(ctx.rr, f, weight, state.throughput)
            u_rr = ctx.sampler.uniform(sp.path_id, stream_key(sp.bounce, Purpose.RR), 1)[:, 0]
            survive = ok & (u_rr < p_continue)
        if last_bounce and not ctx.mis:
            survive &= is_delta  # the next vertex would have depth 0: it adds nothing unless we are delta

        # -- next intersection
        keep = np.nonzero(survive)[0]
        if keep.size == 0:
            return state.take(keep)
        wi = sp.frame.take(keep).to_world(take(w_in, keep))
        throughput = scale(
            take(state.throughput, keep) * take(weight, keep), self.roulette_weight(p_continue[keep])
        )
        p_prev, bsdf_pdf = take(sp.isect.p, keep), pdf[keep]
        origin = ctx.accel.spawn(p_prev, take(sp.ng, keep), wi)
        index, path_id, is_delta = state.index[keep], state.path_id[keep], is_delta[keep]
        next_isect = self.trace_bounce(origin, wi, sp, keep)

        # -- light the BSDF sample found (the recursion adds these to L_next at this vertex)
        if count_here and ctx.mis and not np.all(is_delta):
            # MIS: emission that light sampling could also have found, weighted against it.
            nd = np.nonzero(~is_delta)[0]
            Le = self.mis_emission(next_isect.take(nd), take(p_prev, nd), take(wi, nd), bsdf_pdf[nd])
            add_rows(L, index[nd], take(throughput, nd) * Le)
        if count_here and np.any(is_delta):
            # After a delta bounce the next hit's emission (or the sky) is this path's light. The
            # recursion adds it here too, but only once the next call has returned
            # (`L_next + zero_bounce_radiance(next_ray, next_isect)`); the wavefront adds it now,
            # before the next vertex is shaded, with the throughput that reaches that hit. The
            # terms are the same; only the order of the float additions differs.
            dl = np.nonzero(is_delta)[0]
            hit_dl = next_isect.hit[dl]
            Le = np.zeros((dl.size, 3), np.float32)
            if np.any(hit_dl):
                Le[hit_dl] = self.zero_bounce_radiance(next_isect.take(dl[hit_dl]), wi[dl[hit_dl]])
            if np.any(~hit_dl):
                Le[~hit_dl] = ctx.lights.escaped(wi[dl[~hit_dl]])
            add_rows(L, index[dl], take(throughput, dl) * Le)

        # -- compaction: rays that missed everything leave the wavefront
        following = PathState(index, path_id, next_isect, wi, throughput, state.depth - 1)
        return following.take(np.nonzero(next_isect.hit)[0])

    # ------------------------------------------------------------------------------------------
    def mis_emission(self, hit: Hits, p_prev: np.ndarray, wi: np.ndarray, bsdf_pdf: np.ndarray) -> np.ndarray:
        """Emission reached by BSDF-sampled rays, times the power-heuristic weight against the
        light sampler that could have produced the same direction."""
        ctx = self.ctx
        n = len(hit)
        Le = np.zeros((n, 3), np.float32)
        h = np.nonzero(hit.hit)[0]
        light = ctx.lights.prim_light[hit.prim[h]]
        h, light = h[light >= 0], light[light >= 0]  # only a light's own geometry emits (physical mode)
        if h.size:
            emitted = zero_bounce_radiance(ctx, hit.take(h), take(wi, h))
            for i in np.unique(light):
                sel = np.nonzero(light == i)[0]
                hs = h[sel]
                p_light = ctx.lights.pdf_hit(
                    int(i), take(p_prev, hs), take(hit.p, hs), take(hit.ng, hs), take(wi, hs)
                )
                w = power_heuristic(1, bsdf_pdf[hs], ctx.lights.n_samples(int(i), ctx.ns_area_light), p_light)
                Le[hs] = scale(take(emitted, sel), w)
        miss = np.nonzero(~hit.hit)[0]
        if miss.size:
            for i, radiance in ctx.lights.escaped_by_light(wi[miss]):
                p_light = ctx.lights.pdf_escaped(i, wi[miss])
                w = power_heuristic(1, bsdf_pdf[miss], ctx.lights.n_samples(i, ctx.ns_area_light), p_light)
                Le[miss] += radiance * w[:, None]
        return Le

    def zero_bounce_radiance(self, isect: Hits, d: np.ndarray) -> np.ndarray:
        return zero_bounce_radiance(self.ctx, isect, d)

    def one_bounce_radiance(self, sp: ShadingPoint) -> np.ndarray:
        if self.ctx.direct_hemisphere_sample:
            return self.estimate_direct_lighting_hemisphere(sp)
        return self.estimate_direct_lighting_importance(sp)

    def estimate_direct_lighting_hemisphere(self, sp: ShadingPoint) -> np.ndarray:
        """Uniform hemisphere samples (N per point, contiguous); each counts what it hits."""
        ctx = self.ctx
        k = len(sp)
        num_samples = ctx.mode.hemisphere_sample_count(len(ctx.lights), ctx.ns_area_light)
        if num_samples == 0:
            return np.zeros((k, 3), np.float32)
        # the point's num_samples directions: one set (a low-discrepancy sampler stratifies it)
        stream = stream_key(sp.bounce, Purpose.HEMISPHERE, np.arange(num_samples))
        u = ctx.sampler.uniform_samples(sp.path_id, stream, 2)
        w_in = uniform_hemisphere(u)
        wi = sp.frame.repeat(num_samples).to_world(w_in)
        origin = ctx.accel.spawn(repeat_rows(sp.isect.p, num_samples), repeat_rows(sp.ng, num_samples), wi)
        light_hit = ctx.accel.intersect(origin, wi)
        Le = np.zeros((k * num_samples, 3), np.float32)
        h = light_hit.hit
        if np.any(h):
            Le[h] = zero_bounce_radiance(ctx, light_hit.take(h), wi[h])
        if np.any(~h):
            Le[~h] = ctx.lights.escaped(wi[~h])
        Le[~on_viewer_side(ctx, repeat_rows(sp.ng, num_samples), wi)] = 0
        weighted = Le * self.hemisphere_sample_weight(w_in[:, 2], num_samples)[:, None]
        return self._apply_f(sp, wi, weighted, num_samples)

    def estimate_direct_lighting_importance(self, sp: ShadingPoint) -> np.ndarray:
        """All lights x all their samples for all points; one `occluded` call for every shadow ray.

        A point's n samples of a light are contiguous, so per-point data is repeated (not
        gathered) and per-point sums are reshapes. Only samples that can contribute get a
        shadow ray (often half of them do not: points facing away, lights seen from behind).
        """
        ctx = self.ctx
        k = len(sp)
        L_out = np.zeros((k, 3), np.float32)
        pending = []  # (light's n, its weighted samples, wi, their shadow rays' samples, first ray)
        origins, dirs, t_maxs, near = [], [], [], []
        n_rays = 0
        for i in range(len(ctx.lights)):
            if not ctx.lights.emits(i):
                continue
            n = ctx.lights.n_samples(i, ctx.ns_area_light)
            stream = stream_key(sp.bounce, Purpose.LIGHT, light_sample_index(i, np.arange(n)))
            u = ctx.sampler.uniform_samples(sp.path_id, stream, ctx.lights.dims(i))
            p = repeat_rows(sp.isect.p, n)
            Li, wi, dist, pdf = ctx.lights.sample_L(i, p, u)
            cos_theta = dot(wi, repeat_rows(sp.frame.z, n))
            valid = (cos_theta > 0) & (channel_sum(Li) > 0) & (pdf > 0)  # CS184 skips wi.z < 0
            valid &= on_viewer_side(ctx, repeat_rows(sp.ng, n), wi)
            if not np.any(valid):
                continue
            weighted = scale(
                Li,
                np.where(valid, self.light_sample_weight(cos_theta, np.where(valid, pdf, 1), n), 0).astype(
                    np.float32
                ),
            )
            if ctx.mis and not ctx.lights.lights[i].is_delta:  # BSDF sampling could find it too
                bsdf_pdf = bsdfs.pdf(ctx.scene.materials, *per_sample(sp, wi, n))
                weighted = scale(
                    weighted, np.where(valid, power_heuristic(n, np.where(valid, pdf, 1), 1, bsdf_pdf), 0)
                )
            idx = np.nonzero(valid)[0]
            point = idx // n  # sample idx belongs to point idx // n
            if idx.size == valid.size:  # every sample gets a ray (often): no gathers
                o, dd, t_max = self.shadow_ray(p, repeat_rows(sp.ng, n), wi, dist)
            else:
                o, dd, t_max = self.shadow_ray(
                    np.take(p, idx, axis=0),
                    np.take(sp.ng, point, axis=0),
                    np.take(wi, idx, axis=0),
                    np.take(dist, idx),
                )
            origins.append(o)
            dirs.append(dd)
            t_maxs.append(t_max)
            near.append(self.spheres_near(sp, i, n, None if idx.size == valid.size else point))
            pending.append((n, weighted, wi, idx, n_rays))
            n_rays += idx.size
        if not pending:
            return L_out
        # the per-point sphere cull, if every light had one (else every ray is tested)
        culled = None if any(c is None for c in near) else np.concatenate(near, axis=1)
        if len(pending) == 1:  # the common case: one sampled light, nothing to concatenate
            blocked = ctx.accel.occluded(origins[0], dirs[0], t_maxs[0], sphere_candidates=culled)
        else:
            blocked = ctx.accel.occluded(
                np.concatenate(origins),
                np.concatenate(dirs),
                np.concatenate(t_maxs),
                sphere_candidates=culled,
            )
        for n, weighted, wi, idx, start in pending:
            weighted[idx[blocked[start : start + idx.size]]] = 0
            L_out += self._apply_f(sp, wi, weighted, n)
        return L_out

    # -- the factors of each estimate, one method each: they are the terms of the estimator's
    # formulas, and `gi_pathtracer.check.mistakes` overrides them to model common slips
    def light_sample_weight(self, cos_theta: np.ndarray, pdf: np.ndarray, n: int) -> np.ndarray:
        """Weight of one of the n light samples of a point: ``cos(theta) / (n pdf)`` (times Li and f)."""
        return cos_theta / (n * pdf)

    def hemisphere_sample_weight(self, cos_theta: np.ndarray, n: int) -> np.ndarray:
        """Weight of one of n uniform hemisphere samples: ``cos(theta) / (n / (2 pi))``."""
        return cos_theta / (n * UNIFORM_HEMISPHERE_PDF)

    def bsdf_sample_weight(self, cos_theta: np.ndarray, pdf: np.ndarray) -> np.ndarray:
        """Weight of the BSDF-sampled direction: ``|cos(theta)| / pdf`` (times f)."""
        return cos_theta / pdf

    def roulette_weight(self, p_continue: np.ndarray) -> np.ndarray:
        """What a path that survived Russian roulette is multiplied by: ``1 / p_continue``."""
        return 1 / p_continue

    def shadow_ray(self, p: np.ndarray, ng: np.ndarray, wi: np.ndarray, dist: np.ndarray):
        """Shadow rays toward light samples (`common.shadow_ray`): pushed off the surface and
        stopped short of the light."""
        return shadow_ray(self.ctx, p, ng, wi, dist)

    def spheres_near(self, sp: ShadingPoint, i: int, n: int, point: np.ndarray | None) -> np.ndarray | None:
        """(S, M) bool: the spheres that may block the shadow rays toward light `i` from the
        points `point` of `sp` (None: each point's n samples all have rays), culled once per
        point; None where there is nothing to cull (no spheres) or no cull (lights at infinity,
        one ray per point): `occluded` then tests every ray."""
        accel = self.ctx.accel
        bounds = self.ctx.lights.bounds(i)
        if not accel.sphere_radius.size or bounds is None or n == 1:  # (the cull pays with several rays)
            return None
        near = accel.spheres_near_segments(sp.isect.p, *bounds)
        if point is None:  # each point's column n times (np.repeat would hold the GIL)
            return np.broadcast_to(near[:, :, None], (*near.shape, n)).reshape(near.shape[0], -1)
        return np.take(near, point, axis=1)

    def trace_bounce(self, origin: np.ndarray, wi: np.ndarray, sp: ShadingPoint, keep: np.ndarray) -> Hits:
        """The next hits of the bounce rays leaving the points `keep` of `sp`: a new ray, from
        the pushed-off origin with ``max_t`` infinite (spec 5.5, step 6)."""
        return self.ctx.accel.intersect(origin, wi)

    def _apply_f(self, sp: ShadingPoint, wi: np.ndarray, weighted: np.ndarray, n: int) -> np.ndarray:
        """Sum over each point's n contiguous samples of ``f(wo, wi) x weighted``.

        For BSDFs whose f ignores the directions (diffuse, emission) f factors out of the sum.
        """
        k = len(sp)
        mats = self.ctx.scene.materials
        if bsdfs.direction_independent(mats, sp.isect.material):
            return bsdfs.f(mats, sp.isect.material, None, None) * per_point_sum(weighted, k, n)
        f = bsdfs.f(mats, *per_sample(sp, wi, n), exact=self.ctx.mode.physical)
        return per_point_sum(f * weighted, k, n)


def per_sample(sp: ShadingPoint, wi: np.ndarray, n: int):
    """(material, wo, wi in the local frame) of each of the n contiguous samples of every point,
    from the points' material, frame and wo and per-sample world wi."""
    if n == 1:
        return sp.isect.material, sp.wo, sp.frame.to_local(wi)
    rep = repeat_rows(np.arange(len(sp)), n)
    return sp.isect.material[rep], take(sp.wo, rep), sp.frame.take(rep).to_local(wi)


def add_rows(L: np.ndarray, idx: np.ndarray, x: np.ndarray) -> None:
    """``L[:, idx] += x.T`` for distinct indices `idx` (live paths are distinct, so no add.at),
    channel by channel: 1-D fancy indexing is several times faster than on (N, 3) rows."""
    for c in range(3):
        L[c, idx] += x[:, c]


def per_point_sum(x: np.ndarray, k: int, n: int) -> np.ndarray:
    """(k, 3) sums of the n contiguous rows of each of k points in `x` (k n, 3).

    einsum, not ``reshape(k, n, 3).sum(axis=1)``, which NumPy runs several times slower
    (benchmarks/numpy_idioms.py).
    """
    if n == 1:
        return x
    return np.einsum("knc->kc", x.reshape(k, n, 3))
