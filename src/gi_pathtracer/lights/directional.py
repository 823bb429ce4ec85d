"""Directional light (spec 4.2): radiance from one direction, infinitely far."""

from __future__ import annotations

import numpy as np

from .base import Emitter


class DirectionalEmitter(Emitter):
    def sample_L(self, p: np.ndarray, u: np.ndarray):
        k = p.shape[0]
        wi = np.broadcast_to(self.mode.directional_direction(self.light).astype(np.float32), (k, 3)).copy()
        L = np.broadcast_to(self.light.color, (k, 3)).astype(np.float32)
        return L, wi, np.full(k, np.inf, np.float32), np.ones(k, np.float32)
