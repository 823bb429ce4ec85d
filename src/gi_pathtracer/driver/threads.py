"""The local backend: the tiles of one render on a pool of threads in this process.

One `TileRenderer` (scene, Embree, integrator) is shared by all threads; each thread owns a tile
from its first pass to its last, writing the tile's sums back to the film after every pass, so
checkpoints and interruptions keep every finished pass. embreex and large NumPy operations
release the GIL, so threads overlap; BLAS runs on one thread meanwhile.
"""

from __future__ import annotations

import threading
import time
import warnings
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait

from ..film import Film
from ..scene.model import Scene
from .cores import worker_threads
from .result import RenderResult, RenderStats, finish, start_film
from .settings import RenderSettings
from .tiles import TileRenderer, TileState, TileTracker, blas_single_threaded


def render_threads(
    scene: Scene,
    s: RenderSettings,
    progress: Callable[[int, int], None] | None = None,
    stop: threading.Event | None = None,
    resume: Film | None = None,
) -> RenderResult:
    """Render `scene` with validated settings `s` on ``s.threads`` threads (0: all cores), at
    most as many as the usable cores (`cores.worker_threads`)."""
    threads = worker_threads(s.threads)  # never more than the usable cores (see cores.py)
    tiler = TileRenderer(scene, s, workers=threads)
    film = start_film(s, resume, scene.content_hash(), scene.source)
    stop = stop or threading.Event()
    tiles = tiler.tiles()

    def run_tile(tile) -> bool:
        py, px = tiler.pixels(tile)
        with film.lock:
            state = TileState.from_film(film, py, px)

        def write_back(
            st: TileState,
        ) -> None:  # pass by pass: checkpoints and interrupts keep finished passes
            with film.lock:
                st.to_film(film, py, px)

        tiler.render_tile(tile, state, stop, on_pass=write_back)
        return tiler.is_complete(state)  # False when `stop` cut it short

    t0 = time.perf_counter()
    tracker = TileTracker(film, s, len(tiles), progress)
    with warnings.catch_warnings(), blas_single_threaded(), ThreadPoolExecutor(max_workers=threads) as pool:
        warnings.simplefilter("ignore", RuntimeWarning)  # 0/0 guarded by masks in the shaders
        pending = {pool.submit(run_tile, t) for t in tiles}
        try:
            while pending:
                finished, pending = wait(pending, timeout=tracker.timeout(), return_when=FIRST_COMPLETED)
                for f in finished:
                    if f.result():  # re-raises a worker's exception here
                        tracker.tile_done()  # progress counts only tiles that finished
                tracker.maybe_checkpoint()
        except BaseException:
            stop.set()  # let the workers finish their pass, then propagate (Ctrl-C in Python)
            for f in pending:
                f.cancel()
            raise
    accel = tiler.ctx.accel
    stats = RenderStats(
        seconds=time.perf_counter() - t0,
        rays=accel.rays_traced,
        discarded=tiler.discarded,
        intersect_seconds=accel.seconds,
        embree_seconds=accel.embree_seconds,
        threads=threads,
    )
    return finish(film, s, resume, stats, stop.is_set())
