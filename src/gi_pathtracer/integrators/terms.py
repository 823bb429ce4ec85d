"""The estimator's terms: one set, called by both walks.

`recursive.py` walks a path one vertex at a time by recursion (CS184's structure); `wavefront.py`
walks every live path of a batch at once. Both are subclasses of `EstimatorTerms` and compute
each term of the estimator by calling the same method: the direct light at a vertex
(`DirectLighting`, in `direct.py`), the BSDF sample and its weight, Russian roulette
(`RussianRoulette`, in `roulette.py`), the bounce ray and the light it finds on arrival. The
methods work on batches (arrays of K points); the recursion passes batches of one. So a fix is
made once, and a mistake of gi-check's catalogue (`gi_pathtracer.check.mistakes`) overrides one
term once and renders through either walk (`integrators.on_walk`).
"""

from __future__ import annotations

import numpy as np

from .. import bsdfs
from ..accel import Hits
from ..sampling import Purpose, stream_key
from ..vec import channel_sum, rows_where, scale, take
from .common import Context, ShadingPoint, on_viewer_side, power_heuristic, zero_bounce_radiance
from .direct import DirectLighting
from .roulette import RussianRoulette


class EstimatorTerms(DirectLighting, RussianRoulette):
    """The terms of CS184's estimator (spec 5.2-5.6) over batches of shading points.

    Parameters
    ----------
    ctx : Context
        The render's scene, lights, sampler, mode and estimator settings.
    """

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx

    # -- random numbers: keyed by (path, bounce, purpose), so both walks draw the same ones -----
    def uniform(self, sp: ShadingPoint, purpose: Purpose, dims: int) -> np.ndarray:
        """(K, dims) uniform numbers of the K paths at `sp` for one `purpose` at their vertex."""
        return self.ctx.sampler.uniform(sp.path_id, stream_key(sp.bounce, purpose), dims)

    # -- camera rays (CS184 Part 1) -----------------------------------------------------------
    def generate_camera_rays(
        self, camera, px: np.ndarray, py: np.ndarray, jitter: np.ndarray, lens_u: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(origins, dirs) of the camera rays through the pixel samples (`Camera.generate_rays`);
        the driver calls it, so a mistake in ray generation is one override here too."""
        return camera.generate_rays(px, py, jitter, lens_u)

    def trace_camera(self, origins: np.ndarray, dirs: np.ndarray) -> Hits:
        """The camera rays' first hits, t in the camera's ``[znear, zfar]`` (both walks call it:
        a slip in how the pixel loop traces its rays is one override here)."""
        return self.ctx.accel.intersect(origins, dirs, self.ctx.znear, self.ctx.zfar)

    # -- zero bounces -------------------------------------------------------------------------
    def zero_bounce_radiance(self, isect: Hits, d: np.ndarray) -> np.ndarray:
        """(K, 3) light emitted by the hit surfaces toward rays of directions `d` (spec 5.3)."""
        return zero_bounce_radiance(self.ctx, isect, d)

    def emitted_toward_camera(self, isect: Hits, d: np.ndarray) -> np.ndarray:
        """The zero-bounce term of ``est_radiance_global_illumination``: `zero_bounce_radiance`
        at the camera rays' hits (the walks add it when ``ctx.keeps(0)``)."""
        return self.zero_bounce_radiance(isect, d)

    def camera_miss_radiance(self, d: np.ndarray) -> np.ndarray:
        """(K, 3) radiance seen by camera rays that hit nothing (the walks add it when
        ``ctx.keeps(0)``): an environment map, and the ambient sky in physical mode."""
        return self.ctx.lights.camera_background(d)

    # -- the BSDF sample -------------------------------------------------------------------------
    def sample_bsdf(self, sp: ShadingPoint):
        """The BSDF-sampled directions at `sp`: ``(w_in local, pdf, f, weight, ok)`` with
        ``weight = f |cos| / pdf`` (`bsdf_sample_weight`) and `ok` the samples that carry light
        (pdf > 0 and f > 0; the others have weight 0 and end there)."""
        ctx = self.ctx
        u = self.uniform(sp, Purpose.BSDF, bsdfs.SAMPLE_DIMS)
        w_in, pdf, f = bsdfs.sample_f(
            ctx.scene.materials, sp.isect.material, sp.wo, u, exact=ctx.mode.exact_bsdfs
        )
        cos_theta = self.bsdf_cosine(sp, w_in)
        ok = (pdf > 0) & (channel_sum(f) > 0)  # f >= 0
        ok &= on_viewer_side(ctx, sp.ng, w_in, sp.isect.material, frame=sp.frame)  # not through it
        weight = scale(
            f, np.where(ok, self.bsdf_sample_weight(cos_theta, np.where(ok, pdf, 1)), 0).astype(np.float32)
        )
        return w_in, pdf, f, weight, ok

    def bsdf_cosine(self, sp: ShadingPoint, w_in: np.ndarray) -> np.ndarray:
        """``|cos(theta)|`` of the sampled directions `w_in`, in the local frame: ``|w_in.z|``."""
        return np.abs(w_in[:, 2])

    def bsdf_sample_weight(self, cos_theta: np.ndarray, pdf: np.ndarray) -> np.ndarray:
        """Weight of the BSDF-sampled direction: ``|cos(theta)| / pdf`` (times f)."""
        return cos_theta / pdf

    def continues(self, sp: ShadingPoint, is_delta: np.ndarray) -> np.ndarray:
        """(K,) bool: the paths worth continuing past `sp` before roulette. At the last bounce
        the next vertex adds nothing itself (no depth left): only the light its ray finds on
        arrival counts, which exists after a delta bounce (the emitter seen in a mirror) or with
        MIS (emission weighted against light sampling)."""
        if sp.bounce + 1 < self.ctx.max_depth or self.ctx.mis:
            return np.ones(len(sp), bool)
        return np.asarray(is_delta, bool).copy()

    # -- the bounce ray ----------------------------------------------------------------------------
    def trace_bounce(self, origin: np.ndarray, wi: np.ndarray, sp: ShadingPoint, keep: np.ndarray) -> Hits:
        """The next hits of the bounce rays leaving the points `keep` of `sp`: a new ray, from
        the pushed-off origin with ``max_t`` infinite (spec 5.5, step 6)."""
        return self.ctx.accel.intersect(origin, wi)

    def emission_on_arrival(
        self, hit: Hits, wi: np.ndarray, is_delta: np.ndarray, p_prev: np.ndarray, bsdf_pdf: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The light the K bounce rays (directions `wi` from points `p_prev`) find where they
        arrive, counted at the vertex they left: ``(rows, Le)``, the rows of the K rays that
        bring light and their (len(rows), 3) radiance, to be multiplied by the throughput that
        reaches the hit.

        * after a delta bounce: the hit's emission, or the sky if it missed (light sampling
          cannot reach a light through a mirror);
        * otherwise, with MIS: the emission light sampling could also have found, weighted
          against it (`mis_emission`); without MIS nothing (light sampling counted it).
        """
        ctx = self.ctx
        is_delta = np.asarray(is_delta, bool)
        rows, light = [], []
        if ctx.mis and not np.all(is_delta):
            nd, n_nd = rows_where(~is_delta)
            if n_nd == len(hit):  # no delta bounce: the emission of them all, without copies
                return np.arange(n_nd), self.mis_emission(hit, p_prev, wi, bsdf_pdf)
            rows.append(nd)
            light.append(self.mis_emission(hit.take(nd), take(p_prev, nd), take(wi, nd), bsdf_pdf[nd]))
        if np.any(is_delta):
            dl = np.nonzero(is_delta)[0]
            hit_dl = hit.hit[dl]
            Le = np.zeros((dl.size, 3), np.float32)
            if np.any(hit_dl):
                Le[hit_dl] = self.zero_bounce_radiance(hit.take(dl[hit_dl]), wi[dl[hit_dl]])
            if np.any(~hit_dl):
                Le[~hit_dl] = ctx.lights.escaped(wi[dl[~hit_dl]])
            rows.append(dl)
            light.append(Le)
        if not rows:
            return np.zeros(0, np.int64), np.zeros((0, 3), np.float32)
        if len(rows) == 1:
            return rows[0], light[0]
        return np.concatenate(rows), np.concatenate(light)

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
                w = power_heuristic(1, bsdf_pdf[hs], ctx.lights.n_samples(int(i), ctx.light_samples), p_light)
                Le[hs] = scale(take(emitted, sel), w)
        miss = np.nonzero(~hit.hit)[0]
        if miss.size:
            for i, radiance in ctx.lights.escaped_by_light(wi[miss]):
                p_light = ctx.lights.pdf_escaped(i, wi[miss])
                w = power_heuristic(1, bsdf_pdf[miss], ctx.lights.n_samples(i, ctx.light_samples), p_light)
                Le[miss] += radiance * w[:, None]
        return Le
