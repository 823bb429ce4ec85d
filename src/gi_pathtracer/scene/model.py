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


class BSDFKind(enum.IntEnum):
    """Material kinds of the CS184 format (scene-format.md section 2.3)."""

    DIFFUSE = 0
    EMISSION = 1
    MIRROR = 2
    REFRACTION = 3
    GLASS = 4
    MICROFACET = 5


@dataclass
class Material:
    """One material as read from a file; `MaterialTable` packs many of them into arrays."""

    name: str
    kind: BSDFKind = BSDFKind.DIFFUSE
    reflectance: tuple[float, float, float] = (0.5, 0.5, 0.5)
    transmittance: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emission: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: Emission on both faces (CGL `<emission>`, 3-1) or only along the geometric normal.
    two_sided_emission: bool = True
    ior: float = 1.0
    roughness: float = 0.0
    alpha: float = 0.0
    eta: tuple[float, float, float] = (0.0, 0.0, 0.0)
    k: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass
class MaterialTable:
    """Struct-of-arrays material table indexed by material id (`int32`)."""

    names: list[str]
    kind: np.ndarray  # (M,) int8, a BSDFKind
    reflectance: np.ndarray  # (M, 3) float32
    transmittance: np.ndarray  # (M, 3) float32
    emission: np.ndarray  # (M, 3) float32, emitted radiance Le
    two_sided_emission: np.ndarray  # (M,) bool
    ior: np.ndarray  # (M,) float32
    roughness: np.ndarray  # (M,) float32 (stored, unused as in CS184)
    alpha: np.ndarray  # (M,) float32, microfacet roughness
    eta: np.ndarray  # (M, 3) float32, conductor index of refraction
    k: np.ndarray  # (M, 3) float32, conductor absorption

    @classmethod
    def from_materials(cls, materials: list[Material]) -> MaterialTable:
        """Pack materials into arrays; a negative or non-finite emission raises `ValueError`."""
        for m in materials:
            e = np.asarray(m.emission, np.float64)
            if e.shape != (3,) or not np.all(np.isfinite(e)) or np.any(e < 0):
                raise ValueError(
                    f"material '{m.name}': emission must be 3 finite numbers >= 0, got {m.emission!r}"
                )

        def col(attr: str, dtype: type, width: int | None = None) -> np.ndarray:
            values = [getattr(m, attr) for m in materials]
            shape = (len(materials),) if width is None else (len(materials), width)
            return np.asarray(values, dtype=dtype).reshape(shape)

        return cls(
            names=[m.name for m in materials],
            kind=col("kind", np.int8),
            reflectance=col("reflectance", np.float32, 3),
            transmittance=col("transmittance", np.float32, 3),
            emission=col("emission", np.float32, 3),
            two_sided_emission=col("two_sided_emission", bool),
            ior=col("ior", np.float32),
            roughness=col("roughness", np.float32),
            alpha=col("alpha", np.float32),
            eta=col("eta", np.float32, 3),
            k=col("k", np.float32, 3),
        )

    def __len__(self) -> int:
        return len(self.names)

    def material(self, i: int) -> Material:
        """The `Material` record of id `i` (for inspection and tests)."""
        return Material(
            name=self.names[i],
            kind=BSDFKind(int(self.kind[i])),
            reflectance=tuple(map(float, self.reflectance[i])),
            transmittance=tuple(map(float, self.transmittance[i])),
            emission=tuple(map(float, self.emission[i])),
            two_sided_emission=bool(self.two_sided_emission[i]),
            ior=float(self.ior[i]),
            roughness=float(self.roughness[i]),
            alpha=float(self.alpha[i]),
            eta=tuple(map(float, self.eta[i])),
            k=tuple(map(float, self.k[i])),
        )

    def is_emissive(self) -> np.ndarray:
        """(M,) bool: materials that emit light."""
        return np.any(self.emission > 0, axis=1)


class LightKind(enum.IntEnum):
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
        color = np.asarray(self.color, np.float32).reshape(-1)
        if color.shape != (3,):
            raise ValueError(f"light '{self.name}': color must be 3 numbers (RGB), got {self.color!r}")
        if not np.all(np.isfinite(color)) or np.any(color < 0):
            got = tuple(color.tolist())
            raise ValueError(f"light '{self.name}': color must be finite and >= 0, got {got}")
        self.color = color

    def copy_with(self, **changes) -> Light:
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
    """

    hfov: float = 50.0  # degrees
    vfov: float = 35.0  # degrees
    znear: float = 0.001
    zfar: float = 1000.0
    matrix: np.ndarray = field(default_factory=lambda: np.eye(4))
    name: str = ""

    @property
    def c_dir(self) -> np.ndarray:
        """CS184's view direction quirk: ``normalize((M @ [0, 0, -1, 1]).xyz)`` (w = 1)."""
        v = (self.matrix @ np.array([0.0, 0.0, -1.0, 1.0]))[:3]
        n = np.linalg.norm(v)
        return v / n if n > 0 else np.array([0.0, 0.0, 1.0])

    @property
    def position(self) -> np.ndarray:
        return (self.matrix @ np.array([0.0, 0.0, 0.0, 1.0]))[:3]


@dataclass
class Scene:
    """A whole scene as arrays. Build it with a loader (`load_scene`) or `Scene.from_parts`.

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

    @property
    def n_triangles(self) -> int:
        return int(self.faces.shape[0])

    @property
    def n_spheres(self) -> int:
        return int(self.sphere_radius.shape[0])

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
            add(
                np.asarray(
                    [self.camera.hfov, self.camera.vfov, self.camera.znear, self.camera.zfar], np.float64
                )
            )
        return h.hexdigest()[:16]

    def summary(self) -> str:
        kinds = [LightKind(light.kind).name.lower() for light in self.lights]
        return (
            f"{self.source}: {self.n_triangles} triangles, {self.n_spheres} spheres, "
            f"{len(self.materials)} materials, lights: {', '.join(kinds) or 'none'}"
        )
