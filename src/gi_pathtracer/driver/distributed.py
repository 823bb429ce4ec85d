"""Distributed rendering on Dask: one render across many worker processes, merged exactly.

A work item is one tile (sized by `tiles.tile_shape`, 32 x 32 to 256 x 256 pixels) with all its
sample passes (and CS184's adaptive stopping, which only looks at the tile's own pixels): it starts
from the film's values for those pixels (zeros, or a checkpoint's) and returns the new totals.
Because every random number is keyed by (seed, pixel, sample index, ...) and the pass sums are
added in the same order as in a local render, the merged image is **bit-identical** to a
single-process render with the same seed and settings.

The scene is scattered to every worker once; each worker process builds its Embree scene once per
render (cached by a render key) and reuses it for all its tiles. A killed worker loses only the
tiles it was rendering: Dask reruns them elsewhere, and since a tile's result depends only on its
inputs, the final image is still exact.

Running on a real cluster is the same call with the scheduler's address, e.g. with dask-jobqueue::

    from dask_jobqueue import SLURMCluster
    cluster = SLURMCluster(cores=1, processes=1, memory="4GB"); cluster.scale(64)
    gi-render --scheduler tcp://<scheduler-host>:8786 -s 4096 -m 5 -f out.exr scene.dae

Workers need gi_pathtracer installed (same version); the scene travels with the tasks. Start them
with large glibc trim and mmap thresholds (``distributed.nanny.pre-spawn-environ`` in the Dask
config: ``MALLOC_TRIM_THRESHOLD_: 1073741824`` and ``MALLOC_MMAP_THRESHOLD_: 33554432``): with
Dask's trim default of 64 KiB the wavefront runs 1.6-1.8x slower.
"""

from __future__ import annotations

import threading
import time
import uuid
from contextlib import contextmanager

from ..film import Film
from ..scene.model import Scene
from .result import RenderResult, RenderStats, finish, start_film
from .settings import RenderSettings
from .tiles import TileRenderer, TileState, TileTracker, blas_single_threaded

_WORKER_CACHE: dict = {}  # render key -> TileRenderer, per worker process
WORKER_MALLOC_TRIM = 1 << 30  # see worker_environ: glibc's trim threshold for worker processes
WORKER_MALLOC_MMAP = 32 << 20  # ... and its mmap threshold (the largest glibc allows on 64-bit)


def worker_environ() -> dict:
    """Dask config for a LocalCluster's worker environment (``dask.config.set(worker_environ())``).

    Dask's nanny starts workers with MALLOC_TRIM_THRESHOLD_=65536, which makes glibc return
    memory to the OS after every large free; the wavefront's big short-lived batches then
    page-fault constantly (measured: 1.57x slower). Setting any threshold also turns off glibc's
    adaptive mmap threshold, so arrays above 128 KiB would each be a fresh mmap (measured: 1.8x
    slower than a local thread); keep blocks up to 32 MiB on the heap.
    """
    key = "distributed.nanny.pre-spawn-environ"
    return {
        f"{key}.MALLOC_TRIM_THRESHOLD_": str(WORKER_MALLOC_TRIM),
        f"{key}.MALLOC_MMAP_THRESHOLD_": str(WORKER_MALLOC_MMAP),
    }


def _render_tile_task(key: str, scene, settings, tile, state):
    """Runs on a Dask worker: the tile's passes from `state`; returns (tile, state, rays)."""
    tiler = _WORKER_CACHE.get(key)
    if tiler is None:
        _WORKER_CACHE.clear()  # one render at a time per worker: drop older ones
        tiler = _WORKER_CACHE[key] = TileRenderer(scene, settings)
    before = tiler.ctx.accel.rays_traced
    discarded_before = tiler.discarded
    with blas_single_threaded():  # a worker may run several tasks at once, like our threads
        tiler.render_tile(tile, state)
    state.discarded = tiler.discarded - discarded_before
    return tile, state, tiler.ctx.accel.rays_traced - before


def render_distributed(
    scene: Scene,
    settings: RenderSettings,
    scheduler: str | None = None,
    workers: int | None = None,
    progress=None,
    stop: threading.Event | None = None,
    resume: Film | None = None,
) -> RenderResult:
    """Render on Dask: `scheduler` (an address) or a LocalCluster of `workers` processes.

    Returns the same `RenderResult` as the local backend (`threads.render_threads`), bit-identical.
    """
    _need_dask(workers)  # before the scene is prepared: the cheap mistakes first
    local = TileRenderer(scene, settings)  # validates the scene here, and gives the tile list
    tiles = local.tiles()
    film = start_film(settings, resume, scene.content_hash(), scene.source)
    stop = stop or threading.Event()
    t0 = time.perf_counter()
    with dask_client(workers, scheduler) as client:
        return _render_on(client, local, tiles, film, scene, settings, progress, stop, resume, t0)


def _render_on(client, local, tiles, film, scene, settings, progress, stop, resume, t0) -> RenderResult:
    """The tiles as Dask tasks on `client`, written to `film` as they complete."""
    from dask.distributed import as_completed

    rays = discarded = 0
    tracker = TileTracker(film, settings, len(tiles), progress)
    key = uuid.uuid4().hex
    scene_f = client.scatter(scene, broadcast=True)
    futures = []
    for tile in tiles:
        py, px = local.pixels(tile)
        futures.append(
            client.submit(
                _render_tile_task,
                key,
                scene_f,
                settings,
                tile,
                TileState.from_film(film, py, px),
                pure=False,
                retries=2,
            )
        )
    pending = as_completed(futures)
    for fut in pending:
        tile, state, n_rays = fut.result()
        py, px = local.pixels(tile)
        state.to_film(film, py, px)
        rays += n_rays
        discarded += state.discarded
        tracker.tile_done()
        tracker.maybe_checkpoint()
        if stop.is_set():
            for f in futures:
                f.cancel()
            break
    stats = RenderStats(seconds=time.perf_counter() - t0, rays=rays, discarded=discarded)
    return finish(film, settings, resume, stats, stop.is_set())


def _need_dask(workers) -> None:
    try:
        import dask.distributed  # noqa: F401  (only whether it is there)
    except ImportError:
        raise ValueError("distributed rendering needs Dask: pip install 'gi_pathtracer[dask]'") from None
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise ValueError(f"--workers must be >= 1, got {workers!r}")


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None):
    """A Dask client for `scheduler` (an address), or for a new LocalCluster of `workers`
    single-threaded worker processes (with `worker_environ`); closed, with its cluster, on exit.

    Raises
    ------
    ValueError
        Dask is not installed, `workers` is not >= 1, or the scheduler cannot be reached.
    """
    _need_dask(workers)
    from dask.distributed import Client, LocalCluster

    cluster = None
    if scheduler is None:
        import dask

        with dask.config.set(worker_environ()):
            cluster = LocalCluster(
                n_workers=int(workers),
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=50,
            )
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError) as e:
            raise ValueError(f"cannot reach the Dask scheduler at {scheduler} ({e})") from None
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def worker_pids(client) -> dict[str, int]:
    """{worker address: process id} (for tests and tools that stop workers)."""
    import os

    return client.run(os.getpid)


__all__ = ["dask_client", "render_distributed", "worker_environ", "worker_pids"]
