"""Materials: the `BSDFKind`s of the CS184 format, one validated `Material`, and the
struct-of-arrays `MaterialTable` the integrators index by material id."""

from __future__ import annotations

import enum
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


def _kind(enum_type: type[enum.IntEnum], value, what: str) -> enum.IntEnum:
    """`value` as a member of `enum_type`: a member, its integer, or its name in any case."""
    if isinstance(value, enum_type):
        return value
    if isinstance(value, str) and value.upper() in enum_type.__members__:
        return enum_type[value.upper()]
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        try:
            return enum_type(int(value))
        except ValueError:
            pass
    names = ", ".join(m.name.lower() for m in enum_type)
    raise ValueError(f"{what}: kind must be one of {names}, got {value!r}")


def _rgb3(value, what: str, field: str) -> tuple[float, float, float]:
    """Three finite numbers >= 0 as a float tuple, or `ValueError` naming `what` and `field`."""
    try:
        a = np.asarray(value, np.float64).reshape(-1)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{what}: {field} must be 3 finite numbers (RGB), got {value!r}")
    if np.any(a < 0):
        raise ValueError(f"{what}: negative {field} {tuple(a.tolist())}")
    return (float(a[0]), float(a[1]), float(a[2]))


@dataclass
class Material:
    """One material (scene-format.md section 2.3); `MaterialTable` packs many into arrays.

    Parameters
    ----------
    name : str
        Shown in messages and `Scene.summary`.
    kind : BSDFKind, int or str
        The BSDF: ``"diffuse"``, ``"emission"``, ``"mirror"``, ``"refraction"``, ``"glass"`` or
        ``"microfacet"`` (any case), a `BSDFKind` or its integer.
    reflectance : 3 floats >= 0
        Diffuse albedo (diffuse), mirror colour (mirror), reflection tint (glass). Default 0.5 gray.
    transmittance : 3 floats >= 0
        Transmission tint (refraction, glass).
    emission : 3 floats >= 0
        Emitted radiance Le (W sr^-1 m^-2 per channel). CS184 files set it on emission
        materials only; any kind may have it (a glowing diffuse surface reflects too).
    two_sided_emission : bool
        Emission on both faces (CGL ``<emission>``) or only along the geometric normal.
    ior : float > 0
        Index of refraction (refraction, glass).
    roughness : float
        Stored and unused, as in CS184.
    alpha : float > 0 for microfacet
        Beckmann roughness of the microfacet conductor.
    eta, k : 3 floats >= 0
        The conductor's complex index of refraction per channel (microfacet).
    texture : image file name, PIL image or (H, W, 3) array, optional
        Diffuse albedo map (diffuse materials): the albedo at a hit is `reflectance` times the
        texel at its UV (give the mesh UVs: `SceneBuilder.add_mesh(..., uv=...)`), filtered
        bilinearly (`gi_pathtracer.textures`). Files are read with OpenImageIO; 8-bit images are
        sRGB and decoded, float images and arrays linear. Stored as a float32 linear array.

    Values are checked and converted when the material is created: a bad one raises
    `ValueError` naming the material and the field.
    """

    name: str
    kind: BSDFKind = BSDFKind.DIFFUSE
    reflectance: tuple[float, float, float] = (0.5, 0.5, 0.5)
    transmittance: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emission: tuple[float, float, float] = (0.0, 0.0, 0.0)
    two_sided_emission: bool = True
    ior: float = 1.0
    roughness: float = 0.0
    alpha: float = 0.0
    eta: tuple[float, float, float] = (0.0, 0.0, 0.0)
    k: tuple[float, float, float] = (0.0, 0.0, 0.0)
    texture: object | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        what = f"material '{self.name}'"
        self.kind = _kind(BSDFKind, self.kind, what)
        for f in ("reflectance", "transmittance", "emission", "eta", "k"):
            setattr(self, f, _rgb3(getattr(self, f), what, f))
        for f in ("ior", "roughness", "alpha"):
            v = getattr(self, f)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or v != v:
                raise ValueError(f"{what}: {f} must be a number, got {v!r}")
            setattr(self, f, float(v))
        if self.kind in (BSDFKind.REFRACTION, BSDFKind.GLASS) and not 0 < self.ior < float("inf"):
            raise ValueError(f"{what}: ior must be > 0, got {self.ior}")
        if self.kind == BSDFKind.MICROFACET and not 0 < self.alpha < float("inf"):
            raise ValueError(f"{what}: microfacet alpha must be > 0, got {self.alpha}")
        self.two_sided_emission = bool(self.two_sided_emission)
        if self.texture is not None:
            if self.kind != BSDFKind.DIFFUSE:
                raise ValueError(
                    f"{what}: a texture is a diffuse albedo map; this material is {self.kind.name.lower()}"
                )
            from .texture_image import read_texture

            self.texture = read_texture(self.texture, f"{what} texture")
        for name in ("reflectance", "transmittance"):  # refused here, as a scene with it is (numbers.py)
            v = getattr(self, name)
            if max(v) > 1:
                raise ValueError(
                    f"{what}: {name} ({', '.join(f'{x:g}' for x in v)}) is above 1 (a surface cannot return "
                    "more light than it receives)"
                )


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
        """Pack materials (each validated when it was created) into arrays."""
        for m in materials:
            if not isinstance(m, Material):
                raise ValueError(f"expected a Material, got {type(m).__name__} {m!r}")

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

    def __repr__(self) -> str:
        parts = [f"{n} ({BSDFKind(int(k)).name.lower()})" for n, k in zip(self.names, self.kind, strict=True)]
        return f"<MaterialTable of {len(self)}: {', '.join(parts)}>"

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
