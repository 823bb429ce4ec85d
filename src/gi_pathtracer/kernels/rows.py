"""Row-wise helpers of `vec` and the wavefront's film additions, one pass each."""

from __future__ import annotations

from .base import _njit


@_njit
def take_rows3(a, idx, out):
    """``np.take(a, idx, axis=0)`` of an (N, 3) array into `out` (NumPy copies each 12-byte row
    through a general strided loop, about half as fast); False if an index is out of bounds."""
    n = a.shape[0]
    for i in range(idx.shape[0]):
        j = idx[i]
        if j < 0:
            j += n
        if j < 0 or j >= n:
            return False
        out[i, 0] = a[j, 0]
        out[i, 1] = a[j, 1]
        out[i, 2] = a[j, 2]
    return True


@_njit
def scale_rows(a, s, out):
    """``a * s[:, None]`` for float32 (N, 3) rows and (N,) scalars (`vec.scale`'s three column
    passes in one)."""
    for i in range(a.shape[0]):
        out[i, 0] = a[i, 0] * s[i]
        out[i, 1] = a[i, 1] * s[i]
        out[i, 2] = a[i, 2] * s[i]


@_njit
def dot_rows(a, b, out):
    """``(a * b) @ [1, 1, 1]`` for float32 (N, 3) rows (`vec.dot`): the rounded products summed
    left to right, as OpenBLAS's matrix-vector product sums them."""
    for i in range(a.shape[0]):
        out[i] = (a[i, 0] * b[i, 0] + a[i, 1] * b[i, 1]) + a[i, 2] * b[i, 2]


@_njit
def add_rows(L, idx, x):
    """``L[:, idx] += x.T`` for (3, N) float32 sums `L`, distinct indices `idx` and (len(idx), 3)
    float32 `x` (`wavefront.add_rows`'s three channel passes in one); False if an index is out of
    bounds (nothing is added past it)."""
    n = L.shape[1]
    for i in range(idx.shape[0]):
        j = idx[i]
        if j < 0 or j >= n:
            return False
        L[0, j] += x[i, 0]
        L[1, j] += x[i, 1]
        L[2, j] += x[i, 2]
    return True
