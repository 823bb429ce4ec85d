"""Small scenes built in code, each with a closed-form answer, and the helper that traces paths
along given rays (`samples_along`)."""

from __future__ import annotations

import math

import numpy as np

from ..integrators import INTEGRATORS, make_context
from ..modes import get_mode
from ..scene.model import BSDFKind, CameraInfo, Light, LightKind, Material, MaterialTable, Scene
from ..scene.normals import cs184_vertex_normals

#: A light that emits nothing: CS184's -H draws (lights x l) samples, so a scene lit only by
#: emitting geometry needs one to be seen by -H at all.
DARK = Light(LightKind.POINT, np.zeros(3, np.float32), "dark")


def glow(Le: float) -> Material:
    """CS184's emission BSDF radiating Le on both faces."""
    return Material("glow", BSDFKind.EMISSION, reflectance=(0, 0, 0), emission=(Le,) * 3)


#: Corner order of a horizontal quad that CS184's boundary normal rule turns to +Y.
_UP_QUAD = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], np.float64)


def horizontal_quad(center, half_x: float, half_z: float) -> np.ndarray:
    """(4, 3) corners of an axis-aligned horizontal rectangle with a +Y normal."""
    return _UP_QUAD * [half_x, 0, half_z] + np.asarray(center, np.float64)


def build(
    quads: list[tuple[np.ndarray, int]],
    materials: list[Material],
    lights: list[Light],
    spheres: list[tuple[tuple[float, float, float], float, int]] = (),
    name: str = "built",
) -> Scene:
    """A scene of quads (corners, material index) and spheres (centre, radius, material index),
    each quad with CS184's vertex normals."""
    v, f, n, fm, ranges = [], [], [], [], []
    for k, (corners, mat) in enumerate(quads):
        tri = np.array([[0, 1, 2], [0, 2, 3]])
        v.append(corners)
        n.append(cs184_vertex_normals(corners, tri))
        f.append(tri + 4 * k)
        fm += [mat, mat]
        ranges.append((f"quad{k}", 2 * k, 2))
    return Scene(
        np.concatenate(v).astype(np.float32) if v else np.zeros((0, 3), np.float32),
        np.concatenate(f).astype(np.int32) if f else np.zeros((0, 3), np.int32),
        np.concatenate(n).astype(np.float32) if n else np.zeros((0, 3), np.float32),
        np.array(fm, np.int32),
        np.array([s[0] for s in spheres], np.float32).reshape(-1, 3),
        np.array([s[1] for s in spheres], np.float32),
        np.array([s[2] for s in spheres], np.int32),
        MaterialTable.from_materials(materials),
        list(lights),
        CameraInfo(matrix=np.eye(4)),
        source=name,
        mesh_ranges=ranges,
        cs184_rules=True,  # corner quads with CS184 normals, as the course files are
    )


def plane_scene(
    light: Light | None, albedo: float = 0.5, extra_quads=(), extra_materials=(), spheres=()
) -> Scene:
    """A 40 x 40 diffuse floor at y = 0 (normal +Y) under `light`, with optional extra geometry
    (quads and spheres whose material indices start at 1)."""
    mats = [Material("plane", BSDFKind.DIFFUSE, reflectance=(albedo,) * 3), *extra_materials]
    quads = [(horizontal_quad((0, 0, 0), 20, 20), 0), *extra_quads]
    return build(quads, mats, [light] if light is not None else [], spheres, "plane")


def ceiling_lamp(Le: float = 10.0, h: float = 1.5, wx: float = 0.6, wz: float = 0.8) -> Light:
    """A wx x wz area light of radiance Le centred at height h, facing down (the CB lamp)."""
    return Light(
        LightKind.AREA,
        np.full(3, Le, np.float32),
        "lamp",
        position=np.array([0, h, 0], np.float32),
        direction=np.array([0, -1, 0], np.float32),
        dim_x=np.array([wx, 0, 0], np.float32),
        dim_y=np.array([0, 0, wz], np.float32),
    )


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
            u, v = [a for a in range(3) if a != axis]
            corners = np.zeros((4, 3))
            corners[:, axis] = sign
            corners[:, u] = [-1, 1, 1, -1]
            corners[:, v] = [-1, -1, 1, 1]
            if np.dot(np.cross(corners[1] - corners[0], corners[2] - corners[0]), np.eye(3)[axis] * sign) < 0:
                corners = corners[::-1].copy()
            quads.append((corners, 0))
    mat = Material("furnace", BSDFKind.DIFFUSE, reflectance=(albedo,) * 3, emission=(Le,) * 3)
    dark = Light(LightKind.POINT, np.zeros(3, np.float32), "dark", position=np.zeros(3, np.float32))
    scene = build(quads, [mat], [dark], name="furnace")
    assert np.allclose(np.einsum("ij,ij->i", scene.normals, -scene.vertices), 1)  # flat and inward
    return scene


def rectangle_form_factor(w: float, length: float, h: float) -> float:
    """Form factor from a differential area to a parallel w x length rectangle at height h whose
    corner lies straight above it (the classic closed form)."""
    a, b = w / h, length / h
    sa, sb = math.sqrt(1 + a * a), math.sqrt(1 + b * b)
    return (a / sa * math.atan(b / sa) + b / sb * math.atan(a / sb)) / (2 * math.pi)


def samples_along(
    scene: Scene,
    origins,
    dirs,
    n: int,
    seed: int,
    mode: str = "cs184",
    integrator: str = "wavefront",
    path_id: np.ndarray | None = None,
    **settings,
) -> np.ndarray:
    """Radiance (n, 3) float64 of n paths along the ray(s) (origins, dirs), each path with its own
    random numbers (path ids `path_id`, default 0..n-1: samples 0..n-1 of pixel 0); `settings`
    are `integrators.Context` fields (``max_depth``, ``sampler``, ...)."""
    ctx = make_context(scene, get_mode(mode), seed=seed, **settings)
    o = np.broadcast_to(np.asarray(origins, np.float32), (n, 3)).copy()
    d = np.broadcast_to(np.asarray(dirs, np.float32), (n, 3)).copy()
    pid = np.arange(n, dtype=np.uint64) if path_id is None else np.asarray(path_id, np.uint64)
    return INTEGRATORS[integrator](ctx).Li(o, d, pid).astype(np.float64)


def sphere_directions(n: int, seed: int) -> np.ndarray:
    """n uniformly random unit directions (float32)."""
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)
