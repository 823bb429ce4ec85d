"""A catalogue of common mistakes in CS184 3-1 (Parts 1-5 as they show in Part 3-5 renders), each a
variant of the estimator (`variants`: one `EstimatorTerms` override, walked by `integrators.on_walk`)
or of the pixel loop (`pixel_loop`) that changes the *expected* image. `gi-check` fits them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

import gi_pathtracer.check.pixel_loop as P
import gi_pathtracer.check.variants as V  # the module, not the package (whose __init__ imports this one)

from ..driver.settings import RenderSettings
from ..integrators import on_walk
from ..integrators.common import keeps
from .variants import STUDENT_RR


@dataclass(frozen=True)
class Mistake:
    """One catalogued mistake: its name, what a student recognises, its estimator, when it shows."""

    name: str
    part: int  # the assignment part (1 rays, 2 intersection, 3 direct lighting, 4 GI, 5 adaptive)
    description: str
    terms: type | None  # the variant estimator's terms (None: the slip is in the pixel loop)
    applies: Callable[[RenderSettings, int], bool] = lambda s, n_lights: True
    #: a slip of the pixel loop: the pixel values from the correct render's result (`pixel_loop`)
    pixel_value: Callable | None = None
    #: the range of sizes a student's version may have (None: the catalogue's size is the
    #: mistake's own, fitted at amplitude 1); e.g. another roulette constant
    sizes: tuple[float, float] | None = None
    #: what a fitted size means in the student's code, for the report (e.g. the stray factor)
    factor: Callable[[float], float] | None = None
    #: the catalogue renders its change with this many times `catalogue_spp` (rare bright samples)
    samples: int = 1


def _light_sampling(s: RenderSettings, n: int) -> bool:
    return not s.hemisphere


CATALOGUE: tuple[Mistake, ...] = (
    # -- Part 1: ray generation
    Mistake(
        "fov-without-tangent",
        1,
        "camera rays use the half field of view itself, not its tangent: the view is zoomed in",
        V.FovWithoutTangent,
        lambda s, n: s.lens_radius == 0,
    ),
    Mistake(
        "fov-half-tangent",
        1,
        "the sensor half-width is 0.5 tan(fov), not tan(fov / 2): the view is a little wider",
        V.FovHalfTangent,
        lambda s, n: s.lens_radius == 0,
    ),
    Mistake(
        "fov-axes-swapped",
        1,
        "hFov is applied to the vertical axis and vFov to the horizontal one: the view is stretched",
        V.FovAxesSwapped,
        lambda s, n: s.lens_radius == 0,
    ),
    Mistake(
        "sensor-not-centred",
        1,
        "the sensor point is x * 2 tan(hFov/2), without the -0.5: the view is shifted up and right",
        V.SensorNotCentred,
        lambda s, n: s.lens_radius == 0,
    ),
    Mistake(
        "pixel-samples-at-corner",
        1,
        "every camera sample goes through the pixel's corner (no random offset inside the pixel)",
        V.PixelCornerSamples,
    ),
    # -- Part 2: intersection
    Mistake(
        "sphere-far-root",
        2,
        "ray-sphere intersection takes the far root t2 where the near root t1 is valid",
        V.SphereFarRoot,
    ),
    Mistake(
        "sphere-roots-behind-origin",
        2,
        "the sphere test accepts roots behind the origin: a ray leaving a sphere hits it (dark spheres)",
        V.SphereRootsBehindOrigin,
    ),
    Mistake(
        "shadow-ray-unbounded",
        2,
        "the triangle test ignores the ray's max_t: shadow rays are blocked by geometry beyond the light",
        V.ShadowRayUnbounded,
        _light_sampling,
    ),
    Mistake(
        "ray-min-t-ignored",
        2,
        "secondary rays accept hits behind their origin (min_t not kept, e.g. a BVH box test that "
        "writes its t-range into the ray): a ray leaving a surface hits it, every surface shadows itself",
        V.RayMinTIgnored,
        _light_sampling,
    ),
    Mistake(
        "normals-not-interpolated",
        2,
        "Triangle::intersect gives the face normal, not the interpolated vertex normals: meshes look faceted",
        V.NormalsNotInterpolated,
    ),
    Mistake(
        "barycentrics-swapped",
        2,
        "the vertex normals are interpolated with two barycentric weights swapped: smooth meshes shade wrong",
        V.BarycentricsSwapped,
    ),
    # -- Part 3: direct lighting and the BSDF
    Mistake(
        "diffuse-without-pi",
        3,
        "DiffuseBSDF::f returns the albedo, not albedo / pi: everything lit is pi times too bright",
        V.DiffuseWithoutPi,
        lambda s, n: s.max_depth >= 1,
    ),
    Mistake(
        "diffuse-over-two-pi",
        3,
        "DiffuseBSDF::f returns albedo / (2 pi), not albedo / pi: everything lit is half as bright",
        V.DiffuseOverTwoPi,
        lambda s, n: s.max_depth >= 1,
    ),
    Mistake(
        "light-samples-over-n-plus-1",
        3,
        "a light's -l samples are divided by l + 1 (a counter that ends one past the last sample)",
        V.LightSamplesOverNPlus1,
        _light_sampling,
    ),
    Mistake(
        "direct-scaled",
        3,
        "the direct light estimate carries a stray factor (e.g. return L_out / 2)",
        V.DirectScaled,
        lambda s, n: s.max_depth >= 1,
        # rendered with the factor 0.5 (a change of -0.5 x the direct light): a size a is the factor
        # 1 - a / 2, so (-8, 1.8) spans factors 0.1 to 5
        sizes=(-8.0, 1.8),
        factor=lambda a: 1 - a / 2,
    ),
    Mistake(
        "cosine-in-world-frame",
        3,
        "cos(theta) is taken as the world direction's z, not in the local frame of the hit",
        V.CosineInWorldFrame,
        lambda s, n: s.max_depth >= 1,
    ),
    Mistake(
        "no-cosine-direct",
        3,
        "the cosine term is missing in direct lighting (L * f / pdf instead of L * f * cos / pdf)",
        V.NoCosineDirect,
    ),
    Mistake(
        "cosine-twice",
        3,
        "direct lighting multiplies by the cosine twice (L * f * cos * cos / pdf): darker at grazing light",
        V.CosineTwice,
        _light_sampling,
    ),
    Mistake(
        "no-light-pdf",
        3,
        "direct lighting does not divide by the light sample's pdf",
        V.NoLightPdf,
        _light_sampling,
    ),
    Mistake(
        "light-samples-not-averaged",
        3,
        "direct lighting sums the -l light samples without dividing by their number",
        V.LightSamplesNotAveraged,
        lambda s, n: not s.hemisphere and s.light_samples > 1,
    ),
    Mistake(
        "divided-by-light-count",
        3,
        "direct lighting also divides each light's estimate by the number of lights",
        V.DividedByLightCount,
        lambda s, n: not s.hemisphere and n > 1,
    ),
    Mistake(
        "hemisphere-pdf",
        3,
        "-H: uniform hemisphere samples divided by 1/pi instead of the pdf 1/(2 pi)",
        V.HemispherePdfWrong,
        lambda s, n: s.hemisphere and s.max_depth >= 1,
    ),
    Mistake(
        "shadow-ray-no-offset",
        3,
        "shadow rays start on the surface (min_t 0, no EPS_F offset): surfaces shadow themselves",
        V.ShadowRayNoOffset,
        _light_sampling,
        sizes=(0.25, 4.0),  # how much a surface shadows itself depends on the float precision
    ),
    Mistake(
        "shadow-ray-reaches-light",
        3,
        "shadow rays end exactly on the light sample (max_t = distance, or an origin pushed EPS_F "
        "along wi with max_t = distance - EPS_F): the lamp's own quad blocks the samples on part of it",
        V.ShadowRayEndsOnLight,
        _light_sampling,
    ),
    Mistake(
        "no-zero-bounce",
        3,
        "est_radiance_global_illumination leaves out zero_bounce_radiance: light sources look black",
        V.NoZeroBounce,
        lambda s, n: keeps(s.accumulate, s.max_depth, 0),
    ),
    Mistake(
        "bsdf-uniform-pdf",
        4,
        "the indirect bounce divides by the uniform pdf 1/(2 pi), not the pdf sample_f returned",
        V.BsdfUniformPdf,
        lambda s, n: s.max_depth >= 2,
    ),
    Mistake(
        "no-bsdf-pdf",
        4,
        "the indirect bounce does not divide by the BSDF sample's pdf",
        V.NoBsdfPdf,
        lambda s, n: s.max_depth >= 2,
    ),
    Mistake(
        "roulette-not-divided",
        4,
        f"Russian roulette does not divide by the continuation probability (rendered with p = {STUDENT_RR})",
        V.RouletteNotDivided,
        lambda s, n: s.max_depth >= 3,
        sizes=(0.1, 2.0),  # its size depends on the student's roulette constant (p 0.95 to 0.3)
    ),
    Mistake(
        "emission-every-bounce",
        4,
        "emission is added at every bounce, counting the light twice (it is already in direct light)",
        V.EmissionEveryBounce,
        lambda s, n: s.accumulate and s.max_depth >= 2,
        samples=4,  # carried by the rare bounce rays that hit the lamp: bright, rare samples
    ),
    Mistake(
        "direct-only",
        4,
        "at_least_one_bounce_radiance returns only one_bounce_radiance: no indirect light",
        V.DirectOnly,
        lambda s, n: s.accumulate and s.max_depth >= 2,
    ),
    Mistake(
        "one-bounce-short",
        4,
        "the bounce count is one short (recursion stops at depth 1 instead of 0)",
        V.OneBounceShort,
        lambda s, n: s.max_depth >= 3,
    ),
    Mistake(
        "one-bounce-extra",
        4,
        "the bounce count is one too many (-m k traces k + 1 bounces)",
        V.OneBounceExtra,
        lambda s, n: s.max_depth >= 1,
    ),
    Mistake(
        "bounce-max-t-stale",
        4,
        "the bounce ray's max_t is left at the previous segment's length (far hits are missed)",
        V.BounceMaxTStale,
        lambda s, n: s.max_depth >= 2,
    ),
    Mistake(
        "roulette-divides-forced-bounce",
        4,
        "the camera hit's bounce is always traced but still divided by the continuation probability"
        f" (rendered with p = {STUDENT_RR})",
        V.RouletteDividesForcedBounce,
        lambda s, n: s.max_depth >= 2,
        sizes=(0.25, 4.0),  # its size depends on the student's roulette constant
    ),
    Mistake(
        "roulette-weight-multiplied",
        4,
        "a path that survives Russian roulette is multiplied by the continuation probability, not divided"
        f" (rendered with p = {STUDENT_RR})",
        V.RouletteWeightMultiplied,
        lambda s, n: s.max_depth >= 3,
        sizes=(0.25, 4.0),
    ),
    Mistake(
        "indirect-weight-is-pdf",
        4,
        "the bounce adds pdf * L_next instead of f * L_next * cos / pdf: indirect light faint and colourless",
        V.IndirectWeightIsPdf,
        lambda s, n: s.max_depth >= 2,
    ),
    Mistake(
        "depth-unbounded",
        4,
        "the depth limit -m is ignored (at -m 1 too): paths end by Russian roulette only",
        V.DepthUnbounded,
        lambda s, n: s.accumulate and 1 <= s.max_depth < V.UNBOUNDED_DEPTH,
    ),
    Mistake(
        "bounce-ray-no-offset",
        4,
        "the bounce ray starts on the surface (min_t 0, no EPS_F offset): surfaces shadow themselves",
        V.BounceRayNoOffset,
        lambda s, n: s.max_depth >= 2,
        sizes=(0.25, 4.0),
    ),
    Mistake(
        "average-over-n-plus-1",
        5,
        "a pixel's sum is divided by its sample count + 1",
        None,
        pixel_value=P.over_n_plus_1,
    ),
    Mistake(
        "full-run-over-n-plus-1",
        5,
        "a pixel whose adaptive test never passes is divided by -s + 1 (the loop counter from 1 to -s "
        "used as the divisor); one that stops is divided by its count",
        None,
        lambda s, n: s.adaptive_on,
        pixel_value=P.full_run_over_n_plus_1,
    ),
    Mistake(
        "average-over-n-minus-1",
        5,
        "a pixel's sum is divided by its sample count - 1",
        None,
        lambda s, n: s.spp >= 2,
        pixel_value=P.over_n_minus_1,
    ),
    Mistake(
        "adaptive-divides-by-spp",
        5,
        "adaptive sampling divides a pixel's sum by -s instead of the samples it actually took",
        None,
        lambda s, n: s.adaptive_on,
        pixel_value=P.divided_by_spp,
    ),
    Mistake(
        "camera-ray-traced-twice",
        5,
        "the pixel loop traces each camera ray twice (for the adaptive test, then for the pixel): the "
        "first trace leaves max_t at the hit, the sphere test's strict t < max_t rejects: black spheres",
        V.CameraRayTracedTwice,
    ),
    Mistake(
        "o0-accumulates",
        4,
        "-o 0 returns the accumulated sum of bounces 0..m instead of only the m-th bounce",
        V.OnlyBounceAccumulates,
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
    """The image (region only with ``region``) a student making `mistake` would get: `render`
    with the variant estimator walked as `walk` names ("wavefront" or "recursive"), or the correct
    render through the mistake's pixel rule. `settings`: `RenderSettings` fields (the sampler the
    independent one unless they say otherwise, as the course renderer's)."""
    from ..renderer import render

    settings = {"sampler": "independent", "integrator": walk, **settings}
    if mistake.pixel_value is not None:
        return mistake.pixel_value(render(scene, **settings))
    settings["integrator"] = integrator_of(mistake, settings["integrator"])
    return render(scene, **settings).region_image


def applicable(settings: RenderSettings, n_lights: int) -> list[Mistake]:
    """The catalogued mistakes that change the expected image under `settings`."""
    return [m for m in CATALOGUE if m.applies(settings, n_lights)]
