"""gi_pathtracer itself: the seed command (wall time, samples/s, rays/s) and its time split.

The time split profiles a single-threaded render of every 4th tile with pyinstrument (a sampling
profiler) and charges each sample to the gi_pathtracer module nearest the top of its stack:

* intersection: ``accel.py`` (Embree calls, the analytic spheres, ray set-up);
* sampling: ``sampling.py``, ``sobol.py``, ``lights/``, ``camera.py`` (random numbers, warps, light samples);
* shading: ``bsdfs/``, ``integrators/common.py``, ``modes.py`` (BSDFs, emission, frames);
* bookkeeping: ``integrators/wavefront.py``, ``driver/``, ``film.py`` (the path loop's
  masks and compaction, accumulation, tiles).

NumPy and ``vec.py`` helpers count for the module that called them. Separately, the renderer's
own counters give the thread-seconds inside ray queries and inside embreex calls.
"""

from __future__ import annotations

import os
from collections import defaultdict

import numpy as np

CATEGORIES = (
    ("intersection", ("accel.py",)),
    ("sampling", ("sampling.py", "sobol.py", f"lights{os.sep}", "camera.py")),
    ("shading", (f"bsdfs{os.sep}", f"integrators{os.sep}common.py", "modes.py")),
    (
        "bookkeeping",
        (
            f"integrators{os.sep}wavefront.py",
            f"integrators{os.sep}recursive.py",
            f"driver{os.sep}",
            "film.py",
        ),
    ),
)


def seed_command(scene, spp: int, light_samples: int, threads: int = 2, max_depth: int = 5) -> dict:
    """Wall time and rates of ``-t threads -s spp -l light_samples -m max_depth -r 480 360``."""
    import gi_pathtracer as gp

    r = gp.render(
        scene,
        spp=spp,
        light_samples=light_samples,
        max_depth=max_depth,
        resolution=(480, 360),
        threads=threads,
        seed=1,
    )
    st = r.stats
    return {
        "seconds": st.seconds,
        "samples_per_s": st.camera_samples / st.seconds,
        "rays": st.rays,
        "Mrays_s": st.rays / st.seconds / 1e6,
        # thread-seconds over the thread-seconds available
        "ray_query_share": st.intersect_seconds / (threads * st.seconds),
        "embree_share": st.embree_seconds / (threads * st.seconds),
    }


def _category(path: str) -> str | None:
    if f"gi_pathtracer{os.sep}" not in path or path.endswith("vec.py"):
        return None
    for name, keys in CATEGORIES:
        if any(k in path for k in keys):
            return name
    return "bookkeeping"


def time_split(scene, spp: int, light_samples: int, max_depth: int = 5, every: int = 4) -> dict:
    """Seconds and shares of the four categories on one thread (see the module docstring)."""
    from pyinstrument import Profiler

    from gi_pathtracer.driver.settings import RenderSettings
    from gi_pathtracer.driver.tiles import TileRenderer, TileState, blas_single_threaded

    s = RenderSettings(
        spp=spp, light_samples=light_samples, max_depth=max_depth, resolution=(480, 360), seed=1
    )
    tr = TileRenderer(scene, s)
    tiles = tr.tiles()[::every]
    prof = Profiler(interval=0.0005)
    with blas_single_threaded():
        prof.start()
        for tile in tiles:
            k = tile[2] * tile[3]
            tr.render_tile(
                tile,
                TileState(
                    np.zeros((k, 3)), np.zeros(k), np.zeros(k), np.zeros(k, np.int64), np.zeros(k, bool), {}
                ),
            )
        prof.stop()
    totals: dict = defaultdict(float)

    def walk(frame, category):
        category = _category(frame.file_path or "") or category
        own = frame.time - sum(c.time for c in frame.children)
        totals[category or "bookkeeping"] += own
        for c in frame.children:
            walk(c, category)

    walk(prof.last_session.root_frame(), None)
    profiled = sum(totals.values())
    out = {f"{k}_s": totals.get(k, 0.0) for k, _ in CATEGORIES}
    out.update({f"{k}_share": totals.get(k, 0.0) / profiled for k, _ in CATEGORIES})
    out["embree_s"] = tr.ctx.accel.embree_seconds
    out["embree_share"] = tr.ctx.accel.embree_seconds / profiled
    out["profiled_s"] = profiled
    out["tiles"] = len(tiles)
    return out
