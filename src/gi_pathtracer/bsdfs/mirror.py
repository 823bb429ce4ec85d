"""Perfect mirror (spec 2.3): ``wi = (-wo.x, -wo.y, wo.z)``, pdf 1 (a delta), value
``reflectance / |cos(wi)|`` so that the caller's ``f |cos| / pdf`` is the reflectance."""

from __future__ import annotations

import numpy as np

from .delta import f, pdf  # noqa: F401  (a delta lobe is never hit by chance: f = pdf = 0)

IS_DELTA = True
DIRECTION_INDEPENDENT = False
REFRACTIVE = False


def reflect(wo: np.ndarray) -> np.ndarray:
    return np.stack([-wo[:, 0], -wo[:, 1], wo[:, 2]], axis=1).astype(np.float32)


def sample_f(materials, m: np.ndarray, wo: np.ndarray, u: np.ndarray, exact: bool = False):
    wi = reflect(wo)
    cos = np.maximum(np.abs(wi[:, 2]), np.float32(1e-8))
    return wi, np.ones(wo.shape[0], np.float32), (materials.reflectance[m] / cos[:, None]).astype(np.float32)
