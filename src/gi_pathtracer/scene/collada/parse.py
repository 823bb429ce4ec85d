"""XML access for the COLLADA loader: element helpers, typed values with one-line errors, the
parse context (id table, collected arrays, warnings), and node transforms (sections 1.1-1.4)."""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

from ...errors import SceneError, SceneWarning
from ..model import CameraInfo, Light, Material

#: Entry matrices by `asset/up_axis` (section 1.2): maps file coordinates to the Y-up world.
UP_AXIS_MATRIX = {
    "Y_UP": np.eye(4),
    "Z_UP": np.array([[-1, 0, 0, 0], [0, 0, 1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=np.float64),
    "X_UP": np.array([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, -1, 0], [0, 0, 0, 1]], dtype=np.float64),
}

CGL_PROFILES = ("CGL", "CMU462")  # CMU462 is the 2015/2016 alias with identical contents
BSDF_ELEMENTS = ("emission", "mirror", "microfacet", "refraction", "glass")
LIGHT_TYPES = ("ambient", "directional", "area", "point", "spot")
DEFAULT_MATERIAL = "default-diffuse-0.5"


def _tag(el: ET.Element) -> str:
    """Element name without its XML namespace (names are matched literally, section 1.1)."""
    t = el.tag
    if not isinstance(t, str):  # comments, processing instructions
        return ""
    return t.rsplit("}", 1)[-1]


def _children(el: ET.Element, name: str | None = None) -> list[ET.Element]:
    return [c for c in el if _tag(c) and (name is None or _tag(c) == name)]


def _child(el: ET.Element | None, name: str) -> ET.Element | None:
    if el is None:
        return None
    for c in el:
        if _tag(c) == name:
            return c
    return None


def _path(el: ET.Element | None, *names: str) -> ET.Element | None:
    for n in names:
        el = _child(el, n)
    return el


@dataclass
class _Context:
    """State of one load: the file name for messages, the id table, accumulated output."""

    source: str
    ids: dict[str, ET.Element]
    materials: list[Material] = field(default_factory=list)
    material_index: dict[str, int] = field(default_factory=dict)
    vertices: list[np.ndarray] = field(default_factory=list)
    faces: list[np.ndarray] = field(default_factory=list)
    normals: list[np.ndarray] = field(default_factory=list)
    face_material: list[np.ndarray] = field(default_factory=list)
    mesh_ranges: list[tuple[str, int, int]] = field(default_factory=list)
    n_vertices: int = 0
    n_faces: int = 0
    spheres: list[tuple[np.ndarray, float, int, str]] = field(default_factory=list)
    lights: list[Light] = field(default_factory=list)
    #: `CourseDoubles`' parts: each mesh's positions, each light's (position, dim_x, dim_y) or None
    vertices_f64: list[np.ndarray] = field(default_factory=list)
    light_frames: list[tuple[np.ndarray, np.ndarray, np.ndarray] | None] = field(default_factory=list)
    camera: CameraInfo | None = None
    warned: set[str] = field(default_factory=set)

    def error(self, msg: str) -> SceneError:
        return SceneError(f"{self.source}: {msg}")

    def warn(self, msg: str) -> None:
        if msg not in self.warned:
            self.warned.add(msg)
            warnings.warn(f"{self.source}: {msg}", SceneWarning, stacklevel=4)

    def resolve(self, ref: str | None, what: str, owner: str, expect: str | None = None) -> ET.Element:
        """The element a ``#id`` reference names; `expect` is the element name it must have."""
        if not ref:
            raise self.error(f"{owner} has no {what} reference")
        key = ref[1:] if ref.startswith("#") else ref
        el = self.ids.get(key)
        if el is None:
            raise self.error(f"{owner} references missing id '{ref}' ({what})")
        if expect is not None and _tag(el) != expect:
            raise self.error(f"{owner}: '{ref}' is a <{_tag(el)}>, not a <{expect}>")
        return el


# --------------------------------------------------------------------------------------------
# numbers


def _floats(ctx: _Context, el: ET.Element | None, what: str) -> np.ndarray:
    if el is None or el.text is None:
        return np.zeros(0)
    try:
        values = np.array(el.text.split(), dtype=np.float64)
    except ValueError:
        raise ctx.error(f"non-numeric value in {what}") from None
    if not np.all(np.isfinite(values)):
        raise ctx.error(f"NaN or infinite value in {what}")
    return values


def _float(ctx: _Context, el: ET.Element | None, what: str) -> float:
    values = _floats(ctx, el, what)
    if values.size == 0:
        raise ctx.error(f"missing or empty {what}")
    return float(values[0])


def _rgb(ctx: _Context, el: ET.Element | None, what: str) -> tuple[float, float, float]:
    """An "r g b" string: numbers beyond the third are ignored, missing ones read as 0."""
    if el is None:
        raise ctx.error(f"missing {what}")
    v = _floats(ctx, el, what)[:3]
    v = np.concatenate([v, np.zeros(3 - v.size)])
    return (float(v[0]), float(v[1]), float(v[2]))


def _ints(ctx: _Context, el: ET.Element | None, what: str) -> np.ndarray:
    if el is None or el.text is None:
        return np.zeros(0, dtype=np.int64)
    try:
        return np.array(el.text.split(), dtype=np.int64)
    except ValueError:
        raise ctx.error(f"non-integer value in {what}") from None
    except OverflowError:
        raise ctx.error(f"integer out of range in {what}") from None


# --------------------------------------------------------------------------------------------
# transforms (section 1.3)


def _rotation(axis: np.ndarray, degrees: float) -> np.ndarray:
    n = np.linalg.norm(axis)
    m = np.eye(4)
    if n == 0:
        return m
    x, y, z = axis / n
    a = math.radians(degrees)
    c, s, t = math.cos(a), math.sin(a), 1 - math.cos(a)
    m[:3, :3] = [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ]
    return m


def _local_matrix(ctx: _Context, node: ET.Element, name: str) -> np.ndarray:
    m = np.eye(4)
    for c in node:
        t = _tag(c)
        if t == "matrix":
            # Row-major 16 numbers; CS184 zero-fills a short matrix (CBgems has 15) and stops
            # reading the node's transforms at the first <matrix>, which replaces what came before.
            v = _floats(ctx, c, f"<matrix> of node '{name}'")[:16]
            if v.size < 16:
                ctx.warn(f"<matrix> of node '{name}' has {v.size} numbers; missing ones read as 0")
                v = np.concatenate([v, np.zeros(16 - v.size)])
            return v.reshape(4, 4)
        if t in ("translate", "rotate", "scale"):
            # CS184's parser mis-reads these; no course scene uses them. We follow COLLADA:
            # M = T1 T2 ... in document order.
            v = _floats(ctx, c, f"<{t}> of node '{name}'")
            need = 4 if t == "rotate" else 3
            if v.size < need:
                raise ctx.error(f"<{t}> of node '{name}' needs {need} numbers, got {v.size}")
            x = np.eye(4)
            if t == "translate":
                x[:3, 3] = v[:3]
            elif t == "scale":
                x[0, 0], x[1, 1], x[2, 2] = v[:3]
            else:
                x = _rotation(v[:3], v[3])
            m = m @ x
    return m


def _transform_points(m: np.ndarray, pts: np.ndarray) -> np.ndarray:
    h = np.concatenate([pts, np.ones((pts.shape[0], 1))], axis=1) @ m.T
    w = h[:, 3:4]
    w = np.where(np.abs(w) > 1e-300, w, 1.0)
    return h[:, :3] / w


def _cgl_technique(el: ET.Element) -> ET.Element | None:
    """The first `<extra>` child's first `<technique profile="CGL">` (or its CMU462 alias)."""
    extra = _child(el, "extra")
    if extra is None:
        return None
    for tech in _children(extra, "technique"):
        if tech.get("profile") in CGL_PROFILES:
            return tech
    return None


# --------------------------------------------------------------------------------------------
# materials (sections 1.7 and 2.3)
