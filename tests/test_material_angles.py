"""Glass and microfacet at every angle, through the integrator, against the spec's formulas.

Ground truths written from `../shared/docs/scene-format.md` §2.3 (CS184's Schlick glass and its
Beckmann conductor with the course's quirks) and from textbook optics (exact Fresnel), not from
the project's BSDF code:

* a glass slab (two parallel faces) between a lamp and the camera: the transmitted radiance is
  the series of the paths through it, ``Le T^2 (1 - R1)(1 - R2) s1 s2 / (1 - (rho R2)^2)``, and the
  reflected radiance ``Le (rho R1 + (1 - R1) T s1 rho R2 (1 - R2) T s2 / (1 - (rho R2)^2))``, with
  R1 the reflectance at the camera's angle, R2 inside at the refracted angle, s1 s2 the radiance
  scalings of entering and leaving (CS184: ``1 / eta^2`` with eta = 1 / ior entering); at 11 angles
  from 0 to 85 degrees, both modes;
* a microfacet floor under a constant sky: the radiance toward the camera is ``L`` times the
  directional albedo ``int f cos dw``, a quadrature (midpoint rule, 512 x 1024) of the spec's f
  at each of 6 viewing angles, both modes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import erf

from gi_pathtracer import stats
from gi_pathtracer.scene.model import BSDFKind, Material
from gi_pathtracer.selftest.lights import _with_env
from gi_pathtracer.selftest.scenes import DARK, build, glow, horizontal_quad, samples_along

from support.stats import assert_z

IOR, T, RHO, LE = 1.5, 0.9, 0.8, 2.0
ANGLES = np.linspace(0.0, 85.0, 11)


def schlick(cos: float) -> float:
    """CS184: R0 = ((1 - ior) / (1 + ior))^2, R = R0 + (1 - R0)(1 - |cos(wo)|)^5."""
    r0 = ((1 - IOR) / (1 + IOR)) ** 2
    return r0 + (1 - r0) * (1 - abs(cos)) ** 5


def fresnel(cos_i: float, n1: float, n2: float) -> float:
    """Unpolarised Fresnel reflectance of a dielectric interface (textbook)."""
    sin_t = n1 / n2 * math.sqrt(max(0.0, 1 - cos_i**2))
    if sin_t >= 1:
        return 1.0
    cos_t = math.sqrt(1 - sin_t**2)
    rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t)
    rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i)
    return (rs * rs + rp * rp) / 2


def slab_truth(theta_deg: float, mode: str, T: float = T, RHO: float = RHO) -> tuple[float, float]:
    """(transmitted, reflected) radiance of the slab seen at `theta_deg` from the normal, of
    transmittance `T` and reflectance `RHO`."""
    cos_i = math.cos(math.radians(theta_deg))
    cos_t = math.sqrt(1 - (1 - cos_i**2) / IOR**2)
    if mode == "cs184":  # Schlick at |cos(wo)|; the value divided by eta^2, eta = 1/ior entering
        R1, R2, s1, s2 = schlick(cos_i), schlick(cos_t), IOR**2, 1 / IOR**2
    else:  # exact Fresnel (the same from both sides); radiance scaled by 1 / ior^2 entering
        R1, R2, s1, s2 = fresnel(cos_i, 1, IOR), fresnel(cos_t, IOR, 1), 1 / IOR**2, IOR**2
    inner = 1 / (1 - (RHO * R2) ** 2)  # the internal reflections, summed
    through = (1 - R1) * T * s1 * (1 - R2) * T * s2 * inner
    back = RHO * R1 + (1 - R1) * T * s1 * RHO * R2 * (1 - R2) * T * s2 * inner
    return LE * through, LE * back


def slab_scene(lamp_below: bool):
    """A glass slab 0.5 thick (faces y = 0 and -0.5) and one lamp: below it, or above the camera."""
    glass = Material("glass", BSDFKind.GLASS, reflectance=(RHO,) * 3, transmittance=(T,) * 3, ior=IOR)
    top = horizontal_quad((0, 0, 0), 200, 200)
    bottom = horizontal_quad((0, -0.5, 0), 200, 200)[::-1]  # wound to face -Y: the slab's outside
    lamp = (
        horizontal_quad((0, -1.5, 0), 400, 400) if lamp_below else horizontal_quad((0, 3, 0), 400, 400)[::-1]
    )
    return build([(top, 0), (bottom, 0), (lamp, 1)], [glass, glow(LE)], [DARK])


@pytest.mark.parametrize("mode", ["cs184", "physical"])
@pytest.mark.parametrize("lamp_below", [True, False], ids=["transmitted", "reflected"])
def test_glass_slab_at_every_angle(mode, lamp_below):
    scene = slab_scene(lamp_below)
    for k, theta in enumerate(ANGLES):
        t = math.radians(theta)
        d = np.array([math.sin(t), -math.cos(t), 0.0])
        origin = -d * 1.0  # one unit above the point of the top face it looks at
        L = samples_along(
            scene,
            origin,
            d,
            40_000 if lamp_below else 300_000,
            seed=100 + k,
            mode=mode,
            max_depth=24,
            rr=1.0,
            light_samples=1,
        )
        truth = slab_truth(theta, mode)[0 if lamp_below else 1]
        what = f"glass slab, {mode}, {'through' if lamp_below else 'reflected'} at {theta:.1f} deg"
        assert_z(stats.against_value(what, L[:, 0], truth), what, max_bias=0.05)


def test_slab_truth_conserves_energy_and_differs_between_modes():
    """Lossless glass sends all the light somewhere: the two truths add to Le (a check of the
    series, not of the renderer); the modes' Fresnel laws differ most at grazing angles."""
    for mode in ("cs184", "physical"):
        for theta in ANGLES:
            assert sum(slab_truth(theta, mode, T=1.0, RHO=1.0)) == pytest.approx(LE, rel=1e-12)
    assert abs(slab_truth(80, "cs184")[1] - slab_truth(80, "physical")[1]) > 0.05 * LE


# --------------------------------------------------------------------------------------------
# microfacet floor under a constant sky

ETA, K = (0.2, 0.9, 1.1), (3.9, 2.4, 2.2)  # gold, the course's microfacet values
SKY = 0.8


def spec_f(wo: np.ndarray, wi: np.ndarray, alpha: float, mode: str) -> np.ndarray:
    """The spec's Beckmann conductor f (RGB) for unit vectors in the local frame (z = normal)."""
    h = wo + wi
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    cos_h = h[..., 2]
    D = np.exp(-(1 - cos_h**2) / cos_h**2 / alpha**2) / (math.pi * alpha**2 * cos_h**4)

    def Lambda(w):
        theta = np.arccos(np.clip(w[..., 2], -1 + 1e-5, 1 - 1e-5))
        a = 1 / (alpha * np.tan(theta))
        c = math.pi if mode == "cs184" else math.sqrt(math.pi)  # the course constant; Beckmann's
        return 0.5 * (erf(a) - 1 + np.exp(-a * a) / (a * c))

    G = 1 / (1 + Lambda(wi) + Lambda(wo))
    eta, k = np.array(ETA), np.array(K)
    if mode == "cs184":  # the spec's air-conductor formula at cos(wi) against the macro normal
        c = wi[..., 2, None]
        e2k2 = eta**2 + k**2
        Rs = (e2k2 - 2 * eta * c + c * c) / (e2k2 + 2 * eta * c + c * c)
        Rp = (e2k2 * c * c - 2 * eta * c + 1) / (e2k2 * c * c + 2 * eta * c + 1)
    else:  # exact conductor Fresnel at the half vector
        c = np.sum(wi * h, axis=-1)[..., None]
        n = eta + 1j * k
        cos_t = np.sqrt(1 - (1 - c**2) / n**2)
        Rs = np.abs((c - n * cos_t) / (c + n * cos_t)) ** 2
        Rp = np.abs((n * c - cos_t) / (n * c + cos_t)) ** 2
    F = (Rs + Rp) / 2
    return F * (G * D / (4 * wo[..., 2] * wi[..., 2]))[..., None]


def directional_albedo(
    theta_deg: float, alpha: float, mode: str, nt: int = 512, npp: int = 1024
) -> np.ndarray:
    """int f(wo, wi) cos(wi) dwi over the upper hemisphere: midpoint rule in (theta, phi)."""
    t = math.radians(theta_deg)
    wo = np.array([math.sin(t), 0.0, math.cos(t)])
    th = (np.arange(nt) + 0.5) * (math.pi / 2) / nt
    ph = (np.arange(npp) + 0.5) * 2 * math.pi / npp
    TH, PH = np.meshgrid(th, ph, indexing="ij")
    wi = np.stack([np.sin(TH) * np.cos(PH), np.sin(TH) * np.sin(PH), np.cos(TH)], -1)
    dw = np.sin(TH) * (math.pi / 2 / nt) * (2 * math.pi / npp)
    f = spec_f(np.broadcast_to(wo, wi.shape), wi, alpha, mode)
    return (f * (wi[..., 2] * dw)[..., None]).sum(axis=(0, 1))


@pytest.mark.parametrize("mode", ["cs184", "physical"])
@pytest.mark.parametrize("alpha", [0.25, 0.5])
def test_microfacet_floor_under_a_sky_at_every_angle(mode, alpha):
    mat = Material("m", BSDFKind.MICROFACET, reflectance=(0, 0, 0), alpha=alpha, eta=ETA, k=K)
    floor = build([(horizontal_quad((0, 0, 0), 50, 50), 0)], [mat], [])
    scene = _with_env(floor, np.full((16, 32, 3), SKY))
    strategy = {"mis": True} if mode == "physical" else {}  # cs184: the sky by light sampling alone
    for k, theta in enumerate((0.0, 20.0, 40.0, 55.0, 70.0, 80.0)):
        t = math.radians(theta)
        # the floor is the y = 0 plane (normal +Y): the local frame's x is world x, z is world y
        d = np.array([-math.sin(t), -math.cos(t), 0.0])
        L = samples_along(
            scene, -d, d, 200_000, seed=300 + k, mode=mode, max_depth=1, light_samples=4, **strategy
        )
        truth = SKY * directional_albedo(theta, alpha, mode)
        what = f"microfacet alpha {alpha}, {mode}, sky at {theta:.0f} deg"
        assert_z(stats.against_value(what, L, truth), what, max_bias=0.05)
