"""The emission 'BSDF' of CS184: it emits `radiance` and reflects nothing (f = 0).

Sampling still draws a cosine-weighted direction (as CS184 does) and returns f = 0, so a path that
reaches a light and bounces on carries no throughput.
"""

from __future__ import annotations

import numpy as np

from ..sampling import cosine_hemisphere
from ..vec import dot, scale
from .diffuse import cosine_pdf

IS_DELTA = False
DIRECTION_INDEPENDENT = True
REFRACTIVE = False


def f(
    materials, m: np.ndarray, wo: np.ndarray | None, wi: np.ndarray | None, exact: bool = False
) -> np.ndarray:
    return np.zeros((m.shape[0], 3), np.float32)


def pdf(materials, m: np.ndarray, wo: np.ndarray, wi: np.ndarray) -> np.ndarray:
    return cosine_pdf(wi)


def sample_f(materials, m: np.ndarray, wo: np.ndarray, u: np.ndarray, exact: bool = False):
    wi, p = cosine_hemisphere(u[:, :2])
    return wi, p, f(materials, m, wo, wi)


def Le(emission: np.ndarray, two_sided: np.ndarray, ng: np.ndarray, wo_world: np.ndarray) -> np.ndarray:
    """Emitted radiance toward `wo_world` (unit, pointing away from the surface).

    CGL `<emission>` (3-1) is the same in every direction and on both faces; one-sided emitters
    (area lights made geometry in --physical mode) emit only on the side their normal faces.
    """
    on = two_sided | (dot(ng, wo_world) > 0)
    return scale(emission.astype(np.float32, copy=False), on.astype(np.float32))
