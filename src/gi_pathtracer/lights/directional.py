"""Directional light (spec 4.2): radiance from one direction, infinitely far."""

from __future__ import annotations

import numpy as np


def sample_L(light, p: np.ndarray, u: np.ndarray, mode):
    k = p.shape[0]
    wi = np.broadcast_to(mode.directional_direction(light).astype(np.float32), (k, 3)).copy()
    L = np.broadcast_to(light.color, (k, 3)).astype(np.float32)
    return L, wi, np.full(k, np.inf, np.float32), np.ones(k, np.float32)
