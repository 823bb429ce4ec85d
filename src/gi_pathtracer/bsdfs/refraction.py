"""Pure refraction (CS184's RefractionBSDF, spec 2.3): a delta lobe through the interface; total
internal reflection gives no sample (pdf 0)."""

from __future__ import annotations

import numpy as np

from .delta import f, pdf  # noqa: F401  (a delta lobe is never hit by chance: f = pdf = 0)
from .dielectric import radiance_scale, refract

IS_DELTA = True
DIRECTION_INDEPENDENT = False
REFRACTIVE = True  # its normal tells inside from outside: never flipped toward wo


def sample_f(materials, m: np.ndarray, wo: np.ndarray, u: np.ndarray, exact: bool = False):
    transmittance, ior = materials.transmittance[m], materials.ior[m]
    wi, eta, tir = refract(wo, ior)
    cos = np.maximum(np.abs(wi[:, 2]), np.float32(1e-8))
    val = transmittance * (radiance_scale(eta, exact) / cos)[:, None]
    val = np.where(tir[:, None], 0, val).astype(np.float32)
    return wi, np.where(tir, 0, 1).astype(np.float32), val
