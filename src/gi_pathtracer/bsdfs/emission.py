"""The emission 'BSDF' of CS184: it emits `radiance` and reflects nothing (f = 0).

Sampling still draws a cosine-weighted direction (as CS184 does) and returns f = 0, so a path that
reaches a light and bounces on carries no throughput.
"""

from __future__ import annotations

import numpy as np

from ..sampling import cosine_hemisphere
from ..vec import dot, scale


def f(wo: np.ndarray, wi: np.ndarray) -> np.ndarray:
    return np.zeros((wo.shape[0], 3), np.float32)


def pdf(wo: np.ndarray, wi: np.ndarray) -> np.ndarray:
    return (np.maximum(wi[:, 2], 0) / np.float32(np.pi)).astype(np.float32)


def sample_f(wo: np.ndarray, u: np.ndarray):
    wi, p = cosine_hemisphere(u)
    return wi, p, f(wo, wi)


def Le(emission: np.ndarray, two_sided: np.ndarray, ng: np.ndarray, wo_world: np.ndarray) -> np.ndarray:
    """Emitted radiance toward `wo_world` (unit, pointing away from the surface).

    CGL `<emission>` (3-1) is the same in every direction and on both faces; one-sided emitters
    (area lights made geometry in --physical mode) emit only on the side their normal faces.
    """
    on = two_sided | (dot(ng, wo_world) > 0)
    return scale(emission.astype(np.float32, copy=False), on.astype(np.float32))
