"""Scene loading: CS184 COLLADA files and plain meshes, into the array `Scene`."""

from __future__ import annotations

import os

from ..errors import ArgumentTypeError, SceneError
from .builder import SceneBuilder
from .collada import load_collada
from .mesh_import import load_mesh
from .model import BSDFKind, CameraInfo, Light, LightKind, Material, MaterialTable, Scene

MESH_EXTENSIONS = (".obj", ".ply", ".stl", ".glb", ".gltf", ".off")


def load_scene(path: str | os.PathLike, lights: list[Light] | None = None) -> Scene:
    """Load a scene file: ``.dae`` (CS184 COLLADA) or a mesh format trimesh reads.

    Parameters
    ----------
    path : str or path-like
        A CS184 COLLADA file (scene-format.md) or a mesh (``.obj``, ``.ply``, ``.stl``, ``.glb``,
        ``.gltf``, ``.off``: see `load_mesh` for their materials, lights and camera).
    lights : list of Light, optional
        Plain meshes only: their lights. Default: a mesh that brings no light gets the same
        default sky and key light as ``gi-render`` (`default_lights`), with a `SceneWarning`;
        ``lights=[]`` for none. A COLLADA file's lights are its own.

    Returns
    -------
    Scene
        Geometry, materials, lights and the file camera as arrays (world units).

    Raises
    ------
    SceneError
        With a one-line message naming the file and the problem.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise ArgumentTypeError(
            f"load_scene: path must be a file name (str or path-like), got {type(path).__name__}"
            + (
                ": build scenes in code with gp.SceneBuilder().add_mesh(mesh)"
                if hasattr(path, "faces")
                else ""
            )
        )
    source = os.fspath(path)
    ext = os.path.splitext(source)[1].lower()
    if ext in MESH_EXTENSIONS:
        return load_mesh(source, lights=lights)
    if lights is not None:
        raise ValueError(f"load_scene: lights= is for plain meshes; {source} brings its own")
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
