"""CS184 COLLADA (.dae) loader, following ``scene-format.md`` sections 1 and 2.

The file is parsed with defusedxml (no entity expansion, no external entities), the whole
document's ids go into one table (a later duplicate replaces an earlier one), and the visual scene
is walked in post-order. Every mesh becomes rows of the scene's shared triangle table, every CGL
sphere a row of the sphere arrays, every material a row of the material table.

Errors are `SceneError`s with one-line messages ``"<file>: <problem>"``; elements that are
understood but ignored (unknown CGL BSDFs, unsupported primitive lists, ...) give a `SceneWarning`
naming the element and file.
"""

from __future__ import annotations

import math
import os
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import defusedxml.ElementTree as SafeET
import numpy as np
from defusedxml import DefusedXmlException

from ..errors import SceneError, SceneWarning
from .model import BSDFKind, CameraInfo, Light, LightKind, Material, MaterialTable, Scene
from .normals import cs184_vertex_normals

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


# --------------------------------------------------------------------------------------------
# CGL blocks (section 2.1)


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


def _effect_material(ctx: _Context, effect: ET.Element, name: str) -> Material:
    cgl = _cgl_technique(effect)
    chosen: Material | None = None
    if cgl is not None:
        for c in _children(cgl):
            t = _tag(c)
            what = f"CGL <{t}> of effect '{effect.get('id', name)}'"

            def rgb(child: str) -> tuple[float, float, float]:
                return _rgb(ctx, _child(c, child), f"<{child}> in {what}")  # noqa: B023 (called in this loop)

            def num(child: str) -> float:
                return _float(ctx, _child(c, child), f"<{child}> in {what}")  # noqa: B023

            if t == "emission":
                chosen = Material(name, BSDFKind.EMISSION, reflectance=(0, 0, 0), emission=rgb("radiance"))
            elif t == "mirror":
                chosen = Material(name, BSDFKind.MIRROR, reflectance=rgb("reflectance"))
            elif t == "refraction":
                chosen = Material(
                    name,
                    BSDFKind.REFRACTION,
                    reflectance=(0, 0, 0),
                    transmittance=rgb("transmittance"),
                    roughness=num("roughness"),
                    ior=num("ior"),
                )
            elif t == "glass":
                chosen = Material(
                    name,
                    BSDFKind.GLASS,
                    reflectance=rgb("reflectance"),
                    transmittance=rgb("transmittance"),
                    roughness=num("roughness"),
                    ior=num("ior"),
                )
            elif t == "microfacet":
                chosen = Material(
                    name,
                    BSDFKind.MICROFACET,
                    reflectance=(0, 0, 0),
                    alpha=num("alpha"),
                    eta=rgb("eta"),
                    k=rgb("k"),
                )
            else:
                ctx.warn(
                    f"unknown element <{t}> in the CGL technique of effect '{effect.get('id', name)}' ignored"
                )
        if chosen is not None:
            if chosen.kind in (BSDFKind.REFRACTION, BSDFKind.GLASS) and chosen.ior <= 0:
                raise ctx.error(f"material '{name}': ior must be > 0, got {chosen.ior}")
            if chosen.kind == BSDFKind.MICROFACET and chosen.alpha <= 0:
                raise ctx.error(f"material '{name}': microfacet alpha must be > 0, got {chosen.alpha}")
            if min(chosen.emission) < 0:
                raise ctx.error(f"material '{name}': negative emission radiance {chosen.emission}")
            return chosen

    # Common profile: Diffuse(phong/diffuse/color) (su25 also lambert); everything else ignored.
    tech = None
    profile = _child(effect, "profile_COMMON")
    if profile is not None:
        for t in _children(profile, "technique"):
            if t.get("sid") == "common":
                tech = t
                break
    if tech is None:
        tech = _child(effect, "technique_common")
    if tech is not None:
        for shader in ("phong", "lambert"):
            color = _path(tech, shader, "diffuse", "color")
            if color is not None:
                rgb = _rgb(ctx, color, f"<{shader}><diffuse><color> of effect '{effect.get('id', name)}'")
                if min(rgb) < 0:
                    raise ctx.error(f"material '{name}': negative diffuse reflectance {rgb}")
                return Material(name, BSDFKind.DIFFUSE, reflectance=rgb)
    return Material(name, BSDFKind.DIFFUSE, reflectance=(0.5, 0.5, 0.5))


def _material_id(ctx: _Context, inst_geom: ET.Element, node_name: str) -> int:
    inst = _path(inst_geom, "bind_material", "technique_common", "instance_material")
    if inst is None:
        key = DEFAULT_MATERIAL
        if key not in ctx.material_index:
            ctx.material_index[key] = len(ctx.materials)
            ctx.materials.append(Material(key))
        return ctx.material_index[key]
    mat = ctx.resolve(inst.get("target"), "material", f"node '{node_name}'", expect="material")
    key = mat.get("id", "")
    if key in ctx.material_index:
        return ctx.material_index[key]
    ie = _child(mat, "instance_effect")
    if ie is None:
        raise ctx.error(f"material '{key}' has no <instance_effect>")
    effect = ctx.resolve(ie.get("url"), "effect", f"material '{key}'", expect="effect")
    material = _effect_material(ctx, effect, mat.get("name") or key)
    ctx.material_index[key] = len(ctx.materials)
    ctx.materials.append(material)
    return ctx.material_index[key]


# --------------------------------------------------------------------------------------------
# geometry (sections 1.4 - 1.6)


def _source_array(ctx: _Context, src: ET.Element, what: str) -> np.ndarray:
    fa = _child(src, "float_array")
    if fa is None:
        raise ctx.error(f"{what} <source id='{src.get('id')}'> has no <float_array>")
    values = _floats(ctx, fa, f"<float_array id='{fa.get('id')}'>")
    count_attr = fa.get("count")
    if count_attr is not None:
        try:
            count = int(count_attr)
        except ValueError:
            raise ctx.error(
                f"<float_array id='{fa.get('id')}'> has a non-integer count '{count_attr}'"
            ) from None
        if count < 0 or count > values.size:
            raise ctx.error(
                f"<float_array id='{fa.get('id')}'> declares count={count} but holds {values.size} numbers"
            )
        values = values[:count]  # exactly `count` floats are taken (section 1.4)
    return values


def _mesh(
    ctx: _Context, mesh: ET.Element, geom_id: str, world: np.ndarray, mat_id: int, node_name: str
) -> None:
    prim = _child(mesh, "polylist")
    kind = "polylist"
    if prim is None:
        prim = _child(mesh, "triangles")
        kind = "triangles"
    if prim is None:
        others = [
            t
            for t in ("polygons", "trifans", "tristrips", "lines", "linestrips")
            if _child(mesh, t) is not None
        ]
        ctx.warn(
            f"mesh '{geom_id}' has no <polylist> or <triangles>"
            + (f" (unsupported <{others[0]}>)" if others else "")
            + "; skipped"
        )
        return
    if len(_children(mesh, kind)) > 1 or (kind == "polylist" and _child(mesh, "triangles") is not None):
        ctx.warn(f"mesh '{geom_id}': only the first <{kind}> is read, as in CS184")

    inputs = _children(prim, "input")
    vertex_input = next((i for i in inputs if i.get("semantic") == "VERTEX"), None)
    if vertex_input is None:
        raise ctx.error(f"<{kind}> of mesh '{geom_id}' has no VERTEX input")
    try:
        offsets = [int(i.get("offset", "0")) for i in inputs]
    except ValueError:
        raise ctx.error(f"<{kind}> of mesh '{geom_id}' has a non-integer input offset") from None
    if min(offsets) < 0:
        raise ctx.error(f"<{kind}> of mesh '{geom_id}' has a negative input offset")
    stride = max(offsets) + 1
    v_offset = int(vertex_input.get("offset", "0"))

    verts_el = ctx.resolve(vertex_input.get("source"), "vertices", f"mesh '{geom_id}'")
    pos_input = next((i for i in _children(verts_el, "input") if i.get("semantic") == "POSITION"), None)
    if pos_input is None:
        raise ctx.error(f"<vertices> of mesh '{geom_id}' has no POSITION input")
    pos_src = ctx.resolve(pos_input.get("source"), "position source", f"mesh '{geom_id}'")
    positions = _source_array(ctx, pos_src, f"mesh '{geom_id}'")
    if positions.size % 3:
        raise ctx.error(f"mesh '{geom_id}': {positions.size} position numbers is not a multiple of 3")
    positions = positions.reshape(-1, 3)

    p = _ints(ctx, _child(prim, "p"), f"<p> of mesh '{geom_id}'")
    try:
        count = int(prim.get("count", "-1"))
    except ValueError:
        raise ctx.error(f"<{kind}> of mesh '{geom_id}' has a non-integer count") from None
    if kind == "polylist":
        vcount = _ints(ctx, _child(prim, "vcount"), f"<vcount> of mesh '{geom_id}'")
        if count >= 0 and vcount.size != count:
            raise ctx.error(
                f"<polylist> of mesh '{geom_id}' declares count={count} "
                f"but <vcount> has {vcount.size} entries"
            )
    else:
        if count < 0:
            count = p.size // (3 * stride)
        vcount = np.full(count, 3, dtype=np.int64)
    if np.any(vcount < 0):
        raise ctx.error(f"mesh '{geom_id}': negative corner count in <vcount>")
    corners = int(vcount.sum())
    if p.size < corners * stride:
        raise ctx.error(
            f"mesh '{geom_id}': <p> has {p.size} indices, "
            f"{corners} corners x {stride} inputs need {corners * stride}"
        )
    idx = p[: corners * stride].reshape(corners, stride)[:, v_offset]
    if idx.size and (idx.min() < 0 or idx.max() >= positions.shape[0]):
        raise ctx.error(
            f"mesh '{geom_id}': vertex index "
            f"{int(idx.max() if idx.max() >= positions.shape[0] else idx.min())} "
            f"out of range (0..{positions.shape[0] - 1})"
        )

    # Fan-triangulate polygons (CS184 keeps only the first three corners of a larger polygon).
    starts = np.concatenate([[0], np.cumsum(vcount)[:-1]]).astype(np.int64)
    if np.any(vcount > 3):
        ctx.warn(
            f"mesh '{geom_id}' has polygons with more than 3 corners; "
            "fan-triangulated (CS184 renders only the first triangle)"
        )
    if np.any((vcount > 0) & (vcount < 3)):
        ctx.warn(f"mesh '{geom_id}' has polygons with fewer than 3 corners; skipped")
    tris = []
    for k in range(1, int(vcount.max(initial=0)) - 1):
        sel = vcount >= k + 2
        s = starts[sel]
        tris.append(np.stack([idx[s], idx[s + k], idx[s + k + 1]], axis=1))
    faces = np.concatenate(tris) if tris else np.zeros((0, 3), np.int64)
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    if np.any(repeated):  # CS184's half-edge builder rejects these too
        k = int(np.argmax(repeated))
        raise ctx.error(
            f"mesh '{geom_id}': degenerate polygon {k} repeats vertex {int(np.bincount(faces[k]).argmax())}"
        )

    world_pos = _transform_points(world, positions)
    if not np.all(np.isfinite(world_pos)):
        raise ctx.error(f"mesh '{geom_id}': vertex positions are not finite after the node transform")
    if faces.size:
        area2 = np.linalg.norm(
            np.cross(
                world_pos[faces[:, 1]] - world_pos[faces[:, 0]],
                world_pos[faces[:, 2]] - world_pos[faces[:, 0]],
            ),
            axis=1,
        )
        if np.any(area2 == 0):
            ctx.warn(f"mesh '{geom_id}' has {int((area2 == 0).sum())} zero-area triangles (never hit)")
    normals = cs184_vertex_normals(world_pos, faces)

    # Append to the shared tables (only referenced vertices matter; keep all for simplicity).
    ctx.vertices.append(world_pos.astype(np.float32))
    ctx.normals.append(normals)
    ctx.faces.append((faces + ctx.n_vertices).astype(np.int32))
    ctx.face_material.append(np.full(faces.shape[0], mat_id, dtype=np.int32))
    ctx.mesh_ranges.append((node_name, ctx.n_faces, faces.shape[0]))
    ctx.n_vertices += world_pos.shape[0]
    ctx.n_faces += faces.shape[0]


def _sphere(
    ctx: _Context, geom: ET.Element, geom_id: str, world: np.ndarray, mat_id: int, node_name: str
) -> None:
    cgl = _cgl_technique(geom)
    radius_el = _path(cgl, "sphere", "radius") if cgl is not None else None
    if radius_el is None:
        ctx.warn(f"geometry '{geom_id}' is neither a <mesh> nor a CGL sphere; skipped")
        return
    radius = _float(ctx, radius_el, f"<radius> of sphere '{geom_id}'")
    if not radius > 0:
        raise ctx.error(f"sphere '{geom_id}' has radius {radius}; it must be > 0")
    center = _transform_points(world, np.zeros((1, 3)))[0]
    # World radius = radius x |M (1,0,0,0)|: rotation ignored, non-uniform scale unsupported.
    world_radius = radius * float(np.linalg.norm(world[:3, 0]))
    if not world_radius > 0 or not np.all(np.isfinite(center)):
        raise ctx.error(f"sphere '{geom_id}' of node '{node_name}' has a degenerate transform")
    ctx.spheres.append((center, world_radius, mat_id, node_name))


# --------------------------------------------------------------------------------------------
# lights (sections 1.9, 2.4) and cameras (1.8)


def _light(ctx: _Context, light_el: ET.Element, world: np.ndarray, node_name: str) -> None:
    lid = light_el.get("id", node_name)
    tech = _cgl_technique(light_el)
    if tech is None:
        tech = _child(light_el, "technique_common")
    if tech is None or not _children(tech):
        raise ctx.error(f"light '{lid}' has neither a CGL technique nor a <technique_common>")
    typ_el = _children(tech)[0]
    typ = _tag(typ_el)
    if typ not in LIGHT_TYPES:
        raise ctx.error(f"light '{lid}' has unknown type <{typ}>")
    color = np.array(_rgb(ctx, _child(typ_el, "color"), f"<color> of light '{lid}'"), np.float32)
    if np.any(color < 0):
        raise ctx.error(f"light '{lid}' has negative color {tuple(color.tolist())}")

    def attenuation() -> tuple[float, float, float]:
        names = ("constant_attenuation", "linear_attenuation", "quadratic_attenuation")
        return tuple(_float(ctx, _child(typ_el, n), f"<{n}> of light '{lid}'") for n in names)  # type: ignore[return-value]

    m3 = world[:3, :3]
    position = _transform_points(world, np.zeros((1, 3)))[0].astype(np.float32)
    axis = m3 @ np.array([0.0, 0.0, -1.0])
    axis_n = np.linalg.norm(axis)
    axis = axis / axis_n if axis_n > 0 else np.array([0.0, 0.0, -1.0])

    if typ == "area":
        dim_x = (m3 @ np.array([-1.0, 0.0, 0.0])).astype(np.float32)  # local up x dir = (0,1,0)x(0,0,-1)
        dim_y = (m3 @ np.array([0.0, 1.0, 0.0])).astype(np.float32)
        light = Light(
            LightKind.AREA,
            color,
            lid,
            position=position,
            direction=axis.astype(np.float32),
            dim_x=dim_x,
            dim_y=dim_y,
        )
        if not light.area > 0:
            raise ctx.error(f"area light '{lid}' has zero area (degenerate node transform)")
    elif typ == "point":
        light = Light(LightKind.POINT, color, lid, position=position, attenuation=attenuation())
    elif typ == "directional":
        # CS184 quirk: w = 1 mixes in the node translation (section 4.2). Keep both directions;
        # the mode picks one. Both point from the shading point toward the light.
        cs = (world @ np.array([0.0, 0.0, -1.0, 1.0]))[:3]
        cs_n = np.linalg.norm(cs)
        cs = cs / cs_n if cs_n > 0 else -axis
        light = Light(
            LightKind.DIRECTIONAL,
            color,
            lid,
            direction=(-axis).astype(np.float32),
            direction_cs184=cs.astype(np.float32),
        )
    elif typ == "ambient":
        light = Light(LightKind.AMBIENT, color, lid)
    else:  # spot
        light = Light(
            LightKind.SPOT,
            color,
            lid,
            position=position,
            direction=axis.astype(np.float32),
            attenuation=attenuation(),
            falloff_angle=_float(ctx, _child(typ_el, "falloff_angle"), f"<falloff_angle> of light '{lid}'"),
            falloff_exponent=_float(
                ctx, _child(typ_el, "falloff_exponent"), f"<falloff_exponent> of light '{lid}'"
            ),
        )
    ctx.lights.append(light)


def _camera(ctx: _Context, cam_el: ET.Element, world: np.ndarray, node_name: str) -> None:
    cid = cam_el.get("id", node_name)
    persp = _path(cam_el, "optics", "technique_common", "perspective")
    if persp is None:
        raise ctx.error(
            f"camera '{cid}' has no optics/technique_common/perspective "
            "(only perspective cameras are supported)"
        )

    def opt(name: str) -> float | None:
        el = _child(persp, name)
        return None if el is None else _float(ctx, el, f"<{name}> of camera '{cid}'")

    xfov = opt("xfov")
    yfov = opt("yfov")
    aspect = opt("aspect_ratio")
    hfov = 50.0 if xfov is None else xfov
    if yfov is None:
        if aspect is None:
            raise ctx.error(f"camera '{cid}' has neither <yfov> nor <aspect_ratio>")
        if not aspect > 0:
            raise ctx.error(f"camera '{cid}' has aspect_ratio {aspect}; it must be > 0")
        yfov = math.degrees(2 * math.atan(math.tan(math.radians(hfov) / 2) / aspect))
    for name, fov in (("xfov", hfov), ("yfov", yfov)):
        if not 0 < fov < 180:
            raise ctx.error(f"camera '{cid}' has {name} {fov}; it must be in (0, 180) degrees")
    znear = opt("znear")
    zfar = opt("zfar")
    znear = 0.001 if znear is None else znear
    zfar = 1000.0 if zfar is None else zfar
    if not 0 <= znear < zfar:
        raise ctx.error(f"camera '{cid}' has znear {znear} and zfar {zfar}; need 0 <= znear < zfar")
    # With several cameras the last one in node order wins (section 3.1).
    ctx.camera = CameraInfo(hfov=hfov, vfov=yfov, znear=znear, zfar=zfar, matrix=world.copy(), name=cid)


# --------------------------------------------------------------------------------------------
# node walk


KNOWN_NODE_CHILDREN = {
    "matrix",
    "translate",
    "rotate",
    "scale",
    "lookat",
    "skew",
    "node",
    "extra",
    "asset",
    "instance_camera",
    "instance_light",
    "instance_geometry",
}


def _visit(ctx: _Context, node: ET.Element, parent: np.ndarray, depth: int = 0) -> None:
    if depth > 256:
        raise ctx.error("node hierarchy is nested more than 256 levels deep")
    name = node.get("id") or node.get("name") or "<unnamed>"
    world = parent @ _local_matrix(ctx, node, name)
    # Children first: CS184 records nodes in post-order (section 1.3).
    for child in _children(node, "node"):
        _visit(ctx, child, world, depth + 1)
    for c in _children(node):
        if _tag(c) not in KNOWN_NODE_CHILDREN:
            ctx.warn(f"unsupported element <{_tag(c)}> in node '{name}' ignored")

    # At most one instance per node, checked in CS184's order (section 1.3).
    for inst_name, tag in (
        ("instance_camera", "camera"),
        ("instance_light", "light"),
        ("instance_geometry", "geometry"),
    ):
        inst = _child(node, inst_name)
        if inst is None:
            continue
        target = ctx.resolve(inst.get("url"), tag, f"node '{name}'", expect=tag)
        if tag == "camera":
            _camera(ctx, target, world, name)
        elif tag == "light":
            _light(ctx, target, world, name)
        else:
            mat_id = _material_id(ctx, inst, name)
            gid = target.get("id", name)
            mesh = _child(target, "mesh")
            if mesh is not None:
                _mesh(ctx, mesh, gid, world, mat_id, name)
            else:
                _sphere(ctx, target, gid, world, mat_id, name)
        return


def load_collada(path: str | os.PathLike) -> Scene:
    """Load a CS184 COLLADA scene.

    Parameters
    ----------
    path : str or path-like
        A ``.dae`` file in the CS184 format (``scene-format.md``).

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        The file is missing, unreadable, not (well-formed, safe) XML, or breaks a rule of the
        format; the message names the file and the problem.
    """
    source = os.fspath(path)
    try:
        with open(source, "rb") as fh:
            data = fh.read()
    except FileNotFoundError:
        raise SceneError(f"{source}: no such file") from None
    except IsADirectoryError:
        raise SceneError(f"{source}: is a directory, not a scene file") from None
    except OSError as e:
        raise SceneError(f"{source}: cannot read ({e.strerror or e})") from None
    return loads_collada(data, source)


def loads_collada(data: bytes, source: str = "<bytes>") -> Scene:
    """Load a CS184 COLLADA scene from bytes; `source` names it in messages (see `load_collada`)."""
    try:
        root = SafeET.fromstring(data, forbid_dtd=False, forbid_entities=True, forbid_external=True)
    except DefusedXmlException as e:
        raise SceneError(f"{source}: unsafe XML refused ({type(e).__name__})") from None
    except ET.ParseError as e:
        raise SceneError(f"{source}: malformed XML ({e})") from None
    except (ValueError, UnicodeError) as e:
        raise SceneError(f"{source}: not a readable XML document ({e})") from None
    if _tag(root) != "COLLADA":
        raise SceneError(f"{source}: root element is <{_tag(root)}>, not <COLLADA>")

    ids: dict[str, ET.Element] = {}
    for el in root.iter():
        i = el.get("id") if isinstance(el.tag, str) else None
        if i is not None:
            ids[i] = el  # a later duplicate replaces an earlier one (section 1.1)
    ctx = _Context(source=source, ids=ids)

    up = _path(root, "asset", "up_axis")
    if up is None or (up.text or "").strip() not in UP_AXIS_MATRIX:
        got = "missing" if up is None else f"'{(up.text or '').strip()}'"
        raise ctx.error(f"asset/up_axis is {got}; expected Y_UP, Z_UP or X_UP")
    entry = UP_AXIS_MATRIX[(up.text or "").strip()]

    ivs = _path(root, "scene", "instance_visual_scene")
    if ivs is None:
        raise ctx.error("no scene/instance_visual_scene")
    vs = ctx.resolve(ivs.get("url"), "visual scene", "scene/instance_visual_scene", expect="visual_scene")
    for node in _children(vs, "node"):
        _visit(ctx, node, entry)

    if ctx.camera is None:
        raise ctx.error("the scene has no camera (no node with an <instance_camera>)")
    return _assemble(ctx)


def _assemble(ctx: _Context) -> Scene:
    if not ctx.materials:
        ctx.materials.append(Material(DEFAULT_MATERIAL))
    vertices = np.concatenate(ctx.vertices) if ctx.vertices else np.zeros((0, 3), np.float32)
    normals = np.concatenate(ctx.normals) if ctx.normals else np.zeros((0, 3), np.float32)
    faces = np.concatenate(ctx.faces) if ctx.faces else np.zeros((0, 3), np.int32)
    face_material = np.concatenate(ctx.face_material) if ctx.face_material else np.zeros(0, np.int32)
    if ctx.spheres:
        sphere_center = np.array([s[0] for s in ctx.spheres], np.float32)
        sphere_radius = np.array([s[1] for s in ctx.spheres], np.float32)
        sphere_material = np.array([s[2] for s in ctx.spheres], np.int32)
    else:
        sphere_center = np.zeros((0, 3), np.float32)
        sphere_radius = np.zeros(0, np.float32)
        sphere_material = np.zeros(0, np.int32)
    return Scene(
        vertices=vertices,
        faces=faces,
        normals=normals,
        face_material=face_material,
        sphere_center=sphere_center,
        sphere_radius=sphere_radius,
        sphere_material=sphere_material,
        materials=MaterialTable.from_materials(ctx.materials),
        lights=ctx.lights,
        camera=ctx.camera,
        source=ctx.source,
        mesh_ranges=ctx.mesh_ranges,
        sphere_names=[s[3] for s in ctx.spheres],
    )
