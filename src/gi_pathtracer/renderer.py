"""The render driver: tiles, sample passes, adaptive stopping, threads, checkpoints, the result.

The frame (or the ``region``) is cut into tiles; one thread owns a tile and renders it in
passes of ``adaptive[0]`` samples per pixel, each pass in wavefront batches of at most ``batch``
camera paths. Tiles are sized so that a pass fills about one batch (`tile_shape`), and the batch
so that a bounce traces about 2^20 rays (`auto_batch`): NumPy's per-call overhead, which holds
the GIL, is then small next to the work of each call, so threads scale. A path's random numbers are keyed by its pixel and sample index, and each pass is
reduced per pixel in a fixed order, so the image is bit-identical for any thread count and batch
size, and a run resumed from a checkpoint continues exactly where it stopped. Memory is the film
(a few arrays of the image size) plus one batch, whatever the number of samples.
"""

from __future__ import annotations

import math
import os
import threading
import time
import warnings
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass, field, fields
from typing import Callable

import numpy as np

from .camera import Camera
from .errors import SceneError
from .film import AOV_CHANNELS, Film, merge
from .lights.environment import EnvironmentMap
from .integrators import INTEGRATORS, make_context
from .integrators.common import check_rr
from .modes import get_mode
from .sampling import Purpose, illum, stream_key
from .scene.model import Scene

TILE = 32  # the smallest tile side
MAX_TILE = 256
RAYS_PER_BATCH = 1 << 20  # auto batch: rays per bounce of one batch (measured: benchmarks, README)
PIXEL_STRIDE = 1 << 24  # path id = pixel index x PIXEL_STRIDE + sample index
MAX_SPP = PIXEL_STRIDE

# Settings that must match for a checkpoint to be resumed (spp, threads, batch may change).
RESUME_KEYS = ("resolution", "max_depth", "light_samples", "accumulate", "hemisphere", "mode", "rr", "mis", "seed",
               "integrator", "lens_radius", "focal_distance", "region", "adaptive", "aovs", "envmap")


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
    mis: bool = False  # multiple importance sampling (physical mode, light sampling)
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
    batch: int = 0  # camera paths per wavefront batch; 0 = auto (`auto_batch`)
    aovs: tuple[str, ...] = ()  # any of "albedo", "normal", "depth", "spp"
    envmap: "str | EnvironmentMap | None" = None  # -e: an environment map (path or loaded map)
    checkpoint: str | None = None  # write the film here periodically and at the end
    checkpoint_every: float = 60.0  # seconds between checkpoints

    def validate(self) -> "RenderSettings":
        """Check every value; raises `ValueError` naming the offending setting."""
        def need_int(name: str, v, lo: int, hi: int | None = None) -> None:
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo or (hi is not None and v > hi):
                rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
                raise ValueError(f"{name} must be an integer {rng}, got {v!r}")

        need_int("spp (-s)", self.spp, 1, MAX_SPP)
        need_int("light samples (-l)", self.light_samples, 1, 65535)
        need_int("max depth (-m)", self.max_depth, 0, 10000)
        need_int("threads (-t)", self.threads, 0, 4096)
        need_int("batch", self.batch, 0)
        need_int("seed", self.seed, 0)
        w, h = self.resolution
        need_int("width (-r)", w, 1, 65536)
        need_int("height (-r)", h, 1, 65536)
        get_mode(self.mode)
        self.rr = check_rr(self.rr)
        if self.mis and (get_mode(self.mode).name != "physical" or self.hemisphere):
            raise ValueError("--mis needs --physical and light sampling (not -H): in cs184 mode the lamp that rays "
                             "hit is not the light that is sampled")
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
        need, have = film_bytes(w, h, len(self.aovs)), _physical_memory()
        if have and need > 0.8 * have:
            raise ValueError(f"a {w}x{h} render needs about {need / 2**30:.1f} GiB for its film and images, more than "
                             f"80% of this machine's {have / 2**30:.1f} GiB; use a smaller -r (or -p regions)")
        if self.region is not None:
            x, y, dx, dy = self.region
            for name, v in (("x", x), ("y", y)):
                need_int(f"region {name} (-p)", v, 0)
            for name, v in (("dx", dx), ("dy", dy)):
                need_int(f"region {name} (-p)", v, 1)
            if x + dx > w or y + dy > h:
                raise ValueError(f"region (-p) {x} {y} {dx} {dy} does not fit in the {w}x{h} frame")
        self.aovs = tuple(self.aovs)
        for a in self.aovs:
            if a not in AOV_CHANNELS:
                raise ValueError(f"unknown AOV '{a}' (choose from {', '.join(AOV_CHANNELS)})")
        if self.checkpoint is not None:
            folder = os.path.dirname(os.path.abspath(self.checkpoint))
            if not os.path.isdir(folder):
                raise ValueError(f"{self.checkpoint}: checkpoint folder '{folder}' does not exist")
        if not (math.isfinite(self.checkpoint_every) and self.checkpoint_every > 0):
            raise ValueError(f"checkpoint interval must be > 0 seconds, got {self.checkpoint_every!r}")
        return self

    @property
    def adaptive_on(self) -> bool:
        b, tol = self.adaptive
        return tol > 0 and b <= self.spp

    def resume_key(self) -> dict:
        """The settings a checkpoint records (JSON-friendly)."""
        out = {}
        for k in RESUME_KEYS:
            v = getattr(self, k)
            if k == "envmap" and v is not None and not isinstance(v, str):
                v = v.name
            out[k] = list(v) if isinstance(v, tuple) else v
        return out


def film_bytes(width: int, height: int, n_aovs: int = 0) -> int:
    """Memory a render of this size needs besides its batches: the film's float64 sums, counts and
    flags (49 B/pixel), AOV sums (24 B each) and the images made at the end (about 60 B/pixel)."""
    return width * height * (49 + 24 * n_aovs + 60)


def _physical_memory() -> int:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 0


@dataclass
class RenderStats:
    seconds: float = 0.0
    camera_samples: int = 0
    rays: int = 0
    discarded: int = 0  # samples whose radiance was NaN, infinite or negative (counted as black)
    intersect_seconds: float = 0.0  # thread-seconds inside ray queries (Embree + spheres)
    embree_seconds: float = 0.0  # the part of intersect_seconds inside embreex calls

    def line(self) -> str:
        s = max(self.seconds, 1e-9)
        out = (f"{self.seconds:.2f} s, {self.camera_samples / s / 1e3:.1f} k samples/s, "
               f"{self.rays / s / 1e6:.2f} Mrays/s ({self.rays} rays)")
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

    @property
    def region_image(self) -> np.ndarray:
        """The image cropped to the rendered region (the whole frame without ``-p``)."""
        return crop(self.image, self.settings.region)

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


def crop(img: np.ndarray, region: tuple[int, int, int, int] | None) -> np.ndarray:
    """Crop a top-row-first image to a CS184 region (X, Y from the bottom, DX, DY)."""
    if region is None:
        return img
    x, y, dx, dy = region
    h = img.shape[0]
    return img[h - (y + dy):h - y, x:x + dx]


def make_camera(scene: Scene, s: RenderSettings) -> Camera:
    w, h = s.resolution
    if isinstance(s.camera, Camera):
        return s.camera
    lens = dict(lens_radius=s.lens_radius, focal_distance=s.focal_distance)
    if s.camera_settings:
        return Camera.from_settings_file(s.camera_settings, w, h, **lens)
    if s.camera == "file":
        return Camera.literal(scene, w, h, **lens)
    return Camera.cs184(scene, w, h, **lens)


def blas_single_threaded():
    """A context in which BLAS (OpenBLAS, MKL) runs on one thread.

    The hot path uses small matrix products (row dots, the sphere test); we already run one tile
    per core, and BLAS's own thread pool on top oversubscribes the cores and spins. Measured on 2
    cores with the seed settings: 1 -> 2 tile threads went 102k -> 119k paths/s with BLAS's
    threads, 109k -> 187k paths/s with BLAS on one thread.
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


def render(
    scene: Scene,
    settings: RenderSettings | None = None,
    progress: Callable[[int, int], None] | None = None,
    stop: threading.Event | None = None,
    resume: Film | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    **kwargs,
) -> RenderResult:
    """Render `scene`.

    Parameters
    ----------
    scene : Scene
        From `load_scene`.
    settings : RenderSettings, optional
        All settings; keyword arguments override its fields (``render(scene, spp=16, max_depth=5)``).
    progress : callable(done_tiles, total_tiles), optional
        Called after each finished tile.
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

    Returns
    -------
    RenderResult

    Raises
    ------
    ValueError
        A setting is out of range. `SceneError` if the scene cannot be rendered as asked.
    """
    base = {f.name: getattr(settings, f.name) for f in fields(RenderSettings)} if settings else {}
    s = RenderSettings(**{**base, **kwargs}).validate()
    if workers is not None or scheduler is not None:
        from .distributed import render_distributed

        return render_distributed(scene, s, scheduler=scheduler, workers=workers, progress=progress, stop=stop,
                                  resume=resume)
    tiler = TileRenderer(scene, s)
    film = _start_film(s, resume)
    stop = stop or threading.Event()
    tiles = tiler.tiles()

    def run_tile(tile) -> None:
        py, px = tiler.pixels(tile)
        with film.lock:
            state = TileState.from_film(film, py, px)

        def write_back(st: "TileState") -> None:  # pass by pass: checkpoints and interrupts keep finished passes
            with film.lock:
                st.to_film(film, py, px)

        tiler.render_tile(tile, state, stop, on_pass=write_back)

    t0 = time.perf_counter()
    threads = s.threads or os.cpu_count() or 1
    tracker = TileTracker(film, s, len(tiles), progress)
    with warnings.catch_warnings(), blas_single_threaded(), ThreadPoolExecutor(max_workers=threads) as pool:
        warnings.simplefilter("ignore", RuntimeWarning)  # 0/0 guarded by masks in the shaders
        pending = {pool.submit(run_tile, t) for t in tiles}
        try:
            while pending:
                finished, pending = wait(pending, timeout=tracker.timeout(), return_when=FIRST_COMPLETED)
                for f in finished:
                    f.result()  # re-raise a worker's exception here
                    tracker.tile_done()
                tracker.maybe_checkpoint()
        except BaseException:
            stop.set()  # let the workers finish their pass, then propagate (Ctrl-C in Python)
            for f in pending:
                f.cancel()
            raise
    seconds = time.perf_counter() - t0
    result = finish(film, s, resume, seconds, tiler.ctx.accel.rays_traced, tiler.discarded, stop.is_set())
    result.stats.intersect_seconds = tiler.ctx.accel.seconds
    result.stats.embree_seconds = tiler.ctx.accel.embree_seconds
    return result


class TileTracker:
    """Progress reports and periodic checkpoints while tiles complete (threads or Dask)."""

    def __init__(self, film: Film, s: RenderSettings, n_tiles: int, progress=None) -> None:
        self.film, self.settings, self.n_tiles, self.progress = film, s, n_tiles, progress
        self.done = 0
        self.next_checkpoint = time.monotonic() + s.checkpoint_every

    def timeout(self) -> float | None:
        """How long to wait for the next tile before a checkpoint is due (None: no checkpoints)."""
        return max(0.0, self.next_checkpoint - time.monotonic()) if self.settings.checkpoint else None

    def tile_done(self) -> None:
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, self.n_tiles)

    def maybe_checkpoint(self) -> None:
        if self.settings.checkpoint and time.monotonic() >= self.next_checkpoint:
            self.film.save(self.settings.checkpoint)
            self.next_checkpoint = time.monotonic() + self.settings.checkpoint_every


def finish(film: Film, s: RenderSettings, resume: Film | None, seconds: float, rays: int, discarded: int,
           interrupted: bool) -> RenderResult:
    """The result of a render (and its final checkpoint)."""
    if s.checkpoint:
        film.save(s.checkpoint)
    samples = int(film.count.sum()) - (int(resume.count.sum()) if resume else 0)
    stats = RenderStats(seconds, samples, rays, discarded)
    return RenderResult(film.image(), film.counts(), s, stats, film, film.aovs(), interrupted=interrupted)


@dataclass
class TileState:
    """The film's arrays for the pixels of one tile (flattened); what a tile task starts from
    and returns. Pass sums are added to it in the same order as to the film, so a tile rendered
    anywhere (thread, Dask worker) yields the same bits."""

    sum: np.ndarray
    sum_illum: np.ndarray
    sum_illum_sq: np.ndarray
    count: np.ndarray
    converged: np.ndarray
    aov_sums: dict
    discarded: int = 0

    @classmethod
    def from_film(cls, film: Film, py: np.ndarray, px: np.ndarray) -> "TileState":
        return cls(film.sum[py, px].copy(), film.sum_illum[py, px].copy(), film.sum_illum_sq[py, px].copy(),
                   film.count[py, px].copy(), film.converged[py, px].copy(),
                   {k: v[py, px].copy() for k, v in film.aov_sums.items()})

    def to_film(self, film: Film, py: np.ndarray, px: np.ndarray) -> None:
        film.sum[py, px] = self.sum
        film.sum_illum[py, px] = self.sum_illum
        film.sum_illum_sq[py, px] = self.sum_illum_sq
        film.count[py, px] = self.count
        film.converged[py, px] = self.converged
        for k, v in self.aov_sums.items():
            film.aov_sums[k][py, px] = v


def auto_batch(ctx) -> int:
    """Camera paths per batch such that one bounce traces about `RAYS_PER_BATCH` rays (a bounce
    ray plus each light's shadow rays per path), between 2^14 and 2^18 paths.

    Measured on the seed scene (2 threads): at ``-l 1`` 393k paths/s with 16k-path passes,
    971k with 262k-path batches; at ``-l 16`` batches past ~64k paths gain nothing but memory.
    """
    lights = ctx.lights
    if ctx.direct_hemisphere_sample:
        per_vertex = ctx.mode.hemisphere_sample_count(len(lights), ctx.ns_area_light)
    else:
        per_vertex = sum(lights.n_samples(i, ctx.ns_area_light) for i in range(len(lights)) if lights.emits(i))
    paths = RAYS_PER_BATCH // (1 + per_vertex)
    return int(min(1 << 18, max(1 << 14, 1 << (paths.bit_length() - 1))))  # a power of two


def tile_shape(size: tuple[int, int], pass_size: int, batch: int, min_tiles: int = 8) -> tuple[int, int]:
    """(width, height) of the tiles: the largest of 32x32, 64x32, 64x64, ... 256x256 whose pass
    (pixels x `pass_size` paths) fits in one `batch`, keeping at least `min_tiles` tiles so
    that threads (and Dask workers) share the work evenly. Tiles never change the image."""
    w, h = size
    tw = th = TILE
    while tw < MAX_TILE or th < MAX_TILE:
        nw, nh = (tw * 2, th) if tw == th else (tw, th * 2)
        if nw * nh * pass_size > batch or math.ceil(w / nw) * math.ceil(h / nh) < min_tiles:
            break
        tw, th = nw, nh
    return tw, th


class TileRenderer:
    """Everything needed to render tiles of one render: camera, integrator, pass rules.

    Built once per process (a thread pool shares one; each Dask worker builds its own).
    """

    def __init__(self, scene: Scene, s: RenderSettings) -> None:
        self.settings = s
        self.camera = make_camera(scene, s)  # framed on the scene as loaded, as CS184 frames it
        if s.envmap:
            scene = with_environment(scene, s.envmap)
        self.ctx = make_context(scene, get_mode(s.mode), seed=s.seed, max_ray_depth=s.max_depth,
                                ns_area_light=s.light_samples, direct_hemisphere_sample=s.hemisphere,
                                accumulate_bounces=s.accumulate, rr=s.rr, mis=s.mis,
                                znear=self.camera.znear, zfar=self.camera.zfar)
        self.integrator = INTEGRATORS[s.integrator](self.ctx)
        self.pass_size, self.tol = s.adaptive if s.adaptive_on else (min(s.adaptive[0], s.spp), 0.0)
        self.batch = s.batch or auto_batch(self.ctx)
        w, h = s.resolution
        self.tile = tile_shape(s.region[2:] if s.region else (w, h), self.pass_size, self.batch)
        self.jitter_centre = s.spp == 1  # CS184 samples the pixel centre when -s 1
        self.aov_names = [a for a in s.aovs if a != "spp"]
        self.discarded = 0
        self._lock = threading.Lock()

    def tiles(self) -> list[tuple[int, int, int, int]]:
        """Tiles (x, y, width, height) of `tile` shape covering the frame or the region."""
        w, h = self.settings.resolution
        x0, y0, dx, dy = self.settings.region if self.settings.region else (0, 0, w, h)
        tw, th = self.tile
        return [(tx, ty, min(tw, x0 + dx - tx), min(th, y0 + dy - ty))
                for ty in range(y0, y0 + dy, th) for tx in range(x0, x0 + dx, tw)]

    @staticmethod
    def pixels(tile) -> tuple[np.ndarray, np.ndarray]:
        tx, ty, tw, th = tile
        py, px = np.mgrid[ty:ty + th, tx:tx + tw]
        return py.ravel(), px.ravel()

    def trace(self, px, py, pid):
        """Camera rays for the (pixel, sample) pairs and their radiance (and first-hit AOVs)."""
        ctx, camera = self.ctx, self.camera
        if self.jitter_centre:
            jitter = np.full((pid.size, 2), 0.5, np.float32)
        else:
            jitter = ctx.sampler.uniform(pid, stream_key(0, Purpose.PIXEL), 2)
        lens_u = ctx.sampler.uniform(pid, stream_key(0, Purpose.LENS), 2) if camera.lens_radius > 0 else None
        o, d = camera.generate_rays(px, py, jitter, lens_u)
        L = self.integrator.Li(o, d, pid)
        bad = ~np.all(np.isfinite(L) & (L >= 0), axis=1)
        if np.any(bad):  # a guard of last resort: never let one sample poison a pixel's sum
            L[bad] = 0
            with self._lock:
                self.discarded += int(bad.sum())
        extra = _first_hit_aovs(ctx, o, d, self.aov_names) if self.aov_names else {}
        return L, extra

    def render_tile(self, tile, state: TileState, stop: threading.Event | None = None, on_pass=None) -> TileState:
        """Take samples for the tile's pixels, pass by pass, until each pixel has spp samples or
        converged (CS184's adaptive rule); `state` is updated in place and returned."""
        s = self.settings
        w = s.resolution[0]
        py, px = self.pixels(tile)
        gid = (py.astype(np.uint64) * np.uint64(w) + px.astype(np.uint64)) * np.uint64(PIXEL_STRIDE)
        n = state.count
        active = np.nonzero(~(state.converged | (n >= s.spp)))[0]
        npx = px.size
        while active.size and not (stop is not None and stop.is_set()):
            take = np.minimum(self.pass_size, s.spp - n[active])
            owner = np.repeat(active, take)
            within = np.arange(owner.size) - np.repeat(np.cumsum(take) - take, take)  # 0..take-1 per pixel
            pid = gid[owner] + (n[owner] + within).astype(np.uint64)  # sample indices continue from n
            L = np.empty((owner.size, 3), np.float32)
            extra = {k: np.empty((owner.size, AOV_CHANNELS[k]), np.float32) for k in self.aov_names}
            for b0 in range(0, owner.size, self.batch):
                sl = slice(b0, b0 + self.batch)
                L[sl], e = self.trace(px[owner[sl]], py[owner[sl]], pid[sl])
                for k in self.aov_names:
                    extra[k][sl] = e[k]
            x = illum(L).astype(np.float64)
            L64 = L.astype(np.float64)
            state.sum += np.stack([np.bincount(owner, L64[:, c], npx) for c in range(3)], axis=1)
            state.sum_illum += np.bincount(owner, x, npx)
            state.sum_illum_sq += np.bincount(owner, x * x, npx)
            for k, v in extra.items():
                state.aov_sums[k] += np.stack([np.bincount(owner, v[:, c].astype(np.float64), npx)
                                               for c in range(v.shape[1])], axis=1)
            n[active] += take
            if self.tol > 0:  # CS184's adaptive test (spec 5.1), after every pass
                nn = n[active].astype(np.float64)
                t1, t2 = state.sum_illum[active], state.sum_illum_sq[active]
                var = np.maximum(t2 - t1 ** 2 / nn, 0) / np.maximum(nn - 1, 1)
                state.converged[active] |= (nn > 1) & (1.96 * np.sqrt(var) / np.sqrt(nn) <= self.tol * (t1 / nn))
            if on_pass is not None:
                on_pass(state)
            active = active[~state.converged[active] & (n[active] < s.spp)]
        return state


def with_environment(scene: Scene, envmap) -> Scene:
    """`scene` with an environment-map light added (a path or an `EnvironmentMap`)."""
    from .scene.model import Light, LightKind

    env = envmap if isinstance(envmap, EnvironmentMap) else EnvironmentMap.load(envmap)
    light = Light(LightKind.ENVIRONMENT, np.zeros(3, np.float32), name=env.name, envmap=env)
    return scene.replace(lights=list(scene.lights) + [light])


def _start_film(s: RenderSettings, resume: Film | None) -> Film:
    w, h = s.resolution
    key = s.resume_key()
    if resume is None:
        film = Film(w, h)
    else:
        film = merge([resume])  # a copy: the caller's checkpoint stays as it was
        old = resume.meta.get("settings", {})
        for k, v in key.items():
            if k in old and old[k] != v:
                raise SceneError(f"checkpoint was rendered with {k} = {old[k]!r}, not {v!r}; resume needs the same settings")
        if (film.width, film.height) != (w, h):
            raise SceneError(f"checkpoint is {film.width}x{film.height}, not {w}x{h}")
    for a in s.aovs:
        if a != "spp":
            film.add_aov(a)
    film.meta = {"settings": key, "spp": s.spp, "aovs": list(s.aovs)}
    return film


def _first_hit_aovs(ctx, o: np.ndarray, d: np.ndarray, names: list[str]) -> dict[str, np.ndarray]:
    """Albedo (diffuse reflectance), shading normal and distance of the camera rays' first hits."""
    hits = ctx.accel.intersect(o, d, ctx.znear, ctx.zfar)
    out = {}
    if "albedo" in names:
        a = np.zeros((len(o), 3), np.float32)
        a[hits.hit] = ctx.scene.materials.reflectance[hits.material[hits.hit]]
        out["albedo"] = a
    if "normal" in names:
        out["normal"] = np.where(hits.hit[:, None], hits.ns, 0).astype(np.float32)
    if "depth" in names:
        out["depth"] = np.where(hits.hit, hits.t, 0).astype(np.float32)[:, None]
    return out


def save(result: RenderResult, path: str | os.PathLike, tonemap: str = "cs184", rate: bool | None = None) -> list[str]:
    """Write a render to `path` (format by extension; AOVs go into EXR files as extra channels)
    and, for adaptive renders, CS184's sample-rate image ``<name>_rate.png``. Returns the paths."""
    from .output import rate_path, write_image, write_rate_image

    p = os.fspath(path)
    extra = {k: crop(v, result.settings.region) for k, v in result.aovs.items()}
    written = [write_image(p, result.region_image, tonemap=tonemap, extra=extra or None)]
    if rate is None:
        rate = result.settings.adaptive_on
    if rate:
        written.append(write_rate_image(rate_path(p), result.counts, result.settings.spp))
    return written
