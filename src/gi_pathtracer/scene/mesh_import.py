"""Plain meshes (OBJ, PLY, STL, GLB, ...) through trimesh into a `Scene`.

Such files carry no CS184 materials, lights or camera, so the caller provides them (or gets
defaults: one diffuse material, no lights, a camera framing the object from +Z).
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from ..errors import SceneError
from .model import CameraInfo, Light, Material, MaterialTable, Scene
from .normals import cs184_vertex_normals


def load_mesh(
    path: str | os.PathLike,
    material: Material | None = None,
    lights: list[Light] | None = None,
    camera: CameraInfo | None = None,
    transform: np.ndarray | None = None,
) -> Scene:
    """Load any mesh format trimesh reads into a `Scene`.

    Parameters
    ----------
    path : str or path-like
        Mesh file (``.obj``, ``.ply``, ``.stl``, ``.glb``, ``.off``, ...). Multi-mesh files are
        concatenated (scene graph transforms applied).
    material : Material, optional
        Material of every triangle; default diffuse 0.5 gray.
    lights : list of Light, optional
        Lights of the scene; default none (add them, or use the ambient light of a `Light`).
    camera : CameraInfo, optional
        Default: looks down -Z from the +Z side (the CS184 framing rule then fits the object).
    transform : (4, 4) array, optional
        Applied to all vertices (e.g. to turn a Z-up model Y-up).

    Raises
    ------
    SceneError
        Unreadable file, unknown format, or no triangles.
    """
    import trimesh

    source = os.fspath(path)
    if not os.path.exists(source):
        raise SceneError(f"{source}: no such file")
    try:
        with warnings.catch_warnings():  # a damaged file's numeric warnings are not the user's business
            warnings.simplefilter("ignore")
            loaded = trimesh.load(source, force="mesh", process=True)  # merges duplicate vertices (STL soups)
    except Exception as e:  # trimesh raises many types for bad files
        raise SceneError(f"{source}: cannot load mesh ({type(e).__name__}: {e})".splitlines()[0]) from None
    vertices = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=np.float64)
    faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))), dtype=np.int64)
    if faces.ndim != 2 or faces.shape[0] == 0:
        raise SceneError(f"{source}: no triangles found")
    if transform is not None:
        h = np.c_[vertices, np.ones(len(vertices))] @ np.asarray(transform, float).T
        vertices = h[:, :3] / h[:, 3:4]
    if not np.all(np.isfinite(vertices)):
        raise SceneError(f"{source}: NaN or infinite vertex positions")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise SceneError(f"{source}: face index out of range")
    mat = material or Material("default-diffuse-0.5")
    if camera is None:
        m = np.eye(4)
        m[2, 3] = 1.0
        camera = CameraInfo(hfov=49.13434, vfov=37.849, znear=0.001, zfar=1e4, matrix=m, name="default")
    name = os.path.splitext(os.path.basename(source))[0]
    return Scene(
        vertices=vertices.astype(np.float32),
        faces=faces.astype(np.int32),
        normals=cs184_vertex_normals(vertices, faces),
        face_material=np.zeros(len(faces), np.int32),
        sphere_center=np.zeros((0, 3), np.float32),
        sphere_radius=np.zeros(0, np.float32),
        sphere_material=np.zeros(0, np.int32),
        materials=MaterialTable.from_materials([mat]),
        lights=list(lights or []),
        camera=camera,
        source=source,
        mesh_ranges=[(name, 0, len(faces))],
    )
