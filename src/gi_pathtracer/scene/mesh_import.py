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
from ..paths import check_input, shown
from .builder import SceneBuilder
from .default_lights import FRAMING, default_lights, describe
from .mesh_materials import file_normals, geometries, materials_of, mesh_uv
from .model import CameraInfo, Light, Material, Scene
from .numbers import LENGTH_LIMIT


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
    if not any(_any_area(v, f) for v, f, *_ in parts):  # a .dae warns per mesh; a mesh file is all
        raise SceneError(
            f"{name}: no renderable triangles (all {sum(len(p[1]) for p in parts)} have zero area)"
        )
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


def _any_area(v: np.ndarray, f: np.ndarray) -> bool:
    if f.min() < 0 or f.max() >= len(v):
        return True  # refused below, by index
    return bool(
        np.any(np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1) > 0)
    )


def _stem(name: str) -> str:
    return os.path.splitext(os.path.basename(name))[0] or "mesh"


def _checked_resolver(source: str):
    """trimesh's resolver of the files a mesh names (an OBJ's .mtl, textures), each checked by
    the input policy first (a FIFO or device beside the mesh would block or never end)."""
    from trimesh.resolvers import FilePathResolver

    class Checked(FilePathResolver):
        def get(self, name: str):
            check_input(str(self.absolute(name)), "file the mesh references", "mesh")
            return super().get(name)

    return Checked(source)


def _read(source: str):
    import trimesh

    check_input(source, "mesh file", "mesh", missing="file")  # regular, not over the byte limit
    try:
        with warnings.catch_warnings():  # a damaged file's numeric warnings are not the user's business
            warnings.simplefilter("ignore")
            # process=False: trimesh's processing drops the faces of NaN vertices, which must be
            # refused instead; the vertices are merged (STL soups) once they are known finite.
            loaded = trimesh.load(source, process=False, resolver=_checked_resolver(source))
    except ModuleNotFoundError as e:  # a loader's optional import: the install, not the file
        raise SceneError(
            f"{shown(source)}: cannot load mesh: missing dependency '{e.name}' (pip install {e.name})"
        ) from None
    except Exception as e:  # trimesh raises many types for bad files
        raise SceneError(
            f"{shown(source)}: cannot load mesh ({type(e).__name__}: {e})".splitlines()[0]
        ) from None
    parts = loaded.geometry.values() if isinstance(loaded, trimesh.Scene) else [loaded]
    for mesh in parts:
        v = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), np.float64)
        bad = ~np.isfinite(v).all(axis=1) | (np.abs(v) > LENGTH_LIMIT).any(axis=1) if v.size else []
        if np.any(bad):  # before trimesh hashes the vertices (it overflows beyond ~1e10)
            k = int(np.argmax(bad))
            why = "is not finite" if not np.isfinite(v[k]).all() else f"is outside |x| <= {LENGTH_LIMIT:g}"
            raise SceneError(f"{shown(source)}: vertex {k} {why} ({', '.join(f'{x:g}' for x in v[k])})")
        if isinstance(mesh, trimesh.Trimesh):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    mesh.process()  # what process=True does: merge duplicate vertices
            except (ValueError, OverflowError, IndexError) as e:
                raise SceneError(
                    f"{shown(source)}: cannot load mesh ({type(e).__name__}: {e})".splitlines()[0]
                ) from None
    return loaded
