"""Diffuse image textures: the albedo of a hit read from an image through the mesh's UVs.

A textured material (`Material(texture=...)`, glTF base-colour maps, OBJ/MTL ``map_Kd``) keeps
its image in `Scene.textures`. A render turns every texel into a material of its own
(`with_texels`, once per render: the material's other values, its reflectance times the texel),
and `Accel.intersect` returns, for a hit on a textured face, the material of one of the four
texels around the hit's UV, chosen with its bilinear weight as probability (`Texels.pick`). So
each hit's *expected* albedo is the bilinearly filtered one (stochastic texture filtering: the
albedo enters the estimator linearly at each vertex, so the pixel means are those of bilinear
filtering), and every BSDF, light sampler, AOV and both integrators see an ordinary material:
no code outside this module and one line of `Accel` knows about textures. The choice is a hash
of the ray (its origin's and direction's bits): deterministic, so images stay bit-identical for
any thread count or backend and the two integrators make the same choice.

UVs follow OpenGL (and trimesh): (0, 0) is the image's bottom-left corner; they wrap around
(repeat) outside [0, 1].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scene.material import MaterialTable
from .scene.model import Scene


@dataclass
class Texels:
    """Where each textured material's texels start in the render's material table."""

    first: np.ndarray  # (M,) int64: the material id of texel (0, 0), -1 for untextured materials
    width: np.ndarray  # (M,) int64
    height: np.ndarray  # (M,) int64
    uvs: np.ndarray  # (V, 2) float32 per-vertex UVs (zeros where a mesh has none)
    faces: np.ndarray  # (F, 3) int32

    def pick(self, material: np.ndarray, f: np.ndarray, bu: np.ndarray, bv: np.ndarray, o, d) -> np.ndarray:
        """The hits' material ids with textured materials replaced by one of the four texels
        around the hit's UV (bilinear weights as probabilities). `f` faces and (`bu`, `bv`)
        barycentrics of the hits, `o`, `d` the rays (their bits seed the choice)."""
        textured = (material >= 0) & (np.take(self.first, np.maximum(material, 0)) >= 0)
        idx = np.nonzero(textured)[0]
        if idx.size == 0:
            return material
        m = material[idx]
        fv = self.faces[f[idx]]
        u, v = bu[idx, None], bv[idx, None]
        uv = self.uvs[fv[:, 0]] * (1 - u - v) + self.uvs[fv[:, 1]] * u + self.uvs[fv[:, 2]] * v
        w, h = self.width[m], self.height[m]
        x = uv[:, 0].astype(np.float64) * w - 0.5  # texel centres at half-integers
        y = (1 - uv[:, 1].astype(np.float64)) * h - 0.5  # row 0 is the image's top
        x0, y0 = np.floor(x), np.floor(y)
        r1, r2 = _ray_uniforms(o[idx], d[idx])
        xi = (x0 + (r1 < x - x0)).astype(np.int64) % w
        yi = (y0 + (r2 < y - y0)).astype(np.int64) % h
        out = material.copy()
        out[idx] = self.first[m] + yi * w + xi
        return out


def with_texels(scene: Scene) -> tuple[Scene, Texels | None]:
    """The scene with one material per texel appended to its table, and where they are (None and
    the scene itself when nothing is textured)."""
    if not scene.textures:
        return scene, None
    base = scene.materials
    n_base = len(base)
    first = np.full(n_base, -1, np.int64)
    width = np.zeros(n_base, np.int64)
    height = np.zeros(n_base, np.int64)
    rows, refl = [], []
    next_id = n_base
    for mid, image in sorted(scene.textures.items()):
        h, w = image.shape[:2]
        first[mid], width[mid], height[mid] = next_id, w, h
        rows.append(np.full(h * w, mid, np.int64))
        refl.append(image.reshape(-1, 3) * base.reflectance[mid])
        next_id += h * w
    src = np.concatenate(rows)
    table = MaterialTable(
        names=base.names + [base.names[i] for i in src.tolist()],  # (shared string objects)
        kind=np.concatenate([base.kind, base.kind[src]]),
        reflectance=np.concatenate([base.reflectance, np.concatenate(refl).astype(np.float32)]),
        transmittance=np.concatenate([base.transmittance, base.transmittance[src]]),
        emission=np.concatenate([base.emission, base.emission[src]]),
        two_sided_emission=np.concatenate([base.two_sided_emission, base.two_sided_emission[src]]),
        ior=np.concatenate([base.ior, base.ior[src]]),
        roughness=np.concatenate([base.roughness, base.roughness[src]]),
        alpha=np.concatenate([base.alpha, base.alpha[src]]),
        eta=np.concatenate([base.eta, base.eta[src]]),
        k=np.concatenate([base.k, base.k[src]]),
    )
    uvs = np.zeros((len(scene.vertices), 2), np.float32)  # physical mode appends lamp vertices
    if scene.uvs is not None:
        uvs[: len(scene.uvs)] = scene.uvs
    return scene.replace(materials=table), Texels(first, width, height, uvs, scene.faces.astype(np.int32))


def _ray_uniforms(o: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two uniforms in [0, 1) per ray from the bits of its origin and direction (splitmix64)."""
    bits = np.ascontiguousarray(np.c_[o, d], np.float32).view(np.uint32).astype(np.uint64)
    h = np.zeros(len(bits), np.uint64)
    with np.errstate(over="ignore"):
        for c in range(6):
            h = (h ^ bits[:, c]) * np.uint64(0x9E3779B97F4A7C15)
            h ^= h >> np.uint64(31)
        h = (h ^ (h >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        h = (h ^ (h >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        h ^= h >> np.uint64(31)
    lo = (h & np.uint64(0xFFFFFFFF)).astype(np.float64) / 2.0**32
    hi = (h >> np.uint64(32)).astype(np.float64) / 2.0**32
    return lo, hi
