"""`RenderSettings`: every knob of a render, with one `validate` that names the offending value."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..camera import Camera
from ..film import AOV_CHANNELS
from ..integrators import INTEGRATORS
from ..integrators.common import check_rr
from ..lights.environment import EnvironmentMap
from ..modes import get_mode
from ..sampling import LIGHT_STRIDE, PIXEL_STRIDE

MAX_SPP = PIXEL_STRIDE  # a path id keeps the sample index below PIXEL_STRIDE

# Settings that must match for a checkpoint to be resumed (spp, threads, batch may change).
RESUME_KEYS = (
    "resolution",
    "max_depth",
    "light_samples",
    "accumulate",
    "hemisphere",
    "mode",
    "rr",
    "mis",
    "seed",
    "integrator",
    "lens_radius",
    "focal_distance",
    "region",
    "adaptive",
    "aovs",
    "envmap",
)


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
    integrator: str | type = "wavefront"  # "recursive", or an integrator class (e.g. a subclass)
    camera: str | Camera = "cs184"  # CS184 framing, "file" (literal COLLADA camera) or a Camera
    camera_settings: str | None = None  # -c file
    lens_radius: float = 0.0  # -b
    focal_distance: float = 4.7  # -d
    region: tuple[int, int, int, int] | None = None  # -p X Y DX DY (Y from the bottom)
    adaptive: tuple[int, float] = (32, 0.05)  # -a BATCH TOL; TOL 0 or BATCH > spp turns it off
    batch: int = 0  # camera paths per wavefront batch; 0 = auto (`tiles.auto_batch`)
    aovs: tuple[str, ...] = ()  # any of "albedo", "normal", "depth", "spp"
    envmap: str | EnvironmentMap | None = None  # -e: an environment map (path or loaded map)
    checkpoint: str | None = None  # write the film here periodically and at the end
    checkpoint_every: float = 60.0  # seconds between checkpoints

    def validate(self) -> RenderSettings:
        """Check every value; raises `ValueError` naming the offending setting."""
        need_int("spp (-s)", self.spp, 1, MAX_SPP)
        need_int("light samples (-l)", self.light_samples, 1, LIGHT_STRIDE - 1)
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
            raise ValueError(
                "--mis needs --physical and light sampling (not -H): in cs184 mode the lamp that rays "
                "hit is not the light that is sampled"
            )
        integrator_class(self.integrator)
        self._validate_camera(w, h)
        b, tol = self.adaptive
        need_int("adaptive batch (-a)", b, 1)
        if not (math.isfinite(tol) and tol >= 0):
            raise ValueError(f"adaptive tolerance (-a) must be >= 0, got {tol!r}")
        need, have = film_bytes(w, h, len(self.aovs)), physical_memory()
        if have and need > 0.8 * have:
            raise ValueError(
                f"a {w}x{h} render needs about {need / 2**30:.1f} GiB for its film and images, more than "
                f"80% of this machine's {have / 2**30:.1f} GiB; use a smaller -r (or -p regions)"
            )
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

    def _validate_camera(self, w: int, h: int) -> None:
        if isinstance(self.camera, Camera):
            if (self.camera.width, self.camera.height) != (w, h):
                raise ValueError(
                    f"the camera is {self.camera.width}x{self.camera.height} but the resolution is {w}x{h}"
                )
        elif self.camera not in ("cs184", "file"):
            raise ValueError(f"camera must be 'cs184', 'file' or a Camera, got {self.camera!r}")
        if not (math.isfinite(self.lens_radius) and self.lens_radius >= 0):
            raise ValueError(f"lens radius (-b) must be >= 0, got {self.lens_radius!r}")
        if not (math.isfinite(self.focal_distance) and self.focal_distance > 0):
            raise ValueError(f"focal distance (-d) must be > 0, got {self.focal_distance!r}")

    @property
    def adaptive_on(self) -> bool:
        """CS184's adaptive stopping runs (a tolerance > 0 and a batch no larger than spp)."""
        b, tol = self.adaptive
        return tol > 0 and b <= self.spp

    def resume_key(self) -> dict:
        """The settings a checkpoint records (JSON-friendly)."""
        out = {}
        for k in RESUME_KEYS:
            v = getattr(self, k)
            if k == "envmap" and v is not None and not isinstance(v, str):
                v = v.name
            if k == "integrator" and isinstance(v, type):
                v = f"{v.__module__}.{v.__qualname__}"
            out[k] = list(v) if isinstance(v, tuple) else v
        return out


def integrator_class(integrator: str | type) -> type:
    """The integrator class a setting names: a key of `INTEGRATORS` or a subclass of one of
    them (how `gi_pathtracer.check.mistakes` renders its variants)."""
    if isinstance(integrator, type) and issubclass(integrator, tuple(INTEGRATORS.values())):
        return integrator
    if isinstance(integrator, str) and integrator in INTEGRATORS:
        return INTEGRATORS[integrator]
    raise ValueError(
        f"integrator must be one of {', '.join(INTEGRATORS)} or a subclass of their classes, "
        f"got {integrator!r}"
    )


def need_int(name: str, v, lo: int, hi: int | None = None) -> None:
    """Raise `ValueError` unless `v` is an integer (not a bool) in [lo, hi]."""
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo or (hi is not None and v > hi):
        rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ValueError(f"{name} must be an integer {rng}, got {v!r}")


def film_bytes(width: int, height: int, n_aovs: int = 0) -> int:
    """Memory a render of this size needs besides its batches: the film's float64 sums, counts and
    flags (49 B/pixel), AOV sums (24 B each) and the images made at the end (about 60 B/pixel)."""
    return width * height * (49 + 24 * n_aovs + 60)


def physical_memory() -> int:
    """Bytes of RAM on this machine (0 if the OS does not say)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 0
