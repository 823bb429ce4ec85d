"""`SceneBuilder`: a `Scene` from code -- meshes, spheres, lights and a camera, checked as added.

Example::

    import gi_pathtracer as gp, trimesh
    b = gp.SceneBuilder()
    red = gp.Material("red", reflectance=(0.6, 0.1, 0.1))
    b.add_mesh(trimesh.creation.box(extents=(4, 0.1, 4)), gp.Material("floor"))
    b.add_sphere((0, 0.6, 0), 0.5, red)
    b.add_light(gp.Light("area", color=(8, 8, 8), position=(0, 3, 0), direction=(0, -1, 0),
                         dim_x=(1, 0, 0), dim_y=(0, 0, 1)))
    b.set_camera(eye=(0, 1.5, 5), target=(0, 0.5, 0), hfov=40)
    scene = b.build()
"""

from __future__ import annotations

import numpy as np

from ..errors import ArgumentTypeError
from .material import Material, MaterialTable
from .mesh_materials import DEFAULT_MATERIAL, file_normals, geometries, materials_of, mesh_uv
from .model import CameraInfo, Light, Scene
from .normals import CREASE_ANGLE, crease_normals, cs184_vertex_normals
from .numbers import check_scene

#: A file camera for plain meshes and code-built scenes without one (CS184 framing fits it).
MESH_HFOV, MESH_VFOV = 49.13434, 37.849


def look_at_matrix(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """The (4, 4) camera-to-world matrix of a camera at `eye` looking at `target` (its local -Z)
    with `up` as near its +Y as possible; `ValueError` for coincident points or `up` along the view."""
    eye, target, up = (np.asarray(x, np.float64).reshape(3) for x in (eye, target, up))
    back = eye - target
    if not (np.all(np.isfinite(back)) and np.linalg.norm(back) > 0):
        raise ValueError(
            f"look-at: eye {_point(eye)} and target {_point(target)} must differ (finite points)"
        )
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    if not np.linalg.norm(right) > 1e-9:
        raise ValueError(f"look-at: up {_point(up)} is parallel to the view direction")
    right /= np.linalg.norm(right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, np.cross(back, right), back, eye
    return m


def _point(v: np.ndarray) -> str:
    """(0, 1.5, 5): numbers as a user writes them (not np.float64(0.0))."""
    return "(" + ", ".join(f"{float(x):g}" for x in v) + ")"


def framing_camera(scene: Scene, c_dir=(0.0, 0.0, 1.0)) -> CameraInfo:
    """A file camera placed where CS184's framing rule puts it for view direction `c_dir`
    (from the object toward the camera): `camera="file"` then sees what `"cs184"` sees."""
    lo, hi = scene.bounds()
    c = np.asarray(c_dir, np.float64) / np.linalg.norm(c_dir)
    r = 1.5 * float(np.linalg.norm(hi - lo)) or 1.0
    m = look_at_matrix(
        (lo + hi) / 2 + r * c, (lo + hi) / 2, (0.0, 1.0, 0.0) if abs(c[1]) < 0.999 else (0, 0, -1)
    )
    return CameraInfo(
        hfov=MESH_HFOV, vfov=MESH_VFOV, znear=0.001, zfar=1e4, matrix=m, name="default", view_dir=c
    )


class SceneBuilder:
    """Collects geometry, materials, lights and a camera; `build` returns the array `Scene`.

    Every ``add_*`` method checks its input (a clear `ValueError` naming it) and returns the
    builder, so calls chain. Materials are shared by identity: pass the same `Material` object
    to several shapes and it is stored once.
    """

    def __init__(self, source: str = "<code>") -> None:
        self.source = source
        self._materials: list[Material] = []
        self._mat_index: dict[int, int] = {}
        self._meshes: list[tuple] = []  # (name, vertices, faces, normals, face materials, uv or None)
        self._spheres: list[tuple[str, np.ndarray, float, int]] = []
        self._lights: list[Light] = []
        self._camera: CameraInfo | None = None

    def material_id(self, material: Material) -> int:
        """The id of `material` in the scene's table (added on first use)."""
        if not isinstance(material, Material):
            raise ValueError(f"expected a Material, got {type(material).__name__}")
        if id(material) not in self._mat_index:
            self._mat_index[id(material)] = len(self._materials)
            self._materials.append(material)
        return self._mat_index[id(material)]

    def add_mesh(
        self,
        mesh,
        material=None,
        name: str | None = None,
        face_material=None,
        normals=None,
        smooth: bool | float | None = None,
        uv=None,
    ) -> SceneBuilder:
        """Add a triangle mesh.

        Parameters
        ----------
        mesh : trimesh.Trimesh, trimesh.Scene or (vertices, faces)
            Vertices (V, 3) in world units, faces (F, 3) vertex indices, counter-clockwise seen
            from the front. A trimesh scene adds each of its geometries (see `load_mesh`).
        material : Material or list of Material, optional
            One material for the mesh, or several indexed by `face_material`. Default: what a
            trimesh object describes (`mesh_import.materials_of`), else diffuse 0.5 gray.
        name : str, optional
            The mesh's name in `Scene.mesh_ranges`.
        face_material : (F,) int array, optional
            Each face's index into a list `material`.
        normals : (V, 3) array or "cs184", optional
            Shading normals, one per vertex (normalised here). ``"cs184"``: CS184's half-edge
            rule (`normals.cs184_vertex_normals`; it inverts the normals of open meshes' rims,
            which only the course's COLLADA files expect). Default: the normals the mesh came
            with (a trimesh object read from OBJ ``vn``, glTF or PLY normals), else computed as
            `smooth` says.
        smooth : bool or float, optional
            How computed normals treat edges (`normals.crease_normals`): a crease angle in degrees
            (faces meeting at more than it stay sharp), ``True`` smooth everywhere, ``False`` flat.
            Default 30 degrees: a box is flat-shaded, a tessellated sphere smooth. Giving it
            computes normals even for a mesh that has its own.
        uv : (V, 2) array, optional
            Texture coordinates per vertex, for materials with a ``texture`` (OpenGL convention:
            (0, 0) is the image's bottom-left). A trimesh object brings its own.

        Whatever the normals, light never passes through a surface: the geometric normal (the
        winding) decides which side a ray is on (`modes.Mode.geometric_sides`).
        """
        import trimesh

        if isinstance(mesh, (trimesh.Trimesh, trimesh.Scene)):
            for i, g in enumerate(geometries(mesh)):
                label = name or g.metadata.get("name") or f"mesh{len(self._meshes)}"
                mats, fm = ([material], None) if isinstance(material, Material) else materials_of(g, label)
                own = normals if normals is not None else (file_normals(g) if smooth is None else None)
                self.add_mesh(
                    (g.vertices, g.faces),
                    material or mats,
                    label if i == 0 else f"{label}{i}",
                    fm,
                    normals=own,
                    smooth=smooth,
                    uv=uv if uv is not None else mesh_uv(g),
                )
            return self
        try:
            vertices, faces = mesh
        except (TypeError, ValueError):
            raise ArgumentTypeError(
                f"add_mesh: mesh must be a trimesh object or a (vertices, faces) pair (expected a trimesh "
                f"object or arrays), got {type(mesh).__name__}"
            ) from None
        v = np.asarray(vertices, np.float64)
        f = np.asarray(faces)
        label = name or f"mesh{len(self._meshes)}"
        if v.ndim != 2 or v.shape[1] != 3 or not np.all(np.isfinite(v)):
            raise ValueError(f"mesh '{label}': vertices must be a finite (V, 3) array, not {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] == 0 or f.dtype.kind not in "iu":
            raise ValueError(f"mesh '{label}': faces must be a non-empty (F, 3) integer array, not {f.shape}")
        if f.min() < 0 or f.max() >= len(v):
            raise ValueError(f"mesh '{label}': a face index is outside 0..{len(v) - 1}")
        mats = material if isinstance(material, (list, tuple)) else [material or DEFAULT_MATERIAL]
        ids = np.array([self.material_id(m) for m in mats], np.int32)
        fm = np.zeros(len(f), np.int64) if face_material is None else np.asarray(face_material, np.int64)
        if fm.shape != (len(f),) or fm.min() < 0 or fm.max() >= len(mats):
            raise ValueError(f"mesh '{label}': face_material must give each face an index into `material`")
        if uv is not None:
            uv = np.asarray(uv, np.float64)
            if uv.shape != (len(v), 2) or not np.all(np.isfinite(uv)):
                raise ValueError(
                    f"mesh '{label}': uv must be a finite ({len(v)}, 2) array (per vertex), not {uv.shape}"
                )
        v, f, n, src = _mesh_normals(label, v, f.astype(np.int64), normals, smooth)
        self._meshes.append((label, v, f, n, ids[fm], None if uv is None else uv[src].astype(np.float32)))
        return self

    def add_sphere(self, center, radius: float, material: Material | None = None, name: str | None = None):
        """Add an analytic sphere (`center` 3 numbers, `radius` > 0, in world units)."""
        label = name or f"sphere{len(self._spheres)}"
        c = np.asarray(center, np.float64).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ValueError(f"sphere '{label}': center must be 3 finite numbers, got {center!r}")
        if isinstance(radius, bool) or not (isinstance(radius, (int, float)) and 0 < radius < float("inf")):
            raise ValueError(f"sphere '{label}': radius must be a number > 0, got {radius!r}")
        self._spheres.append((label, c, float(radius), self.material_id(material or DEFAULT_MATERIAL)))
        return self

    def add_light(self, light: Light | None = None, **fields) -> SceneBuilder:
        """Add a `Light`, or make one from its fields: ``add_light(kind="point", color=(5, 5, 5),
        position=(0, 3, 3))`` (see `Light` for each kind's fields and units)."""
        if light is None:
            light = Light(**fields)
        elif fields:
            raise ValueError("add_light: give a Light or its fields, not both")
        if not isinstance(light, Light):
            raise ValueError(f"add_light: expected a Light, got {type(light).__name__}")
        self._lights.append(light)
        return self

    def set_camera(self, eye, target, up=(0.0, 1.0, 0.0), hfov: float = 50.0, vfov: float | None = None):
        """The scene's camera: at `eye` looking at `target`; `hfov` (and `vfov`, default from a
        4:3 frame) in degrees. ``camera="file"`` renders it literally; CS184's framing
        (``camera="cs184"``) keeps its direction and refits the distance to the scene."""
        if vfov is None:
            vfov = float(np.degrees(2 * np.arctan(np.tan(np.radians(hfov) / 2) * 3 / 4)))
        for what, fov in (("hfov", hfov), ("vfov", vfov)):
            if not (isinstance(fov, (int, float)) and 0 < fov < 180):
                raise ValueError(f"set_camera: {what} must be in (0, 180) degrees, got {fov!r}")
        m = look_at_matrix(eye, target, up)
        fovs = dict(hfov=float(hfov), vfov=float(vfov))
        self._camera = CameraInfo(**fovs, znear=1e-3, zfar=1e5, matrix=m, name="camera", view_dir=m[:3, 2])
        return self

    def _textures(self) -> dict:
        """`Scene.uvs` and `Scene.textures` (empty when no material has a texture)."""
        textures = {i: m.texture for i, m in enumerate(self._materials) if m.texture is not None}
        if not textures:
            return {}
        uvs = [m[5] if m[5] is not None else np.zeros((len(m[1]), 2), np.float32) for m in self._meshes]
        return {"uvs": _cat(uvs, (0, 2), np.float32), "textures": textures}

    def build(self, camera: CameraInfo | None = None) -> Scene:
        """The `Scene` (arrays copied; the builder may go on and build another)."""
        if not self._meshes and not self._spheres:
            raise ValueError("build: the scene has no meshes or spheres")
        offsets = np.cumsum([0] + [len(m[1]) for m in self._meshes])
        face_counts = np.cumsum([0] + [len(m[2]) for m in self._meshes])
        scene = Scene(
            vertices=_cat([m[1] for m in self._meshes], (0, 3), np.float32),
            faces=_cat([m[2] + o for m, o in zip(self._meshes, offsets, strict=False)], (0, 3), np.int32),
            normals=_cat([m[3] for m in self._meshes], (0, 3), np.float32),
            face_material=_cat([m[4] for m in self._meshes], (0,), np.int32),
            sphere_center=np.array([s[1] for s in self._spheres], np.float32).reshape(-1, 3),
            sphere_radius=np.array([s[2] for s in self._spheres], np.float32),
            sphere_material=np.array([s[3] for s in self._spheres], np.int32),
            materials=MaterialTable.from_materials(list(self._materials)),
            lights=list(self._lights),
            camera=camera or self._camera,
            source=self.source,
            mesh_ranges=[(m[0], int(face_counts[i]), len(m[2])) for i, m in enumerate(self._meshes)],
            sphere_names=[s[0] for s in self._spheres],
            **self._textures(),
        )
        check_scene(scene)  # the numeric policy, before the framing camera uses the bounds
        if scene.camera is None:
            scene = scene.replace(camera=framing_camera(scene))
        return scene


def _mesh_normals(label: str, v: np.ndarray, f: np.ndarray, normals, smooth):
    """(vertices, faces, normals) of a mesh as `SceneBuilder.add_mesh` documents them."""
    if isinstance(normals, str):
        if normals != "cs184":
            raise ValueError(f"mesh '{label}': normals must be a (V, 3) array or 'cs184', got {normals!r}")
        return v, f, cs184_vertex_normals(v, f), np.arange(len(v))
    if normals is not None:
        if smooth is not None:
            raise ValueError(f"mesh '{label}': give normals or smooth, not both")
        n = np.asarray(normals, np.float64)
        if n.shape != v.shape or not np.all(np.isfinite(n)):
            raise ValueError(
                f"mesh '{label}': normals must be a finite {v.shape} array (one per vertex), not {n.shape}"
            )
        length = np.linalg.norm(n, axis=1, keepdims=True)
        if not np.all(length[np.unique(f)] > 0):
            raise ValueError(f"mesh '{label}': a vertex normal is (0, 0, 0)")
        return v, f, (n / np.where(length > 0, length, 1)).astype(np.float32), np.arange(len(v))
    if smooth is None:
        angle = CREASE_ANGLE
    elif isinstance(smooth, (bool, np.bool_)):
        angle = 180.0 if smooth else 0.0
    elif isinstance(smooth, (int, float)) and 0 <= smooth <= 180:
        angle = float(smooth)
    else:
        raise ValueError(
            f"mesh '{label}': smooth must be True, False or a crease angle in degrees (0-180), got {smooth!r}"
        )
    return crease_normals(v, f, angle)


def _cat(parts: list[np.ndarray], empty: tuple[int, ...], dtype) -> np.ndarray:
    with np.errstate(over="ignore"):  # a number beyond float32 becomes inf: `check_scene` names it
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(empty, dtype)
