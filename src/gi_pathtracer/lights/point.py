"""Point light (spec 4.2): a delta light at `position`."""

from __future__ import annotations

import numpy as np

from ..vec import norm


def sample_L(light, p: np.ndarray, u: np.ndarray, mode):
    d = light.position.astype(np.float32) - p
    dist = norm(d).astype(np.float32)
    wi = d / np.maximum(dist, np.float32(1e-30))[:, None]
    L = mode.point_light_radiance(light.color, dist)  # CS184: no 1/dist^2 falloff
    return L, wi.astype(np.float32), dist, np.ones(p.shape[0], np.float32)
