"""Per-vertex shading normals: the CS184 half-edge rule (scene-format.md section 1.5), for the
course's COLLADA files only, and angle-weighted normals with a crease angle for every other mesh.

The file's NORMAL arrays are not used by CS184: it recomputes vertex normals from its half-edge
mesh. Interior vertices get the area-weighted sum of the face normals around them. Boundary
vertices get an odd sum that walks around a *neighbour* `u = pred(v)` instead of `v`; for a flat
open quad this yields the negation of the winding normal, which is what turns the outward-wound
Cornell-box walls of the course files into inward-facing ones. Reproducing the rule exactly is
what makes CS184 walls light up on the correct side.
"""

from __future__ import annotations

import numpy as np


def _normalize_rows(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit winding normals ``(b - a) x (c - a)`` of triangles (zero for degenerate ones)."""
    v = vertices.astype(np.float64)
    a, b, c = v[faces[:, 0]], v[faces[:, 1]], v[faces[:, 2]]
    return _normalize_rows(np.cross(b - a, c - a))


def cs184_vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Vertex normals (V, 3) float32 of one triangle mesh, by the CS184 half-edge rule.

    Parameters
    ----------
    vertices : (V, 3) array
        World-space positions of one mesh.
    faces : (F, 3) int array
        Triangles, in file winding order.

    Returns
    -------
    (V, 3) float32 array of unit normals. Vertices used by no face, and vertices whose sum
    vanishes (degenerate geometry), fall back to the plain area-weighted face normal sum and,
    failing that, to +Y, so that the renderer never sees a zero normal.
    """
    p = vertices.astype(np.float64)
    nv = p.shape[0]
    if faces.shape[0] == 0:
        out = np.zeros((nv, 3), np.float32)
        out[:, 1] = 1.0
        return out

    # Interior rule: sum over faces around v of (b - v) x (c - v), b and c following v in the
    # winding order. For a triangle (a, b, c) every corner gets the same face cross product.
    fa, fb, fc = faces[:, 0], faces[:, 1], faces[:, 2]
    cross = np.cross(p[fb] - p[fa], p[fc] - p[fa])
    area_sum = np.zeros((nv, 3))
    for corner in (fa, fb, fc):
        np.add.at(area_sum, corner, cross)

    # Directed face edges s -> q. An edge is open (boundary) when its twin q -> s is no face edge.
    src = np.concatenate([fa, fb, fc])
    dst = np.concatenate([fb, fc, fa])
    key = src.astype(np.int64) * nv + dst
    twin = dst.astype(np.int64) * nv + src
    open_edge = ~np.isin(twin, key)

    # pred(x) = w for the open edge w -> x (unique on a manifold boundary; last one wins otherwise).
    pred = np.full(nv, -1, dtype=np.int64)
    pred[dst[open_edge]] = src[open_edge]

    # For every vertex u: S[u] = sum of q over face edges u -> q leaving u, K[u] = their count.
    out_sum = np.zeros((nv, 3))
    np.add.at(out_sum, src, p[dst])
    out_count = np.bincount(src, minlength=nv).astype(np.float64)

    # Boundary rule, with the cross product's linearity in its second argument:
    #   sum_q (u - v) x (q - v) + (u - v) x (pred(u) - v)
    #   = (u - v) x (S[u] - K[u] v + pred(u) - v)
    normals = area_sum.copy()
    boundary = np.nonzero(pred >= 0)[0]
    if boundary.size:
        v = boundary
        u = pred[v]
        pu = pred[u]
        rhs = out_sum[u] - out_count[u][:, None] * p[v]
        has_pu = pu >= 0
        rhs[has_pu] += p[pu[has_pu]] - p[v[has_pu]]
        normals[v] = np.cross(p[u] - p[v], rhs)

    bad = np.linalg.norm(normals, axis=1) < 1e-30
    normals[bad] = area_sum[bad]
    result = _normalize_rows(normals)
    still_bad = np.linalg.norm(result, axis=1) < 0.5
    result[still_bad] = (0.0, 1.0, 0.0)
    return result.astype(np.float32)


#: Faces meeting at more than this angle (degrees) keep separate normals: a box is flat-shaded.
CREASE_ANGLE = 30.0
PAIR_BLOCK = 1 << 22


def crease_normals(
    vertices: np.ndarray, faces: np.ndarray, crease_angle: float = CREASE_ANGLE
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Angle-weighted vertex normals with a crease angle, for meshes that are not CS184 files.

    At each corner of a face the normal is the sum of the unit normals of the faces around the
    corner's *position* (vertices at the same place count as one, so an unwelded STL soup is
    smoothed too) that turn by at most `crease_angle` from this face, each weighted by its angle
    at that position (Thürmer and Wüthrich's weights: independent of how a surface is
    triangulated). ``crease_angle=0`` is flat shading, ``180`` smooth everywhere. Corners whose
    normals differ get their own vertices, so the result may have more vertices than the input.

    Parameters
    ----------
    vertices : (V, 3) array
    faces : (F, 3) int array
        Counter-clockwise seen from the front: the normals point to the winding side.
    crease_angle : float
        Degrees.

    Returns
    -------
    (vertices (V', 3) float64, faces (F, 3) int64, normals (V', 3) float32, source (V',) int64)
        ``vertices[i]`` is input vertex ``source[i]`` (only copies are added; per-vertex data
        such as UVs follow with ``uv[source]``).
    """
    p = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    fn = face_normals(p, f)
    corner_v = f.reshape(-1)  # corner c = 3 face + k
    corner_f = np.repeat(np.arange(len(f)), 3)
    # the angle of each face at each of its corners
    a, b, c = p[f[:, 0]], p[f[:, 1]], p[f[:, 2]]
    angles = np.stack([_angle(b - a, c - a), _angle(c - b, a - b), _angle(a - c, b - c)], axis=1).reshape(-1)
    _, pos = np.unique(p, axis=0, return_inverse=True)
    corner_pos = pos.reshape(-1)[corner_v]
    # every ordered pair of corners sharing a position (sum of valence^2 pairs)
    order = np.argsort(corner_pos, kind="stable")
    sorted_pos = corner_pos[order]
    starts = np.searchsorted(sorted_pos, sorted_pos, side="left")
    counts = np.searchsorted(sorted_pos, sorted_pos, side="right") - starts
    cos_limit = np.cos(np.radians(min(max(float(crease_angle), 0.0), 180.0))) - 1e-6
    summed = np.zeros((len(corner_v), 3))
    ends = np.cumsum(counts)
    lo = 0
    while lo < len(order):  # blocks of about 2^22 pairs bound the memory of large meshes
        hi = max(lo + 1, int(np.searchsorted(ends, ends[lo] - counts[lo] + PAIR_BLOCK, side="right")))
        c, st = counts[lo:hi], starts[lo:hi]
        first = np.repeat(order[lo:hi], c)  # the corner whose normal is summed
        offsets = np.arange(c.sum()) - np.repeat(np.cumsum(c) - c, c)
        second = order[np.repeat(st, c) + offsets]  # a corner at the same position
        near = np.einsum("ij,ij->i", fn[corner_f[first]], fn[corner_f[second]]) >= cos_limit
        first, second = first[near], second[near]
        contrib = fn[corner_f[second]] * angles[second, None]
        for k in range(3):  # (bincount: many times faster than np.add.at)
            summed[:, k] += np.bincount(first, weights=contrib[:, k], minlength=len(summed))
        lo = hi
    n = _normalize_rows(summed)
    bad = np.linalg.norm(n, axis=1) < 0.5  # degenerate faces: their own (or any) normal
    n[bad] = fn[corner_f[bad]]
    n[np.linalg.norm(n, axis=1) < 0.5] = (0.0, 1.0, 0.0)
    # one output vertex per distinct (input vertex, normal)
    key = np.concatenate([corner_v[:, None].astype(np.float64), np.round(n, 6)], axis=1)
    _, first_corner, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    source = corner_v[first_corner]
    return p[source], inverse.reshape(-1, 3).astype(np.int64), n[first_corner].astype(np.float32), source


def _angle(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    nu, nw = np.linalg.norm(u, axis=1), np.linalg.norm(w, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.einsum("ij,ij->i", u, w) / (nu * nw)
    return np.where((nu > 0) & (nw > 0), np.arccos(np.clip(c, -1, 1)), 0.0)
