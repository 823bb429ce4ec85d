"""Beckmann microfacet conductor (spec 2.3): ``f = F G D / (4 cos(wo) cos(wi))`` above the surface.

Per-channel conductor index of refraction `eta` and absorption `k`; the half vector is sampled from
the Beckmann NDF (``pdf(wi) = D(h) cos(theta_h) / (4 wo . h)``). Quirks of the course code, fixed in
--physical mode (the `exact` flag):

* Smith's Lambda: CS184's constant is ``a pi`` where the Beckmann Lambda has ``a sqrt(pi)``.
* Fresnel: CS184 evaluates the usual conductor approximation at the angle of wi to the *macro*
  normal; physical mode uses the exact conductor Fresnel equations at the microfacet (wi . h).
"""

from __future__ import annotations

import math

import numpy as np


def erf(x: np.ndarray) -> np.ndarray:
    """Error function, Abramowitz & Stegun 7.1.26 (absolute error < 1.5e-7)."""
    s = np.sign(x)
    a = np.abs(x)
    t = 1 / (1 + 0.3275911 * a)
    poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))))
    return s * (1 - poly * np.exp(-a * a))


def beckmann_D(h_z: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    c2 = np.maximum(h_z * h_z, 1e-12)
    tan2 = (1 - c2) / c2
    return np.where(h_z > 0, np.exp(-tan2 / (alpha * alpha)) / (math.pi * alpha * alpha * c2 * c2), 0)


def smith_lambda(w_z: np.ndarray, alpha: np.ndarray, exact: bool) -> np.ndarray:
    theta = np.arccos(np.clip(w_z, -1 + 1e-5, 1 - 1e-5))
    a = 1 / (alpha * np.tan(theta))
    k = math.sqrt(math.pi) if exact else math.pi  # the course's constant (quirk) vs Beckmann's
    return 0.5 * (erf(a) - 1 + np.exp(-a * a) / (a * k))


def fresnel_conductor_approx(c: np.ndarray, eta: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The usual air-conductor approximation CS184 uses (per RGB channel)."""
    c = c[:, None]
    e2k2 = eta * eta + k * k
    rs = (e2k2 - 2 * eta * c + c * c) / (e2k2 + 2 * eta * c + c * c)
    rp = (e2k2 * c * c - 2 * eta * c + 1) / (e2k2 * c * c + 2 * eta * c + 1)
    return (rs + rp) / 2


def fresnel_conductor_exact(c: np.ndarray, eta: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Exact Fresnel reflectance of a conductor (complex index eta + i k) in air, per channel."""
    c = np.clip(c, 0, 1)[:, None]
    c2 = c * c
    s2 = 1 - c2
    t0 = eta * eta - k * k - s2
    a2b2 = np.sqrt(t0 * t0 + 4 * eta * eta * k * k)
    a = np.sqrt(np.maximum(0.5 * (a2b2 + t0), 0))
    t1 = a2b2 + c2
    t2 = 2 * c * a
    rs = (t1 - t2) / (t1 + t2)
    t3 = c2 * a2b2 + s2 * s2
    t4 = t2 * s2
    rp = rs * (t3 - t4) / (t3 + t4)
    return (rs + rp) / 2


IS_DELTA = False
DIRECTION_INDEPENDENT = False
REFRACTIVE = False


def f(materials, m: np.ndarray, wo: np.ndarray, wi: np.ndarray, exact: bool = False) -> np.ndarray:
    """(N, 3) BSDF values of materials `m`; zero unless both directions are above the surface."""
    return beckmann_f(materials.alpha[m], materials.eta[m], materials.k[m], wo, wi, exact)


def pdf(materials, m: np.ndarray, wo: np.ndarray, wi: np.ndarray) -> np.ndarray:
    """(N,) solid-angle pdf of `sample_f` producing wi."""
    return beckmann_pdf(materials.alpha[m], wo, wi)


def sample_f(materials, m: np.ndarray, wo: np.ndarray, u: np.ndarray, exact: bool = False):
    """Half vector from the Beckmann NDF; returns (wi, pdf, f)."""
    return beckmann_sample_f(materials.alpha[m], materials.eta[m], materials.k[m], wo, u[:, :2], exact)


def beckmann_f(
    alpha: np.ndarray, eta: np.ndarray, k: np.ndarray, wo: np.ndarray, wi: np.ndarray, exact: bool
) -> np.ndarray:
    """(N, 3) ``F G D / (4 cos(wo) cos(wi))``; zero unless both directions are above the surface."""
    ok = (wo[:, 2] > 0) & (wi[:, 2] > 0)
    h = wo + wi
    h = h / np.maximum(np.linalg.norm(h, axis=1, keepdims=True), 1e-12)
    D = beckmann_D(h[:, 2], alpha)
    # Lambda only matters above the surface; clamping keeps the masked rows finite.
    lam = smith_lambda(np.maximum(wi[:, 2], 1e-6), alpha, exact) + smith_lambda(
        np.maximum(wo[:, 2], 1e-6), alpha, exact
    )
    G = 1 / np.maximum(1 + lam, 1e-6)
    if exact:
        F = fresnel_conductor_exact(np.einsum("ij,ij->i", wi, h), eta, k)
    else:
        F = fresnel_conductor_approx(wi[:, 2], eta, k)
    denom = np.maximum(4 * wo[:, 2] * wi[:, 2], 1e-12)
    val = F * (G * D / denom)[:, None]
    return np.where(ok[:, None], val, 0).astype(np.float32)


def beckmann_pdf(alpha: np.ndarray, wo: np.ndarray, wi: np.ndarray) -> np.ndarray:
    ok = (wo[:, 2] > 0) & (wi[:, 2] > 0)
    h = wo + wi
    h = h / np.maximum(np.linalg.norm(h, axis=1, keepdims=True), 1e-12)
    wh = np.einsum("ij,ij->i", wi, h)
    p = beckmann_D(h[:, 2], alpha) * h[:, 2] / np.maximum(4 * wh, 1e-12)
    return np.where(ok & (wh > 0), p, 0).astype(np.float32)


def beckmann_sample_f(
    alpha: np.ndarray, eta: np.ndarray, k: np.ndarray, wo: np.ndarray, u: np.ndarray, exact: bool
):
    """Half vector from the Beckmann NDF: ``theta_h = atan(sqrt(-alpha^2 ln(1 - u0)))``, ``phi = 2 pi u1``."""
    tan2 = -alpha * alpha * np.log(np.maximum(1 - u[:, 0], 1e-12))
    cos_h = 1 / np.sqrt(1 + tan2)
    sin_h = np.sqrt(np.maximum(0, 1 - cos_h * cos_h))
    phi = 2 * math.pi * u[:, 1]
    h = np.stack([sin_h * np.cos(phi), sin_h * np.sin(phi), cos_h], axis=1)
    wi = 2 * np.einsum("ij,ij->i", wo, h)[:, None] * h - wo
    wi = wi.astype(np.float32)
    p = beckmann_pdf(alpha, wo, wi)
    val = beckmann_f(alpha, eta, k, wo, wi, exact)
    bad = p <= 0
    return wi, np.where(bad, 0, p).astype(np.float32), np.where(bad[:, None], 0, val).astype(np.float32)
