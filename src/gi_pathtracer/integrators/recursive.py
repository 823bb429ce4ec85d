"""The recursive reference estimator, one ray at a time, with CS184's function names.

Read it next to the lecture pseudocode (CS184 3-1 Parts 3-4, spec sections 5.2-5.6). It calls the
same light, BSDF, sampling and intersection code as the wavefront integrator, with batches of one.
It is slow (pure Python per ray) and meant for tests, notebooks and small images
(``--integrator recursive``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import bsdfs
from ..sampling import UNIFORM_HEMISPHERE_PDF, Purpose, light_sample_index, stream_key, uniform_hemisphere
from .common import (
    Context,
    continuation_probability,
    on_viewer_side,
    power_heuristic,
    shading_frame,
    shadow_ray,
    zero_bounce_radiance,
)


@dataclass
class Ray:
    o: np.ndarray  # (3,) origin
    d: np.ndarray  # (3,) unit direction
    depth: int  # remaining bounces (camera rays start at max_ray_depth)
    path_id: int  # names the camera sample: all its random numbers derive from it
    min_t: float = 0.0
    max_t: float = np.inf
    throughput: np.ndarray | None = None  # only the "auto" roulette rule looks at it


class RecursiveIntegrator:
    """CS184's `PathTracer` estimator over single rays."""

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx
        self.max_ray_depth = ctx.max_ray_depth

    # -- helpers: one ray / one sample through the batch code --------------------------------
    def _uniform(self, r: Ray, purpose: Purpose, index: int = 0, dims: int = 2) -> np.ndarray:
        bounce = self.max_ray_depth - r.depth
        return self.ctx.sampler.uniform(
            np.array([r.path_id], np.uint64), stream_key(bounce, purpose, index), dims
        )

    def _uniform_set(self, r: Ray, purpose: Purpose, indices: np.ndarray, dims: int = 2) -> np.ndarray:
        """The n samples one vertex takes of one light (or of the hemisphere), drawn as one set:
        a low-discrepancy sampler stratifies them among themselves. (n, dims)."""
        bounce = self.max_ray_depth - r.depth
        return self.ctx.sampler.uniform_samples(
            np.array([r.path_id], np.uint64), stream_key(bounce, purpose, indices), dims
        )

    def _intersect(self, r: Ray):
        h = self.ctx.accel.intersect(r.o[None], r.d[None], r.min_t, r.max_t)
        return h if h.hit[0] else None

    # -- the estimator ----------------------------------------------------------------------
    def Li(self, origins: np.ndarray, dirs: np.ndarray, path_ids: np.ndarray) -> np.ndarray:
        """Radiance of each camera ray (loops over rays: this is the readable version)."""
        out = np.zeros((origins.shape[0], 3), np.float32)
        for k in range(origins.shape[0]):
            r = Ray(
                origins[k],
                dirs[k],
                self.max_ray_depth,
                int(path_ids[k]),
                self.ctx.znear,
                self.ctx.zfar,
                np.ones(3, np.float32),
            )
            out[k] = self.est_radiance_global_illumination(r)
        return out

    def est_radiance_global_illumination(self, r: Ray) -> np.ndarray:
        isect = self._intersect(r)
        if isect is None:  # the sky seen directly is zero-bounce light
            if self.ctx.accumulate_bounces or self.max_ray_depth == 0:
                return self.ctx.lights.camera_background(r.d[None])[0]
            return np.zeros(3, np.float32)
        L_out = np.zeros(3, np.float32)
        if self.ctx.accumulate_bounces or self.max_ray_depth == 0:
            L_out += self.zero_bounce_radiance(r, isect)
        L_out += self.at_least_one_bounce_radiance(r, isect)
        return L_out

    def zero_bounce_radiance(self, r: Ray, isect) -> np.ndarray:
        return zero_bounce_radiance(self.ctx, isect, r.d[None])[0]

    def one_bounce_radiance(self, r: Ray, isect) -> np.ndarray:
        if self.ctx.direct_hemisphere_sample:
            return self.estimate_direct_lighting_hemisphere(r, isect)
        return self.estimate_direct_lighting_importance(r, isect)

    def estimate_direct_lighting_hemisphere(self, r: Ray, isect) -> np.ndarray:
        """Uniform hemisphere samples; a sample counts the emission of whatever it hits."""
        ctx = self.ctx
        frame, wo, ng = shading_frame(isect, r.d[None], ctx.mode, ctx.scene.materials)
        hit_p = isect.p
        num_samples = ctx.mode.hemisphere_sample_count(len(ctx.lights), ctx.ns_area_light)
        L_out = np.zeros(3, np.float32)
        u_set = self._uniform_set(r, Purpose.HEMISPHERE, np.arange(num_samples))
        for k in range(num_samples):
            w_in = uniform_hemisphere(u_set[k : k + 1])  # local, pdf 1/(2 pi)
            wi = frame.to_world(w_in)
            if not on_viewer_side(ctx, ng, wi)[0]:
                continue
            o = ctx.accel.spawn(hit_p, ng, wi)
            light_hit = ctx.accel.intersect(o, wi)
            if light_hit.hit[0]:
                Le = zero_bounce_radiance(ctx, light_hit, wi)[0]
            else:
                Le = ctx.lights.escaped(wi)[0]
            f = bsdfs.f(ctx.scene.materials, isect.material, wo, w_in, exact=ctx.mode.physical)[0]
            L_out += f * Le * w_in[0, 2] / UNIFORM_HEMISPHERE_PDF
        return L_out / num_samples if num_samples else L_out

    def estimate_direct_lighting_importance(self, r: Ray, isect) -> np.ndarray:
        """Sample every light (delta lights once, the others ns_area_light times)."""
        ctx = self.ctx
        frame, wo, ng = shading_frame(isect, r.d[None], ctx.mode, ctx.scene.materials)
        hit_p = isect.p
        L_out = np.zeros(3, np.float32)
        for i in range(len(ctx.lights)):
            if not ctx.lights.emits(i):
                continue
            n = ctx.lights.n_samples(i, ctx.ns_area_light)
            streams = light_sample_index(i, np.arange(n))
            u_set = self._uniform_set(r, Purpose.LIGHT, streams, ctx.lights.dims(i))
            for k in range(n):
                u = u_set[k : k + 1]
                Li, wi, dist, pdf = ctx.lights.sample_L(i, hit_p, u)
                cos_theta = frame.cos_theta(wi)[0]
                if cos_theta <= 0 or not np.any(Li) or not pdf[0] > 0 or not on_viewer_side(ctx, ng, wi)[0]:
                    continue  # light below the surface (CS184 skips wi.z < 0)
                o, d, t_max = shadow_ray(ctx, hit_p, ng, wi, dist)
                if ctx.accel.occluded(o, d, t_max)[0]:
                    continue
                w_in = frame.to_local(wi)
                f = bsdfs.f(ctx.scene.materials, isect.material, wo, w_in, exact=ctx.mode.physical)[0]
                mis_weight = 1.0
                if ctx.mis and not ctx.lights.lights[i].is_delta:  # BSDF sampling could find it too
                    bsdf_pdf = bsdfs.pdf(ctx.scene.materials, isect.material, wo, w_in)
                    mis_weight = float(power_heuristic(n, pdf, 1, bsdf_pdf)[0])
                L_out += f * Li[0] * cos_theta / (n * pdf[0]) * mis_weight
        return L_out

    def at_least_one_bounce_radiance(self, r: Ray, isect) -> np.ndarray:
        ctx = self.ctx
        if r.depth == 0:
            return np.zeros(3, np.float32)
        frame, wo, ng = shading_frame(isect, r.d[None], ctx.mode, ctx.scene.materials)
        is_delta = bool(bsdfs.is_delta(ctx.scene.materials, isect.material)[0])
        last_bounce = r.depth == 1  # -o 0 keeps only light that made exactly max_ray_depth bounces
        count_here = ctx.accumulate_bounces or last_bounce

        L_out = np.zeros(3, np.float32)
        # -- emitter sampling: direct light, except at delta vertices
        if not is_delta and count_here:
            L_out += self.one_bounce_radiance(r, isect)

        # -- BSDF sampling
        w_in, pdf, f = bsdfs.sample_f(
            ctx.scene.materials,
            isect.material,
            wo,
            self._uniform(r, Purpose.BSDF, dims=bsdfs.SAMPLE_DIMS),
            exact=ctx.mode.physical,
        )
        pdf, f = pdf[0], f[0]
        cos_theta = abs(w_in[0, 2])
        if not pdf > 0 or not np.any(f):
            return L_out
        if not on_viewer_side(ctx, ng, w_in, isect.material, frame=frame)[0]:
            return L_out
        weight = f * cos_theta / pdf

        # -- Russian roulette, with the forced first bounce of the camera ray's hit (spec 5.5)
        forced = ctx.forced_first_bounce and self.max_ray_depth > 1 and r.depth == self.max_ray_depth
        if forced:
            p_continue = 1.0
        else:
            p_continue = float(continuation_probability(ctx.rr, f[None], weight[None], r.throughput[None])[0])
            if not self._uniform(r, Purpose.RR, dims=1)[0, 0] < p_continue:
                return L_out
        if last_bounce and not is_delta and not ctx.mis:
            return L_out  # the next vertex would have depth 0: it adds nothing unless we are delta

        # -- next intersection
        wi = frame.to_world(w_in)
        next_ray = Ray(
            ctx.accel.spawn(isect.p, ng, wi)[0],
            wi[0],
            r.depth - 1,
            r.path_id,
            throughput=r.throughput * weight / p_continue,
        )
        next_isect = self._intersect(next_ray)
        if next_isect is None:
            L_next = ctx.lights.escaped(wi)[0] if (is_delta and count_here) else np.zeros(3, np.float32)
        else:
            L_next = self.at_least_one_bounce_radiance(next_ray, next_isect)
            if is_delta and count_here:
                L_next = L_next + self.zero_bounce_radiance(next_ray, next_isect)  # emitters seen in mirrors
        # -- light the BSDF sample found
        if ctx.mis and not is_delta and count_here:  # MIS: weighted against light sampling
            L_next = L_next + self.mis_emission(isect.p, wi, next_isect, pdf)
        return L_out + weight * L_next / p_continue

    def mis_emission(self, p, wi, next_isect, bsdf_pdf: float) -> np.ndarray:
        """Light a BSDF-sampled ray found, weighted against the light sampler (power heuristic)."""
        ctx = self.ctx
        Le = np.zeros(3, np.float32)
        if next_isect is None:  # escaped to the sky
            for i, radiance in ctx.lights.escaped_by_light(wi):
                p_light = ctx.lights.pdf_escaped(i, wi)
                w = power_heuristic(
                    1, np.float32([bsdf_pdf]), ctx.lights.n_samples(i, ctx.ns_area_light), p_light
                )
                Le += radiance[0] * w[0]
            return Le
        i = int(ctx.lights.prim_light[next_isect.prim[0]])
        if i < 0:
            return Le  # no light samples this surface: light sampling alone could not find it
        p_light = ctx.lights.pdf_hit(i, p, next_isect.p, next_isect.ng, wi)
        w = power_heuristic(1, np.float32([bsdf_pdf]), ctx.lights.n_samples(i, ctx.ns_area_light), p_light)
        return zero_bounce_radiance(ctx, next_isect, wi)[0] * w[0]
