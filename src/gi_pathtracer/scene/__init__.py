"""Scene loading: CS184 COLLADA files and plain meshes, into the array `Scene`."""

from __future__ import annotations

import os

from ..errors import SceneError
from .builder import SceneBuilder
from .collada import load_collada
from .mesh_import import load_mesh
from .model import BSDFKind, CameraInfo, Light, LightKind, Material, MaterialTable, Scene

MESH_EXTENSIONS = (".obj", ".ply", ".stl", ".glb", ".gltf", ".off")


def load_scene(path: str | os.PathLike) -> Scene:
    """Load a scene file: ``.dae`` (CS184 COLLADA) or a mesh format trimesh reads.

    Parameters
    ----------
    path : str or path-like
        A CS184 COLLADA file (scene-format.md) or a mesh (``.obj``, ``.ply``, ``.stl``, ``.glb``,
        ``.gltf``, ``.off``: see `load_mesh` for their materials, lights and camera).

    Returns
    -------
    Scene
        Geometry, materials, lights and the file camera as arrays (world units).

    Raises
    ------
    SceneError
        With a one-line message naming the file and the problem.
    """
    source = os.fspath(path)
    ext = os.path.splitext(source)[1].lower()
    if ext in MESH_EXTENSIONS:
        return load_mesh(source)
    if ext not in (".dae", ".xml", ""):
        raise SceneError(
            f"{source}: unknown scene format '{ext}' (expected .dae or one of {', '.join(MESH_EXTENSIONS)})"
        )
    return load_collada(source)


__all__ = [
    "BSDFKind",
    "CameraInfo",
    "Light",
    "LightKind",
    "Material",
    "MaterialTable",
    "Scene",
    "SceneBuilder",
    "SceneError",
    "load_collada",
    "load_mesh",
    "load_scene",
]
