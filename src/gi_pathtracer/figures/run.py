"""Rendering a figure set: locally one image after another on all threads, or on a Dask cluster
with every image of the set in one work queue; either way the same bits.

Each finished image leaves ``<key>.exr`` (linear), ``<key>.png`` (CS184 tone map), for adaptive
images ``<key>_rate.png``, and last ``<key>.json`` (its settings, command, time): the JSON marks
it done, so an interrupted set skips it next time. A local render checkpoints to
``.partial/<key>.npz`` every 30 s, and a rerun continues it from there (on Dask too: the
checkpoint travels with the task).
"""

from __future__ import annotations

import dataclasses
import json
import os
import threading
import time

import numpy as np

from ..driver.result import RenderResult, save
from ..driver.settings import RenderSettings
from ..film import Film
from .plan import Figure

CHECKPOINT_EVERY = 30.0


def figure_settings(fig: Figure, resolution, seed: int, threads: int = 0) -> RenderSettings:
    """The `RenderSettings` of a figure in a set rendered at `resolution` with `seed`."""
    return RenderSettings(**fig.settings, resolution=tuple(resolution), seed=seed, threads=threads).validate()


def record(fig: Figure, s: RenderSettings) -> dict:
    """What a finished figure's JSON holds about how it was made (compared on resume)."""
    return {"key": fig.key, "scene": os.path.abspath(fig.scene), "settings": s.resume_key(), "spp": s.spp}


def is_done(fig: Figure, s: RenderSettings | None, out: str) -> bool:
    """The figure's files are there and were made with these settings."""
    p = os.path.join(out, f"{fig.key}.json")
    if not os.path.exists(p) or not os.path.exists(os.path.join(out, f"{fig.key}.exr")):
        return False
    try:
        with open(p) as fh:
            meta = json.load(fh)
    except (OSError, json.JSONDecodeError):
        return False
    if fig.derived:
        return meta.get("derived") == list(fig.derived)
    want = record(fig, s)
    return all(meta.get(k) == v for k, v in want.items())


def cost(s: RenderSettings | None, n_lights: int = 1) -> float:
    """Relative work of a figure: camera samples times rays per sample (an upper bound when
    adaptive sampling stops pixels early)."""
    if s is None:
        return 0.0
    w, h = s.resolution
    per_vertex = 1 + (n_lights * s.light_samples)
    depth = min(s.max_depth, 8)  # Russian roulette ends the deep ones in a few bounces
    return float(w * h * s.spp * (1 + depth * per_vertex))


def write_figure(
    fig: Figure,
    s: RenderSettings,
    result: RenderResult,
    out: str,
    seconds: float,
    resumed: bool = False,
    ran_on: str = "",
) -> dict:
    """Write a rendered figure's images, then its JSON (the done marker). `seconds` is the time
    of this run (of its last part, for a figure resumed from a checkpoint); `ran_on` says where
    it ran (``"2 threads"``, ``"a Dask worker (1 thread)"``)."""
    from ..driver.cores import worker_threads

    threads = 1 if "Dask" in ran_on else worker_threads(s.threads)
    written = save(result, os.path.join(out, f"{fig.key}.exr"))
    written += save(result, os.path.join(out, f"{fig.key}.png"), rate=False, aovs=False)
    samples = int(result.counts.sum())
    meta = {
        **record(fig, s),
        "part": fig.part,
        "series": fig.series,
        "label": fig.label,
        "command": fig.command(s.resolution, s.seed),
        "gi_render": fig.gi_render_command(s.resolution, s.seed, threads),
        "ran_on": ran_on or f"{threads} thread{'s' if threads > 1 else ''}",
        "seconds": round(seconds, 3),
        "resumed": bool(resumed),
        "samples_per_second": round(result.stats.camera_samples / max(seconds, 1e-9), 1),
        "samples": samples,
        "mean_spp": round(float(result.counts.mean()), 2),
        "mean": float(result.image.mean()),
        "files": [os.path.basename(p) for p in written],
    }
    _write_json(os.path.join(out, f"{fig.key}.json"), meta)
    return meta


def write_derived(fig: Figure, out: str, seed: int) -> dict:
    """An image computed from two finished ones (``a - b``), written like a render."""
    from ..output import read_image, write_image

    a, b = (read_image(os.path.join(out, f"{k}.exr"))[..., :3] for k in fig.derived)
    diff = (a - b).astype(np.float32)
    write_image(os.path.join(out, f"{fig.key}.exr"), diff)
    write_image(os.path.join(out, f"{fig.key}.png"), diff)
    meta = {
        "key": fig.key,
        "part": fig.part,
        "series": fig.series,
        "label": fig.label,
        "derived": list(fig.derived),
        "command": fig.command((0, 0), seed),
        "seconds": 0.0,
        "mean": float(diff.mean()),
        "min": float(diff.min()),
        "files": [f"{fig.key}.exr", f"{fig.key}.png"],
    }
    _write_json(os.path.join(out, f"{fig.key}.json"), meta)
    return meta


def _write_json(path: str, data: dict) -> None:
    from ..output import atomic_path

    with atomic_path(path) as tmp, open(tmp, "w") as fh:
        json.dump(data, fh, indent=1)


def render_local(
    todo: list[tuple[Figure, RenderSettings]],
    scenes: dict,
    out: str,
    on_progress=None,
    stop: threading.Event | None = None,
) -> None:
    """Render figures one after another on this machine's threads, checkpointing each."""
    from ..renderer import render

    partial = os.path.join(out, ".partial")
    os.makedirs(partial, exist_ok=True)
    for fig, s in todo:
        if stop is not None and stop.is_set():
            return
        ck = os.path.join(partial, f"{fig.key}.npz")
        resume = _checkpoint(ck)
        s_ck = dataclasses.replace(s, checkpoint=ck, checkpoint_every=CHECKPOINT_EVERY)

        def tile_progress(done, total, fig=fig):
            if on_progress:
                on_progress(fig, done / total)

        t0 = time.perf_counter()
        result = render(scenes[fig.scene], s_ck, progress=tile_progress, stop=stop, resume=resume)
        if result.interrupted:
            return  # the checkpoint keeps its samples for the next run
        write_figure(fig, s, result, out, time.perf_counter() - t0, resumed=resume is not None)
        os.remove(ck)
        if on_progress:
            on_progress(fig, 1.0)


def _checkpoint(path: str) -> Film | None:
    if not os.path.exists(path):
        return None
    try:
        return Film.load(path)
    except Exception:  # a damaged partial render is started again, not an error of the set
        os.remove(path)
        return None


def _render_task(scene, settings: RenderSettings, resume: Film | None):
    """A Dask task: one whole figure on one single-threaded worker."""
    from ..renderer import render

    t0 = time.perf_counter()
    r = render(scene, settings, resume=resume)
    return r, time.perf_counter() - t0


def render_dask(
    todo: list[tuple[Figure, RenderSettings]],
    scenes: dict,
    out: str,
    workers: int | None = None,
    scheduler: str | None = None,
    on_progress=None,
    stop: threading.Event | None = None,
) -> None:
    """Render the figures as one Dask work queue (each figure a task, largest first)."""
    from ..driver.distributed import dask_client

    with dask_client((workers or 1) if scheduler is None else workers, scheduler) as client:
        _run_queue(client, todo, scenes, out, on_progress, stop)


def _run_queue(client, todo, scenes: dict, out: str, on_progress, stop) -> None:
    """Submit every figure, largest first; write each as it completes."""
    from dask.distributed import as_completed

    scene_f = {path: client.scatter(sc, broadcast=True) for path, sc in scenes.items()}
    futures = {}
    for fig, s in sorted(todo, key=lambda fs: -cost(fs[1])):
        one = dataclasses.replace(s, threads=1)
        resume = _checkpoint(os.path.join(out, ".partial", f"{fig.key}.npz"))
        fut = client.submit(_render_task, scene_f[fig.scene], one, resume, pure=False, retries=1)
        futures[fut] = (fig, s)
    for fut in as_completed(list(futures)):
        fig, s = futures[fut]
        result, seconds = fut.result()
        write_figure(
            fig,
            s,
            result,
            out,
            seconds,
            resumed=bool(result.stats.camera_samples < result.counts.sum()),
            ran_on="a Dask worker (1 thread)",
        )
        ck = os.path.join(out, ".partial", f"{fig.key}.npz")
        if os.path.exists(ck):
            os.remove(ck)
        if on_progress:
            on_progress(fig, 1.0)
        if stop is not None and stop.is_set():
            for f in futures:
                f.cancel()
            break


__all__ = ["cost", "figure_settings", "is_done", "render_dask", "render_local", "write_derived"]
