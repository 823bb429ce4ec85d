"""The variant estimators of gi-check's catalogue: each a subclass of `EstimatorTerms` that
overrides one term (or one setting of the `Context`) the way a student's slip changes it.

They are grouped by the part of CS184 3-1 where the slip is made: Part 1 ray generation
(`generate_camera_rays`), Part 2 intersection (the scene's `Accel`, copied with one method
changed), Part 3 direct lighting and the BSDF, Part 4 global illumination. Either walk renders
any of them (`integrators.on_walk`). Part 5's slips are in the pixel loop: functions of the
correct render's result (`pixel_loop`). The catalogue
(`mistakes.CATALOGUE`) says what each is.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np

from ..accel import Accel, Hits
from ..integrators import EstimatorTerms
from ..integrators.common import Context, ShadingPoint
from ..sampling import UNIFORM_HEMISPHERE_PDF
from ..scene.model import BSDFKind, LightKind
from ..vec import normalize
from .lamp import crosses_before_end, lamp_quad, sample_points

#: The continuation probability the roulette mistake is rendered with (the handout suggests 0.6-0.7).
STUDENT_RR = 0.65
#: The depth that stands for "no depth limit" (roulette alone ends paths: 0.65^60 ~ 6e-12).
UNBOUNDED_DEPTH = 60


# -- Part 1: ray generation ---------------------------------------------------------------------
def pinhole_rays(camera, sx: np.ndarray, sy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rays of a pinhole `camera` through camera-space sensor points (sx, sy, -1)."""
    d_cam = np.stack([sx, sy, -np.ones_like(sx, dtype=np.float64)], axis=1)
    d = normalize(d_cam @ camera.c2w.T)
    o = np.broadcast_to(camera.position, d.shape)
    return np.ascontiguousarray(o, np.float32), d.astype(np.float32)


def _sensor(camera, px, py, jitter):
    return (px + jitter[:, 0]) / camera.width, (py + jitter[:, 1]) / camera.height


class FovWithoutTangent(EstimatorTerms):
    def generate_camera_rays(self, camera, px, py, jitter, lens_u):
        x, y = _sensor(camera, px, py, jitter)  # the half angles themselves, not their tangents
        return pinhole_rays(
            camera, (2 * x - 1) * math.radians(camera.hfov) / 2, (2 * y - 1) * math.radians(camera.vfov) / 2
        )


class FovHalfTangent(EstimatorTerms):
    def generate_camera_rays(self, camera, px, py, jitter, lens_u):
        x, y = _sensor(camera, px, py, jitter)  # 0.5 tan(fov) for tan(fov / 2): the view a little wider
        th, tv = 0.5 * math.tan(math.radians(camera.hfov)), 0.5 * math.tan(math.radians(camera.vfov))
        return pinhole_rays(camera, (2 * x - 1) * th, (2 * y - 1) * tv)


class FovAxesSwapped(EstimatorTerms):
    def generate_camera_rays(self, camera, px, py, jitter, lens_u):
        x, y = _sensor(camera, px, py, jitter)  # hFov on the vertical axis and vFov on the horizontal
        th, tv = math.tan(math.radians(camera.vfov) / 2), math.tan(math.radians(camera.hfov) / 2)
        return pinhole_rays(camera, (2 * x - 1) * th, (2 * y - 1) * tv)


class SensorNotCentred(EstimatorTerms):
    def generate_camera_rays(self, camera, px, py, jitter, lens_u):
        x, y = _sensor(camera, px, py, jitter)  # x * 2 tan instead of (x - 0.5) * 2 tan
        th, tv = math.tan(math.radians(camera.hfov) / 2), math.tan(math.radians(camera.vfov) / 2)
        return pinhole_rays(camera, 2 * x * th, 2 * y * tv)


class PixelCornerSamples(EstimatorTerms):
    def generate_camera_rays(self, camera, px, py, jitter, lens_u):
        return super().generate_camera_rays(
            camera, px, py, np.zeros_like(jitter), lens_u
        )  # (x, y), no offset


# -- Part 2: intersection ------------------------------------------------------------------------
class _FarRootAccel(Accel):
    def _sphere_roots(self, o, d, s, t_min, t_max):
        # the far root whenever it is in range (t2 taken for t1): the back of every sphere
        near = super()._sphere_roots(o, d, s, t_min, t_max)
        oc = o.astype(np.float64) - self.sphere_center[s]
        dd = d.astype(np.float64)
        a, b = np.einsum("ij,ij->i", dd, dd), np.einsum("ij,ij->i", oc, dd)
        c = np.einsum("ij,ij->i", oc, oc) - self.sphere_radius[s] ** 2
        disc = b * b - a * c
        with np.errstate(invalid="ignore", divide="ignore"):
            far = (-b + np.sqrt(np.where(disc >= 0, disc, 0))) / a
        ok = np.isfinite(near) & (far <= t_max.astype(np.float64))
        return np.where(ok, np.maximum(near, far), near)


class _AnyRootAccel(Accel):
    def _sphere_roots(self, o, d, s, t_min, t_max):
        # the test rejects a sphere only when the segment lies inside it (t1 < min_t and
        # t2 > max_t): roots behind the origin count, so a ray leaving a sphere hits it again
        oc = o.astype(np.float64) - self.sphere_center[s]
        dd = d.astype(np.float64)
        a, b = np.einsum("ij,ij->i", dd, dd), np.einsum("ij,ij->i", oc, dd)
        c = np.einsum("ij,ij->i", oc, oc) - self.sphere_radius[s] ** 2
        disc = b * b - a * c
        sq = np.sqrt(np.where(disc >= 0, disc, 0))
        with np.errstate(invalid="ignore", divide="ignore"):
            t1, t2 = (-b - sq) / a, (-b + sq) / a
        inside = (t1 < t_min.astype(np.float64)) & (t2 > t_max.astype(np.float64))
        root = np.where(t1 > 0, t1, t2)
        return np.where((disc >= 0) & ~inside & np.isfinite(root), root, np.inf)


def _with_accel(ctx: Context, cls: type) -> Context:
    """The context with the scene's `Accel` copied as `cls` (the same Embree scene, one method
    changed: a slip in the student's intersection code)."""
    accel = copy.copy(ctx.accel)
    accel.__class__ = cls
    return dataclasses.replace(ctx, accel=accel)


class SphereFarRoot(EstimatorTerms):
    def __init__(self, ctx: Context) -> None:
        super().__init__(_with_accel(ctx, _FarRootAccel))


class SphereRootsBehindOrigin(EstimatorTerms):
    def __init__(self, ctx: Context) -> None:
        super().__init__(_with_accel(ctx, _AnyRootAccel))


class ShadowRayUnbounded(EstimatorTerms):
    def shadow_ray(self, p, ng, wi, dist):
        # the triangle test ignores the ray's max_t: anything beyond the light blocks it too
        o, d, t_max = super().shadow_ray(p, ng, wi, dist)
        return o, d, np.full_like(t_max, np.inf)


class RayMinTIgnored(EstimatorTerms):
    """Secondary rays that accept hits behind their origin (min_t not kept: a BVH whose box test
    writes the box's t-range into the ray gives a ray that starts inside a box a negative min_t):
    each ray leaving a surface hits that surface again. Modelled by starting the shadow and
    bounce rays a little behind their origin, so the surface they leave is their first hit."""

    BEHIND = np.float32(1e-3)  # scene units (the course boxes are 2 wide): past any offset

    def shadow_ray(self, p, ng, wi, dist):
        o, d, t_max = super().shadow_ray(p, ng, wi, dist)
        return (p - self.BEHIND * wi).astype(np.float32), d, t_max + self.BEHIND

    def trace_bounce(self, origin: np.ndarray, wi: np.ndarray, sp: ShadingPoint, keep: np.ndarray) -> Hits:
        p = np.take(sp.isect.p, keep, axis=0)
        return self.ctx.accel.intersect((p - self.BEHIND * wi).astype(np.float32), wi)


class _FlatNormalsAccel(Accel):
    def _interpolated_normals(self, f, u, w, face_ng):
        return np.take(self.face_flat_ns, f, axis=0)  # the face's one normal: no interpolation


class NormalsNotInterpolated(EstimatorTerms):
    def __init__(self, ctx: Context) -> None:
        super().__init__(_with_accel(ctx, _FlatNormalsAccel))


class _SwappedBarycentricsAccel(Accel):
    def _interpolated_normals(self, f, u, w, face_ng):
        return super()._interpolated_normals(f, w, u, face_ng)  # n1 weighted by w, n2 by u


class BarycentricsSwapped(EstimatorTerms):
    def __init__(self, ctx: Context) -> None:
        super().__init__(_with_accel(ctx, _SwappedBarycentricsAccel))


# -- Part 3: direct lighting and the BSDF ----------------------------------------------------------
def _scaled_diffuse(ctx: Context, factor: float) -> Context:
    """The context with every diffuse BSDF's f multiplied by `factor` (a wrong normalisation)."""
    mats = ctx.scene.materials
    diffuse = (mats.kind == int(BSDFKind.DIFFUSE))[:, None]
    scaled = np.where(diffuse, mats.reflectance * np.float32(factor), mats.reflectance).astype(np.float32)
    return dataclasses.replace(
        ctx, scene=ctx.scene.replace(materials=dataclasses.replace(mats, reflectance=scaled))
    )


class DiffuseWithoutPi(EstimatorTerms):
    def __init__(self, ctx: Context) -> None:
        super().__init__(_scaled_diffuse(ctx, math.pi))  # f = albedo, not albedo / pi


class DiffuseOverTwoPi(EstimatorTerms):
    def __init__(self, ctx: Context) -> None:
        super().__init__(_scaled_diffuse(ctx, 0.5))  # f = albedo / (2 pi)


class LightSamplesOverNPlus1(EstimatorTerms):
    def light_sample_weight(self, cos_theta, pdf, n):
        return cos_theta / ((n + 1) * pdf)  # a sample counter that ends at n + 1


class DirectScaled(EstimatorTerms):
    def one_bounce_radiance(self, sp):
        return super().one_bounce_radiance(sp) * np.float32(0.5)  # a stray factor (L_out / 2)


class CosineInWorldFrame(EstimatorTerms):
    def light_cosine(self, sp, wi, n):
        return wi[:, 2].copy()  # the world direction's z, not its cosine with the normal

    def bsdf_cosine(self, sp, w_in):
        return np.abs(sp.frame.to_world(w_in)[:, 2])


# -- Part 3: direct lighting --------------------------------------------------------------------
class NoCosineDirect(EstimatorTerms):
    def light_sample_weight(self, cos_theta, pdf, n):
        return np.ones_like(cos_theta) / (n * pdf)

    def hemisphere_sample_weight(self, cos_theta, n):
        return np.ones_like(cos_theta) / (n * UNIFORM_HEMISPHERE_PDF)


class CosineTwice(EstimatorTerms):
    def light_sample_weight(self, cos_theta, pdf, n):  # cos * |cos|: a sample from below stays out
        return cos_theta * np.abs(cos_theta) / (n * pdf)


class NoLightPdf(EstimatorTerms):
    def light_sample_weight(self, cos_theta, pdf, n):
        return cos_theta / n


class LightSamplesNotAveraged(EstimatorTerms):
    def light_sample_weight(self, cos_theta, pdf, n):
        return cos_theta / pdf


class DividedByLightCount(EstimatorTerms):
    def light_sample_weight(self, cos_theta, pdf, n):
        return cos_theta / (n * pdf * len(self.ctx.lights))


class HemispherePdfWrong(EstimatorTerms):
    def hemisphere_sample_weight(self, cos_theta, n):
        return cos_theta / (n / np.pi)  # the cosine-weighted normaliser 1/pi, not 1/(2 pi)


class ShadowRayNoOffset(EstimatorTerms):
    def shadow_ray(self, p, ng, wi, dist):
        o, d, t_max = super().shadow_ray(p, ng, wi, dist)
        finite = np.isfinite(dist)
        d = np.where(finite[:, None], d + (o - p), d).astype(np.float32)  # from p itself, min_t 0
        return p.astype(np.float32), d, t_max


class ShadowRayEndsOnLight(EstimatorTerms):
    """Shadow rays that end exactly on the light sample: the lamp's own emissive quad, a hair off
    the light's plane in the course's double precision, blocks those that cross it first
    (`lamp`); every other blocker is tested as before."""

    def light_samples(self, sp, i, n, u):
        weighted, wi, valid, pdf, idx, rays = out = super().light_samples(sp, i, n, u)
        if not idx.size or self.ctx.lights.lights[i].kind != LightKind.AREA:
            return out
        quads = self.__dict__.setdefault("_lamp_quads", {})
        if i not in quads:
            quads[i] = lamp_quad(self.ctx.scene, i, float(self.ctx.accel.epsilon))
        triangles, frame = quads[i]
        p = np.take(sp.isect.p, idx // n, axis=0).astype(np.float64)
        blocked = crosses_before_end(p, sample_points(frame, np.take(u, idx, axis=0)), triangles)
        weighted[idx[blocked]] = 0
        return weighted, wi, valid, pdf, idx, rays


class NoZeroBounce(EstimatorTerms):
    def emitted_toward_camera(self, isect, d):  # zero_bounce_radiance left out
        return np.zeros((len(isect), 3), np.float32)


# -- Part 4: global illumination ----------------------------------------------------------------
class BsdfUniformPdf(EstimatorTerms):
    def bsdf_sample_weight(self, cos_theta, pdf):
        return cos_theta / np.float32(UNIFORM_HEMISPHERE_PDF)


class NoBsdfPdf(EstimatorTerms):
    def bsdf_sample_weight(self, cos_theta, pdf):
        return cos_theta


class AtStudentRoulette(EstimatorTerms):
    """Rendered with a student's constant continuation probability `STUDENT_RR`: a roulette slip's
    size depends on the rule, and the reference's ``cs184`` rule is 1 on most diffuse surfaces
    (where dividing by it, or not, changes nothing)."""

    def __init__(self, ctx: Context) -> None:
        super().__init__(dataclasses.replace(ctx, rr=STUDENT_RR))


class RouletteNotDivided(AtStudentRoulette):
    def roulette_weight(self, p_continue):
        return np.ones_like(p_continue)


class EmissionEveryBounce(EstimatorTerms):
    def emission_on_arrival(self, hit, wi, is_delta, p_prev, bsdf_pdf):
        # every bounce ray's hit adds its emission again (on top of what a delta bounce adds)
        rows, Le = super().emission_on_arrival(hit, wi, is_delta, p_prev, bsdf_pdf)
        out = np.zeros((len(hit), 3), np.float32)
        out[rows] = Le
        h = np.nonzero(hit.hit)[0]
        out[h] += self.zero_bounce_radiance(hit.take(h), wi[h])
        return np.arange(len(hit)), out


class DirectOnly(EstimatorTerms):
    def continues(self, sp, is_delta):  # no recursion: one_bounce_radiance only
        return np.zeros(len(sp), bool)


class OneBounceShort(EstimatorTerms):
    def __init__(self, ctx: Context) -> None:
        super().__init__(dataclasses.replace(ctx, max_depth=ctx.max_depth - 1))  # stops a bounce early


class OneBounceExtra(EstimatorTerms):
    def __init__(self, ctx: Context) -> None:
        super().__init__(dataclasses.replace(ctx, max_depth=ctx.max_depth + 1))


class BounceMaxTStale(EstimatorTerms):
    def trace_bounce(self, origin: np.ndarray, wi: np.ndarray, sp: ShadingPoint, keep: np.ndarray) -> Hits:
        # the ray object reused: max_t still the length of the segment that arrived here
        return self.ctx.accel.intersect(origin, wi, 0.0, sp.isect.t[keep])


# -- Part 5 and -o 0 -------------------------------------------------------------------------------
class OnlyBounceAccumulates(EstimatorTerms):
    def __init__(self, ctx: Context) -> None:
        super().__init__(dataclasses.replace(ctx, accumulate=True))


class DepthUnbounded(EstimatorTerms):
    def __init__(self, ctx: Context) -> None:
        # -m ignored: the camera ray carries no depth, so its hit's bounce is not forced either
        # (the same image when roulette is divided; not with a roulette slip beside it)
        replaced = dataclasses.replace(
            ctx, max_depth=max(ctx.max_depth, UNBOUNDED_DEPTH), forced_first_bounce=False
        )
        super().__init__(replaced)


class BounceRayNoOffset(EstimatorTerms):
    def trace_bounce(self, origin: np.ndarray, wi: np.ndarray, sp: ShadingPoint, keep: np.ndarray) -> Hits:
        # from the hit point itself with min_t 0 (no EPS_F): the surface shadows itself
        return self.ctx.accel.intersect(np.take(sp.isect.p, keep, axis=0).astype(np.float32), wi)


class RouletteDividesForcedBounce(AtStudentRoulette):
    def russian_roulette(self, sp, f, weight, throughput, ok):
        p_continue, survive = super().russian_roulette(sp, f, weight, throughput, ok)
        if self.ctx.forced_first_bounce and self.ctx.max_depth > 1 and sp.bounce == 0:
            # traced for sure, but divided by the continuation probability all the same
            p_continue = self.ctx.continuation(f, weight, throughput)
        return p_continue, survive


class RouletteWeightMultiplied(AtStudentRoulette):
    def roulette_weight(self, p_continue):
        return p_continue.astype(np.float32)  # x p instead of / p


class IndirectWeightIsPdf(EstimatorTerms):
    def sample_bsdf(self, sp):
        w_in, pdf, f, weight, ok = super().sample_bsdf(sp)
        grey = np.where(ok, pdf, 0).astype(np.float32)[:, None]  # L += pdf * L_next: no f, no cos
        return w_in, pdf, f, np.repeat(grey, 3, axis=1), ok


class CameraRayTracedTwice(EstimatorTerms):
    """Part 5's pixel loop tracing each camera ray twice (the adaptive test's illuminance, then the
    radiance it stores): the first trace leaves the ray's (mutable) max_t at its hit, and the
    sphere test's strict ``t < max_t`` rejects that very hit the second time, where the triangle
    test's ``t <= max_t`` keeps it. A camera ray whose first hit is a sphere hits nothing."""

    def trace_camera(self, origins: np.ndarray, dirs: np.ndarray) -> Hits:
        h = super().trace_camera(origins, dirs)
        sphere = (h.prim >= self.ctx.accel.n_tri)[:, None]
        return Hits(
            h.hit & ~sphere[:, 0],
            np.where(sphere[:, 0], np.float32(np.inf), h.t).astype(np.float32),
            np.where(sphere, origins, h.p).astype(np.float32),
            np.where(sphere, np.float32(0), h.ng).astype(np.float32),
            np.where(sphere, np.float32(0), h.ns).astype(np.float32),
            np.where(sphere[:, 0], -1, h.material).astype(np.int32),
            np.where(sphere[:, 0], -1, h.prim).astype(np.int32),
        )
