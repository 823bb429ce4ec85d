"""Live display in Jupyter (``render(..., display=True)``): the image refines round by round.

The render runs in rounds of samples per pixel -- one adaptive batch, then doubling -- each
resuming the film of the round before (`start_film`'s resume continues every pixel from its own
sample count with the random numbers it would have drawn), so the final image is bit-identical
to a render without display. After every round the notebook's image and progress bar (tqdm's
notebook bar where ipywidgets is installed, a text bar otherwise) are updated. The kernel's
interrupt (KeyboardInterrupt) stops the render cleanly: the result holds every finished round's
samples, with ``interrupted=True``, as the CLI keeps its samples on Ctrl-C.
"""

from __future__ import annotations

import dataclasses

from ..film import Film
from ..scene.model import Scene
from .result import RenderResult
from .settings import RenderSettings


def rounds(s: RenderSettings) -> list[int]:
    """The spp reached after each round: multiples of the pass size, doubling, ending at spp."""
    step = s.adaptive[0] if s.adaptive_on else min(s.adaptive[0], s.spp)
    out, n = [], step
    while n < s.spp:
        out.append(n)
        n *= 2
    return out + [s.spp]


def render_live(scene: Scene, s: RenderSettings, render_once, resume: Film | None = None) -> RenderResult:
    """Render `scene` round by round with `render_once(scene, settings, resume)`, showing each."""
    if s.part is not None:  # each round raises spp, which would move the part's sample range
        raise ValueError("live=True renders one run: a part (--part) is rendered with live=False")
    from IPython.display import Image, display

    tqdm = _progress_bar()
    targets = rounds(s)
    handle = display(Image(data=_blank_png(s)), display_id=True)
    bar = tqdm(total=s.spp, desc="spp", unit="spp")
    result, film = None, resume
    seconds = rays = 0.0
    try:
        for n in targets:
            if film is not None and int(film.count.min()) >= n:
                continue
            result = render_once(scene, dataclasses.replace(s, spp=n), film)
            film = result.film
            seconds, rays = seconds + result.stats.seconds, rays + result.stats.rays
            result.stats.seconds, result.stats.rays = seconds, int(rays)
            result.stats.camera_samples = int(film.count.sum()) - (int(resume.count.sum()) if resume else 0)
            handle.update(Image(data=result._repr_png_()))
            bar.update(n - bar.n)
            if result.interrupted:
                break
    except KeyboardInterrupt:  # the kernel's interrupt: keep the finished rounds
        if result is None:
            raise
        result.interrupted = True
    finally:
        bar.close()
    if result.settings.spp != s.spp:  # stopped before the last round
        result.interrupted = True
    return result


def _progress_bar():
    """tqdm's notebook bar where ipywidgets is installed, else its text bar: ``tqdm.auto`` would
    warn "IProgress not found" in every notebook without ipywidgets."""
    import importlib.util

    if importlib.util.find_spec("ipywidgets") is not None:
        from tqdm.notebook import tqdm
    else:
        from tqdm.std import tqdm
    return tqdm


def _blank_png(s: RenderSettings) -> bytes:
    import numpy as np

    from .result import RenderResult

    w, h = s.resolution
    blank = RenderResult(np.zeros((h, w, 3), np.float32), np.zeros((h, w), np.int32), s)
    return blank._repr_png_()
