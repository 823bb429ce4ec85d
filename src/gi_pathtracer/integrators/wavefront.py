"""The wavefront integrator: `recursive.py`'s estimator over whole batches of paths.

The recursion is unrolled into a loop over the remaining depth. Each live path carries its
`throughput` (the product of ``f cos / (pdf p_continue)`` so far); each step shades all live paths
at once: direct lighting (every shadow ray of every light in one `occluded` call), a BSDF sample,
the Russian-roulette mask, one `intersect` call for all continuing rays, and compaction of the
live set. Step for step it is the recursive code; read the two side by side.
"""

from __future__ import annotations

import numpy as np

from .. import bsdfs
from ..sampling import Purpose, UNIFORM_HEMISPHERE_PDF, stream_key, uniform_hemisphere
from ..vec import channel_sum, dot, scale, take
from .common import Context, continuation_probability, power_heuristic, shading_frame, shadow_ray, zero_bounce_radiance


class WavefrontIntegrator:
    """The batched path tracer."""

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx
        self.max_ray_depth = ctx.max_ray_depth

    def Li(self, origins: np.ndarray, dirs: np.ndarray, path_ids: np.ndarray) -> np.ndarray:
        """Radiance of each camera ray, (N, 3) float32: `est_radiance_global_illumination`."""
        ctx = self.ctx
        m = self.max_ray_depth
        n = origins.shape[0]
        L = np.zeros((3, n), np.float32)  # per channel: adding rows at indices is then three fast 1-D ops
        isect = ctx.accel.intersect(origins, dirs, ctx.znear, ctx.zfar)
        miss = ~isect.hit
        if np.any(miss) and (ctx.accumulate_bounces or m == 0):  # the sky seen directly: zero bounces
            add_rows(L, np.nonzero(miss)[0], ctx.lights.camera_background(take(dirs, miss)))

        # Live paths: indices into the batch, with their hit, incoming direction and throughput.
        live = np.nonzero(isect.hit)[0]
        isect = isect.take(live)
        d = take(dirs, live)
        if ctx.accumulate_bounces or m == 0:
            add_rows(L, live, self.zero_bounce_radiance(isect, d))
        throughput = np.ones((live.size, 3), np.float32)

        # at_least_one_bounce_radiance, unrolled: `depth` is the remaining depth of the live rays.
        for depth in range(m, 0, -1):
            if live.size == 0:
                break
            bounce = m - depth
            pid = path_ids[live]
            frame, wo, ng = shading_frame(isect, d, ctx.mode, ctx.scene.materials)
            is_delta = bsdfs.is_delta(ctx.scene.materials, isect.material)
            last_bounce = depth == 1
            count_here = ctx.accumulate_bounces or last_bounce

            if count_here:
                lit = np.nonzero(~is_delta)[0]
                if lit.size:
                    L_direct = self.one_bounce_radiance(isect.take(lit), frame.take(lit), take(wo, lit), take(ng, lit),
                                                        pid[lit], bounce)
                    add_rows(L, live[lit], take(throughput, lit) * L_direct)

            u = ctx.sampler.uniform(pid, stream_key(bounce, Purpose.BSDF), bsdfs.SAMPLE_DIMS)
            w_in, pdf, f = bsdfs.sample_f(ctx.scene.materials, isect.material, wo, u, exact=ctx.mode.physical)
            cos_theta = np.abs(w_in[:, 2])
            ok = (pdf > 0) & (channel_sum(f) > 0)  # f >= 0
            weight = scale(f, np.where(ok, cos_theta / np.where(ok, pdf, 1), 0).astype(np.float32))

            # Russian roulette, with the forced first bounce of the camera ray's hit (spec 5.5).
            forced = ctx.forced_first_bounce and m > 1 and depth == m
            if forced:
                p_continue = np.ones(live.size, np.float32)
                survive = ok
            else:
                p_continue = continuation_probability(ctx.rr, f, weight, throughput)
                u_rr = ctx.sampler.uniform(pid, stream_key(bounce, Purpose.RR), 1)[:, 0]
                survive = ok & (u_rr < p_continue)
            if last_bounce and not ctx.mis:
                survive &= is_delta  # a depth-0 vertex adds nothing unless reached through a delta

            keep = np.nonzero(survive)[0]
            if keep.size == 0:
                break
            wi = frame.take(keep).to_world(take(w_in, keep))
            throughput = scale(take(throughput, keep) * take(weight, keep), 1 / p_continue[keep])
            p_prev, bsdf_pdf = take(isect.p, keep), pdf[keep]
            origin = ctx.accel.spawn(p_prev, take(ng, keep), wi)
            live, is_delta = live[keep], is_delta[keep]
            next_isect = ctx.accel.intersect(origin, wi)

            if count_here and ctx.mis and not np.all(is_delta):
                # MIS: the BSDF-sampled ray found light that light sampling could also have found.
                nd = np.nonzero(~is_delta)[0]
                Le = self.mis_emission(next_isect.take(nd), take(p_prev, nd), take(wi, nd), bsdf_pdf[nd])
                add_rows(L, live[nd], take(throughput, nd) * Le)

            if count_here and np.any(is_delta):
                # After a delta bounce the next hit's emission (or the sky) is this path's light.
                dl = np.nonzero(is_delta)[0]
                hit_dl = next_isect.hit[dl]
                Le = np.zeros((dl.size, 3), np.float32)
                if np.any(hit_dl):
                    Le[hit_dl] = self.zero_bounce_radiance(next_isect.take(dl[hit_dl]), wi[dl[hit_dl]])
                if np.any(~hit_dl):
                    Le[~hit_dl] = ctx.lights.escaped(wi[dl[~hit_dl]])
                add_rows(L, live[dl], take(throughput, dl) * Le)

            cont = np.nonzero(next_isect.hit)[0]  # compaction: missed rays leave the wavefront
            live, isect, d, throughput = live[cont], next_isect.take(cont), take(wi, cont), take(throughput, cont)
        return np.ascontiguousarray(L.T)

    # ------------------------------------------------------------------------------------------
    def mis_emission(self, hit, p_prev: np.ndarray, wi: np.ndarray, bsdf_pdf: np.ndarray) -> np.ndarray:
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
                p_light = ctx.lights.pdf_hit(int(i), take(p_prev, hs), take(hit.p, hs), take(hit.ng, hs), take(wi, hs))
                w = power_heuristic(1, bsdf_pdf[hs], ctx.lights.n_samples(int(i), ctx.ns_area_light), p_light)
                Le[hs] = scale(take(emitted, sel), w)
        miss = np.nonzero(~hit.hit)[0]
        if miss.size:
            for i, radiance in ctx.lights.escaped_by_light(wi[miss]):
                p_light = ctx.lights.pdf_escaped(i, wi[miss])
                w = power_heuristic(1, bsdf_pdf[miss], ctx.lights.n_samples(i, ctx.ns_area_light), p_light)
                Le[miss] += radiance * w[:, None]
        return Le

    def zero_bounce_radiance(self, isect, d: np.ndarray) -> np.ndarray:
        return zero_bounce_radiance(self.ctx, isect, d)

    def one_bounce_radiance(self, isect, frame, wo, ng, pid, bounce) -> np.ndarray:
        if self.ctx.direct_hemisphere_sample:
            return self.estimate_direct_lighting_hemisphere(isect, frame, wo, ng, pid, bounce)
        return self.estimate_direct_lighting_importance(isect, frame, wo, ng, pid, bounce)

    def estimate_direct_lighting_hemisphere(self, isect, frame, wo, ng, pid, bounce) -> np.ndarray:
        """Uniform hemisphere samples (N per point, contiguous); each counts what it hits."""
        ctx = self.ctx
        k = len(isect)
        num_samples = ctx.mode.hemisphere_sample_count(len(ctx.lights), ctx.ns_area_light)
        if num_samples == 0:
            return np.zeros((k, 3), np.float32)
        sample = np.tile(np.arange(num_samples), k)
        u = ctx.sampler.uniform(np.repeat(pid, num_samples), stream_key(bounce, Purpose.HEMISPHERE, sample), 2)
        w_in = uniform_hemisphere(u)
        wi = frame.repeat(num_samples).to_world(w_in)
        origin = ctx.accel.spawn(np.repeat(isect.p, num_samples, axis=0), np.repeat(ng, num_samples, axis=0), wi)
        light_hit = ctx.accel.intersect(origin, wi)
        Le = np.zeros((k * num_samples, 3), np.float32)
        h = light_hit.hit
        if np.any(h):
            Le[h] = zero_bounce_radiance(ctx, light_hit.take(h), wi[h])
        if np.any(~h):
            Le[~h] = ctx.lights.escaped(wi[~h])
        weighted = Le * (w_in[:, 2] / (num_samples * UNIFORM_HEMISPHERE_PDF))[:, None]
        return self._apply_f(isect, frame, wo, wi, weighted, num_samples)

    def estimate_direct_lighting_importance(self, isect, frame, wo, ng, pid, bounce) -> np.ndarray:
        """All lights x all their samples for all points; one `occluded` call for every shadow ray.

        A point's n samples of a light are contiguous, so per-point data is repeated (not
        gathered) and per-point sums are reshapes. Only samples that can contribute get a
        shadow ray (often half of them do not: points facing away, lights seen from behind).
        """
        ctx = self.ctx
        k = len(isect)
        L_out = np.zeros((k, 3), np.float32)
        pending = []  # (light's n, its weighted samples, wi, their shadow rays' samples, first ray)
        origins, dirs, t_maxs = [], [], []
        n_rays = 0
        for i in range(len(ctx.lights)):
            if not ctx.lights.emits(i):
                continue
            n = ctx.lights.n_samples(i, ctx.ns_area_light)
            u = ctx.sampler.uniform_samples(pid, stream_key(bounce, Purpose.LIGHT, i * 65536 + np.arange(n)),
                                            ctx.lights.dims(i))
            p = np.repeat(isect.p, n, axis=0)
            Li, wi, dist, pdf = ctx.lights.sample_L(i, p, u)
            cos_theta = dot(wi, np.repeat(frame.z, n, axis=0))
            valid = (cos_theta > 0) & (channel_sum(Li) > 0) & (pdf > 0)  # CS184 skips wi.z < 0
            if not np.any(valid):
                continue
            weighted = scale(Li, np.where(valid, cos_theta / (n * np.where(valid, pdf, 1)), 0).astype(np.float32))
            if ctx.mis and not ctx.lights.lights[i].is_delta:
                bsdf_pdf = bsdfs.pdf(ctx.scene.materials, *per_sample(isect, frame, wo, wi, n))
                weighted = scale(weighted, np.where(valid, power_heuristic(n, np.where(valid, pdf, 1), 1, bsdf_pdf), 0))
            idx = np.nonzero(valid)[0]
            point = idx // n  # sample idx belongs to point idx // n
            o, dd, t_max = shadow_ray(ctx, np.take(p, idx, axis=0), np.take(ng, point, axis=0),
                                      np.take(wi, idx, axis=0), np.take(dist, idx))
            origins.append(o)
            dirs.append(dd)
            t_maxs.append(t_max)
            pending.append((n, weighted, wi, idx, n_rays))
            n_rays += idx.size
        if not pending:
            return L_out
        if len(pending) == 1:  # the common case: one sampled light, nothing to concatenate
            blocked = ctx.accel.occluded(origins[0], dirs[0], t_maxs[0])
        else:
            blocked = ctx.accel.occluded(np.concatenate(origins), np.concatenate(dirs), np.concatenate(t_maxs))
        for n, weighted, wi, idx, start in pending:
            weighted[idx[blocked[start:start + idx.size]]] = 0
            L_out += self._apply_f(isect, frame, wo, wi, weighted, n)
        return L_out

    def _apply_f(self, isect, frame, wo, wi, weighted, n: int) -> np.ndarray:
        """Sum over each point's n contiguous samples of ``f(wo, wi) x weighted``.

        For BSDFs whose f ignores the directions (diffuse, emission) f factors out of the sum.
        """
        k = len(isect)
        mats = self.ctx.scene.materials
        if bsdfs.direction_independent(mats, isect.material):
            return bsdfs.f(mats, isect.material, None, None) * per_point_sum(weighted, k, n)
        f = bsdfs.f(mats, *per_sample(isect, frame, wo, wi, n), exact=self.ctx.mode.physical)
        return per_point_sum(f * weighted, k, n)


def per_sample(isect, frame, wo: np.ndarray, wi: np.ndarray, n: int):
    """(material, wo, wi in the local frame) of each of the n contiguous samples of every point,
    from per-point material, frame and wo and per-sample world wi."""
    if n == 1:
        return isect.material, wo, frame.to_local(wi)
    rep = np.repeat(np.arange(len(isect)), n)
    return isect.material[rep], take(wo, rep), frame.repeat(n).to_local(wi)


def add_rows(L: np.ndarray, idx: np.ndarray, x: np.ndarray) -> None:
    """``L[:, idx] += x.T`` for distinct indices `idx` (live paths are distinct, so no add.at),
    channel by channel: 1-D fancy indexing is several times faster than on (N, 3) rows."""
    for c in range(3):
        L[c, idx] += x[:, c]


def per_point_sum(x: np.ndarray, k: int, n: int) -> np.ndarray:
    """(k, 3) sums of the n contiguous rows of each of k points in `x` (k n, 3).

    einsum, not ``reshape(k, n, 3).sum(axis=1)``, which NumPy runs several times slower (benchmarks/numpy_idioms.py).
    """
    if n == 1:
        return x
    return np.einsum("knc->kc", x.reshape(k, n, 3))
