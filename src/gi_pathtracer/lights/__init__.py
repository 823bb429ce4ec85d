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
        return _SAMPLERS[LightKind(light.kind)](light, p, u, self.mode)

    def background(self, d: np.ndarray) -> np.ndarray:
        """(N, 3) radiance seen by rays escaping along `d` (zero in cs184 mode without a map)."""
        out = np.zeros((d.shape[0], 3), np.float32)
        if self.mode.ambient_visible:
            for light in self.lights:
                if light.kind == LightKind.AMBIENT:
                    out += ambient.radiance(light, d)
        return out
