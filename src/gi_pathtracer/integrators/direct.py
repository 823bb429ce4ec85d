"""Direct lighting: where light is sampled at a shading point (CS184 3-1 Part 3, spec 5.4).

`DirectLighting` holds `one_bounce_radiance` and its two estimators, written once over a batch of
K shading points, with the terms of their formulas as methods of their own (the light and
hemisphere sample weights, the shadow rays): both walks call them, the recursion with a batch of
one point, as pbrt-v4 keeps ``SampleLd`` apart from its integrators. gi-check's mistakes override
single terms. The lights themselves (their ``sample_L`` and pdfs) are in `gi_pathtracer.lights`.
"""

from __future__ import annotations

import numpy as np

from .. import bsdfs, kernels
from ..accel import Accel
from ..lights import LightSet
from ..lights.area import AreaEmitter
from ..modes import Mode
from ..sampling import UNIFORM_HEMISPHERE_PDF, Purpose, light_sample_index, stream_key, uniform_hemisphere
from ..vec import channel_sum, dot, repeat_rows, scale
from .common import Context, ShadingPoint, on_viewer_side, power_heuristic, zero_bounce_radiance


class DirectLighting:
    """The direct-lighting terms of the estimator (a mixin of `terms.EstimatorTerms`; `self.ctx`
    is the render's `Context`)."""

    ctx: Context

    def one_bounce_radiance(self, sp: ShadingPoint) -> np.ndarray:
        if self.ctx.hemisphere:
            return self.estimate_direct_lighting_hemisphere(sp)
        return self.estimate_direct_lighting_importance(sp)

    def estimate_direct_lighting_hemisphere(self, sp: ShadingPoint) -> np.ndarray:
        """Uniform hemisphere samples (N per point, contiguous); each counts what it hits."""
        ctx = self.ctx
        k = len(sp)
        num_samples = ctx.mode.hemisphere_sample_count(len(ctx.lights), ctx.light_samples)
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
            n = ctx.lights.n_samples(i, ctx.light_samples)
            stream = stream_key(sp.bounce, Purpose.LIGHT, light_sample_index(i, np.arange(n)))
            u = ctx.sampler.uniform_samples(sp.path_id, stream, ctx.lights.dims(i))
            weighted, wi, valid, pdf, idx, (o, dd, t_max) = self.light_samples(sp, i, n, u)
            if not idx.size:
                continue
            if ctx.mis and not ctx.lights.lights[i].is_delta:  # BSDF sampling could find it too
                bsdf_pdf = bsdfs.pdf(ctx.scene.materials, *per_sample(sp, wi, n))
                weighted = scale(
                    weighted, np.where(valid, power_heuristic(n, np.where(valid, pdf, 1), 1, bsdf_pdf), 0)
                )
            point = idx // n  # sample idx belongs to point idx // n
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

    def light_samples(self, sp: ShadingPoint, i: int, n: int, u: np.ndarray):
        """The n samples of light `i` at each point of `sp` drawn with the uniforms `u` (K n, dims),
        weighted by the light-sample estimator, and the shadow rays of those that can contribute:
        ``(weighted, wi, valid, pdf, idx, (o, d, t_max))``, with ``weighted = Li cos(theta) /
        (n pdf)`` (0 where not `valid`) and `idx` the samples that get a ray.

        An area light's samples come from the compiled kernel `kernels.area_light_samples` (the
        same bits) when it runs and no term it fuses is overridden (gi-check's variants)."""
        ctx = self.ctx
        if self._fuses_area_light(i, len(sp) * n):
            return self._area_light_samples_kernel(sp, i, n, u)
        p = repeat_rows(sp.isect.p, n)
        Li, wi, dist, pdf = ctx.lights.sample_L(i, p, u)
        cos_theta = self.light_cosine(sp, wi, n)
        valid = (cos_theta > 0) & (channel_sum(Li) > 0) & (pdf > 0)  # CS184 skips wi.z < 0
        valid &= on_viewer_side(ctx, repeat_rows(sp.ng, n), wi)
        idx = np.nonzero(valid)[0]
        if not idx.size:
            return None, wi, valid, pdf, idx, (None, None, None)
        weighted = scale(
            Li,
            np.where(valid, self.light_sample_weight(cos_theta, np.where(valid, pdf, 1), n), 0).astype(
                np.float32
            ),
        )
        if idx.size == valid.size:  # every sample gets a ray (often): no gathers
            rays = self.shadow_ray(p, repeat_rows(sp.ng, n), wi, dist)
        else:
            rays = self.shadow_ray(
                np.take(p, idx, axis=0),
                np.take(sp.ng, idx // n, axis=0),
                np.take(wi, idx, axis=0),
                np.take(dist, idx),
            )
        return weighted, wi, valid, pdf, idx, rays

    def _fuses_area_light(self, i: int, rows: int) -> bool:
        """Whether light `i`'s samples may come from the compiled kernel: it runs, the light is
        an area light, the batch is large enough, and none of the terms it fuses is overridden."""
        ctx = self.ctx
        emitter = ctx.lights.emitters[i]
        return (
            kernels.ENABLED
            and rows >= kernels.MIN_ROWS
            and type(emitter) is AreaEmitter
            and kernels.unchanged(_AREA_LIGHT_FUSES, self, ctx.lights, ctx.accel, ctx.mode, emitter)
        )

    def _area_light_samples_kernel(self, sp: ShadingPoint, i: int, n: int, u: np.ndarray):
        """`light_samples` of area light `i` by `kernels.area_light_samples`."""
        ctx = self.ctx
        e = ctx.lights.emitters[i]
        m = len(sp) * n
        weighted = np.empty((m, 3), np.float32)
        wi = np.empty((m, 3), np.float32)
        pdf = np.empty(m, np.float32)
        valid = np.empty(m, bool)
        o, d, t_max = np.empty((m, 3), np.float32), np.empty((m, 3), np.float32), np.empty(m, np.float32)
        idx = np.empty(m, np.int64)
        rays = kernels.area_light_samples(
            np.ascontiguousarray(sp.isect.p, np.float32),
            np.ascontiguousarray(sp.frame.z, np.float32),
            np.ascontiguousarray(sp.ng, np.float32),
            np.ascontiguousarray(u, np.float32),
            n,
            e.sample_axes,
            e.D,
            e.color,
            np.float32(e.area),
            bool(ctx.mode.physical),
            bool(ctx.mode.geometric_sides),
            np.float32(ctx.accel.epsilon),
            weighted,
            wi,
            pdf,
            valid,
            o,
            d,
            t_max,
            idx,
        )
        return weighted, wi, valid, pdf, idx[:rays], (o[:rays], d[:rays], t_max[:rays])

    def light_cosine(self, sp: ShadingPoint, wi: np.ndarray, n: int) -> np.ndarray:
        """``cos(theta)`` of each of the n light samples `wi` (world) of every point: the cosine
        with the shading normal, ``wi . n``."""
        return dot(wi, repeat_rows(sp.frame.z, n))

    def light_sample_weight(self, cos_theta: np.ndarray, pdf: np.ndarray, n: int) -> np.ndarray:
        """Weight of one of the n light samples of a point: ``cos(theta) / (n pdf)`` (times Li and f)."""
        return cos_theta / (n * pdf)

    def hemisphere_sample_weight(self, cos_theta: np.ndarray, n: int) -> np.ndarray:
        """Weight of one of n uniform hemisphere samples: ``cos(theta) / (n / (2 pi))``."""
        return cos_theta / (n * UNIFORM_HEMISPHERE_PDF)

    def shadow_ray(self, p: np.ndarray, ng: np.ndarray, wi: np.ndarray, dist: np.ndarray):
        """Shadow rays toward light samples (`shadow_ray` below): pushed off the surface and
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

    def _apply_f(self, sp: ShadingPoint, wi: np.ndarray, weighted: np.ndarray, n: int) -> np.ndarray:
        """Sum over each point's n contiguous samples of ``f(wo, wi) x weighted``.

        For BSDFs whose f ignores the directions (diffuse, emission) f factors out of the sum.
        """
        k = len(sp)
        mats = self.ctx.scene.materials
        if bsdfs.direction_independent(mats, sp.isect.material):
            return bsdfs.f(mats, sp.isect.material, None, None) * per_point_sum(weighted, k, n)
        f = bsdfs.f(mats, *per_sample(sp, wi, n), exact=self.ctx.mode.exact_bsdfs)
        return per_point_sum(f * weighted, k, n)


#: What `kernels.area_light_samples` computes, as written here (`kernels.unchanged`).
_AREA_LIGHT_FUSES = kernels.originals(
    (DirectLighting, "light_cosine"),
    (DirectLighting, "light_sample_weight"),
    (DirectLighting, "shadow_ray"),
    (LightSet, "sample_L"),
    (Accel, "spawn"),
    (Mode, "area_light_pdf"),
    (AreaEmitter, "sample_L"),
    (AreaEmitter, "solid_angle_pdf"),
)


def per_sample(sp: ShadingPoint, wi: np.ndarray, n: int):
    """(material, wo, wi in the local frame) of each of the n contiguous samples of every point,
    from the points' material, frame and wo and per-sample world wi."""
    if n == 1:
        return sp.isect.material, sp.wo, sp.frame.to_local(wi)
    return repeat_rows(sp.isect.material, n), repeat_rows(sp.wo, n), sp.frame.to_local(wi, n)


def per_point_sum(x: np.ndarray, k: int, n: int) -> np.ndarray:
    """(k, 3) sums of the n contiguous rows of each of k points in `x` (k n, 3).

    einsum, not ``reshape(k, n, 3).sum(axis=1)``, which NumPy runs several times slower
    (benchmarks/numpy_idioms.py).
    """
    if n == 1:
        return x
    if kernels.ENABLED and x.dtype == np.float32 and x.flags.c_contiguous and k >= kernels.MIN_ROWS:
        out = np.empty((k, 3), np.float32)
        kernels.per_point_sums(x, n, out)  # the same additions, in one pass
        return out
    return np.einsum("knc->kc", x.reshape(k, n, 3))


def shadow_ray(ctx: Context, p: np.ndarray, ng: np.ndarray, wi: np.ndarray, dist: np.ndarray):
    """Shadow rays from surface points toward light samples at distance `dist` along `wi`.

    The origin is pushed off the surface (`Accel.spawn`). Toward a finite light sample x the ray
    is ``o + t (x - o)``, unnormalised, so x is at t = 1 and the ray stops `epsilon` short of it
    at ``t_max = 1 - epsilon / dist``; toward lights at infinity it is unbounded along wi.
    """
    o = ctx.accel.spawn(p, ng, wi)
    finite = np.isfinite(dist)
    eps = ctx.accel.epsilon
    if np.all(finite):  # every sample is a point (area, point, mesh lights): no masks
        t_max = (1 - eps / dist).astype(np.float32, copy=False)
        return (
            o,
            (p + scale(wi, dist.astype(np.float32, copy=False)) - o).astype(np.float32, copy=False),
            t_max,
        )
    with np.errstate(divide="ignore", invalid="ignore"):
        t_max = np.where(finite, 1 - eps / dist, np.inf).astype(np.float32)
    if not np.any(finite):
        return o, wi, t_max
    d = p + scale(wi, np.where(finite, dist, 0).astype(np.float32)) - o
    d[~finite] = wi[~finite]
    return o, d.astype(np.float32, copy=False), t_max
