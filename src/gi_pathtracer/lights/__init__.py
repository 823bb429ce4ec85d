"""Lights: each kind returns ``(L, wi, dist, pdf)`` for a batch of shading points (spec 4).

`LightSet` is built once per render; it holds what the samplers need (e.g. the emissive
triangles' arrays) and answers the two questions the integrators ask: how many samples a light
gets (delta lights once, others ``-l`` times), and what radiance escaped rays see.
"""

from __future__ import annotations

import numpy as np

from ..scene.model import Light, LightKind, Scene
from . import ambient, area, directional, point, spot
from .mesh import MeshEmitter

_SAMPLERS = {
    LightKind.AREA: area.sample_L,
    LightKind.POINT: point.sample_L,
    LightKind.DIRECTIONAL: directional.sample_L,
    LightKind.AMBIENT: ambient.sample_L,
    LightKind.SPOT: spot.sample_L,
}


class LightSet:
    """The lights of a (mode-prepared) scene, ready to be sampled.

    Parameters
    ----------
    scene : Scene
        The scene as the mode renders it (`Mode.prepare_scene`).
    mode : Mode
    """

    def __init__(self, scene: Scene, mode) -> None:
        self.mode = mode
        self.lights: list[Light] = list(scene.lights)
        self._mesh = {i: MeshEmitter(lt, scene) for i, lt in enumerate(self.lights) if lt.kind == LightKind.MESH}
        # Which light (if any) a primitive's emission belongs to: MIS needs the light's pdf there.
        self.prim_light = np.full(scene.n_triangles + scene.n_spheres, -1, np.int32)
        for i, lt in enumerate(self.lights):
            if lt.triangles is not None and lt.kind in (LightKind.AREA, LightKind.MESH):
                self.prim_light[np.asarray(lt.triangles, np.int64)] = i
            if lt.spheres is not None:
                self.prim_light[scene.n_triangles + np.asarray(lt.spheres, np.int64)] = i

    def __len__(self) -> int:
        return len(self.lights)

    def n_samples(self, i: int, ns_area_light: int) -> int:
        """Samples per shading point: 1 for delta lights, `ns_area_light` (``-l``) otherwise."""
        return 1 if self.lights[i].is_delta else ns_area_light

    def dims(self, i: int) -> int:
        """Uniform numbers a sample of light `i` uses (emissive meshes pick a primitive too)."""
        return 3 if self.lights[i].kind == LightKind.MESH else 2

    def emits(self, i: int) -> bool:
        """False for lights that cannot contribute (CS184's spot lights), so no ray is wasted."""
        return not (self.lights[i].kind == LightKind.SPOT and not self.mode.spot_emits)

    def environment(self):
        """The environment map light's map, or None."""
        for light in self.lights:
            if light.kind == LightKind.ENVIRONMENT:
                return light.envmap
        return None

    def sample_L(self, i: int, p: np.ndarray, u: np.ndarray):
        """Sample light `i` from points `p` (K, 3) with uniforms `u` (K, `dims(i)`).

        Returns
        -------
        L : (K, 3) float32 incoming radiance (0 where the sample cannot light p)
        wi : (K, 3) float32 unit direction from p toward the light
        dist : (K,) float32 distance to the sample (inf for lights at infinity)
        pdf : (K,) float32 solid-angle pdf (1 for delta lights)
        """
        light = self.lights[i]
        if light.kind == LightKind.MESH:
            return self._mesh[i].sample_L(p, u, self.mode)
        if light.kind == LightKind.ENVIRONMENT:
            return light.envmap.sample_L(light, p, u, self.mode)
        return _SAMPLERS[LightKind(light.kind)](light, p, u, self.mode)

    def pdf_hit(self, i: int, p: np.ndarray, x: np.ndarray, n_x: np.ndarray, wi: np.ndarray) -> np.ndarray:
        """Solid-angle pdf with which light `i`'s sampler picks the point x (normal n_x) seen from
        p along wi -- for MIS weights of BSDF-sampled rays that hit the light's geometry."""
        light = self.lights[i]
        d2 = np.sum((x - p) ** 2, axis=1)
        if light.kind == LightKind.AREA:
            cos_l = wi @ light.direction.astype(np.float32)
            return self.mode.area_light_pdf(np.sqrt(d2), cos_l, light.area)
        if light.kind == LightKind.MESH:
            cos_l = np.abs(np.sum(wi * n_x, axis=1))
            with np.errstate(divide="ignore", invalid="ignore"):
                return np.where(cos_l > 0, d2 / (self._mesh[i].total_area * cos_l), 0).astype(np.float32)
        return np.zeros(len(p), np.float32)

    def pdf_escaped(self, i: int, wi: np.ndarray) -> np.ndarray:
        """Solid-angle pdf of an infinite light `i` (ambient, environment) producing wi."""
        light = self.lights[i]
        if light.kind == LightKind.AMBIENT:
            return np.where(wi[:, 1] > 0, 1 / (2 * np.pi), 0).astype(np.float32)
        if light.kind == LightKind.ENVIRONMENT:
            return light.envmap.pdf(wi)
        return np.zeros(len(wi), np.float32)

    def escaped_by_light(self, d: np.ndarray):
        """(light index, radiance) of each infinite light for rays escaping along d (physical)."""
        for i, light in enumerate(self.lights):
            if light.kind == LightKind.AMBIENT:
                yield i, ambient.radiance(light, d)
            elif light.kind == LightKind.ENVIRONMENT:
                yield i, light.envmap.radiance(d)

    def camera_background(self, d: np.ndarray) -> np.ndarray:
        """(N, 3) radiance seen by camera rays that miss everything: the environment map in both
        modes (spec 4.2); the ambient sky only in physical mode."""
        out = self.escaped(d)
        env = self.environment()
        if env is not None and not self.mode.physical:
            out += env.radiance(d)
        return out

    def escaped(self, d: np.ndarray) -> np.ndarray:
        """(N, 3) radiance seen by other rays that escape (after a delta bounce, -H samples).

        CS184 adds nothing (spec 5.5: "bounce rays never pick up environment radiance");
        physical mode sees the environment map and the ambient sky.
        """
        out = np.zeros((d.shape[0], 3), np.float32)
        if self.mode.ambient_visible:
            for _, L in self.escaped_by_light(d):
                out += L
        return out
