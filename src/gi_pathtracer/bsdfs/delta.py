"""`f` and `pdf` shared by the Dirac-delta BSDFs (mirror, refraction, glass).

A delta lobe is hit by a given direction pair with probability zero, so both are 0 for any
(wo, wi); the lobe's weight comes only from `sample_f` (its ``f / pdf`` pair).
"""

from __future__ import annotations

import numpy as np


def f(
    materials, m: np.ndarray, wo: np.ndarray | None, wi: np.ndarray | None, exact: bool = False
) -> np.ndarray:
    return np.zeros((m.shape[0], 3), np.float32)


def pdf(materials, m: np.ndarray, wo: np.ndarray, wi: np.ndarray) -> np.ndarray:
    return np.zeros(m.shape[0], np.float32)
