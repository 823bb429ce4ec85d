"""`render()`: merge the settings, validate them, and hand the render to a backend.

The backends are `driver.threads` (local threads, the default) and `driver.distributed` (a Dask
cluster); both render the same tiles with the same `driver.tiles.TileRenderer`, so their images
are bit-identical. See `driver/__init__.py` for the layers behind this call.
"""

from __future__ import annotations

import threading
import warnings
from collections.abc import Callable
from dataclasses import fields

import numpy as np

from .driver.result import RenderResult, save
from .driver.settings import RenderSettings
from .errors import SceneWarning, expect
from .film import Film
from .scene.model import Scene

__all__ = ["RenderResult", "RenderSettings", "render", "save"]


def _silent(done: int, total: int) -> None:
    pass


def render(
    scene: Scene,
    settings: RenderSettings | None = None,
    progress: Callable[[int, int], None] | None = None,
    stop: threading.Event | None = None,
    resume: Film | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    display: bool = False,
    **kwargs,
) -> RenderResult:
    """Render `scene`.

    Parameters
    ----------
    scene : Scene
        From `load_scene` or `SceneBuilder`. A plain mesh's scene is framed with ``camera="fit"``
        (`Scene.framing`, the same as ``gi-render``) unless a camera is given: ``camera="cs184"``
        as a keyword for CS184's crop.
    settings : RenderSettings, optional
        All settings; keyword arguments override its fields (``render(scene, spp=16, max_depth=5)``).
    progress : callable(done_tiles, total_tiles) or False, optional
        Called after each finished tile; False for no progress at all (no terminal bar either).
    stop : threading.Event, optional
        Set it (e.g. from a signal handler) to stop after the passes in flight; the result then
        holds the samples taken so far and ``interrupted=True``.
    resume : Film, optional
        A checkpoint (`Film.load`) of a run with the same settings: its samples are kept and each
        pixel continues from its sample count up to ``spp``.
    workers, scheduler : optional
        Render on Dask instead of local threads: `workers` starts a `distributed.LocalCluster` of
        that many single-threaded worker processes, `scheduler` connects to an existing Dask
        scheduler (``"tcp://host:8786"``). The image is bit-identical to a local render.
    display : bool
        In Jupyter: show the image refining round by round with a progress bar; the kernel's
        interrupt stops the render and returns the samples taken (`driver.live`). The image is
        bit-identical to a render without display. Outside a notebook: a progress bar on
        stderr (tqdm), unless `progress` is given.

    Returns
    -------
    RenderResult

    Raises
    ------
    ValueError
        A setting is out of range. `SceneError` if the scene cannot be rendered as asked.
    """
    expect(scene, Scene, "render: scene", "a Scene (gp.load_scene(path) or gp.SceneBuilder().build())")
    if settings is not None:
        expect(
            settings, RenderSettings, "render: settings", "a RenderSettings (or give its fields as keywords)"
        )
    if progress is False:
        progress = _silent  # no bar: the caller said so
    elif progress is not None and not callable(progress):
        expect(progress, (), "render: progress", "a callable(done_tiles, total_tiles), None or False")
    base = {f.name: getattr(settings, f.name) for f in fields(RenderSettings)} if settings else {}
    if scene.framing and "camera" not in kwargs and base.get("camera", "cs184") == "cs184":
        kwargs["camera"] = scene.framing  # a plain mesh: `default_lights.FRAMING` unless a camera is given
    s = RenderSettings(**{**base, **kwargs}).validate()
    if s.envmap is not None and scene.framing:
        from .scene.default_lights import without_defaults

        scene = without_defaults(scene)  # a map lights a plain mesh alone, as gi-render -e does
    unlit = not scene.emits_light() and s.envmap is None
    if unlit:
        warnings.warn(
            f"{scene.source}: no light, no emissive surface and no environment map: the image will be black",
            SceneWarning,
            stacklevel=2,
        )
    if workers is not None or scheduler is not None:
        from .driver.distributed import render_distributed  # Dask is an optional extra

        def once(scene, s, resume):
            return render_distributed(
                scene, s, scheduler=scheduler, workers=workers, progress=progress, stop=stop, resume=resume
            )
    else:
        from .driver.threads import render_threads

        def once(scene, s, resume):
            return render_threads(scene, s, progress=progress, stop=stop, resume=resume)

    bar = None
    if display:
        from .driver.live import render_live
        from .progress import in_notebook

        if not in_notebook():  # plain Python: no image to update; tqdm's bar on stderr instead
            display = False
            if progress is None:
                from .progress import TerminalBar

                bar = TerminalBar()
                progress = bar.update
    try:
        result = render_live(scene, s, once, resume) if display else once(scene, s, resume)
    finally:
        if bar is not None:
            bar.close()
    if not (unlit or result.interrupted) and result.counts.min() > 0 and not np.any(result.region_image):
        warnings.warn(
            f"{scene.source}: the image renders black: the camera sees nothing lit (nothing in view, "
            "or the lights shut off from what it sees, e.g. inside a closed mesh)",
            SceneWarning,
            stacklevel=2,
        )
    return result
