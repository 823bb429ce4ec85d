"""Small scenes built in code for closed-form tests, and a helper that traces paths along given rays."""

from __future__ import annotations

import math

import numpy as np

from gi_pathtracer.integrators import INTEGRATORS, make_context
from gi_pathtracer.modes import get_mode
from gi_pathtracer.scene.model import BSDFKind, CameraInfo, Light, LightKind, Material, MaterialTable, Scene
from gi_pathtracer.scene.normals import cs184_vertex_normals


def box_enclosure(albedo: float, Le: float) -> Scene:
    """A furnace: a closed cube of six separate quads of a diffuse material that also emits Le.

    Each quad is wound outward, so CS184's boundary rule gives it a flat inward normal (as for
    the Cornell-box walls); flat normals make shading and geometric normals agree, so no sampled
    direction can slip out through the surface. A non-emitting point light is present because
    CS184 draws ``lights x l`` hemisphere samples: with no light at all, -H sees nothing.
    """
    quads = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, v = [(a) for a in range(3) if a != axis]
            corners = np.zeros((4, 3))
            corners[:, axis] = sign
            corners[:, u] = [-1, 1, 1, -1]
            corners[:, v] = [-1, -1, 1, 1]
            if np.dot(np.cross(corners[1] - corners[0], corners[2] - corners[0]), np.eye(3)[axis] * sign) < 0:
                corners = corners[::-1].copy()
            quads.append(corners)
    v = np.concatenate(quads)
    f = np.concatenate([np.array([[0, 1, 2], [0, 2, 3]]) + 4 * k for k in range(6)])
    n = np.concatenate([cs184_vertex_normals(q, np.array([[0, 1, 2], [0, 2, 3]])) for q in quads])
    assert np.allclose(np.einsum("ij,ij->i", n, -v), 1)  # flat and inward
    mat = Material("furnace", BSDFKind.DIFFUSE, reflectance=(albedo,) * 3, emission=(Le,) * 3)
    dark = Light(LightKind.POINT, np.zeros(3, np.float32), "dark", position=np.zeros(3, np.float32))
    return Scene(
        v.astype(np.float32),
        f.astype(np.int32),
        n,
        np.zeros(len(f), np.int32),
        np.zeros((0, 3), np.float32),
        np.zeros(0, np.float32),
        np.zeros(0, np.int32),
        MaterialTable.from_materials([mat]),
        [dark],
        CameraInfo(matrix=np.eye(4)),
        source="furnace",
        mesh_ranges=[(f"wall{k}", 2 * k, 2) for k in range(6)],
    )


def samples_along(scene, origins, dirs, n, seed, mode="cs184", **settings):
    ctx = make_context(scene, get_mode(mode), seed=seed, **settings)
    o = np.broadcast_to(np.asarray(origins, np.float32), (n, 3)).copy()
    d = np.broadcast_to(np.asarray(dirs, np.float32), (n, 3)).copy()
    return INTEGRATORS["wavefront"](ctx).Li(o, d, np.arange(n, dtype=np.uint64)).astype(np.float64)


def plane_scene(light: Light, albedo: float = 0.5) -> Scene:
    v = np.array([[-20, 0, -20], [20, 0, -20], [20, 0, 20], [-20, 0, 20]], np.float64)
    f = np.array([[0, 1, 2], [0, 2, 3]])  # wound downward: CS184's boundary rule gives +Y normals
    n = cs184_vertex_normals(v, f)
    assert np.allclose(n, (0, 1, 0))
    mat = Material("plane", BSDFKind.DIFFUSE, reflectance=(albedo,) * 3)
    return Scene(
        v.astype(np.float32),
        f.astype(np.int32),
        n,
        np.zeros(2, np.int32),
        np.zeros((0, 3), np.float32),
        np.zeros(0, np.float32),
        np.zeros(0, np.int32),
        MaterialTable.from_materials([mat]),
        [light],
        CameraInfo(matrix=np.eye(4)),
        source="plane",
        mesh_ranges=[("plane", 0, 2)],
    )


def rectangle_form_factor(w: float, length: float, h: float) -> float:
    """Form factor from a differential area to a parallel w x length rectangle at height h whose
    corner lies straight above it (the classic closed form)."""
    a, b = w / h, length / h
    sa, sb = math.sqrt(1 + a * a), math.sqrt(1 + b * b)
    return (a / sa * math.atan(b / sa) + b / sb * math.atan(a / sb)) / (2 * math.pi)


def sky(h: int = 32, w: int = 64, seed: int = 0) -> np.ndarray:
    """A bright 'sun' blob plus a gradient sky, with a fully black band: a hard map to sample."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:h, 0:w]
    img = np.zeros((h, w, 3), np.float32)
    img[...] = (0.2 + 0.8 * (1 - y / h))[..., None] * np.array([0.4, 0.6, 1.0])
    img[(y - 6) ** 2 + (x - 40) ** 2 < 6] = (50, 45, 40)
    img[20:24] = 0  # black texels next to lit ones: bilinear look-ups still glow there
    img *= rng.uniform(0.8, 1.2, (h, w, 1))
    return img.astype(np.float32)
