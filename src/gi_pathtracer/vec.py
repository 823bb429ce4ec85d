"""Row-wise vector helpers for (N, 3) float32 batches.

NumPy is fast on same-shape arrays and on matrix products, but slow whenever an (N, 3) array is
broadcast against an (N, 1) or (3,) operand (its inner loop then runs over 3 elements at a time:
3-10x slower: ``python -m benchmarks.numpy_idioms``). These helpers express the hot-path operations as
matrix products or as one pass per column instead.
"""

from __future__ import annotations

import numpy as np

from . import kernels

_ONES3 = np.ones(3, np.float32)


def rows3(*arrays: np.ndarray) -> bool:
    """Whether the arrays are float32 (N, 3) rows (or (N,) scalars) for the compiled kernels:
    C-contiguous, of one length, at least `kernels.MIN_ROWS` long."""
    n = arrays[0].shape[0]
    return (
        kernels.ENABLED
        and n >= kernels.MIN_ROWS
        and all(
            isinstance(x, np.ndarray)
            and x.dtype == np.float32
            and x.shape[0] == n
            and (x.ndim == 1 or (x.ndim == 2 and x.shape[1] == 3))
            and x.flags.c_contiguous
            for x in arrays
        )
    )


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) dot products of matching rows."""
    if a.ndim == 2 and b.ndim == 2 and rows3(a, b):
        out = np.empty(a.shape[0], np.float32)
        kernels.dot_rows(a, b, out)  # one pass, the same sums
        return out
    return (a * b) @ _ONES3


def channel_sum(a: np.ndarray) -> np.ndarray:
    """(N,) sums of the three entries of each row (e.g. r + g + b)."""
    return a @ _ONES3


def norm(a: np.ndarray) -> np.ndarray:
    """(N,) Euclidean lengths of rows."""
    return np.sqrt(dot(a, a))


def scale(a: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``a * s[:, None]``: rows of `a` (N, 3) times the scalars `s` (N,), one pass per column."""
    if isinstance(s, np.ndarray) and a.ndim == 2 and s.ndim == 1 and rows3(a, s):
        out = np.empty(a.shape, np.float32)
        kernels.scale_rows(a, s, out)  # one pass, the same products
        return out
    out = np.empty(a.shape, np.result_type(a, s))
    for c in range(3):
        np.multiply(a[:, c], s, out=out[:, c])
    return out


def outer(s: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``s[:, None] * v``: the (N, 3) rows ``s_i v`` for scalars `s` (N,) and one vector `v` (3,)."""
    out = np.empty((s.shape[0], 3), np.result_type(s, v))
    for c in range(3):
        np.multiply(s, v[c], out=out[:, c])
    return out


def affine(u: np.ndarray, axes: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """``origin + u @ axes``: points from coordinates `u` (N, k) along `axes` (k, 3), as one
    matrix product (the origin rides along as a constant coordinate)."""
    n, k = u.shape
    aug = np.ones((n, k + 1), np.float32)
    for j in range(k):  # column by column: ``aug[:, :k] = u`` runs 8x slower (an inner loop of k)
        aug[:, j] = u[:, j]
    return aug @ np.vstack([axes, origin]).astype(np.float32)


def normalize(a: np.ndarray) -> np.ndarray:
    """Rows scaled to unit length (zero rows stay zero)."""
    n = norm(a)
    return scale(a, 1 / np.where(n > 0, n, 1))


def repeat_rows(a: np.ndarray, n: int) -> np.ndarray:
    """``np.repeat(a, n, axis=0)``: each row n times, consecutively (n samples per point).

    Not `np.repeat`, which holds the GIL while it copies: with tile threads it serialized a
    tenth of the render (measured with ``py-spy --gil``). 1-D arrays are a copy of a broadcast
    view; rows are gathered by `np.take` (as fast as `np.repeat`; the broadcast copy of (k, n, 3)
    is 2x slower), both of which release the GIL.
    """
    if n == 1:
        return a
    k = a.shape[0]
    if a.ndim == 1:
        return np.broadcast_to(a[:, None], (k, n)).reshape(k * n)
    return np.take(a, np.broadcast_to(np.arange(k)[:, None], (k, n)).reshape(k * n), axis=0)


def rows_where(mask: np.ndarray) -> tuple[np.ndarray | slice, int]:
    """``(np.nonzero(mask)[0], count)``, with ``slice(None)`` for the rows when `mask` holds on
    every row: every `take` of them is then the array itself (a view), not a copy of it (a
    wavefront step of diffuse surfaces lights all of its vertices)."""
    idx = np.nonzero(mask)[0]
    return (slice(None) if idx.size == mask.shape[0] else idx), idx.size


def take(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Rows `idx` (indices or a boolean mask) of `a`: `np.take` along axis 0, which is several
    times faster than ``a[idx]`` on (N, 3) arrays."""
    if isinstance(idx, slice):
        return a[idx]
    idx = np.asarray(idx)
    if idx.dtype == bool:
        idx = np.flatnonzero(idx)
    if idx.size >= kernels.MIN_ROWS and idx.dtype == np.int64 and idx.ndim == 1 and a.ndim == 2 and rows3(a):
        out = np.empty((idx.size, 3), np.float32)
        if not kernels.take_rows3(a, idx, out):  # np.take's error, not a wild read
            raise IndexError(f"index out of bounds for axis 0 with size {a.shape[0]}")
        return out
    return np.take(a, idx, axis=0)
