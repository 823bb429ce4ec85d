"""Plain meshes (OBJ, PLY, STL, GLB, ...) and `trimesh` objects into a `Scene`.

Such files carry no CS184 lights or camera, so the caller provides them or gets the plain-mesh
defaults (`default_lights`: a sky and a key light, said in a `SceneWarning`; a camera framing the
object from +Z, rendered with ``camera="fit"``). Materials come from the file where trimesh reads
them (`materials_of`): glTF PBR materials, OBJ/MTL diffuse colours, PLY face or vertex colours.
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from ..errors import ArgumentTypeError, SceneError, SceneWarning
from .builder import SceneBuilder
from .default_lights import FRAMING, default_lights, describe
from .mesh_materials import file_normals, geometries, materials_of, mesh_uv
from .model import CameraInfo, Light, Material, Scene


def load_mesh(
    source,
    material: Material | None = None,
    lights: list[Light] | None = None,
    camera: CameraInfo | None = None,
    transform: np.ndarray | None = None,
) -> Scene:
    """Load a mesh file, or take a `trimesh.Trimesh` / `trimesh.Scene`, into a `Scene`.

    Parameters
    ----------
    source : str, path-like, trimesh.Trimesh or trimesh.Scene
        Mesh file (``.obj``, ``.ply``, ``.stl``, ``.glb``, ``.off``, ...) or an object in memory.
        A scene's geometries keep their own materials, with the scene graph's transforms applied.
    material : Material, optional
        One material for every triangle. By default each mesh gets the material its file
        describes (`materials_of`), or diffuse 0.5 gray where it describes none.
    lights : list of Light, optional
        Lights of the scene. Default: when the file brings no light (no emissive material), the
        plain-mesh defaults (`default_lights`: a uniform sky and a key light, also what
        ``gi-render`` adds), with a `SceneWarning` saying so. ``lights=[]``: none.
    camera : CameraInfo, optional
        Default: a camera on +Z of the object looking down -Z, at the distance CS184's framing
        rule places it, so that ``camera="file"`` and ``"cs184"`` give the same view.
    transform : (4, 4) array, optional
        Applied to all vertices (e.g. to turn a Z-up model Y-up).

    Returns
    -------
    Scene
        One mesh per geometry of the file, in its own materials, with the file's normals (OBJ
        ``vn``, glTF and PLY normals) or, where it has none, angle-weighted normals with a 30
        degree crease angle (`SceneBuilder.add_mesh`).

    Raises
    ------
    SceneError
        Unreadable file, unknown format, or no triangles.
    """
    import trimesh

    if isinstance(source, (trimesh.Trimesh, trimesh.Scene)):
        name, loaded = "<trimesh>", source
    else:
        name = os.fspath(source)
        loaded = _read(name)
    meshes = geometries(loaded)
    parts = []  # (vertices, faces, face_material_local, materials, mesh name, the file's normals)
    for i, mesh in enumerate(meshes):
        v = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=np.float64)
        f = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
        if f.ndim != 2 or f.shape[0] == 0:
            continue
        if material is not None:
            mats, fm = [material], np.zeros(len(f), np.int32)
        else:
            mats, fm = materials_of(mesh, f"{_stem(name)}:{i}")
        label = getattr(mesh, "metadata", {}).get("name") or f"{_stem(name)}{i}"
        parts.append((v, f, fm, mats, label, file_normals(mesh), mesh_uv(mesh)))
    if not parts:
        raise SceneError(f"{name}: no triangles found")
    b = SceneBuilder(source=name)
    for v, f, fm, mats, mesh_name, normals, uv in parts:
        if transform is not None:
            t = np.asarray(transform, float)
            h = np.c_[v, np.ones(len(v))] @ t.T
            v = h[:, :3] / h[:, 3:4]
            if normals is not None:  # normals transform by the inverse transpose
                normals = normals @ np.linalg.inv(t[:3, :3])
        if not np.all(np.isfinite(v)):
            raise SceneError(f"{name}: NaN or infinite vertex positions")
        if f.min() < 0 or f.max() >= len(v):
            raise SceneError(f"{name}: face index out of range")
        b.add_mesh((v, f), mats, name=mesh_name, face_material=fm, normals=normals, uv=uv)
    scene = b.build(camera=camera)  # no camera: `framing_camera`
    if lights is None and not scene.emits_light():
        warnings.warn(
            f"{os.path.basename(name)} has no light: {describe()} (lights=[] for none)",
            SceneWarning,
            stacklevel=3,
        )
        lights = default_lights(scene)
    if lights is not None and (isinstance(lights, Light) or not all(isinstance(x, Light) for x in lights)):
        raise ArgumentTypeError(f"load_mesh: lights must be a list of Light, got {lights!r}"[:200])
    return scene.replace(lights=list(lights or []), framing=FRAMING)


def _stem(name: str) -> str:
    return os.path.splitext(os.path.basename(name))[0] or "mesh"


def _read(source: str):
    import trimesh

    if not os.path.exists(source):
        raise SceneError(f"{source}: no such file")
    try:
        with warnings.catch_warnings():  # a damaged file's numeric warnings are not the user's business
            warnings.simplefilter("ignore")
            return trimesh.load(source, process=True)  # merges duplicate vertices (STL soups)
    except Exception as e:  # trimesh raises many types for bad files
        raise SceneError(f"{source}: cannot load mesh ({type(e).__name__}: {e})".splitlines()[0]) from None
