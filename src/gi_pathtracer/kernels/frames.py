"""The shading frame at each hit (`integrators.common.shading_frame`), in one pass."""

from __future__ import annotations

import numpy as np

from .base import _njit


@_njit
def _dot(a, i, b, j):
    # vec.dot's sums: the rounded products left to right (see rows.dot_rows)
    return (a[i, 0] * b[j, 0] + a[i, 1] * b[j, 1]) + a[i, 2] * b[j, 2]


@_njit
def shading_frames(ns, ng, d, geometric_sides, refractive, x, y, z, wo, ng_out):
    """`shading_frame`'s NumPy passes fused, for float32 (K, 3) shading normals `ns`, geometric
    normals `ng` and ray directions `d`: the frame ``Frame(n)`` into `x`, `y`, `z`, ``wo =
    frame.to_local(-d)`` and, when `geometric_sides`, the viewer-side geometric normal into
    `ng_out` with

    * ``ng = scale(ng, where(dot(ng, -d) < 0, -1, 1))``,
    * ``n = scale(ns, where((dot(ns, ng) < 0) & ~refractive, -1, 1))``;

    then ``z = scale(n, 1 / where(|n| > 0, |n|, 1))`` and Duff et al.'s x and y from z (the same
    float32 operations in the same order as `sampling.Frame`)."""
    one = np.float32(1)
    for i in range(ns.shape[0]):
        d0, d1, d2 = -d[i, 0], -d[i, 1], -d[i, 2]  # wo_world = -d
        n0, n1, n2 = ns[i, 0], ns[i, 1], ns[i, 2]
        if geometric_sides:
            g = ng[i, 0] * d0 + ng[i, 1] * d1
            g = g + ng[i, 2] * d2
            s = np.float32(-1) if g < 0 else one
            g0, g1, g2 = ng[i, 0] * s, ng[i, 1] * s, ng[i, 2] * s
            ng_out[i, 0], ng_out[i, 1], ng_out[i, 2] = g0, g1, g2
            back = (n0 * g0 + n1 * g1) + n2 * g2
            t = np.float32(-1) if (back < 0 and not refractive[i]) else one
            n0, n1, n2 = n0 * t, n1 * t, n2 * t
        length = np.sqrt((n0 * n0 + n1 * n1) + n2 * n2)
        inv = one / (length if length > 0 else one)
        nx, ny, nz = n0 * inv, n1 * inv, n2 * inv
        sign = one if nz >= 0 else np.float32(-1)
        a = np.float32(-1) / (sign + nz)
        b = nx * ny * a
        x0, x1, x2 = one + sign * nx * nx * a, sign * b, -sign * nx
        y0, y1, y2 = b, sign + ny * ny * a, -ny
        x[i, 0], x[i, 1], x[i, 2] = x0, x1, x2
        y[i, 0], y[i, 1], y[i, 2] = y0, y1, y2
        z[i, 0], z[i, 1], z[i, 2] = nx, ny, nz
        wo[i, 0] = (d0 * x0 + d1 * x1) + d2 * x2
        wo[i, 1] = (d0 * y0 + d1 * y1) + d2 * y2
        wo[i, 2] = (d0 * nx + d1 * ny) + d2 * nz


@_njit
def frames_to_world(x, y, z, w, n, out):
    """``Frame.to_world``: ``scale(x, w0) + scale(y, w1) + scale(z, w2)`` for local directions
    `w` (M, 3) in frames (x, y, z) (K, 3), sample i in frame ``i // n`` (n = 1: one each)."""
    for j in range(x.shape[0]):
        for i in range(j * n, (j + 1) * n):
            w0, w1, w2 = w[i, 0], w[i, 1], w[i, 2]
            out[i, 0] = (x[j, 0] * w0 + y[j, 0] * w1) + z[j, 0] * w2
            out[i, 1] = (x[j, 1] * w0 + y[j, 1] * w1) + z[j, 1] * w2
            out[i, 2] = (x[j, 2] * w0 + y[j, 2] * w1) + z[j, 2] * w2


@_njit
def frames_to_local(x, y, z, w, n, out):
    """``Frame.to_local``: ``(dot(w, x), dot(w, y), dot(w, z))`` for world directions `w`
    (M, 3) in frames (x, y, z) (K, 3), sample i in frame ``i // n`` (n = 1: one each)."""
    for j in range(x.shape[0]):
        for i in range(j * n, (j + 1) * n):
            w0, w1, w2 = w[i, 0], w[i, 1], w[i, 2]
            out[i, 0] = (w0 * x[j, 0] + w1 * x[j, 1]) + w2 * x[j, 2]
            out[i, 1] = (w0 * y[j, 0] + w1 * y[j, 1]) + w2 * y[j, 2]
            out[i, 2] = (w0 * z[j, 0] + w1 * z[j, 1]) + w2 * z[j, 2]
