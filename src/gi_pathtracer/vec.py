"""Row-wise vector helpers for (N, 3) float32 batches (faster than einsum / linalg.norm)."""

from __future__ import annotations

import numpy as np


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) dot products of matching rows."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def norm(a: np.ndarray) -> np.ndarray:
    """(N,) Euclidean lengths of rows."""
    return np.sqrt(dot(a, a))
