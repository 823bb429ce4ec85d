"""Compiled kernels: a few hot NumPy expressions of the wavefront fused into one pass each.

A NumPy expression runs as a chain of whole-array passes, each reading and writing memory and
holding the GIL between them; a kernel compiled by numba (``@njit(nogil=True, cache=True)``)
runs the same arithmetic element by element in one loop, without the GIL, so threads scale.
Each kernel is named after what it computes, says in its docstring which NumPy expression it
replaces, and is tested equal to it bit for bit (`tests/test_kernels.py`): the Sobol' kernel is
integer arithmetic (its tables' exact arithmetic forms); the others do the same float32
operations in the same order as NumPy (its matrix products as OpenBLAS rounds them). So no image
changes. The loops are written so that LLVM turns them into SIMD code (flat loops of few arrays,
constant strides, no look-ups): a loop it leaves scalar is several times slower.

numba is a dependency; the NumPy expressions stay, as the readable reference: with
``GI_PATHTRACER_KERNELS=0`` in the environment (or without numba) they run instead. Compiled
code is cached on disk (numba's ``__pycache__``): the first process after an install compiles
(about 2 s on this 2-core machine), later ones load the cache (about 0.4 s), in `warm_up`,
before a render's clock starts.
"""

from __future__ import annotations

import threading

import numpy as np

from .base import MIN_ROWS, WANTED, originals, unchanged

#: The kernels run: `warm_up` loaded them (until then, and if not `WANTED`, the NumPy runs).
ENABLED = False
_lock = threading.Lock()

#: Renders of at least this many ``pixels x spp x max(1, -l)`` load the kernels (`wants`): below
#: it the NumPy's time is about what loading them costs (0.35 s to import numba, 0.5 s to load).
WORTH_LOADING = 1 << 21

_KERNELS = {
    "frames": ("frames_to_local", "frames_to_world", "shading_frames"),
    "lights": ("area_light_samples", "per_point_sums"),
    "rows": ("add_rows", "dot_rows", "scale_rows", "take_rows3"),
    "sobol": ("owen_sobol_points", "path_hashes"),
    "spheres": ("spheres_block", "spheres_nearest"),
}

__all__ = ["ENABLED", "MIN_ROWS", "WANTED", "WORTH_LOADING", "originals", "unchanged", "wants", "warm_up"]
__all__ += [name for names in _KERNELS.values() for name in names]


def wants(work: float) -> bool:
    """Whether a render of `work` (``pixels x spp x max(1, -l)``) should load the kernels: they
    may run and are loaded already, or the render is large enough to repay loading them."""
    return WANTED and (ENABLED or work >= WORTH_LOADING)


def warm_up() -> None:
    """Load every kernel (from numba's disk cache, or compile it the first time) by one call on
    tiny arrays of the types a render passes, so that the first render's timing does not pay it
    (about 0.5 s per process once cached, plus 0.35 s to import numba; 2-3 s the first
    time after an install). Called by a render that `wants` them; thread-safe."""
    global ENABLED
    if ENABLED or not WANTED:
        return
    with _lock:
        if ENABLED:
            return
        _load()
        ENABLED = True


def _load() -> None:
    """Import the kernel modules (numba compiles or loads each kernel) and call each once."""
    import importlib
    from types import SimpleNamespace

    loaded = {}
    for module, names in _KERNELS.items():
        m = importlib.import_module(f"{__name__}.{module}")
        loaded.update({name: getattr(m, name) for name in names})
    globals().update(loaded)
    k = SimpleNamespace(**loaded)
    u32, f32 = np.uint32, np.float32
    one = np.zeros(1, u32)
    k.owen_sobol_points(one, one, one, 1, 3, np.zeros((1, 3), f32))
    k.path_hashes(np.zeros(1, np.uint64), u32(1), 24, 0, one.copy(), one.copy())
    v3, v = np.zeros((1, 3), f32), np.zeros(1, f32)
    k.area_light_samples(
        v3, v3, v3, np.zeros((1, 2), f32), 1, np.zeros((3, 3), f32), np.zeros(3, f32), np.zeros(3, f32),
        f32(1), False, False, f32(1), v3.copy(), v3.copy(), v.copy(), np.zeros(1, bool), v3.copy(), v3.copy(),
        v.copy(), np.zeros(1, np.int64),
    )  # fmt: skip
    c64 = np.zeros((1, 3))
    k.spheres_block(v3, v3, v, v, c64, np.ones(1), np.zeros((1, 1), bool), True, np.zeros(1, bool))
    i32 = np.zeros(1, np.int32)
    k.spheres_nearest(
        v3,
        v3,
        v,
        v,
        c64,
        np.ones(1),
        np.ones(1),
        i32,
        0,
        v.copy(),
        i32.copy(),
        v3.copy(),
        v3.copy(),
        i32.copy(),
    )
    k.shading_frames(v3, v3, v3, True, np.zeros(1, bool), *(v3.copy() for _ in range(5)))
    k.frames_to_local(v3, v3, v3, v3, 1, v3.copy())
    k.frames_to_world(v3, v3, v3, v3, 1, v3.copy())
    k.take_rows3(v3, np.zeros(1, np.int64), v3.copy())
    k.per_point_sums(v3, 1, v3.copy())
    k.scale_rows(v3, v, v3.copy())
    k.dot_rows(v3, v3, v.copy())
    k.add_rows(np.zeros((3, 1), f32), np.zeros(1, np.int64), v3)
