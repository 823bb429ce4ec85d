"""Lights: where light is sampled. One module per kind, each an `Emitter` (see `base.py`),
looked up in one table (`EMITTERS`).

`LightSet` is built once per render from the mode-prepared scene. It holds one emitter per light
and answers what the integrators ask of the lights as a whole: how many samples a light gets
(delta lights once, others ``-l`` times), which light a hit primitive belongs to (for MIS), and
what radiance rays that escape the scene see in each mode.
"""

from __future__ import annotations

import numpy as np

from ..scene.model import Light, LightKind, Scene
from .ambient import AmbientEmitter
from .area import AreaEmitter
from .base import Emitter
from .directional import DirectionalEmitter
from .environment import EnvironmentEmitter
from .mesh import MeshEmitter
from .point import PointEmitter
from .spot import SpotEmitter

#: The emitter class of each light kind.
EMITTERS: dict[LightKind, type[Emitter]] = {
    LightKind.AREA: AreaEmitter,
    LightKind.POINT: PointEmitter,
    LightKind.DIRECTIONAL: DirectionalEmitter,
    LightKind.AMBIENT: AmbientEmitter,
    LightKind.SPOT: SpotEmitter,
    LightKind.MESH: MeshEmitter,
    LightKind.ENVIRONMENT: EnvironmentEmitter,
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
        self.emitters: list[Emitter] = [EMITTERS[LightKind(lt.kind)](lt, scene, mode) for lt in self.lights]
        # once per render: the integrators ask for them at every vertex of every batch
        self._bounds = [e.bounds() for e in self.emitters]
        # Which light (if any) a primitive's emission belongs to: MIS needs the light's pdf there.
        self.prim_light = np.full(scene.n_triangles + scene.n_spheres, -1, np.int32)
        for i, lt in enumerate(self.lights):
            if lt.triangles is not None and lt.kind in (LightKind.AREA, LightKind.MESH):
                self.prim_light[np.asarray(lt.triangles, np.int64)] = i
            if lt.spheres is not None:
                self.prim_light[scene.n_triangles + np.asarray(lt.spheres, np.int64)] = i

    def __len__(self) -> int:
        return len(self.lights)

    def n_samples(self, i: int, light_samples: int) -> int:
        """Samples per shading point: 1 for delta lights, `light_samples` (``-l``) otherwise."""
        return 1 if self.emitters[i].is_delta else light_samples

    def dims(self, i: int) -> int:
        """Uniform numbers a sample of light `i` uses (emissive meshes pick a primitive too)."""
        return self.emitters[i].dims

    def emits(self, i: int) -> bool:
        """False for lights that cannot contribute (CS184's spot lights), so no ray is wasted."""
        return self.emitters[i].emits

    def environment(self):
        """The environment map light's map, or None."""
        for e in self.emitters:
            if isinstance(e, EnvironmentEmitter):
                return e.envmap
        return None

    def sample_L(self, i: int, p: np.ndarray, u: np.ndarray):
        """Sample light `i` from points `p` (K, 3) with uniforms `u` (K, `dims(i)`); returns
        ``(L, wi, dist, pdf)`` (see `Emitter.sample_L`)."""
        return self.emitters[i].sample_L(p, u)

    def bounds(self, i: int) -> tuple[np.ndarray, float] | None:
        """(center, radius) of a ball holding light `i`'s samples, or None (see `Emitter.bounds`)."""
        return self._bounds[i]

    def pdf_hit(self, i: int, p: np.ndarray, x: np.ndarray, n_x: np.ndarray, wi: np.ndarray) -> np.ndarray:
        """Solid-angle pdf with which light `i`'s sampler picks the point x (normal n_x) seen from
        p along wi -- for MIS weights of BSDF-sampled rays that hit the light's geometry."""
        return self.emitters[i].pdf_hit(p, x, n_x, wi)

    def pdf_escaped(self, i: int, wi: np.ndarray) -> np.ndarray:
        """Solid-angle pdf of an infinite light `i` (ambient, environment) producing wi."""
        return self.emitters[i].pdf_escaped(wi)

    def escaped_by_light(self, d: np.ndarray):
        """(light index, radiance) of each light at infinity for rays escaping along d."""
        for i, e in enumerate(self.emitters):
            if e.at_infinity:
                yield i, e.radiance(d)

    def camera_background(self, d: np.ndarray) -> np.ndarray:
        """(N, 3) radiance seen by camera rays that miss everything: the environment map in both
        modes (spec 4.2); the ambient sky only in physical mode."""
        out = self.escaped(d)
        env = self.environment()
        if env is not None and self.mode.environment_camera_only:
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
