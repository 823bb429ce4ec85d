"""Tiles and sample passes: how a frame is cut up and how one tile takes its samples.

The frame (or the ``region``) is cut into tiles; one worker (thread or Dask process) owns a tile
and renders it in passes of ``adaptive[0]`` samples per pixel, each pass in wavefront batches of
at most ``batch`` camera paths. Tiles are sized so that a pass fills about one batch
(`tile_shape`), and the batch so that a bounce traces about 2^20 rays (`auto_batch`): NumPy's
per-call overhead, which holds the GIL, is then small next to the work of each call, so threads
scale. A path's random numbers are keyed by its pixel and sample index (`sampling.path_ids`),
and each pass is reduced per pixel in a fixed order, so the image is bit-identical for any thread
count, batch size, tiling or backend, and a run resumed from a checkpoint continues exactly where
it stopped. Memory is the film (a few arrays of the image size) plus one batch.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass

import numpy as np

from .. import kernels, replicates
from ..camera import Camera
from ..film import AOV_CHANNELS, Film
from ..integrators import Context, make_context
from ..lights.environment import EnvironmentMap
from ..modes import get_mode
from ..sampling import Purpose, illum, path_ids, stream_key
from ..scene.model import Light, LightKind, Scene
from .aovs import first_hit_aovs, traced_aovs
from .parts import sum_array
from .settings import RenderSettings, integrator_class

TILE = 32  # the smallest tile side
MAX_TILE = 256
RAYS_PER_BATCH = 1 << 20  # auto batch: rays per bounce of one batch (measured: docs/benchmarks.md)


def blas_single_threaded():
    """A context in which BLAS (OpenBLAS, MKL) runs on one thread.

    The hot path uses small matrix products (row dots, the sphere test); we already run one tile
    per core, and BLAS's own thread pool on top oversubscribes the cores and spins. Measured on 2
    cores with the seed settings: 1 -> 2 tile threads went 102k -> 119k paths/s with BLAS's
    threads, 109k -> 187k paths/s with BLAS on one thread.
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


def auto_batch(ctx: Context) -> int:
    """Camera paths per batch such that one bounce traces about `RAYS_PER_BATCH` rays (a bounce
    ray plus each light's shadow rays per path), between 2^14 and 2^18 paths.

    Measured on the seed scene (2 threads): at ``-l 1`` 393k paths/s with 16k-path passes,
    971k with 262k-path batches; at ``-l 16`` batches past ~64k paths gain nothing but memory.
    """
    lights = ctx.lights
    if ctx.hemisphere:
        per_vertex = ctx.mode.hemisphere_sample_count(len(lights), ctx.light_samples)
    else:
        per_vertex = sum(
            lights.n_samples(i, ctx.light_samples) for i in range(len(lights)) if lights.emits(i)
        )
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


def make_camera(scene: Scene, s: RenderSettings) -> Camera:
    """The camera a render uses: given, from a ``-c`` file, the file's literal one, or CS184's framing."""
    w, h = s.resolution
    if isinstance(s.camera, Camera):
        return s.camera
    lens = dict(lens_radius=s.lens_radius, focal_distance=s.focal_distance)
    if s.camera_settings:
        return Camera.from_settings_file(s.camera_settings, w, h, **lens)
    if s.camera == "file":
        return Camera.literal(scene, w, h, **lens)
    if s.camera == "fit":
        return Camera.fit(scene, w, h, **lens)
    if s.camera == "course":
        return Camera.course(scene, w, h, **lens)
    return Camera.cs184(scene, w, h, **lens)


def with_environment(scene: Scene, envmap: str | EnvironmentMap) -> Scene:
    """`scene` with an environment-map light added (a path or an `EnvironmentMap`)."""
    env = envmap if isinstance(envmap, EnvironmentMap) else EnvironmentMap.load(envmap)
    light = Light(LightKind.ENVIRONMENT, np.zeros(3, np.float32), name=env.name, envmap=env)
    return scene.replace(lights=list(scene.lights) + [light])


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
    passes: dict | None = None  # a --part's pass sums by checkpoint name (`driver.parts`)

    @classmethod
    def from_film(cls, film: Film, py: np.ndarray, px: np.ndarray) -> TileState:
        return cls(
            film.sum[py, px].copy(),
            film.sum_illum[py, px].copy(),
            film.sum_illum_sq[py, px].copy(),
            film.count[py, px].copy(),
            film.converged[py, px].copy(),
            {k: v[py, px].copy() for k, v in film.aov_sums.items()},
            passes={k: v[:, py, px].copy() for k, v in film.passes.items()},
        )

    def to_film(self, film: Film, py: np.ndarray, px: np.ndarray) -> None:
        film.sum[py, px] = self.sum
        film.sum_illum[py, px] = self.sum_illum
        film.sum_illum_sq[py, px] = self.sum_illum_sq
        film.count[py, px] = self.count
        film.converged[py, px] = self.converged
        for k, v in self.aov_sums.items():
            film.aov_sums[k][py, px] = v
        for k, v in (self.passes or {}).items():
            film.passes[k][:, py, px] = v


def adaptive_converged(
    n: np.ndarray, sum_illum: np.ndarray, sum_illum_sq: np.ndarray, tol: float
) -> np.ndarray:
    """CS184's adaptive test (spec 5.1) for pixels with `n` samples: the 95 % confidence
    half-width of the mean illuminance is at most `tol` times the mean."""
    nn = n.astype(np.float64)
    var = np.maximum(sum_illum_sq - sum_illum**2 / nn, 0) / np.maximum(nn - 1, 1)
    return (nn > 1) & (1.96 * np.sqrt(var) / np.sqrt(nn) <= tol * (sum_illum / nn))


class TileRenderer:
    """Everything needed to render tiles of one render: camera, integrator, pass rules.

    Built once per process (a thread pool shares one; each Dask worker builds its own).
    """

    def __init__(self, scene: Scene, s: RenderSettings, workers: int | None = None) -> None:
        """`workers`: the threads that will share the tiles (None: unknown, as for Dask; every
        process that renders tiles of one render must pass the same, so that they agree on them)."""
        self.settings = s
        self.camera = make_camera(scene, s)  # framed on the scene as loaded, as CS184 frames it
        if s.envmap:
            scene = with_environment(scene, s.envmap)
        self.ctx = make_context(
            scene,
            get_mode(s.mode),
            seed=s.seed,
            sampler=s.sampler,
            replicates=s.replicates,
            znear=self.camera.znear,
            zfar=self.camera.zfar,
            **s.estimator_settings(),
        )
        self.integrator = integrator_class(s.integrator)(self.ctx)
        # the compiled kernels (the same bits) for a render large enough to repay loading them,
        # loaded here, before the render's clock starts
        if kernels.wants(s.resolution[0] * s.resolution[1] * s.spp * max(1, s.light_samples)):
            kernels.warm_up()
        self.pass_size, self.tol = s.pass_size, (s.adaptive[1] if s.adaptive_on else 0.0)
        self.start, end = s.sample_range  # sample indices [start, end): all, or a --part's
        self.span = end - self.start  # the samples each pixel takes
        self.batch = s.batch or auto_batch(self.ctx)
        w, h = s.resolution
        # Two tiles per thread keep threads evenly busy; more, on small frames at low spp, only
        # shrink the batches (160 x 120 at 4 spp, 2 threads: 0.37 s with 8 tiles, 0.17 s with 4).
        min_tiles = 2 * workers if workers else 8
        self.tile = tile_shape(s.region[2:] if s.region else (w, h), self.pass_size, self.batch, min_tiles)
        self.jitter_centre = s.spp == 1  # CS184 samples the pixel centre when -s 1
        self.aov_names = traced_aovs(s.aovs)
        self.replicates = s.replicates  # > 0: the film keeps replicate sums ("stderr")
        # Sobol' samples of a pixel are not independent: its adaptive test uses the replicates
        self.replicate_test = self.replicates > 0 and s.sampler == "sobol"
        self.discarded = 0
        self._lock = threading.Lock()

    def tiles(self) -> list[tuple[int, int, int, int]]:
        """Tiles (x, y, width, height) of `tile` shape covering the frame or the region."""
        w, h = self.settings.resolution
        x0, y0, dx, dy = self.settings.region if self.settings.region else (0, 0, w, h)
        tw, th = self.tile
        return [
            (tx, ty, min(tw, x0 + dx - tx), min(th, y0 + dy - ty))
            for ty in range(y0, y0 + dy, th)
            for tx in range(x0, x0 + dx, tw)
        ]

    @staticmethod
    def pixels(tile) -> tuple[np.ndarray, np.ndarray]:
        """Row and column (film rows from the bottom) of each pixel of a tile, flattened."""
        tx, ty, tw, th = tile
        py, px = np.mgrid[ty : ty + th, tx : tx + tw]
        return py.ravel(), px.ravel()

    def trace(self, px, py, pid):
        """Camera rays for the (pixel, sample) pairs and their radiance (and first-hit AOVs)."""
        ctx, camera = self.ctx, self.camera
        if self.jitter_centre:
            jitter = np.full((pid.size, 2), 0.5, np.float32)
        else:
            jitter = ctx.sampler.uniform(pid, stream_key(0, Purpose.PIXEL), 2)
        lens_u = ctx.sampler.uniform(pid, stream_key(0, Purpose.LENS), 2) if camera.lens_radius > 0 else None
        o, d = self.integrator.generate_camera_rays(camera, px, py, jitter, lens_u)
        first = {} if self.aov_names else None
        L = self.integrator.Li(o, d, pid, first_hit=first)
        bad = ~np.all(np.isfinite(L) & (L >= 0), axis=1)
        if np.any(bad):  # a guard of last resort: never let one sample poison a pixel's sum
            L[bad] = 0
            with self._lock:
                self.discarded += int(bad.sum())
        extra = (
            first_hit_aovs(ctx, o, d, self.aov_names, (first or {}).get("isect")) if self.aov_names else {}
        )
        return L, extra

    def is_complete(self, state: TileState) -> bool:
        """Every pixel of the tile has its spp samples or was stopped by adaptive sampling."""
        return bool(np.all(state.converged | (state.count >= self.span)))

    def render_tile(
        self, tile, state: TileState, stop: threading.Event | None = None, on_pass=None
    ) -> TileState:
        """Take samples for the tile's pixels, pass by pass, until each pixel has spp samples or
        converged (CS184's adaptive rule); `state` is updated in place and returned."""
        w, span, P = self.settings.resolution[0], self.span, self.pass_size
        py, px = self.pixels(tile)
        pixel = py.astype(np.uint64) * np.uint64(w) + px.astype(np.uint64)
        n = state.count
        active = np.nonzero(~(state.converged | (n >= span)))[0]
        npx = px.size
        while active.size and not (stop is not None and stop.is_set()):
            take = np.minimum(P, span - n[active])
            owner = np.repeat(active, take)
            within = np.arange(owner.size) - np.repeat(np.cumsum(take) - take, take)  # 0..take-1 per pixel
            index = self.start + n[owner] + within  # sample indices continue from n
            pid = path_ids(pixel[owner], index)
            L = np.empty((owner.size, 3), np.float32)
            extra = {k: np.empty((owner.size, AOV_CHANNELS[k]), np.float32) for k in self.aov_names}
            for b0 in range(0, owner.size, self.batch):
                sl = slice(b0, b0 + self.batch)
                L[sl], e = self.trace(px[owner[sl]], py[owner[sl]], pid[sl])
                for k in self.aov_names:
                    extra[k][sl] = e[k]
            rep = replicates.replicate_of(index, self.replicates) if self.replicates else None
            sums = pass_sums(owner, npx, L, extra, rep, self.replicates)
            add_pass(state, sums, active, n[active] // P)
            n[active] += take
            if self.tol > 0 and self.replicate_test:  # the replicates' t test (`replicates.converged`)
                rep_sums = state.aov_sums["stderr"][active]
                state.converged[active] |= replicates.converged(rep_sums, self.tol, self.replicates)
            elif self.tol > 0:  # CS184's adaptive test (spec 5.1), after every pass
                state.converged[active] |= adaptive_converged(
                    n[active], state.sum_illum[active], state.sum_illum_sq[active], self.tol
                )
            if on_pass is not None:
                on_pass(state)
            active = active[~state.converged[active] & (n[active] < span)]
        return state


def pass_sums(
    owner: np.ndarray, npx: int, L: np.ndarray, extra: dict, rep: np.ndarray | None = None, k: int = 0
) -> dict[str, np.ndarray]:
    """One pass's per-pixel sums (``owner`` is each sample's pixel), by checkpoint name: radiance,
    illuminance and its square, each AOV (``aov_<name>``), and with `rep` (each sample's replicate
    of `k`) the replicate sums (``aov_stderr``, `replicates.pass_sums`).

    `np.bincount` sums in sample order, always the same order for a given tile and pass, so the
    float64 sums are bit-reproducible.
    """
    x = illum(L).astype(np.float64)
    L64 = L.astype(np.float64)
    out = {
        "sum": np.stack([np.bincount(owner, L64[:, c], npx) for c in range(3)], axis=1),
        "sum_illum": np.bincount(owner, x, npx),
        "sum_illum_sq": np.bincount(owner, x * x, npx),
    }
    for name, v in extra.items():
        out[f"aov_{name}"] = np.stack(
            [np.bincount(owner, v[:, c].astype(np.float64), npx) for c in range(v.shape[1])], axis=1
        )
    if rep is not None:
        out["aov_stderr"] = replicates.pass_sums(owner, rep, L64, npx, k)
    return out


def add_pass(state: TileState, sums: dict[str, np.ndarray], active: np.ndarray, j: np.ndarray) -> None:
    """Add one pass's sums to the tile's running sums (``S = S + p``, the order a resume and a
    merge of parts repeat); a --part also keeps them as pass ``j`` of its `active` pixels."""
    for name, p in sums.items():
        total = sum_array(state, name)
        total += p
        if state.passes:
            state.passes[name][j, active] = p[active]


class TileTracker:
    """Progress reports and periodic checkpoints while tiles complete (threads or Dask)."""

    def __init__(self, film: Film, s: RenderSettings, n_tiles: int, progress=None) -> None:
        self.film, self.settings, self.n_tiles, self.progress = film, s, n_tiles, progress
        self.done = 0
        self.next_checkpoint = time.monotonic() + s.checkpoint_every
        if progress is not None:  # (0, total) at once: a one-tile render would report only at its end
            progress(0, n_tiles)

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
