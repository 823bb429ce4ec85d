"""What a render starts from and what it returns: the film, `RenderResult`, and `save`."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from ..checkpoint import mismatches
from ..errors import SceneError
from ..film import Film
from .aovs import traced_aovs
from .parts import pass_names, sum_array
from .settings import RenderSettings


@dataclass
class RenderStats:
    """Counters of one render (for the summary line and the benchmarks)."""

    seconds: float = 0.0
    camera_samples: int = 0
    rays: int = 0
    discarded: int = 0  # samples whose radiance was NaN, infinite or negative (counted as black)
    intersect_seconds: float = 0.0  # thread-seconds inside ray queries (Embree + spheres)
    embree_seconds: float = 0.0  # the part of intersect_seconds inside embreex calls
    threads: int = 0  # worker threads the local backend ran (0: a Dask render)

    def line(self) -> str:
        s = max(self.seconds, 1e-9)
        out = (
            f"{self.seconds:.2f} s, {self.camera_samples / s / 1e3:.1f} k samples/s, "
            f"{self.rays / s / 1e6:.2f} Mrays/s ({self.rays} rays)"
        )
        return out + (f", {self.discarded} non-finite samples discarded" if self.discarded else "")


@dataclass
class RenderResult:
    """A finished (or interrupted) render. Images are top row first, like the files."""

    image: np.ndarray  # (H, W, 3) float32 linear radiance, mean of the samples
    counts: np.ndarray  # (H, W) int32 samples taken per pixel
    settings: RenderSettings
    stats: RenderStats = field(default_factory=RenderStats)
    film: Film | None = None  # the sums behind the image (for checkpoints and merging)
    aovs: dict[str, np.ndarray] = field(default_factory=dict)  # name -> (H, W[, 3]) float32
    interrupted: bool = False  # stopped early (Ctrl-C, SIGTERM, stop event)

    def __repr__(self) -> str:
        s = self.settings
        w, h = s.resolution
        n = self.counts
        spp = f"{int(n.max())} spp"
        if n.min() != n.max():  # pixels stopped early by the adaptive test, or by an interrupt
            why = "adaptive" if s.adaptive_on and not self.interrupted else "stopped early"
            spp = f"{float(n.mean()):.1f} spp ({why})"
        region = f", region {s.region}" if s.region else ""
        aovs = f", AOVs {', '.join(self.aovs)}" if self.aovs else ""
        stop = ", interrupted" if self.interrupted else ""
        return (
            f"<RenderResult {w}x{h}{region}, {s.mode} mode, m={s.max_depth}, {spp}, "
            f"mean {float(self.region_image.mean()):.4g}{aovs}, {self.stats.seconds:.2f} s{stop}>"
        )

    @property
    def region_image(self) -> np.ndarray:
        """The image cropped to the rendered region (the whole frame without ``-p``)."""
        return crop(self.image, self.settings.region)

    def _repr_png_(self) -> bytes:
        import tempfile

        from ..output import write_image

        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "preview.png")
            write_image(p, self.region_image)
            with open(p, "rb") as fh:
                return fh.read()

    def show(self):
        """The image tone-mapped as a PNG: an IPython ``Image`` in Jupyter (shown when it is a
        cell's value), the PNG file's bytes elsewhere (plain Python, the IPython terminal)."""
        from ..progress import in_notebook

        data = self._repr_png_()
        if in_notebook():
            from IPython.display import Image

            return Image(data=data)
        return data


def crop(img: np.ndarray, region: tuple[int, int, int, int] | None) -> np.ndarray:
    """Crop a top-row-first image to a CS184 region (X, Y from the bottom, DX, DY)."""
    if region is None:
        return img
    x, y, dx, dy = region
    h = img.shape[0]
    return img[h - (y + dy) : h - y, x : x + dx]


def start_film(
    s: RenderSettings, resume: Film | None, scene_hash: str | None = None, scene_path: str | None = None
) -> Film:
    """The film a render adds its samples to: empty, or a copy of the checkpoint `resume`.

    A checkpoint of another scene (`Scene.content_hash`) or rendered with other settings is
    refused with `SceneError`, every mismatch listed at once.
    """
    w, h = s.resolution
    meta = {"settings": s.resume_key(), "spp": s.spp, "aovs": list(s.aovs), "scene": scene_hash}
    if scene_path and os.path.isfile(scene_path):  # lets `gi-render --resume run.npz` find the scene
        meta["scene_path"] = os.path.abspath(scene_path)
    if resume is None:
        film = Film(w, h)
    else:
        diff = mismatches(resume.meta, meta)
        if (resume.width, resume.height) != (w, h):
            diff.insert(0, f"size ({resume.width}x{resume.height} vs {w}x{h})")
        if diff:
            raise SceneError("cannot resume: the checkpoint differs in " + ", ".join(diff))
        if s.spp < resume.meta.get("spp", 0):
            raise SceneError(
                f"cannot resume: -s {s.spp} is below the checkpoint's -s {resume.meta['spp']} "
                "(a resume may only raise -s)"
            )
        film = resume.copy()  # the caller's checkpoint stays as it was
    for a in traced_aovs(s.aovs):
        film.add_aov(a)
    if s.replicates:  # per-replicate sums for the standard errors (`gi_pathtracer.replicates`)
        if resume is not None and "stderr" not in resume.aov_sums:
            raise SceneError(
                "cannot resume: the checkpoint has no replicate sums (rendered before adaptive "
                "sampling under --sampler sobol used replicates); render it again"
            )
        film.add_aov("stderr")
    if s.part is not None:  # a --part records its sample range; past sample 0, its pass sums too
        meta["samples"] = list(s.sample_range)
        if s.kept_passes and not film.passes:
            for name in pass_names(film):
                like = sum_array(film, name)
                film.passes[name] = np.zeros((s.kept_passes, *like.shape), np.float64)
    film.meta = meta
    return film


def finish(
    film: Film, s: RenderSettings, resume: Film | None, stats: RenderStats, interrupted: bool
) -> RenderResult:
    """The result of a render (and its final checkpoint); `stats.camera_samples` is filled in."""
    if s.checkpoint:
        from ..output import remove_stale_temporaries

        film.save(s.checkpoint)
        remove_stale_temporaries(s.checkpoint)  # left by a run killed mid-write
    stats.camera_samples = int(film.count.sum()) - (int(resume.count.sum()) if resume else 0)
    return RenderResult(film.image(), film.counts(), s, stats, film, film.aovs(), interrupted=interrupted)


def save(
    result: RenderResult,
    path: str | os.PathLike,
    tonemap: str = "cs184",
    rate: bool | None = None,
    aovs: bool = True,
) -> list[str]:
    """Write a render to `path` and, for adaptive renders, CS184's sample-rate image.

    Parameters
    ----------
    result : RenderResult
        From `render`.
    path : str or path-like
        The image file; its extension picks the format (``.png``, ``.exr``, ``.hdr``, ``.tif``,
        ...). AOVs go into EXR files as extra channels (coverage as alpha ``A``); a ``-p`` region's
        EXR records its place in the frame (data and display windows).
    tonemap : {"cs184", "srgb"}
        The 8-bit conversion for PNG and other 8-bit formats.
    rate : bool, optional
        Write ``<name>_rate.png`` (CS184's sample-rate image); default: when adaptive sampling ran.
    aovs : bool
        Write the result's AOVs (EXR only: another format keeps the colour alone and says so in
        a `SceneWarning`, as ``gi-render`` refuses ``--aov`` without an ``.exr``). ``False``:
        the colour image alone, without a word.

    Returns
    -------
    list of str
        The files written. The file appears complete or not at all (temporary file + rename).
    """
    import warnings

    from ..errors import SceneWarning, expect
    from ..output import rate_path, write_image, write_rate_image

    expect(result, RenderResult, "save: result", "a RenderResult (what gp.render returns)")
    expect(path, (str, os.PathLike), "save: path", "a file name (str or path-like)")
    p = os.fspath(path)
    keep = result.aovs if aovs else {}
    if keep and not p.lower().endswith(".exr"):
        warnings.warn(
            f"{p} holds the colour image only: the AOVs ({', '.join(keep)}) need an .exr file "
            "(save(result, 'name.exr'); aovs=False says you want the colour alone)",
            SceneWarning,
            stacklevel=2,
        )
        keep = {}
    extra = {k: crop(v, result.settings.region) for k, v in keep.items()}
    window = None
    if result.settings.region is not None:  # EXR: the cell's data window inside the whole frame
        x, y, dx, dy = result.settings.region
        w, h = result.settings.resolution
        window = (x, h - (y + dy), w, h)
    written = [write_image(p, result.region_image, tonemap=tonemap, extra=extra or None, window=window)]
    if rate is None:
        rate = result.settings.adaptive_on
    if rate:
        written.append(write_rate_image(rate_path(p), result.counts, result.settings.spp))
    return written
