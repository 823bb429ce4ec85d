"""Rectangular area light (spec 4.1): uniform points on the parallelogram, one-sided emission."""

from __future__ import annotations

import numpy as np

from ..vec import norm

from ..sampling import uniform_parallelogram


def sample_L(light, p: np.ndarray, u: np.ndarray, mode):
    """Sample the light from shading points `p` (K, 3); returns (L, wi, dist, pdf)."""
    q = uniform_parallelogram(light.position, light.dim_x, light.dim_y, u)
    d = q - p
    dist = norm(d).astype(np.float32)
    wi = d / np.maximum(dist, np.float32(1e-30))[:, None]
    cos_light = wi @ light.direction.astype(np.float32)
    pdf = mode.area_light_pdf(dist, cos_light, light.area)  # the CS184 pdf quirk lives in the mode
    lit = cos_light < 0  # one-sided: p must be on the side D points to
    L = np.where(lit[:, None], light.color, 0).astype(np.float32)
    return L, wi.astype(np.float32), dist, pdf
