"""Rectangular area light (spec 4.1): uniform points on the parallelogram, one-sided emission."""

from __future__ import annotations

import numpy as np

from ..sampling import parallelogram_corner, uniform_parallelogram
from ..vec import norm, outer, scale
from .base import Emitter


class AreaEmitter(Emitter):
    def __init__(self, light, scene, mode) -> None:
        super().__init__(light, scene, mode)
        self.D = light.direction.astype(np.float32)
        self.color = light.color.astype(np.float32)
        self.area = light.area  # (a property computing two norms: once, not per call)
        # `uniform_parallelogram`'s matrix (dim_x, dim_y, corner) as float32, for the compiled kernel
        corner = parallelogram_corner(light.position, light.dim_x, light.dim_y)
        self.sample_axes = np.vstack([light.dim_x, light.dim_y, corner]).astype(np.float32)

    def bounds(self) -> tuple[np.ndarray, float]:
        light = self.light
        half_diagonals = 0.5 * (light.dim_x + light.dim_y), 0.5 * (light.dim_x - light.dim_y)
        return light.position.astype(np.float64), float(max(np.linalg.norm(h) for h in half_diagonals))

    def solid_angle_pdf(self, dist: np.ndarray, cos_light: np.ndarray) -> np.ndarray:
        """The area pdf 1/A as a solid-angle pdf, for a light point at `dist` whose normal makes
        `cos_light` with wi. The CS184 quirk of this conversion lives in `Mode.area_light_pdf`."""
        return self.mode.area_light_pdf(dist, cos_light, self.area)

    def sample_L(self, p: np.ndarray, u: np.ndarray):
        light = self.light
        q = uniform_parallelogram(light.position, light.dim_x, light.dim_y, u)
        d = q - p
        dist = norm(d).astype(np.float32, copy=False)
        wi = scale(d, 1 / np.maximum(dist, np.float32(1e-30)))
        cos_light = wi @ self.D
        pdf = self.solid_angle_pdf(dist, cos_light)
        lit = cos_light < 0  # one-sided: p must be on the side D points to
        L = outer(lit.astype(np.float32), self.color)
        return L, wi.astype(np.float32, copy=False), dist, pdf

    def pdf_hit(self, p: np.ndarray, x: np.ndarray, n_x: np.ndarray, wi: np.ndarray) -> np.ndarray:
        return self.solid_angle_pdf(np.sqrt(np.sum((x - p) ** 2, axis=1)), wi @ self.D)
