"""Geometry: triangle meshes (polylists and triangles, fan-triangulated) and CGL spheres
(sections 1.5-1.7, 2.1-2.2)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from ..normals import cs184_vertex_normals
from .parse import (
    _cgl_technique,
    _child,
    _children,
    _Context,
    _float,
    _floats,
    _ints,
    _path,
    _transform_points,
)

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
    # as CS184 holds them: its parser reads <float_array> into C floats, its transforms are double
    ctx.vertices_f64.append(_transform_points(world, positions.astype(np.float32).astype(np.float64)))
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
