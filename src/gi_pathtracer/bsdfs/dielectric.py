"""Smooth dielectrics: pure refraction and Fresnel-weighted glass (spec 2.3), both deltas.

Conventions (local frame, normal +z): a ray entering from the +z side has ``eta = 1 / ior``,
leaving has ``eta = ior`` (eta = n(wo side) / n(wi side)).

Quirks of the course code, fixed in --physical mode (the `exact` flag):

* Fresnel: CS184 uses Schlick's approximation with ``|cos(wo)|`` on either side; physical mode
  uses the exact dielectric Fresnel equations (unpolarised).
* Radiance across the interface: CS184 scales refracted radiance by ``1 / eta^2``; radiance
  invariance (L / n^2 is conserved) gives ``eta^2`` for camera paths, as pbrt and Mitsuba use.
  The two agree for paths that enter and leave a closed object (the factors cancel).
"""

from __future__ import annotations

import numpy as np

from .mirror import reflect


def refract(wo: np.ndarray, ior: np.ndarray):
    """Refracted directions; returns (wi, eta, total_internal_reflection mask)."""
    entering = wo[:, 2] > 0
    eta = np.where(entering, 1.0 / ior, ior).astype(np.float32)
    cos2_t = 1 - eta * eta * (1 - wo[:, 2] * wo[:, 2])
    tir = cos2_t < 0
    cos_t = np.sqrt(np.maximum(cos2_t, 0))
    wi = np.stack([-eta * wo[:, 0], -eta * wo[:, 1], np.where(entering, -cos_t, cos_t)], axis=1).astype(np.float32)
    return wi, eta, tir


def schlick(cos_o: np.ndarray, ior: np.ndarray) -> np.ndarray:
    r0 = ((1 - ior) / (1 + ior)) ** 2
    return (r0 + (1 - r0) * (1 - np.abs(cos_o)) ** 5).astype(np.float32)


def fresnel_dielectric(cos_o: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """Exact unpolarised Fresnel reflectance; eta = n(wo side) / n(wi side) (1 on TIR)."""
    ci = np.abs(cos_o)
    sin2_t = eta * eta * (1 - ci * ci)
    tir = sin2_t >= 1
    ct = np.sqrt(np.maximum(0, 1 - sin2_t))
    # n_i = 1 and n_t = 1 / eta up to a common factor
    n_t = 1 / eta
    rs = (ci - n_t * ct) / (ci + n_t * ct)
    rp = (n_t * ci - ct) / (n_t * ci + ct)
    return np.where(tir, 1, 0.5 * (rs * rs + rp * rp)).astype(np.float32)


def _radiance_scale(eta: np.ndarray, exact: bool) -> np.ndarray:
    return (eta * eta) if exact else 1 / (eta * eta)


def sample_refraction(transmittance: np.ndarray, ior: np.ndarray, wo: np.ndarray, exact: bool):
    wi, eta, tir = refract(wo, ior)
    cos = np.maximum(np.abs(wi[:, 2]), np.float32(1e-8))
    val = transmittance * (_radiance_scale(eta, exact) / cos)[:, None]
    val = np.where(tir[:, None], 0, val).astype(np.float32)
    return wi, np.where(tir, 0, 1).astype(np.float32), val


def sample_glass(reflectance: np.ndarray, transmittance: np.ndarray, ior: np.ndarray, wo: np.ndarray,
                 u: np.ndarray, exact: bool):
    """Reflect with probability F (pdf F), else refract (pdf 1 - F); TIR always reflects."""
    t_wi, eta, tir = refract(wo, ior)
    F = fresnel_dielectric(wo[:, 2], eta) if exact else schlick(wo[:, 2], ior)
    F = np.where(tir, 1, F).astype(np.float32)
    r_wi = reflect(wo)
    do_reflect = u < F
    wi = np.where(do_reflect[:, None], r_wi, t_wi).astype(np.float32)
    cos = np.maximum(np.abs(wi[:, 2]), np.float32(1e-8))
    pdf = np.where(do_reflect, F, 1 - F).astype(np.float32)
    val_r = reflectance * (F / cos)[:, None]
    val_t = transmittance * ((1 - F) * _radiance_scale(eta, exact) / cos)[:, None]
    return wi, pdf, np.where(do_reflect[:, None], val_r, val_t).astype(np.float32)
