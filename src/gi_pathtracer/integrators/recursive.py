"""The recursive walk: the reference estimator, one ray at a time, with CS184's function names.

Read it next to the lecture pseudocode (CS184 3-1 Parts 3-4, spec sections 5.2-5.6). Every term
of the estimator -- the direct light at a vertex, the BSDF sample and its weight, Russian
roulette, the bounce ray and the light it finds -- is a method of `terms.EstimatorTerms`, shared
with the wavefront walk; the recursion calls them with batches of one point. It is slow (pure
Python per ray) and meant for tests, notebooks and small images (``--integrator recursive``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import bsdfs
from ..accel import Hits
from .common import shading_point
from .terms import EstimatorTerms


@dataclass
class Ray:
    o: np.ndarray  # (3,) origin
    d: np.ndarray  # (3,) unit direction
    bounce: int  # bounces made before this ray (camera rays: 0)
    path_id: int  # names the camera sample: all its random numbers derive from it
    min_t: float = 0.0
    max_t: float = np.inf
    throughput: np.ndarray | None = None  # f cos / (pdf p_continue) so far ("auto" roulette reads it)


class RecursiveIntegrator(EstimatorTerms):
    """CS184's `PathTracer` estimator over single rays."""

    def _intersect(self, r: Ray) -> Hits | None:
        h = self.ctx.accel.intersect(r.o[None], r.d[None], r.min_t, r.max_t)
        return h if h.hit[0] else None

    # -- the estimator ----------------------------------------------------------------------
    def Li(
        self, origins: np.ndarray, dirs: np.ndarray, path_ids: np.ndarray, first_hit: dict | None = None
    ) -> np.ndarray:
        """Radiance of each camera ray, (N, 3) float32 (loops over rays: this is the readable
        version). `first_hit`, when given, receives the camera rays' intersections (``"isect"``)."""
        ctx = self.ctx
        out = np.zeros((origins.shape[0], 3), np.float32)
        for k in range(origins.shape[0]):
            r = Ray(origins[k], dirs[k], 0, int(path_ids[k]), ctx.znear, ctx.zfar, np.ones(3, np.float32))
            out[k] = self.est_radiance_global_illumination(r)
        if first_hit is not None:  # the AOVs' hits, as the wavefront reports them
            first_hit["isect"] = self.trace_camera(origins, dirs)
        return out

    def est_radiance_global_illumination(self, r: Ray) -> np.ndarray:
        ctx = self.ctx
        h = self.trace_camera(r.o[None], r.d[None])  # r is a camera ray: t in [znear, zfar]
        isect = h if h.hit[0] else None
        if isect is None:  # the sky seen directly is zero-bounce light
            if ctx.keeps(0):
                return self.camera_miss_radiance(r.d[None])[0]
            return np.zeros(3, np.float32)
        L_out = np.zeros(3, np.float32)
        if ctx.keeps(0):
            L_out += self.emitted_toward_camera(isect, r.d[None])[0]  # zero_bounce_radiance
        L_out += self.at_least_one_bounce_radiance(r, isect)
        return L_out

    def at_least_one_bounce_radiance(self, r: Ray, isect: Hits) -> np.ndarray:
        ctx = self.ctx
        if r.bounce >= ctx.max_depth:
            return np.zeros(3, np.float32)
        sp = shading_point(
            isect, r.d[None], ctx.mode, ctx.scene.materials, np.array([r.path_id], np.uint64), r.bounce
        )
        is_delta = bsdfs.is_delta(ctx.scene.materials, isect.material)
        count_here = ctx.keeps(r.bounce + 1)  # light leaving this vertex has made bounce + 1 bounces

        L_out = np.zeros(3, np.float32)
        # -- emitter sampling: direct light, except at delta vertices
        if not is_delta[0] and count_here:
            L_out += self.one_bounce_radiance(sp)[0]

        # -- BSDF sampling
        w_in, pdf, f, weight, ok = self.sample_bsdf(sp)
        if not ok[0]:
            return L_out

        # -- Russian roulette, with the forced first bounce of the camera ray's hit (spec 5.5)
        p_continue, survive = self.russian_roulette(sp, f, weight, r.throughput[None], ok)
        if not (survive & self.continues(sp, is_delta))[0]:
            return L_out
        boost = self.roulette_weight(p_continue)[0]

        # -- next intersection
        wi = sp.frame.to_world(w_in)
        next_ray = Ray(
            ctx.accel.spawn(isect.p, sp.ng, wi)[0],
            wi[0],
            r.bounce + 1,
            r.path_id,
            throughput=r.throughput * weight[0] * boost,
        )
        next_isect = self.trace_bounce(next_ray.o[None], wi, sp, np.zeros(1, np.int64))
        if next_isect.hit[0]:
            L_next = self.at_least_one_bounce_radiance(next_ray, next_isect)
        else:
            L_next = np.zeros(3, np.float32)
        # -- the light the BSDF sample found on arrival: an emitter seen in a mirror, or MIS
        if count_here:
            rows, Le = self.emission_on_arrival(next_isect, wi, is_delta, isect.p, pdf)
            if rows.size:
                L_next = L_next + Le[0]
        return L_out + weight[0] * boost * L_next
