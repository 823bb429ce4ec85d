"""Convert a `Scene` (as ``--physical`` mode renders it) into a Mitsuba 3 scene, for cross-checks
and benchmarks against a peer renderer.

Only the physical interpretation has a Mitsuba equivalent: diffuse surfaces become ``twosided``
``diffuse`` BSDFs (physical mode shades both faces), area lights become one-sided ``area``
emitters on their rectangle, two-sided emissive meshes get a second, flipped copy, point lights
become ``point`` emitters. Meshes go through PLY files written with trimesh (vertex normals kept),
spheres stay analytic. The camera is the same `Camera` (position, basis, horizontal fov), with a
box pixel filter so that both renderers average radiance uniformly over each pixel. Mitsuba's
``path`` integrator counts path segments, so ``max_depth = m + 1``.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

from ..camera import Camera
from ..modes import PHYSICAL
from ..scene.model import BSDFKind, LightKind, Scene


def _rgb(v) -> dict:
    return {"type": "rgb", "value": [float(x) for x in v]}


def _bsdf(mats, m: int) -> dict:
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
    if kind == BSDFKind.MICROFACET:
        return {
            "type": "roughconductor",
            "distribution": "beckmann",
            "alpha": float(mats.alpha[m]),
            "eta": _rgb(mats.eta[m]),
            "k": _rgb(mats.k[m]),
        }
    raise NotImplementedError(f"no Mitsuba equivalent of the {kind.name.lower()} BSDF")


def scene_dict(scene: Scene, camera: Camera, max_depth: int, spp: int, folder: str, seed: int = 0) -> dict:
    """A Mitsuba `load_dict` dictionary for `scene` rendered in physical mode.

    Parameters
    ----------
    scene : Scene
        The scene as loaded (it is prepared for physical mode here).
    camera : Camera
        gi_pathtracer's camera, so that both renderers see the same view.
    max_depth : int
        gi_pathtracer's bounce count m (Mitsuba gets m + 1).
    spp : int
        Samples per pixel of the Mitsuba sampler.
    folder : str
        Where the PLY files are written.
    """
    import trimesh

    s = PHYSICAL.prepare_scene(scene)
    mats = s.materials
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
            "to_world": _look_at(camera.position, target, camera.c2w[:, 1]),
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
            shape: dict = {"type": "ply", "filename": path}
            if kind == BSDFKind.EMISSION:
                shape["bsdf"] = {"type": "diffuse", "reflectance": _rgb((0, 0, 0))}
                shape["emitter"] = {"type": "area", "radiance": _rgb(mats.emission[m])}
                shape["face_normals"] = True  # one-sided emission follows the winding
            else:
                shape["bsdf"] = _bsdf(mats, m)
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
            shape["bsdf"] = _bsdf(mats, m)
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
        elif light.kind == LightKind.ENVIRONMENT:
            d[f"light_{i}"] = _envmap(light.envmap, folder)
        else:
            raise NotImplementedError(
                f"no Mitsuba conversion for {LightKind(light.kind).name.lower()} lights yet"
            )
    return d


def _envmap(env, folder: str) -> dict:
    """Mitsuba's `envmap` emitter showing our lat-long map in our orientation.

    Ours (CS184's): ``u = (atan2(-z, x) + pi) / 2 pi``, ``v = acos(y) / pi``; Mitsuba's, in the
    emitter's local frame: ``u = atan2(x, -z) / 2 pi``, ``v = acos(y) / pi``. With the image
    mirrored left to right, the two agree for the local direction ``(-z, y, x)`` of a world
    direction: a rotation about +Y, which becomes the emitter's `to_world`.
    """
    import mitsuba as mi

    from ..output import write_image

    path = os.path.join(folder, "envmap.exr")
    write_image(path, np.ascontiguousarray(env.image[:, ::-1]))
    to_world = mi.ScalarTransform4f([[0, 0, 1, 0], [0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 1]])
    return {"type": "envmap", "filename": path, "to_world": to_world}


def _look_at(origin, target, up):
    import mitsuba as mi

    return mi.ScalarTransform4f().look_at(
        origin=[float(x) for x in origin], target=[float(x) for x in target], up=[float(x) for x in up]
    )


def render(
    scene: Scene, camera: Camera, max_depth: int, spp: int, seed: int = 0, variant: str = "scalar_rgb"
) -> np.ndarray:
    """Render with Mitsuba 3; returns (H, W, 3) float32 linear radiance, top row first."""
    import mitsuba as mi

    if mi.variant() != variant:
        mi.set_variant(variant)
    with tempfile.TemporaryDirectory() as folder:
        ms = mi.load_dict(scene_dict(scene, camera, max_depth, spp, folder, seed))
        img = mi.render(ms, spp=spp, seed=seed)
    return np.asarray(img, np.float32)[..., :3]
