"""`gi-figures` / `gp.figures`: every figure the CS184 3-1 write-up asks for (Parts 3-5), rendered
as one labelled set with an ``index.html``, on this machine or a Dask cluster.

`plan.py` says what the set holds and the ``pathtracer`` command of each image, `run.py` renders
it (locally or as one Dask work queue, resuming where an earlier run stopped), `page.py` lays it
out. The images are bit-identical whichever way they are rendered.
"""

from __future__ import annotations

import dataclasses
import os
import threading
import time
import warnings
from dataclasses import dataclass, field

from ..callable_module import make_callable
from .plan import FRAMING, QUALITIES, Figure, make_plan
from .run import cost, figure_settings, is_done, render_dask, render_local, write_derived


@dataclass
class FigureSet:
    """A rendered (or partly rendered) figure set.

    Attributes
    ----------
    out : str
        The folder holding the images, their JSON records and ``index.html``.
    figures : list of Figure
        The set's plan.
    records : dict
        key -> the JSON record of each finished figure (command, spp, seconds, samples/s, mean).
    seconds : float
        Wall time of this run.
    complete : bool
        Every figure is finished (False after an interruption: run again to resume).
    """

    out: str
    figures: list[Figure]
    records: dict = field(default_factory=dict)
    seconds: float = 0.0
    complete: bool = False

    @property
    def index(self) -> str:
        """Path of the set's ``index.html``."""
        return os.path.join(self.out, "index.html")

    def __repr__(self) -> str:
        state = "complete" if self.complete else f"{len(self.records)} of {len(self.figures)} done"
        return f"<FigureSet {self.out}: {len(self.figures)} figures, {state}, {self.seconds:.1f} s>"


def figures(
    scenes,
    out: str | os.PathLike,
    quality: str = "preview",
    seed: int = 0,
    threads: int = 0,
    workers: int | None = None,
    scheduler: str | None = None,
    resolution: tuple[int, int] | None = None,
    progress=None,
    stop: threading.Event | None = None,
    estimate=None,
) -> FigureSet:
    """Render the write-up's figure set for `scenes` into `out` (see `figures.plan.make_plan`).

    Parameters
    ----------
    scenes : str or list of str
        Scene files (``.dae``, or meshes `load_scene` reads).
    out : str or path-like
        Output folder (created). Figures finished there with the same settings are skipped; a
        half-finished one continues from its checkpoint.
    quality : {"preview", "course", "draft"}
        ``course``: the write-up's sample counts at 480 x 360; ``preview``: 240 x 180 with spp
        capped at 64; ``draft``: 160 x 120, spp capped at 16.
    seed : int
        Random seed of every image.
    threads : int
        Local threads (0: all usable cores).
    workers, scheduler : optional
        Render on Dask instead: a local cluster of `workers` processes or the scheduler at
        address `scheduler`; each image is one task of a single work queue.
    resolution : (int, int), optional
        Overrides the quality's resolution.
    progress : callable(done_fraction), optional
        Called as the set advances (by estimated work).
    stop : threading.Event, optional
        Set it to stop after the images (or, locally, the passes) in flight; run again to resume.
    estimate : callable(str), optional
        Receives one line with the expected wall time before rendering starts.

    Returns
    -------
    FigureSet
    """
    from ..scene import LightKind, load_scene

    paths = [os.fspath(scenes)] if isinstance(scenes, (str, os.PathLike)) else [os.fspath(s) for s in scenes]
    res = tuple(resolution or QUALITIES.get(quality, ((0, 0),))[0])
    out = os.fspath(out)
    loaded = {}
    for p in dict.fromkeys(paths):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loaded[p] = load_scene(p)
    area = next((p for p in paths if any(lt.kind == LightKind.AREA for lt in loaded[p].lights)), paths[0])
    figs = make_plan(paths, quality, area_light_scene=area)
    os.makedirs(out, exist_ok=True)
    settings = {f.key: None if f.derived else figure_settings(f, res, seed, threads) for f in figs}
    todo = [(f, settings[f.key]) for f in figs if not f.derived and not is_done(f, settings[f.key], out)]
    n_lights = {p: max(1, len(sc.lights)) for p, sc in loaded.items()}
    costs = {f.key: cost(settings[f.key], n_lights[f.scene]) for f in figs}
    total = sum(costs[f.key] for f, _ in todo) or 1.0
    if estimate is not None:
        estimate(_estimate_line(figs, todo, total, loaded[paths[0]], res, threads, workers, scheduler))
    done = [0.0]

    def on_progress(fig: Figure, fraction: float) -> None:
        if progress is not None:
            progress(min(1.0, (done[0] + fraction * costs[fig.key]) / total))
        if fraction >= 1.0:
            done[0] += costs[fig.key]

    t0 = time.perf_counter()
    if workers is not None or scheduler is not None:
        render_dask(
            todo, loaded, out, workers=workers, scheduler=scheduler, on_progress=on_progress, stop=stop
        )
    else:
        render_local(todo, loaded, out, on_progress=on_progress, stop=stop)
    for f in figs:
        if (
            f.derived
            and not is_done(f, None, out)
            and all(is_done(_by(figs, k), settings[k], out) for k in f.derived)
        ):
            write_derived(f, out, seed)
    records = _records(figs, out)
    from .page import write_page

    write_page(
        figs,
        records,
        out,
        f"CS184 path tracer write-up figures ({quality}, {res[0]} x {res[1]})",
        ran=_ran_line(paths, out, quality, resolution, seed, threads, workers, scheduler),
        framing=FRAMING[quality],
    )
    return FigureSet(out, figs, records, time.perf_counter() - t0, complete=len(records) == len(figs))


def _ran_line(paths, out, quality, resolution, seed, threads, workers, scheduler) -> str:
    """The ``gi-figures`` command equivalent to this call, and where it ran."""
    import shlex

    from ..driver.cores import worker_threads

    words = ["gi-figures", "--quality", quality]
    if resolution:
        words += ["-r", str(resolution[0]), str(resolution[1])]
    if seed:
        words += ["--seed", str(seed)]
    if workers is not None:
        words += ["--workers", str(workers)]
        lanes = f"{workers} local Dask workers"
    elif scheduler is not None:
        words += ["--scheduler", scheduler]
        lanes = "a Dask cluster"
    else:
        words += ["-t", str(threads)] if threads else []
        lanes = f"{worker_threads(threads)} threads"
    words += ["--out", out, *paths]
    return f"{shlex.join(words)} (on {lanes})"


def _by(figs: list[Figure], key: str) -> Figure:
    return next(f for f in figs if f.key == key)


def _records(figs: list[Figure], out: str) -> dict:
    import json

    recs = {}
    for f in figs:
        p = os.path.join(out, f"{f.key}.json")
        if os.path.exists(p):
            with open(p) as fh:
                recs[f.key] = json.load(fh)
    return recs


def _estimate_line(figs, todo, total_cost, scene, res, threads, workers, scheduler) -> str:
    """One line: how many images, and the wall time a 1-spp pilot render predicts."""
    from ..driver.cores import worker_threads
    from ..renderer import render

    skipped = len([f for f in figs if not f.derived]) - len(todo)
    head = f"{len(figs)} images ({len(todo)} to render" + (f", {skipped} already done)" if skipped else ")")
    if not todo:
        return head
    w, h = res
    pilot_spp = max(1, min(64, round(2e5 / (w * h))))  # enough samples that start-up costs vanish
    pilot = figure_settings(
        Figure("pilot", "", "", "", "", dict(spp=pilot_spp, light_samples=4, max_depth=5)), res, 0, threads
    )
    t0 = time.perf_counter()
    render(scene, dataclasses.replace(pilot, spp=1))  # what every image pays to start
    setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    render(scene, pilot)
    per_unit = (time.perf_counter() - t0) / cost(pilot, max(1, len(scene.lights)))
    if workers is not None or scheduler is not None:
        lanes = f"{workers} Dask workers" if workers else "the Dask cluster"
        seconds = (total_cost * per_unit * worker_threads(threads) + len(todo) * setup) / max(1, workers or 1)
    else:
        lanes = f"{worker_threads(threads)} threads"
        seconds = total_cost * per_unit + len(todo) * setup
    return (
        f"{head}; expected about {_duration(seconds)} on {lanes} "
        "(less where adaptive sampling stops pixels early)"
    )


def _duration(seconds: float) -> str:
    return (
        f"{seconds:.0f} s"
        if seconds < 90
        else f"{seconds / 60:.0f} min"
        if seconds < 5400
        else f"{seconds / 3600:.1f} h"
    )


make_callable(__name__, figures)  # gp.figures(...) calls figures: the package and the function share the name

__all__ = ["QUALITIES", "Figure", "FigureSet", "figures", "make_plan"]
