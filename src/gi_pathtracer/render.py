"""The render driver: tiles, sample passes, adaptive stopping, threads, and the result.

The frame (or the ``region``) is cut into 32x32 tiles; a thread renders a tile in passes of
``adaptive[0]`` samples per pixel, each pass one or more wavefront batches of at most ``batch``
camera paths. Per-pixel sums are reduced pass by pass in a fixed order, and every random number
is keyed by the path it belongs to, so the image is bit-identical for any thread count and batch
size. Memory is bounded by the batch and the film (a few arrays of the image size), not by spp.
"""

from __future__ import annotations

import math
import os
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import bsdfs
from .camera import Camera
from .errors import SceneError
from .integrators import INTEGRATORS, make_context
from .integrators.common import check_rr
from .modes import get_mode
from .sampling import Purpose, illum, stream_key
from .scene.model import Scene

TILE = 32


@dataclass
class RenderSettings:
    """All knobs of a render; CLI flags map one to one (see ``gi-render --help``)."""

    spp: int = 1  # -s: camera rays per pixel (the maximum when adaptive stopping triggers)
    light_samples: int = 1  # -l
    max_depth: int = 1  # -m
    accumulate: bool = True  # -o 1 (True) sums bounces 0..m; -o 0 keeps only bounce m
    hemisphere: bool = False  # -H
    mode: str = "cs184"  # or "physical"
    rr: float | str = 0.7  # continuation probability, "auto" or "cs184"
    resolution: tuple[int, int] = (800, 600)  # -r W H
    seed: int = 0
    threads: int = 0  # 0 = all cores
    integrator: str = "wavefront"  # or "recursive"
    camera: "str | Camera" = "cs184"  # CS184 framing, "file" (literal COLLADA camera) or a Camera
    camera_settings: str | None = None  # -c file
    lens_radius: float = 0.0  # -b
    focal_distance: float = 4.7  # -d
    region: tuple[int, int, int, int] | None = None  # -p X Y DX DY (Y from the bottom)
    adaptive: tuple[int, float] = (32, 0.05)  # -a BATCH TOL; TOL 0 or BATCH > spp turns it off
    batch: int = 1 << 16  # camera paths per wavefront batch

    def validate(self) -> "RenderSettings":
        """Check every value; raises `ValueError` naming the offending setting."""
        def need_int(name: str, v, lo: int, hi: int | None = None) -> None:
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo or (hi is not None and v > hi):
                rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
                raise ValueError(f"{name} must be an integer {rng}, got {v!r}")

        need_int("spp (-s)", self.spp, 1)
        need_int("light samples (-l)", self.light_samples, 1, 65535)
        need_int("max depth (-m)", self.max_depth, 0, 10000)
        need_int("threads (-t)", self.threads, 0, 4096)
        need_int("batch", self.batch, 1)
        need_int("seed", self.seed, 0)
        w, h = self.resolution
        need_int("width (-r)", w, 1, 65536)
        need_int("height (-r)", h, 1, 65536)
        get_mode(self.mode)
        self.rr = check_rr(self.rr)
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {', '.join(INTEGRATORS)}, got {self.integrator!r}")
        if isinstance(self.camera, Camera):
            if (self.camera.width, self.camera.height) != (w, h):
                raise ValueError(f"the camera is {self.camera.width}x{self.camera.height} but the resolution is {w}x{h}")
        elif self.camera not in ("cs184", "file"):
            raise ValueError(f"camera must be 'cs184', 'file' or a Camera, got {self.camera!r}")
        if not (math.isfinite(self.lens_radius) and self.lens_radius >= 0):
            raise ValueError(f"lens radius (-b) must be >= 0, got {self.lens_radius!r}")
        if not (math.isfinite(self.focal_distance) and self.focal_distance > 0):
            raise ValueError(f"focal distance (-d) must be > 0, got {self.focal_distance!r}")
        b, tol = self.adaptive
        need_int("adaptive batch (-a)", b, 1)
        if not (math.isfinite(tol) and tol >= 0):
            raise ValueError(f"adaptive tolerance (-a) must be >= 0, got {tol!r}")
        if self.region is not None:
            x, y, dx, dy = self.region
            for name, v in (("x", x), ("y", y)):
                need_int(f"region {name} (-p)", v, 0)
            for name, v in (("dx", dx), ("dy", dy)):
                need_int(f"region {name} (-p)", v, 1)
            if x + dx > w or y + dy > h:
                raise ValueError(f"region (-p) {x} {y} {dx} {dy} does not fit in the {w}x{h} frame")
        return self

    @property
    def adaptive_on(self) -> bool:
        b, tol = self.adaptive
        return tol > 0 and b <= self.spp


@dataclass
class RenderStats:
    seconds: float = 0.0
    camera_samples: int = 0
    rays: int = 0

    def line(self) -> str:
        s = max(self.seconds, 1e-9)
        return (f"{self.seconds:.2f} s, {self.camera_samples / s / 1e3:.1f} k samples/s, "
                f"{self.rays / s / 1e6:.2f} Mrays/s ({self.rays} rays)")


@dataclass
class RenderResult:
    """A finished render. Images are top row first (like the PNG)."""

    image: np.ndarray  # (H, W, 3) float32 linear radiance, mean of the samples
    counts: np.ndarray  # (H, W) int32 samples taken per pixel
    settings: RenderSettings
    stats: RenderStats = field(default_factory=RenderStats)
    #: Per-pixel sums (H, W, 3) float64 and sums of squared illuminance (H, W): for merging runs.
    sum: np.ndarray | None = None
    sum_illum: np.ndarray | None = None
    sum_illum_sq: np.ndarray | None = None

    @property
    def region_image(self) -> np.ndarray:
        """The image cropped to the rendered region (the whole frame without ``-p``)."""
        return _crop(self.image, self.settings)

    def _repr_png_(self) -> bytes:
        import tempfile

        from .output import write_image

        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "preview.png")
            write_image(p, self.region_image)
            with open(p, "rb") as fh:
                return fh.read()

    def show(self):
        """Display in Jupyter (an IPython Image), or return the PNG bytes elsewhere."""
        data = self._repr_png_()
        try:
            from IPython.display import Image

            return Image(data=data)
        except ImportError:
            return data


def _crop(img: np.ndarray, s: RenderSettings) -> np.ndarray:
    if s.region is None:
        return img
    x, y, dx, dy = s.region
    h = img.shape[0]
    return img[h - (y + dy):h - y, x:x + dx]


def make_camera(scene: Scene, s: RenderSettings) -> Camera:
    w, h = s.resolution
    lens = dict(lens_radius=s.lens_radius, focal_distance=s.focal_distance)
    if isinstance(s.camera, Camera):
        return s.camera
    if s.camera_settings:
        return Camera.from_settings_file(s.camera_settings, w, h, **lens)
    if s.camera == "file":
        return Camera.literal(scene, w, h, **lens)
    return Camera.cs184(scene, w, h, **lens)


def render(scene: Scene, settings: RenderSettings | None = None, progress: Callable[[int, int], None] | None = None,
           **kwargs) -> RenderResult:
    """Render `scene`.

    Parameters
    ----------
    scene : Scene
        From `load_scene`.
    settings : RenderSettings, optional
        All settings; keyword arguments override its fields (``render(scene, spp=16, max_depth=5)``).
    progress : callable(done_tiles, total_tiles), optional
        Called after each finished tile (from worker threads).

    Returns
    -------
    RenderResult

    Raises
    ------
    ValueError
        A setting is out of range. `SceneError` if the scene cannot be rendered as asked.
    """
    s = RenderSettings(**{**(settings.__dict__ if settings else {}), **kwargs}).validate()
    mode = get_mode(s.mode)
    w, h = s.resolution
    camera = make_camera(scene, s)  # framed on the scene as loaded, as CS184 frames it
    ctx = make_context(scene, mode, seed=s.seed, max_ray_depth=s.max_depth, ns_area_light=s.light_samples,
                       direct_hemisphere_sample=s.hemisphere, accumulate_bounces=s.accumulate, rr=s.rr,
                       znear=camera.znear, zfar=camera.zfar)
    if s.max_depth > 0:
        used = np.concatenate([ctx.scene.face_material, ctx.scene.sphere_material])
        bad = bsdfs.unsupported_kinds(ctx.scene.materials, used)
        if bad:
            name, kind = bad[0]
            raise SceneError(f"{scene.source}: material '{name}' uses the {kind} BSDF, which this version "
                             f"cannot shade yet (only diffuse and emission); -m 0 renders emission only")
    integrator = INTEGRATORS[s.integrator](ctx)

    film_sum = np.zeros((h, w, 3), np.float64)  # row 0 = bottom, as CS184's buffer
    film_s1 = np.zeros((h, w), np.float64)
    film_s2 = np.zeros((h, w), np.float64)
    film_n = np.zeros((h, w), np.int32)

    x0, y0, dx, dy = s.region if s.region else (0, 0, w, h)
    tiles = [(tx, ty, min(TILE, x0 + dx - tx), min(TILE, y0 + dy - ty))
             for ty in range(y0, y0 + dy, TILE) for tx in range(x0, x0 + dx, TILE)]
    pass_size, tol = s.adaptive if s.adaptive_on else (min(s.adaptive[0], s.spp), 0.0)
    jitter_centre = s.spp == 1  # CS184 samples the pixel centre when -s 1

    def render_tile(tile) -> None:
        tx, ty, tw, th = tile
        py, px = np.mgrid[ty:ty + th, tx:tx + tw]
        px, py = px.ravel(), py.ravel()
        gid = (py.astype(np.uint64) * np.uint64(w) + px.astype(np.uint64)) * np.uint64(s.spp)
        npx = px.size
        t_sum = np.zeros((npx, 3), np.float64)
        t_s1 = np.zeros(npx, np.float64)
        t_s2 = np.zeros(npx, np.float64)
        t_n = np.zeros(npx, np.int64)
        active = np.arange(npx)
        done = 0
        while done < s.spp and active.size:
            k = min(pass_size, s.spp - done)
            owner = np.repeat(active, k)
            pid = gid[owner] + np.tile(np.arange(done, done + k, dtype=np.uint64), active.size)
            L = np.empty((owner.size, 3), np.float32)
            for b0 in range(0, owner.size, s.batch):
                sl = slice(b0, b0 + s.batch)
                L[sl] = trace_camera_paths(px[owner[sl]], py[owner[sl]], pid[sl])
            L = L.reshape(active.size, k, 3).astype(np.float64)
            x = illum(L.astype(np.float32)).astype(np.float64)
            t_sum[active] += L.sum(axis=1)
            t_s1[active] += x.sum(axis=1)
            t_s2[active] += (x * x).sum(axis=1)
            t_n[active] += k
            done += k
            if tol > 0:  # CS184's adaptive test (spec 5.1), after every pass of `pass_size` samples
                n = t_n[active].astype(np.float64)
                mu = t_s1[active] / n
                var = np.maximum(t_s2[active] - t_s1[active] ** 2 / n, 0) / np.maximum(n - 1, 1)
                converged = (n > 1) & (1.96 * np.sqrt(var) / np.sqrt(n) <= tol * mu)
                active = active[~converged]
        film_sum[py, px] = t_sum
        film_s1[py, px] = t_s1
        film_s2[py, px] = t_s2
        film_n[py, px] = t_n

    def trace_camera_paths(px, py, pid):
        if jitter_centre:
            jitter = np.full((pid.size, 2), 0.5, np.float32)
        else:
            jitter = ctx.sampler.uniform(pid, stream_key(0, Purpose.PIXEL), 2)
        lens_u = ctx.sampler.uniform(pid, stream_key(0, Purpose.LENS), 2) if camera.lens_radius > 0 else None
        o, d = camera.generate_rays(px, py, jitter, lens_u)
        return integrator.Li(o, d, pid)

    t0 = time.perf_counter()
    threads = s.threads or os.cpu_count() or 1
    done_tiles = 0
    lock = threading.Lock()

    def run(tile):
        nonlocal done_tiles
        render_tile(tile)
        with lock:
            done_tiles += 1
            if progress is not None:
                progress(done_tiles, len(tiles))

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # 0/0 guarded by masks in the shaders
        if threads == 1 or len(tiles) == 1:
            for tile in tiles:
                run(tile)
        else:
            with ThreadPoolExecutor(max_workers=threads) as pool:
                for _ in pool.map(run, tiles):
                    pass
    seconds = time.perf_counter() - t0

    mean = np.divide(film_sum, film_n[..., None], out=np.zeros_like(film_sum), where=film_n[..., None] > 0)
    flip = slice(None, None, -1)  # buffer row 0 is the bottom; images are top row first
    stats = RenderStats(seconds, int(film_n.sum()), ctx.accel.rays_traced)
    return RenderResult(mean[flip].astype(np.float32), film_n[flip].copy(), s, stats,
                        film_sum[flip].copy(), film_s1[flip].copy(), film_s2[flip].copy())


def save(result: RenderResult, path: str | os.PathLike, tonemap: str = "cs184", rate: bool | None = None) -> list[str]:
    """Write a render to `path` (format by extension) and, for adaptive renders, CS184's
    sample-rate image ``<name>_rate.png`` beside it. Returns the paths written."""
    from .output import rate_path, write_image, write_rate_image

    p = os.fspath(path)
    written = [write_image(p, result.region_image, tonemap=tonemap)]
    if rate is None:
        rate = result.settings.adaptive_on
    if rate:
        written.append(write_rate_image(rate_path(p), result.counts, result.settings.spp))
    return written
