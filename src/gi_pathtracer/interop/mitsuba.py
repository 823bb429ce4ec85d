"""Convert a `Scene` (as ``--physical`` mode renders it) into a Mitsuba 3 scene: a `load_dict`
dictionary for cross-checks and benchmarks, or an XML file a Mitsuba user can open
(`interop.mitsuba_xml`, ``gi-render --export-mitsuba``).

Only the physical interpretation has a Mitsuba equivalent: diffuse surfaces become ``twosided``
``diffuse`` BSDFs (physical mode shades both faces), area lights become one-sided ``area``
emitters on their rectangle, two-sided emissive meshes get a second, flipped copy, point and
directional lights map one to one, an environment map becomes an ``envmap`` emitter with our
orientation, the ambient light an ``envmap`` bright over the +Y hemisphere. CS184's pure
refraction BSDF (no reflected part) has no Mitsuba plugin: `register_plugins` adds one,
``gi_refraction``; ``refraction="dielectric"`` writes Mitsuba's own dielectric with zero
reflectance instead, which also loses the Fresnel-reflected share of the light (an
approximation). Meshes go through PLY files written with trimesh (vertex normals kept), spheres
stay analytic. The camera is the same `Camera` (position, basis, horizontal fov), with a box pixel
filter so that both renderers average radiance uniformly over each pixel. Mitsuba's ``path``
integrator counts path segments, so ``max_depth = m + 1``.

The neutral description (`scene_spec`) holds plain numbers and `Transform` matrices, so that it
needs no Mitsuba to build or to write as XML.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass

import numpy as np

from ..camera import Camera
from ..modes import PHYSICAL
from ..scene.model import BSDFKind, LightKind, Scene

AMBIENT_ROWS = 512  # rows of the ambient light's lat-long map: its horizon is sharp to 1/512 of pi


@dataclass
class Transform:
    """A 4 x 4 affine transform (Mitsuba's ``to_world``) as a NumPy matrix."""

    matrix: np.ndarray


def _rgb(v) -> dict:
    return {"type": "rgb", "value": [float(x) for x in v]}


def _bsdf(mats, m: int, refraction: str) -> dict:
    """The Mitsuba BSDF of material m (physical-mode semantics)."""
    kind = BSDFKind(int(mats.kind[m]))
    if kind == BSDFKind.DIFFUSE:
        return {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": _rgb(mats.reflectance[m])}}
    if kind == BSDFKind.MIRROR:
        return {"type": "conductor", "material": "none", "specular_reflectance": _rgb(mats.reflectance[m])}
    if kind == BSDFKind.GLASS:
        return {
            "type": "dielectric",
            "int_ior": float(mats.ior[m]),
            "ext_ior": 1.0,
            "specular_reflectance": _rgb(mats.reflectance[m]),
            "specular_transmittance": _rgb(mats.transmittance[m]),
        }
    if kind == BSDFKind.REFRACTION:
        if refraction == "plugin":
            return {
                "type": "gi_refraction",
                "ior": float(mats.ior[m]),
                "transmittance": _rgb(mats.transmittance[m]),
            }
        return {
            "type": "dielectric",
            "int_ior": float(mats.ior[m]),
            "ext_ior": 1.0,
            "specular_reflectance": _rgb((0, 0, 0)),
            "specular_transmittance": _rgb(mats.transmittance[m]),
        }
    if kind == BSDFKind.MICROFACET:
        return {
            "type": "roughconductor",
            "distribution": "beckmann",
            "alpha": float(mats.alpha[m]),
            "eta": _rgb(mats.eta[m]),
            "k": _rgb(mats.k[m]),
        }
    raise ValueError(f"material {mats.names[m]!r}: no Mitsuba equivalent of the {kind.name.lower()} BSDF")


def look_at(origin, target, up) -> Transform:
    """Mitsuba's ``look_at`` (camera looking down local +Z, +X to its left) as a `Transform`."""
    o, t, u = (np.asarray(x, np.float64) for x in (origin, target, up))
    d = (t - o) / np.linalg.norm(t - o)
    left = np.cross(u, d)
    left /= np.linalg.norm(left)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = left, np.cross(d, left), d, o
    return Transform(m)


def scene_spec(
    scene: Scene,
    camera: Camera,
    max_depth: int,
    spp: int,
    folder: str,
    seed: int = 0,
    refraction: str = "plugin",
    relative_to: str | None = None,
) -> dict:
    """The Mitsuba scene of `scene` in physical mode, as a neutral dictionary (`Transform`
    matrices instead of Mitsuba objects); meshes and maps are written into `folder`, and named
    relative to `relative_to` when given (an XML file's folder)."""
    import trimesh

    if refraction not in ("plugin", "dielectric"):
        raise ValueError(f"refraction must be 'plugin' or 'dielectric', got {refraction!r}")
    s = PHYSICAL.prepare_scene(scene)
    mats = s.materials

    def name(path: str) -> str:
        return os.path.relpath(path, relative_to) if relative_to else path

    target = camera.position - camera.c2w[:, 2]
    d: dict = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": int(max_depth) + 1},
        "sensor": {
            "type": "perspective",
            "fov": float(camera.hfov),
            "fov_axis": "x",
            "near_clip": float(camera.znear),
            "far_clip": float(camera.zfar),
            "to_world": look_at(camera.position, target, camera.c2w[:, 1]),
            "sampler": {"type": "independent", "sample_count": int(spp), "seed": int(seed)},
            "film": {
                "type": "hdrfilm",
                "width": camera.width,
                "height": camera.height,
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
        },
    }
    for m in np.unique(s.face_material):
        faces = s.faces[s.face_material == m]
        used = np.unique(faces)
        remap = np.full(s.vertices.shape[0], -1, np.int64)
        remap[used] = np.arange(used.size)
        v, n, f = s.vertices[used], s.normals[used], remap[faces]
        kind = BSDFKind(int(mats.kind[m]))
        copies = [(f, n)]
        if kind == BSDFKind.EMISSION and mats.two_sided_emission[m]:
            copies.append((f[:, ::-1], -n))
        for c, (ff, nn) in enumerate(copies):
            path = os.path.join(folder, f"mat{m}_{c}.ply")
            trimesh.Trimesh(v, ff, vertex_normals=nn, process=False).export(path)
            shape: dict = {"type": "ply", "filename": name(path)}
            if kind == BSDFKind.EMISSION:
                shape["bsdf"] = {"type": "diffuse", "reflectance": _rgb((0, 0, 0))}
                shape["emitter"] = {"type": "area", "radiance": _rgb(mats.emission[m])}
                shape["face_normals"] = True  # one-sided emission follows the winding
            else:
                shape["bsdf"] = _bsdf(mats, m, refraction)
            d[f"mesh_{m}_{c}"] = shape
    for i in range(s.n_spheres):
        m = s.sphere_material[i]
        kind = BSDFKind(int(mats.kind[m]))
        shape = {
            "type": "sphere",
            "center": [float(x) for x in s.sphere_center[i]],
            "radius": float(s.sphere_radius[i]),
        }
        if kind == BSDFKind.EMISSION:
            shape["bsdf"] = {"type": "diffuse", "reflectance": _rgb((0, 0, 0))}
            shape["emitter"] = {"type": "area", "radiance": _rgb(mats.emission[m])}
        else:
            shape["bsdf"] = _bsdf(mats, m, refraction)
        d[f"sphere_{i}"] = shape
    for i, light in enumerate(s.lights):
        if light.kind == LightKind.POINT:
            d[f"light_{i}"] = {
                "type": "point",
                "position": [float(x) for x in light.position],
                "intensity": _rgb(light.color),
            }
        elif light.kind == LightKind.DIRECTIONAL:
            d[f"light_{i}"] = {
                "type": "directional",
                "direction": [float(-x) for x in light.direction],
                "irradiance": _rgb(light.color),
            }
        elif light.kind in (LightKind.AREA, LightKind.MESH):
            pass  # already geometry with an area emitter
        elif light.kind == LightKind.ENVIRONMENT and light.envmap is None:  # a uniform sky
            d[f"light_{i}"] = {"type": "constant", "radiance": _rgb(light.color)}
        elif light.kind == LightKind.ENVIRONMENT:
            d[f"light_{i}"] = _envmap(light.envmap.image, os.path.join(folder, f"envmap{i}.exr"), name)
        elif light.kind == LightKind.AMBIENT:
            d[f"light_{i}"] = _envmap(
                _hemisphere_map(light.color), os.path.join(folder, f"ambient{i}.exr"), name
            )
        else:
            raise ValueError(
                f"light {light.name!r}: no Mitsuba equivalent of {LightKind(light.kind).name.lower()} lights "
                "(CS184's spot falloff differs from Mitsuba's spot)"
            )
    return d


def _hemisphere_map(color) -> np.ndarray:
    """A lat-long map of radiance `color` over the +Y hemisphere and 0 below (the ambient light)."""
    img = np.zeros((AMBIENT_ROWS, 8, 3), np.float32)
    img[: AMBIENT_ROWS // 2] = np.asarray(color, np.float32)
    return img


def _envmap(image: np.ndarray, path: str, name) -> dict:
    """Mitsuba's `envmap` emitter showing our lat-long map in our orientation.

    Ours (CS184's): ``u = (atan2(-z, x) + pi) / 2 pi``, ``v = acos(y) / pi``; Mitsuba's, in the
    emitter's local frame: ``u = atan2(x, -z) / 2 pi``, ``v = acos(y) / pi``. With the image
    mirrored left to right, the two agree for the local direction ``(-z, y, x)`` of a world
    direction: a rotation about +Y, which becomes the emitter's `to_world`.
    """
    from ..output import write_image

    write_image(path, np.ascontiguousarray(image[:, ::-1]))
    rot = np.array([[0, 0, 1, 0], [0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 1]], np.float64)
    return {"type": "envmap", "filename": name(path), "to_world": Transform(rot)}


def to_load_dict(spec: dict) -> dict:
    """`spec` with its `Transform`s as Mitsuba transforms, for ``mi.load_dict`` (variant set)."""
    import mitsuba as mi

    def conv(v):
        if isinstance(v, Transform):
            return mi.ScalarTransform4f(v.matrix.tolist())
        if isinstance(v, dict):
            return {k: conv(x) for k, x in v.items()}
        return v

    return conv(spec)


def scene_dict(scene: Scene, camera: Camera, max_depth: int, spp: int, folder: str, seed: int = 0) -> dict:
    """A Mitsuba `load_dict` dictionary for `scene` rendered in physical mode (see `scene_spec`);
    registers the ``gi_refraction`` plugin when the scene needs it."""
    register_plugins()
    return to_load_dict(scene_spec(scene, camera, max_depth, spp, folder, seed))


def render(
    scene: Scene,
    camera: Camera,
    max_depth: int,
    spp: int,
    seed: int = 0,
    variant: str = "scalar_rgb",
    envmap=None,
) -> np.ndarray:
    """Render with Mitsuba 3 (`envmap`: a path or `EnvironmentMap` to add, as ``envmap=`` does
    for our render); returns (H, W, 3) float32 linear radiance, top row first."""
    import mitsuba as mi

    if envmap is not None:
        from ..driver.tiles import with_environment

        scene = with_environment(scene, envmap)
    if mi.variant() != variant:
        mi.set_variant(variant)
    with tempfile.TemporaryDirectory() as folder:
        ms = mi.load_dict(scene_dict(scene, camera, max_depth, spp, folder, seed))
        img = mi.render(ms, spp=spp, seed=seed)
    return np.asarray(img, np.float32)[..., :3]


def register_plugins() -> None:
    """Register ``gi_refraction`` (CS184's pure refraction BSDF) with Mitsuba's current variant;
    call it before loading an exported XML file that uses it."""
    from .mitsuba_plugin import register

    register()
