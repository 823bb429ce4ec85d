"""Why `gi_pathtracer.vec` exists: NumPy idioms on (N, 3) float32 batches, timed side by side.

``python -m benchmarks.numpy_idioms`` prints milliseconds per call at N = 524288 (one wavefront
batch's shadow rays at ``-l 16``), median of 30 calls.
"""

from __future__ import annotations

import json
import timeit

import numpy as np

from gi_pathtracer import vec


def idioms(n: int = 524288) -> dict:
    rng = np.random.default_rng(0)
    a, b = rng.random((n, 3), dtype=np.float32), rng.random((n, 3), dtype=np.float32)
    s = rng.random(n, dtype=np.float32)
    v = np.float32([1, 2, 3])
    u = rng.random((n, 2), dtype=np.float32)
    axes = rng.random((2, 3), dtype=np.float32)
    idx = np.nonzero(s < 0.9)[0]
    x = rng.random((n // 16, 16, 3), dtype=np.float32).reshape(n, 3)
    cases = {
        "same-shape a + b (reference)": lambda: a + b,
        "row dot: a[:,0]*b[:,0] + ...": lambda: a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2],
        "row dot: einsum('ij,ij->i')": lambda: np.einsum("ij,ij->i", a, b),
        "row dot: vec.dot ((a*b) @ ones)": lambda: vec.dot(a, b),
        "scale: a * s[:, None]": lambda: a * s[:, None],
        "scale: vec.scale (per column)": lambda: vec.scale(a, s),
        "outer: s[:, None] * v": lambda: s[:, None] * v,
        "outer: vec.outer (per column)": lambda: vec.outer(s, v),
        "affine: c + u0 dx + u1 dy (broadcast)": lambda: v + u[:, 0:1] * axes[0] + u[:, 1:2] * axes[1],
        "affine: vec.affine (one matmul)": lambda: vec.affine(u, axes, v),
        "gather: a[idx]": lambda: a[idx],
        "gather: np.take(a, idx, axis=0)": lambda: np.take(a, idx, axis=0),
        "mask: np.where(m[:, None], a, 0)": lambda: np.where((s < 0.5)[:, None], a, 0),
        "per-point sum: reshape(k,16,3).sum(1)": lambda: x.reshape(-1, 16, 3).sum(axis=1),
        "per-point sum: einsum('knc->kc')": lambda: np.einsum("knc->kc", x.reshape(-1, 16, 3)),
    }
    return {name: float(np.median(timeit.repeat(f, number=1, repeat=30)) * 1e3) for name, f in cases.items()}


def main() -> None:
    from gi_pathtracer.driver.tiles import blas_single_threaded

    with blas_single_threaded():
        res = idioms()
    for k, ms in res.items():
        print(f"{k:44s} {ms:8.2f} ms")
    print(json.dumps(res))


if __name__ == "__main__":
    main()
