"""Perfect mirror (spec 2.3): ``wi = (-wo.x, -wo.y, wo.z)``, pdf 1 (a delta), value
``reflectance / |cos(wi)|`` so that the caller's ``f |cos| / pdf`` is the reflectance."""

from __future__ import annotations

import numpy as np


def reflect(wo: np.ndarray) -> np.ndarray:
    return np.stack([-wo[:, 0], -wo[:, 1], wo[:, 2]], axis=1).astype(np.float32)


def sample_f(reflectance: np.ndarray, wo: np.ndarray):
    wi = reflect(wo)
    cos = np.maximum(np.abs(wi[:, 2]), np.float32(1e-8))
    return wi, np.ones(wo.shape[0], np.float32), (reflectance / cos[:, None]).astype(np.float32)
