"""Smooth glass (CS184's GlassBSDF, spec 2.3): reflect with probability F (pdf F), else refract
(pdf 1 - F); total internal reflection always reflects. Both lobes are deltas.

Fresnel is Schlick's approximation in cs184 mode and the exact dielectric equations in physical
mode (`exact`); see `dielectric.py` for that quirk and for radiance scaling.
"""

from __future__ import annotations

import numpy as np

from .delta import f, pdf  # noqa: F401  (a delta lobe is never hit by chance: f = pdf = 0)
from .dielectric import fresnel_dielectric, radiance_scale, refract, schlick
from .mirror import reflect

IS_DELTA = True
DIRECTION_INDEPENDENT = False
REFRACTIVE = True  # its normal tells inside from outside: never flipped toward wo


def sample_f(materials, m: np.ndarray, wo: np.ndarray, u: np.ndarray, exact: bool = False):
    reflectance, transmittance, ior = materials.reflectance[m], materials.transmittance[m], materials.ior[m]
    u = u[:, 2]  # dims 0-1 are the direction's (unused by a delta lobe); 2 picks the lobe
    t_wi, eta, tir = refract(wo, ior)
    F = fresnel_dielectric(wo[:, 2], eta) if exact else schlick(wo[:, 2], ior)
    F = np.where(tir, 1, F).astype(np.float32)
    r_wi = reflect(wo)
    do_reflect = u < F
    wi = np.where(do_reflect[:, None], r_wi, t_wi).astype(np.float32)
    cos = np.maximum(np.abs(wi[:, 2]), np.float32(1e-8))
    p = np.where(do_reflect, F, 1 - F).astype(np.float32)
    val_r = reflectance * (F / cos)[:, None]
    val_t = transmittance * ((1 - F) * radiance_scale(eta, exact) / cos)[:, None]
    return wi, p, np.where(do_reflect[:, None], val_r, val_t).astype(np.float32)
