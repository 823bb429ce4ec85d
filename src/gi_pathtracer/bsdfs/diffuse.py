"""Lambertian BSDF: ``f = reflectance / pi``, sampled with the cosine-weighted hemisphere."""

from __future__ import annotations

import numpy as np

from ..sampling import cosine_hemisphere

INV_PI = np.float32(1.0 / np.pi)


def f(reflectance: np.ndarray, wo: np.ndarray, wi: np.ndarray) -> np.ndarray:
    """CS184's diffuse value for any pair of directions (callers skip wi below the surface)."""
    return np.asarray(reflectance * INV_PI, np.float32)


def pdf(wo: np.ndarray, wi: np.ndarray) -> np.ndarray:
    return (np.maximum(wi[:, 2], 0) * INV_PI).astype(np.float32)


def sample_f(reflectance: np.ndarray, wo: np.ndarray, u: np.ndarray):
    """Cosine-weighted `wi` with pdf ``cos(theta) / pi``; returns (wi, pdf, f)."""
    wi, p = cosine_hemisphere(u)
    return wi, p, f(reflectance, wo, wi)
