"""Ambient ('hemisphere') light (spec 4.2): uniform radiance over the +Y hemisphere of directions.

Sampled uniformly over that hemisphere: a local +z sample (x, y, z) maps to world (x, z, -y).
Rays that escape see it only in physical mode (`Mode.ambient_visible`, applied by `LightSet`).
"""

from __future__ import annotations

import numpy as np

from ..sampling import UNIFORM_HEMISPHERE_PDF, uniform_hemisphere
from .base import Emitter


class AmbientEmitter(Emitter):
    at_infinity = True

    def sample_L(self, p: np.ndarray, u: np.ndarray):
        k = p.shape[0]
        w = uniform_hemisphere(u)
        wi = np.stack([w[:, 0], w[:, 2], -w[:, 1]], axis=1)
        L = np.broadcast_to(self.light.color, (k, 3)).astype(np.float32)
        return L, wi, np.full(k, np.inf, np.float32), np.full(k, UNIFORM_HEMISPHERE_PDF, np.float32)

    def pdf_escaped(self, wi: np.ndarray) -> np.ndarray:
        return np.where(wi[:, 1] > 0, UNIFORM_HEMISPHERE_PDF, 0).astype(np.float32)

    def radiance(self, d: np.ndarray) -> np.ndarray:
        up = d[:, 1] > 0
        return np.where(up[:, None], self.light.color, 0).astype(np.float32)
