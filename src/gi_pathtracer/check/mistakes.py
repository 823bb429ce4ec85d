"""A catalogue of common mistakes in CS184's Parts 3-5, each a small variant of the estimator.

Every entry is a subclass of `EstimatorTerms` that overrides one term of the estimator (a
sample weight, a ray's bounds, the light found on arrival, whether a path goes on) the way a
student's slip changes it; the reference integrators know nothing of them. Either walk renders
it (`integrators.on_walk`): the wavefront for speed, the recursion for the gallery and as a
check that the two agree. Each changes the
*expected* image (a slip that only changes noise, such as another roulette constant, is not a
mistake). `gi-check` renders the variants that apply to the student's settings and ranks them
against a differing image; the tests render them as "student" images.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..accel import Hits
from ..driver.settings import RenderSettings
from ..integrators import EstimatorTerms, on_walk
from ..integrators.common import Context, ShadingPoint, keeps
from ..sampling import UNIFORM_HEMISPHERE_PDF

#: The continuation probability the roulette mistake is rendered with (the handout suggests 0.6-0.7).
STUDENT_RR = 0.65


# -- Part 3: direct lighting --------------------------------------------------------------------
class NoCosineDirect(EstimatorTerms):
    def light_sample_weight(self, cos_theta, pdf, n):
        return np.ones_like(cos_theta) / (n * pdf)

    def hemisphere_sample_weight(self, cos_theta, n):
        return np.ones_like(cos_theta) / (n * UNIFORM_HEMISPHERE_PDF)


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


class ShadowRayNotShortened(EstimatorTerms):
    def shadow_ray(self, p, ng, wi, dist):
        o, d, t_max = super().shadow_ray(p, ng, wi, dist)
        return o, d, np.where(np.isfinite(dist), np.float32(1), t_max).astype(np.float32)  # max_t = dist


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


class RouletteNotDivided(EstimatorTerms):
    def __init__(self, ctx: Context) -> None:
        super().__init__(dataclasses.replace(ctx, rr=STUDENT_RR))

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


def _divided_by_spp(result) -> np.ndarray:
    """Pixels that adaptive sampling stopped early come out too dark by taken / -s."""
    from ..driver.result import crop

    counts = crop(result.counts, result.settings.region).astype(np.float32)
    return result.region_image * (counts / np.float32(result.settings.spp))[..., None]


@dataclass(frozen=True)
class Mistake:
    """One catalogued mistake: its name, what a student would recognise, its estimator, and
    when it changes the expected image at all."""

    name: str
    part: int  # the assignment part (3: direct lighting, 4: global illumination, 5: adaptive sampling)
    description: str
    terms: type | None  # the variant estimator's terms (None: the slip is in the pixel loop)
    applies: Callable[[RenderSettings, int], bool] = lambda s, n_lights: True
    #: a slip in the pixel loop (raytrace_pixel): the pixel values from the correct render's
    #: result (its image and per-pixel sample counts)
    pixel_value: Callable | None = None


def _light_sampling(s: RenderSettings, n: int) -> bool:
    return not s.hemisphere


def _accumulating(s: RenderSettings, n: int) -> bool:
    return s.accumulate


CATALOGUE: tuple[Mistake, ...] = (
    Mistake(
        "no-cosine-direct",
        3,
        "the cosine term is missing in direct lighting (L * f / pdf instead of L * f * cos / pdf)",
        NoCosineDirect,
    ),
    Mistake(
        "no-light-pdf",
        3,
        "direct lighting does not divide by the light sample's pdf",
        NoLightPdf,
        _light_sampling,
    ),
    Mistake(
        "light-samples-not-averaged",
        3,
        "direct lighting sums the -l light samples without dividing by their number",
        LightSamplesNotAveraged,
        lambda s, n: not s.hemisphere and s.light_samples > 1,
    ),
    Mistake(
        "divided-by-light-count",
        3,
        "direct lighting also divides each light's estimate by the number of lights",
        DividedByLightCount,
        lambda s, n: not s.hemisphere and n > 1,
    ),
    Mistake(
        "hemisphere-pdf",
        3,
        "-H: uniform hemisphere samples divided by 1/pi instead of the pdf 1/(2 pi)",
        HemispherePdfWrong,
        lambda s, n: s.hemisphere,
    ),
    Mistake(
        "shadow-ray-no-offset",
        3,
        "shadow rays start on the surface (min_t 0, no EPS_F offset): surfaces shadow themselves",
        ShadowRayNoOffset,
        _light_sampling,
    ),
    Mistake(
        "shadow-ray-reaches-light",
        3,
        "shadow rays are not stopped short of the light (max_t = distance, not distance - EPS_F)",
        ShadowRayNotShortened,
        _light_sampling,
    ),
    Mistake(
        "no-zero-bounce",
        3,
        "est_radiance_global_illumination leaves out zero_bounce_radiance: light sources look black",
        NoZeroBounce,
        lambda s, n: keeps(s.accumulate, s.max_depth, 0),
    ),
    Mistake(
        "bsdf-uniform-pdf",
        4,
        "the indirect bounce divides by the uniform pdf 1/(2 pi), not the pdf sample_f returned",
        BsdfUniformPdf,
        lambda s, n: s.max_depth >= 2,
    ),
    Mistake(
        "no-bsdf-pdf",
        4,
        "the indirect bounce does not divide by the BSDF sample's pdf",
        NoBsdfPdf,
        lambda s, n: s.max_depth >= 2,
    ),
    Mistake(
        "roulette-not-divided",
        4,
        f"Russian roulette does not divide by the continuation probability (rendered with p = {STUDENT_RR})",
        RouletteNotDivided,
        lambda s, n: s.max_depth >= 3,
    ),
    Mistake(
        "emission-every-bounce",
        4,
        "emission is added at every bounce, counting the light twice (it is already in direct light)",
        EmissionEveryBounce,
        lambda s, n: s.accumulate and s.max_depth >= 2,
    ),
    Mistake(
        "direct-only",
        4,
        "at_least_one_bounce_radiance returns only one_bounce_radiance: no indirect light",
        DirectOnly,
        lambda s, n: s.accumulate and s.max_depth >= 2,
    ),
    Mistake(
        "one-bounce-short",
        4,
        "the bounce count is one short (recursion stops at depth 1 instead of 0)",
        OneBounceShort,
        lambda s, n: s.max_depth >= 3,
    ),
    Mistake(
        "one-bounce-extra",
        4,
        "the bounce count is one too many (-m k traces k + 1 bounces)",
        OneBounceExtra,
        lambda s, n: s.max_depth >= 1,
    ),
    Mistake(
        "bounce-max-t-stale",
        4,
        "the bounce ray's max_t is left at the previous segment's length (far hits are missed)",
        BounceMaxTStale,
        lambda s, n: s.max_depth >= 2,
    ),
    Mistake(
        "adaptive-divides-by-spp",
        5,
        "adaptive sampling divides a pixel's sum by -s instead of the samples it actually took",
        None,
        lambda s, n: s.adaptive_on,
        pixel_value=_divided_by_spp,
    ),
    Mistake(
        "o0-accumulates",
        4,
        "-o 0 returns the accumulated sum of bounces 0..m instead of only the m-th bounce",
        OnlyBounceAccumulates,
        lambda s, n: not s.accumulate and s.max_depth >= 1,
    ),
)

BY_NAME = {m.name: m for m in CATALOGUE}


def integrator_of(mistake: Mistake, walk: str = "wavefront") -> type:
    """The integrator class that renders `mistake` walking paths as `walk` names."""
    if mistake.terms is None:
        raise ValueError(f"{mistake.name} is a slip in the pixel loop: it has no estimator of its own")
    return on_walk(mistake.terms, walk)


def render_mistake(scene, mistake: Mistake, walk: str = "wavefront", **settings) -> np.ndarray:
    """The image (region only with ``region``) a student making `mistake` would get:
    `gi_pathtracer.render` with the variant estimator walked as `walk` names ("wavefront" or
    "recursive"), or the correct render passed through the mistake's pixel rule. `settings` are
    `RenderSettings` fields; the sampler defaults to the independent one, as the course
    renderer's."""
    from ..renderer import render

    settings = {"sampler": "independent", "integrator": walk, **settings}
    if mistake.pixel_value is not None:
        return mistake.pixel_value(render(scene, **settings))
    settings["integrator"] = integrator_of(mistake, settings["integrator"])
    return render(scene, **settings).region_image


def applicable(settings: RenderSettings, n_lights: int) -> list[Mistake]:
    """The catalogued mistakes that change the expected image under `settings`."""
    return [m for m in CATALOGUE if m.applies(settings, n_lights)]
