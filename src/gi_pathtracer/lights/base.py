"""The interface every light kind implements (`Emitter`), with the defaults most kinds keep.

An emitter is built once per render from a `Light` of the mode-prepared scene and answers the
integrators' questions about that light:

* ``sample_L(p, u) -> (L, wi, dist, pdf)`` -- next-event estimation from shading points p;
* ``pdf_hit(p, x, n_x, wi)`` -- the solid-angle pdf with which `sample_L` from p would pick the
  point x (normal n_x) that a BSDF-sampled ray along wi hit (MIS weights; lights with geometry);
* ``pdf_escaped(wi)`` and ``radiance(d)`` -- the same pdf, and the radiance arriving, for rays
  escaping along d (lights at infinity: ambient sky, environment map).
"""

from __future__ import annotations

import numpy as np

from ..scene.model import Light


class Emitter:
    """A light ready to be sampled; subclasses override what their kind has."""

    #: Uniform numbers one `sample_L` sample uses.
    dims = 2
    #: Rays escaping the scene can reach it (it has `radiance` and `pdf_escaped`).
    at_infinity = False

    def __init__(self, light: Light, scene, mode) -> None:
        self.light = light
        self.mode = mode

    @property
    def is_delta(self) -> bool:
        """Sampled once per shading point (a delta in position or direction)."""
        return self.light.is_delta

    @property
    def emits(self) -> bool:
        """False for a light that cannot contribute (CS184's spot lights): it gets no rays."""
        return True

    def sample_L(self, p: np.ndarray, u: np.ndarray):
        """Sample the light from points `p` (K, 3) with uniforms `u` (K, `dims`).

        Returns
        -------
        L : (K, 3) float32 incoming radiance (0 where the sample cannot light p)
        wi : (K, 3) float32 unit direction from p toward the light
        dist : (K,) float32 distance to the sample (inf for lights at infinity)
        pdf : (K,) float32 solid-angle pdf (1 for delta lights)
        """
        raise NotImplementedError

    def bounds(self) -> tuple[np.ndarray, float] | None:
        """(center, radius) of a ball holding every point `sample_L` can pick, or None for
        lights at infinity. Shadow rays toward the light then lie in the hull of their origin and
        that ball, which lets `Accel.spheres_near_segments` cull spheres once per shading point."""
        return None

    def pdf_hit(self, p: np.ndarray, x: np.ndarray, n_x: np.ndarray, wi: np.ndarray) -> np.ndarray:
        """(K,) solid-angle pdf of sampling the light point x from p (0: no geometry to hit)."""
        return np.zeros(len(p), np.float32)

    def pdf_escaped(self, wi: np.ndarray) -> np.ndarray:
        """(K,) solid-angle pdf of sampling direction wi (0 unless at infinity)."""
        return np.zeros(len(wi), np.float32)

    def radiance(self, d: np.ndarray) -> np.ndarray:
        """(K, 3) radiance arriving along -d for rays escaping in direction d (lights at infinity)."""
        return np.zeros((len(d), 3), np.float32)
