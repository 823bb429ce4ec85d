"""Ground truths for the BSDFs in both modes: a mirror and an open glass slab in closed form
(the slab shows the radiance scaling that cancels in closed objects), and the microfacet
conductor against an independent transcription of its formulas, its white-furnace albedo by
quadrature, and the conductor Fresnel at normal incidence."""

from __future__ import annotations

import math

import numpy as np

from .. import bsdfs, stats
from ..scene.model import BSDFKind, Material, MaterialTable
from .registry import check, exact
from .scenes import DARK, build, glow, horizontal_quad, samples_along

ORIGIN = np.array([0.0, 1.0, 1.0])
VIEW = -ORIGIN / np.linalg.norm(ORIGIN)  # 45 degrees onto the surface at the origin


@check("mirror", "both", "closed form: R Le (an emitter seen in a mirror; exact without Russian roulette)")
def mirror():
    R, Le = 0.8, 3.0
    mats = [Material("mirror", BSDFKind.MIRROR, reflectance=(R,) * 3), glow(Le)]
    scene = build(
        [(horizontal_quad((0, 0, 0), 20, 20), 0), (horizontal_quad((0, 2, 0), 20, 20), 1)], mats, [DARK]
    )
    return [
        exact(
            f"mirror, {mode}",
            samples_along(scene, ORIGIN, VIEW, 16, 1, mode=mode, max_depth=1, rr=1.0).mean(axis=0),
            R * Le,
        )
        for mode in ("cs184", "physical")
    ]


def fresnel_exact(cos_i: float, n1: float, n2: float) -> float:
    """Unpolarised dielectric Fresnel reflectance (textbook form, complex-free)."""
    sin_t = n1 / n2 * math.sqrt(max(0.0, 1 - cos_i * cos_i))
    if sin_t >= 1:
        return 1.0
    cos_t = math.sqrt(1 - sin_t * sin_t)
    rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t)
    rp = (n2 * cos_i - n1 * cos_t) / (n2 * cos_i + n1 * cos_t)
    return 0.5 * (rs * rs + rp * rp)


def schlick(cos_i: float, ior: float) -> float:
    r0 = ((1 - ior) / (1 + ior)) ** 2
    return r0 + (1 - r0) * (1 - cos_i) ** 5


@check(
    "glass and refraction",
    "both",
    "closed form: an open slab, (1 - F) T s Le with CS184's s = ior^2 "
    "(Schlick F) and the physical s = 1 / ior^2 (exact F)",
)
def glass_slab():
    ior, T, Le = 1.5, 0.9, 2.0
    cos_i = 1 / math.sqrt(2)
    out = []
    for kind in (BSDFKind.GLASS, BSDFKind.REFRACTION):
        mats = [Material("glass", kind, reflectance=(1,) * 3, transmittance=(T,) * 3, ior=ior), glow(Le)]
        # the glass surface at y = 0 (normal up: air above); an emitter inside, below it; nothing above
        scene = build(
            [(horizontal_quad((0, 0, 0), 20, 20), 0), (horizontal_quad((0, -1, 0), 20, 20), 1)], mats, [DARK]
        )
        for mode, F, s in (
            ("cs184", schlick(cos_i, ior), ior**2),
            ("physical", fresnel_exact(cos_i, 1, ior), 1 / ior**2),
        ):
            if kind == BSDFKind.REFRACTION:
                L = samples_along(scene, ORIGIN, VIEW, 16, 1, mode=mode, max_depth=1, rr=1.0)
                out.append(exact(f"refraction, {mode}", L.mean(axis=0), T * s * Le))
            else:
                L = samples_along(scene, ORIGIN, VIEW, 100_000, 2, mode=mode, max_depth=1)
                out.append(stats.against_value(f"glass slab, {mode}", L, (1 - F) * T * s * Le))
    return out


# --------------------------------------------------------------------------------------------
# microfacet conductor: an independent transcription of the spec's formulas


def beckmann_reference(wo: np.ndarray, wi: np.ndarray, alpha: float, eta, k, exact_mode: bool) -> np.ndarray:
    """f of the Beckmann conductor, written again from the formulas (spec 2.3 / pbrt): D, the
    Smith G of Beckmann's Lambda (CS184's constant pi where Beckmann has sqrt(pi)), and the
    conductor Fresnel (complex, at the half vector) or CS184's approximation at the macro normal."""
    from scipy.special import erf

    h = wo + wi
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    cos_h = h[:, 2]
    tan2 = (1 - cos_h**2) / cos_h**2
    D = np.exp(-tan2 / alpha**2) / (math.pi * alpha**2 * cos_h**4)

    def lam(w):
        a = 1 / (alpha * np.sqrt(1 - w[:, 2] ** 2) / w[:, 2])
        c = math.sqrt(math.pi) if exact_mode else math.pi
        return 0.5 * (erf(a) - 1 + np.exp(-a * a) / (a * c))

    G = 1 / (1 + lam(wo) + lam(wi))
    n = np.asarray(eta) + 1j * np.asarray(k)
    if exact_mode:
        c = np.sum(wi * h, axis=1)[:, None]
        cos_t = np.sqrt(1 - (1 - c**2) / n**2)
        rs = (c - n * cos_t) / (c + n * cos_t)
        rp = (n * c - cos_t) / (n * c + cos_t)
        F = (np.abs(rs) ** 2 + np.abs(rp) ** 2) / 2
    else:
        c = wi[:, 2][:, None]
        e, kk = np.asarray(eta), np.asarray(k)
        e2k2 = e * e + kk * kk
        Rs = (e2k2 - 2 * e * c + c * c) / (e2k2 + 2 * e * c + c * c)
        Rp = (e2k2 * c * c - 2 * e * c + 1) / (e2k2 * c * c + 2 * e * c + 1)
        F = (Rs + Rp) / 2
    return F * (G * D / (4 * wo[:, 2] * wi[:, 2]))[:, None]


ETA, K = (0.2, 0.9, 1.1), (3.9, 2.4, 2.2)


def _upper(n: int, seed: int) -> np.ndarray:
    w = np.random.default_rng(seed).normal(size=(n, 3))
    w[:, 2] = np.abs(w[:, 2]) + 0.05
    return w / np.linalg.norm(w, axis=1, keepdims=True)


@check(
    "microfacet",
    "both",
    "an independent transcription of f; quadrature of its albedo; Fresnel at "
    "normal incidence ((eta - 1)^2 + k^2) / ((eta + 1)^2 + k^2)",
)
def microfacet():
    out = []
    for alpha in (0.05, 0.25, 0.6):
        mats = MaterialTable.from_materials([Material("m", BSDFKind.MICROFACET, alpha=alpha, eta=ETA, k=K)])
        wo, wi = _upper(4000, 1), _upper(4000, 2)
        m = np.zeros(len(wo), np.int32)
        for exact_mode, mode in ((False, "cs184"), (True, "physical")):
            got = bsdfs.f(mats, m, wo.astype(np.float32), wi.astype(np.float32), exact=exact_mode)
            ref = beckmann_reference(wo, wi, alpha, ETA, K, exact_mode)
            keep = ref.max(axis=1) > 1e-6 * ref.max()  # far tails of D underflow in float32
            out.append(
                exact(f"microfacet f, alpha {alpha}, {mode}", got[keep], ref[keep], rtol=2e-3, atol=1e-6)
            )
            out.append(albedo_check(mats, alpha, exact_mode, mode))
    for exact_mode in (False, True):
        from ..bsdfs.microfacet import fresnel_conductor_approx, fresnel_conductor_exact

        fn = fresnel_conductor_exact if exact_mode else fresnel_conductor_approx
        e, k = np.asarray(ETA), np.asarray(K)
        out.append(
            exact(
                f"conductor Fresnel at normal incidence ({'exact' if exact_mode else 'cs184'})",
                fn(np.ones(1), e, k)[0],
                ((e - 1) ** 2 + k**2) / ((e + 1) ** 2 + k**2),
                rtol=1e-5,
            )
        )
    return out


def albedo_check(mats, alpha: float, exact_mode: bool, mode: str) -> stats.Result:
    """E[f cos / pdf] over `sample_f` (Monte Carlo) against the integral of f cos over the
    hemisphere (a 400 x 800 midpoint rule in the frame of the mirror direction)."""
    wo = np.array([math.sin(0.7), 0.0, math.cos(0.7)])
    n = 200_000
    u = np.random.default_rng(5).uniform(size=(n, 3)).astype(np.float32)
    wi, pdf, f = bsdfs.sample_f(
        mats, np.zeros(n, np.int32), np.tile(wo, (n, 1)).astype(np.float32), u, exact_mode
    )
    w = np.where(pdf[:, None] > 0, f * (np.abs(wi[:, 2]) / np.where(pdf > 0, pdf, 1))[:, None], 0)
    nt, npp = 400, 800
    t = (np.arange(nt) + 0.5) * (math.pi / 2) / nt
    p = (np.arange(npp) + 0.5) * 2 * math.pi / npp
    T, P = np.meshgrid(t, p, indexing="ij")
    dirs = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    dw = (np.sin(T) * (math.pi / 2 / nt) * (2 * math.pi / npp)).ravel()
    fq = bsdfs.f(
        mats,
        np.zeros(len(dirs), np.int32),
        np.tile(wo, (len(dirs), 1)).astype(np.float32),
        dirs.astype(np.float32),
        exact=exact_mode,
    ).astype(np.float64)
    integral = (fq * (dirs[:, 2] * dw)[:, None]).sum(axis=0)
    return stats.against_value(
        f"microfacet albedo, alpha {alpha}, {mode} (sampling vs quadrature)", w, integral
    )
