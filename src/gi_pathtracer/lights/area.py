"""Rectangular area light (spec 4.1): uniform points on the parallelogram, one-sided emission."""

from __future__ import annotations

import numpy as np

from ..sampling import uniform_parallelogram
from ..vec import norm, outer, scale


def sample_L(light, p: np.ndarray, u: np.ndarray, mode):
    """Sample the light from shading points `p` (K, 3); returns (L, wi, dist, pdf)."""
    q = uniform_parallelogram(light.position, light.dim_x, light.dim_y, u)
    d = q - p
    dist = norm(d).astype(np.float32)
    wi = scale(d, 1 / np.maximum(dist, np.float32(1e-30)))
    cos_light = wi @ light.direction.astype(np.float32)
    pdf = mode.area_light_pdf(dist, cos_light, light.area)  # the CS184 pdf quirk lives in the mode
    lit = cos_light < 0  # one-sided: p must be on the side D points to
    L = outer(lit.astype(np.float32), light.color.astype(np.float32))
    return L, wi.astype(np.float32, copy=False), dist, pdf
