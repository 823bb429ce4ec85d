"""Point light (spec 4.2): a delta light at `position`."""

from __future__ import annotations

import numpy as np

from ..vec import norm
from .base import Emitter


class PointEmitter(Emitter):
    def bounds(self) -> tuple[np.ndarray, float]:
        return self.light.position.astype(np.float64), 0.0

    def sample_L(self, p: np.ndarray, u: np.ndarray):
        d = self.light.position.astype(np.float32) - p
        dist = norm(d).astype(np.float32)
        wi = d / np.maximum(dist, np.float32(1e-30))[:, None]
        L = self.mode.point_light_radiance(self.light.color, dist)  # CS184: no 1/dist^2 falloff
        return L, wi.astype(np.float32), dist, np.ones(p.shape[0], np.float32)
