"""Smooth dielectric interfaces: refraction, Fresnel and radiance scaling, shared by the
`refraction` and `glass` BSDFs (spec 2.3).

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


def refract(wo: np.ndarray, ior: np.ndarray):
    """Refracted directions; returns (wi, eta, total_internal_reflection mask)."""
    entering = wo[:, 2] > 0
    eta = np.where(entering, 1.0 / ior, ior).astype(np.float32)
    cos2_t = 1 - eta * eta * (1 - wo[:, 2] * wo[:, 2])
    tir = cos2_t < 0
    cos_t = np.sqrt(np.maximum(cos2_t, 0))
    wi = np.stack([-eta * wo[:, 0], -eta * wo[:, 1], np.where(entering, -cos_t, cos_t)], axis=1).astype(
        np.float32
    )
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


def radiance_scale(eta: np.ndarray, exact: bool) -> np.ndarray:
    """Factor on radiance refracted into a medium (eta = n(wo side) / n(wi side)): CS184's
    ``1 / eta^2``, or ``eta^2`` from radiance invariance in physical mode."""
    return (eta * eta) if exact else 1 / (eta * eta)
