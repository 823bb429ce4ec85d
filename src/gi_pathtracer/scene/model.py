"""The `Scene`: plain NumPy arrays built once by a loader, read by everything downstream.

No per-ray or per-triangle Python objects: triangles of all meshes live in one vertex/face table,
spheres in three arrays, materials in a struct-of-arrays `MaterialTable`. Lights are few, so they
are small dataclasses (`Light`), each holding the arrays its sampler needs.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
from dataclasses import dataclass, field

import numpy as np

from .material import BSDFKind, Material, MaterialTable, _kind

__all__ = [
    "BSDFKind",
    "CameraInfo",
    "CourseDoubles",
    "Light",
    "LightKind",
    "Material",
    "MaterialTable",
    "Scene",
]


class LightKind(enum.IntEnum):
    """Light kinds: the CS184 format's five (spec 4), and two this renderer adds."""

    AREA = 0
    POINT = 1
    DIRECTIONAL = 2
    AMBIENT = 3
    SPOT = 4
    MESH = 5  # emissive triangles sampled by next-event estimation (--physical only)
    ENVIRONMENT = 6  # a lat-long radiance map at infinity (-e)


@dataclass
class Light:
    """One light as described by the scene file (scene-format.md sections 2.4 and 4).

    Geometry is in world space. Which fields are meaningful depends on `kind`:

    * AREA: `position` (centre P), `direction` (emitting direction D, unit), `dim_x`, `dim_y`
      (edge vectors, not normalised: the light is ``P + s*dim_x + t*dim_y`` for s, t in [-1/2, 1/2]).
    * POINT: `position`. DIRECTIONAL: `direction` (unit, from the shading point toward the light).
    * AMBIENT: only `color` (uniform radiance over the +Y hemisphere).
    * ENVIRONMENT: `envmap` (a `lights.environment.EnvironmentMap`), or none: a uniform sky of
      radiance `color` in every direction.
    * SPOT: `position`, `direction` (the cone axis), `falloff_angle` (degrees), `falloff_exponent`.
    * MESH: `triangles` (indices into `Scene.faces`) and `spheres` (indices into the sphere
      arrays) of emissive surfaces -- created by `--physical` mode only. In physical mode an AREA
      light's `triangles` are its two emitting triangles (for MIS).
    """

    kind: LightKind
    color: np.ndarray  # (3,) float32: radiance (area, ambient) or intensity (point, spot)
    name: str = ""
    position: np.ndarray = field(default_factory=lambda: np.zeros(3, np.float32))
    direction: np.ndarray = field(default_factory=lambda: np.array([0, 0, -1], np.float32))
    dim_x: np.ndarray = field(default_factory=lambda: np.zeros(3, np.float32))
    dim_y: np.ndarray = field(default_factory=lambda: np.zeros(3, np.float32))
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0)
    falloff_angle: float = 180.0
    falloff_exponent: float = 0.0
    triangles: np.ndarray | None = None
    spheres: np.ndarray | None = None
    envmap: object | None = None  # ENVIRONMENT: a lights.environment.EnvironmentMap
    #: Directional lights: the CS184 direction (w = 1 quirk) and the node's true -Z axis.
    direction_cs184: np.ndarray | None = None

    def __post_init__(self) -> None:
        what = f"light '{self.name}'"
        self.kind = _kind(LightKind, self.kind, what)
        color = np.asarray(self.color, np.float32).reshape(-1)
        if color.shape != (3,):
            raise ValueError(f"{what}: color must be 3 numbers (RGB), got {self.color!r}")
        if not np.all(np.isfinite(color)) or np.any(color < 0):
            got = tuple(color.tolist())
            raise ValueError(f"{what}: color must be finite and >= 0, got {got}")
        self.color = color
        for f in ("position", "direction", "dim_x", "dim_y", "direction_cs184"):
            v = getattr(self, f)
            if v is None and f == "direction_cs184":
                continue
            try:
                a = np.asarray(v, np.float32).reshape(-1)
            except (TypeError, ValueError):
                a = np.zeros(0, np.float32)
            if a.shape != (3,) or not np.all(np.isfinite(a)):
                raise ValueError(f"{what}: {f} must be 3 finite numbers (x, y, z), got {v!r}")
            setattr(self, f, a)
        if self.kind in (LightKind.DIRECTIONAL, LightKind.SPOT, LightKind.AREA):
            n = float(np.linalg.norm(self.direction))
            if n == 0:
                raise ValueError(f"{what}: direction must not be (0, 0, 0)")
            if abs(n - 1) > 1e-5:  # unit as documented; loaded lights are unit already, bits kept
                self.direction = (self.direction / n).astype(np.float32)
        if self.kind == LightKind.AREA and not self.area > 0:
            raise ValueError(f"{what}: an area light needs edge vectors dim_x, dim_y of non-zero length")
        att = tuple(float(x) for x in self.attenuation)
        if len(att) != 3 or not all(np.isfinite(att)) or min(att) < 0:
            raise ValueError(f"{what}: attenuation must be 3 finite numbers >= 0, got {self.attenuation!r}")
        self.attenuation = att

    def __repr__(self) -> str:
        def v(a) -> str:
            return "(" + ", ".join(f"{float(x):.3g}" for x in a) + ")"

        kind = LightKind(self.kind)
        what = "intensity" if kind in (LightKind.POINT, LightKind.SPOT) else "radiance"
        if kind == LightKind.DIRECTIONAL:
            what = "irradiance"
        parts = [f"<Light {kind.name.lower()} {self.name!r} {what} {v(self.color)}"]
        if kind in (LightKind.AREA, LightKind.POINT, LightKind.SPOT):
            parts.append(f"at {v(self.position)}")
        if kind in (LightKind.AREA, LightKind.SPOT, LightKind.DIRECTIONAL):
            parts.append(f"{'toward' if kind == LightKind.DIRECTIONAL else 'facing'} {v(self.direction)}")
        if kind == LightKind.AREA:
            parts.append(f"{np.linalg.norm(self.dim_x):.3g} x {np.linalg.norm(self.dim_y):.3g}")
        if kind == LightKind.MESH:
            n_t = 0 if self.triangles is None else len(self.triangles)
            n_s = 0 if self.spheres is None else len(self.spheres)
            parts.append(f"{n_t} triangles, {n_s} spheres")
        return " ".join(parts) + ">"

    def copy_with(self, **changes) -> Light:
        """A copy with some fields replaced (validated again)."""
        return dataclasses.replace(self, **changes)

    @property
    def is_delta(self) -> bool:
        """Point, directional and spot lights are sampled once per shading point."""
        return self.kind in (LightKind.POINT, LightKind.DIRECTIONAL, LightKind.SPOT)

    @property
    def area(self) -> float:
        """Area of an AREA light: ``|dim_x| * |dim_y|`` (as CS184 computes it)."""
        return float(np.linalg.norm(self.dim_x) * np.linalg.norm(self.dim_y))


@dataclass
class CameraInfo:
    """The camera as stored in the file (scene-format.md section 1.8).

    `matrix` is the camera node's world matrix (entry matrix T included); the CS184 framing rule
    (section 3) uses only `c_dir` and the scene bounding box, `--camera file` uses `matrix`.

    Parameters
    ----------
    hfov, vfov : float
        Fields of view in degrees (COLLADA ``xfov``, ``yfov``).
    znear, zfar : float
        Clip distances along the camera ray (scene units).
    matrix : (4, 4) array
        Camera-to-world; the camera looks down its local -Z with +Y up.
    name : str
        The camera node's name.
    view_dir : (3,) array, optional
        The framing direction (from the scene toward the camera) for cameras made in code
        (`SceneBuilder.set_camera`, plain meshes); files leave it None and CS184's rule derives it
        from `matrix`.
    """

    hfov: float = 50.0  # degrees
    vfov: float = 35.0  # degrees
    znear: float = 0.001
    zfar: float = 1000.0
    matrix: np.ndarray = field(default_factory=lambda: np.eye(4))
    name: str = ""
    view_dir: np.ndarray | None = None

    @property
    def c_dir(self) -> np.ndarray:
        """CS184's view direction quirk: ``normalize((M @ [0, 0, -1, 1]).xyz)`` (w = 1), or
        `view_dir` when set."""
        if self.view_dir is not None:
            return np.asarray(self.view_dir, np.float64)
        v = (self.matrix @ np.array([0.0, 0.0, -1.0, 1.0]))[:3]
        n = np.linalg.norm(v)
        return v / n if n > 0 else np.array([0.0, 0.0, 1.0])

    @property
    def position(self) -> np.ndarray:
        """(3,) the camera's world position (the matrix's translation)."""
        return (self.matrix @ np.array([0.0, 0.0, 0.0, 1.0]))[:3]


@dataclass(frozen=True)
class CourseDoubles:
    """A COLLADA scene's geometry as CS184 holds it in double precision: the file's numbers read
    into C floats, then its double-precision node transforms, before this renderer rounds them
    to float32. No render reads it. gi-check's model of shadow rays that end exactly on a light
    sample does: in the course boxes the lamp's own quad is tilted by its transform's rounding
    (5e-8 across it) and that hair decides which of those rays it blocks."""

    #: (V, 3) float64, the rows of `Scene.vertices`
    vertices: np.ndarray
    #: per `Scene.lights` entry: an area light's (position, dim_x, dim_y), each (3,) float64, or None
    light_frames: tuple


@dataclass
class Scene:
    """A whole scene as arrays. Build it with a loader (`load_scene`, `load_mesh`) or in code
    with a `scene.builder.SceneBuilder` (``gp.SceneBuilder()``).

    Triangles of every mesh share one table: `vertices` (V, 3) float32 world positions, `faces`
    (F, 3) int32, per-vertex shading `normals` (V, 3) float32, and `face_material` (F,) int32.
    Spheres: `sphere_center` (S, 3), `sphere_radius` (S,), `sphere_material` (S,).
    Primitive ids used by intersection: triangles are 0..F-1, spheres F..F+S-1.
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    face_material: np.ndarray
    sphere_center: np.ndarray
    sphere_radius: np.ndarray
    sphere_material: np.ndarray
    materials: MaterialTable
    lights: list[Light]
    camera: CameraInfo | None
    source: str = "<memory>"
    #: (name, first face, face count) of each mesh instance, in load order.
    mesh_ranges: list[tuple[str, int, int]] = field(default_factory=list)
    sphere_names: list[str] = field(default_factory=list)
    #: A CS184 COLLADA scene: in cs184 mode the course's shading-side rule holds (normals never
    #: flipped, the shading normal alone decides the side). Other scenes: `Mode.for_scene`.
    cs184_rules: bool = False
    #: The ``camera`` setting `render` uses when none is given (plain meshes: "fit",
    #: `default_lights.FRAMING`); None: the settings' default, CS184's framing.
    framing: str | None = None
    #: Per-vertex texture coordinates (V, 2) float32 (OpenGL: v = 0 at the image's bottom), or
    #: None; `textures` maps a material id to its albedo map (H, W, 3) float32 linear.
    uvs: np.ndarray | None = None
    textures: dict[int, np.ndarray] = field(default_factory=dict)
    #: The double-precision geometry of a COLLADA scene (`CourseDoubles`), None for others; not
    #: in `content_hash` (it changes no render)
    course_doubles: CourseDoubles | None = None

    @property
    def n_triangles(self) -> int:
        """Number of triangles (all meshes)."""
        return int(self.faces.shape[0])

    @property
    def n_spheres(self) -> int:
        """Number of analytic spheres."""
        return int(self.sphere_radius.shape[0])

    def emits_light(self) -> bool:
        """The scene has a light or an emissive material (an environment map is a setting)."""
        return bool(self.lights) or bool(self.materials.is_emissive().any())

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounding box of all objects (meshes and spheres, lights excluded).

        Only vertices referenced by faces count, as CS184 boxes its primitives.
        """
        pts = []
        if self.n_triangles:
            pts.append(self.vertices[np.unique(self.faces)].astype(np.float64))
        if self.n_spheres:
            c = self.sphere_center.astype(np.float64)
            r = self.sphere_radius.astype(np.float64)[:, None]
            pts += [c - r, c + r]
        if not pts:
            z = np.zeros(3)
            return z, z
        allp = np.concatenate(pts)
        return allp.min(axis=0), allp.max(axis=0)

    def __repr__(self) -> str:
        return f"<Scene {self.summary()}>"

    def replace(self, **changes) -> Scene:
        """A shallow copy with some fields replaced (scenes are treated as immutable)."""
        return dataclasses.replace(self, **changes)

    def content_hash(self) -> str:
        """A short hex digest of everything that changes the rendered image: geometry, materials,
        lights (environment maps by their pixels) and the file camera. Checkpoints record it so
        that a resume or merge across different scenes is refused."""
        h = hashlib.sha256()

        def add(x) -> None:
            a = np.ascontiguousarray(np.asarray(x))
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())

        for a in (self.vertices, self.faces, self.normals, self.face_material):
            add(a)
        for a in (self.sphere_center, self.sphere_radius, self.sphere_material):
            add(a)
        for f in dataclasses.fields(self.materials):
            v = getattr(self.materials, f.name)
            add(np.asarray(v, dtype=object).astype(str) if f.name == "names" else v)
        for light in self.lights:
            for f in dataclasses.fields(light):
                v = getattr(light, f.name)
                if f.name == "envmap" and v is not None:
                    v = v.image
                add(
                    np.zeros(0) if v is None else np.asarray(v, dtype=np.float64 if f.name != "name" else str)
                )
        if self.camera is not None:
            add(np.asarray(self.camera.matrix, np.float64))
            if self.camera.view_dir is not None:
                add(np.asarray(self.camera.view_dir, np.float64))
            add(
                np.asarray(
                    [self.camera.hfov, self.camera.vfov, self.camera.znear, self.camera.zfar], np.float64
                )
            )
        if not self.cs184_rules:  # (COLLADA scenes keep their hashes: checkpoints stay valid)
            h.update(b"geometric sides")
        if self.textures:
            add(self.uvs if self.uvs is not None else np.zeros(0))
            for mid, image in sorted(self.textures.items()):
                add(np.asarray([mid]))
                add(image)
        return h.hexdigest()[:16]

    def summary(self) -> str:
        """One line: source, triangle, sphere and material counts, light kinds (the repr)."""
        kinds = [LightKind(light.kind).name.lower() for light in self.lights]
        return (
            f"{self.source}: {self.n_triangles} triangles, {self.n_spheres} spheres, "
            f"{len(self.materials)} materials, lights: {', '.join(kinds) or 'none'}"
        )
