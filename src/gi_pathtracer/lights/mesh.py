"""Emissive surfaces as a sampled light (--physical mode): pick a primitive by area, then a
uniform point on it; the area pdf ``1 / A_total`` becomes ``dist^2 / (A_total |cos|)``."""

from __future__ import annotations

import numpy as np

from ..sampling import uniform_sphere, uniform_triangle
from ..vec import dot, norm
from .base import Emitter


class MeshEmitter(Emitter):
    """Precomputed arrays of the emissive triangles and spheres of one MESH light."""

    dims = 3  # a point on a primitive, and which primitive

    def __init__(self, light, scene, mode) -> None:
        super().__init__(light, scene, mode)
        tri = np.asarray(light.triangles if light.triangles is not None else [], np.int64)
        sph = np.asarray(light.spheres if light.spheres is not None else [], np.int64)
        v = scene.vertices.astype(np.float64)
        f = scene.faces[tri]
        a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
        cross = np.cross(b - a, c - a)
        tri_area = 0.5 * np.linalg.norm(cross, axis=1)
        self.tri_v = np.stack([a, b, c], axis=1).astype(np.float32)  # (T, 3, 3)
        self.tri_n = (cross / np.maximum(2 * tri_area, 1e-30)[:, None]).astype(np.float32)
        self.sph_c = scene.sphere_center[sph].astype(np.float32)
        self.sph_r = scene.sphere_radius[sph].astype(np.float32)
        sph_area = 4 * np.pi * self.sph_r.astype(np.float64) ** 2
        mats = np.concatenate([scene.face_material[tri], scene.sphere_material[sph]]).astype(np.int64)
        self.Le = scene.materials.emission[mats].astype(np.float32)
        self.two_sided = scene.materials.two_sided_emission[mats]
        area = np.concatenate([tri_area, sph_area])
        self.n_tri = tri.size
        self.total_area = float(area.sum())
        self.cdf = np.cumsum(area) / max(self.total_area, 1e-300)

    def bounds(self) -> tuple[np.ndarray, float] | None:
        """The box around its triangles' vertices and its spheres, as a ball."""
        if self.cdf.size == 0:
            return None
        r = self.sph_r.astype(np.float64)[:, None]
        points = self.tri_v.reshape(-1, 3).astype(np.float64)
        lo = np.min(np.concatenate([points, self.sph_c - r]), axis=0)
        hi = np.max(np.concatenate([points, self.sph_c + r]), axis=0)
        return 0.5 * (lo + hi), float(0.5 * np.linalg.norm(hi - lo))

    def solid_angle_pdf(self, dist2: np.ndarray, abs_cos_light: np.ndarray) -> np.ndarray:
        """The area pdf 1 / A_total as a solid-angle pdf (inf or nan where the cosine is 0)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return dist2 / (self.total_area * abs_cos_light)

    def sample_L(self, p: np.ndarray, u: np.ndarray):
        k = p.shape[0]
        prim = np.minimum(np.searchsorted(self.cdf, u[:, 2], side="right"), self.cdf.size - 1)
        q = np.zeros((k, 3), np.float32)
        nq = np.zeros((k, 3), np.float32)
        is_tri = prim < self.n_tri
        if np.any(is_tri):
            t = prim[is_tri]
            b = uniform_triangle(u[is_tri, :2])
            q[is_tri] = np.einsum("ij,ijk->ik", b, self.tri_v[t])
            nq[is_tri] = self.tri_n[t]
        if np.any(~is_tri):
            s = prim[~is_tri] - self.n_tri
            n = uniform_sphere(u[~is_tri, :2])
            q[~is_tri] = self.sph_c[s] + self.sph_r[s, None] * n
            nq[~is_tri] = n
        d = q - p
        dist = norm(d).astype(np.float32)
        wi = d / np.maximum(dist, np.float32(1e-30))[:, None]
        cos_l = -dot(wi, nq)  # cosine at the light, toward p
        lit = self.two_sided[prim] | (cos_l > 0)
        pdf = self.solid_angle_pdf(dist * dist, np.abs(cos_l)).astype(np.float32)
        good = lit & np.isfinite(pdf) & (pdf > 0)
        L = np.where(good[:, None], self.Le[prim], 0).astype(np.float32)
        pdf = np.where(good, pdf, 1).astype(np.float32)
        return L, wi.astype(np.float32), dist, pdf

    def pdf_hit(self, p: np.ndarray, x: np.ndarray, n_x: np.ndarray, wi: np.ndarray) -> np.ndarray:
        cos_l = np.abs(np.sum(wi * n_x, axis=1))
        return np.where(cos_l > 0, self.solid_angle_pdf(np.sum((x - p) ** 2, axis=1), cos_l), 0).astype(
            np.float32
        )
