"""Lambertian BSDF: ``f = reflectance / pi``, sampled with the cosine-weighted hemisphere."""

from __future__ import annotations

import numpy as np

from ..sampling import cosine_hemisphere
from ..vec import take

IS_DELTA = False
DIRECTION_INDEPENDENT = True  # f ignores wo and wi (callers may skip local frames)
REFRACTIVE = False

INV_PI = np.float32(1.0 / np.pi)


def f(
    materials, m: np.ndarray, wo: np.ndarray | None, wi: np.ndarray | None, exact: bool = False
) -> np.ndarray:
    """CS184's diffuse value for any pair of directions (callers skip wi below the surface)."""
    return np.asarray(take(materials.reflectance, m) * INV_PI, np.float32)


def pdf(materials, m: np.ndarray, wo: np.ndarray, wi: np.ndarray) -> np.ndarray:
    """Cosine-weighted hemisphere density ``max(cos(theta), 0) / pi``."""
    return cosine_pdf(wi)


def cosine_pdf(wi: np.ndarray) -> np.ndarray:
    return (np.maximum(wi[:, 2], 0) * INV_PI).astype(np.float32)


def sample_f(materials, m: np.ndarray, wo: np.ndarray, u: np.ndarray, exact: bool = False):
    """Cosine-weighted `wi` with pdf ``cos(theta) / pi``; returns (wi, pdf, f)."""
    wi, p = cosine_hemisphere(u[:, :2])
    return wi, p, f(materials, m, wo, wi)
