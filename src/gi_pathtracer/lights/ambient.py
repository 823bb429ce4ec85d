"""Ambient ('hemisphere') light (spec 4.2): uniform radiance over the +Y hemisphere of directions.

Sampled uniformly over that hemisphere: a local +z sample (x, y, z) maps to world (x, z, -y).
"""

from __future__ import annotations

import numpy as np

from ..sampling import UNIFORM_HEMISPHERE_PDF, uniform_hemisphere


def sample_L(light, p: np.ndarray, u: np.ndarray, mode):
    k = p.shape[0]
    w = uniform_hemisphere(u)
    wi = np.stack([w[:, 0], w[:, 2], -w[:, 1]], axis=1)
    L = np.broadcast_to(light.color, (k, 3)).astype(np.float32)
    return L, wi, np.full(k, np.inf, np.float32), np.full(k, UNIFORM_HEMISPHERE_PDF, np.float32)


def radiance(light, d: np.ndarray) -> np.ndarray:
    """Radiance arriving along -d for rays escaping in direction d (physical mode only)."""
    up = d[:, 1] > 0
    return np.where(up[:, None], light.color, 0).astype(np.float32)
