"""`RenderSettings`: every knob of a render, with one `validate` that names the offending value."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..camera import Camera
from ..checkpoint import RECORDED_LATER
from ..film import AOV_CHANNELS
from ..flags import estimator_fields, flag_of, recorded_keys
from ..integrators import INTEGRATORS
from ..integrators.common import check_sampler
from ..integrators.roulette import check_rr
from ..lights.environment import EnvironmentMap
from ..modes import get_mode
from ..replicates import REPLICATES
from ..sampling import LIGHT_STRIDE, PIXEL_STRIDE
from ..sobol import MAX_INDEX
from .parts import check_part, pass_size, sample_range

CAMERAS = ("cs184", "file", "fit", "course")
MAX_SPP = PIXEL_STRIDE  # a path id keeps the sample index below PIXEL_STRIDE
MAX_SEED = (1 << 32) - 1  # the Sobol' sampler hashes seed mod 2^32: larger seeds repeat smaller ones

# Settings that must match for a checkpoint to be resumed (spp, threads, batch may change), the
# flag of each (for messages) and the settings the integrators take: all read from one table.
RESUME_KEYS = recorded_keys()
FLAGS = {k: flag_of(k) for k in RESUME_KEYS}
ESTIMATOR_FIELDS = estimator_fields()


@dataclass
class RenderSettings:
    """All knobs of a render; CLI flags map one to one (see ``gi-render --help``).

    Pass them to `render` as keywords (``render(scene, spp=16, max_depth=5)``) or as a
    `RenderSettings` object. The numbers (spp, light samples, depth, threads, batch, seed,
    resolution) are checked when it is created; `validate` (which `render` calls) checks the
    rest -- combinations, files, memory -- and names the setting that is wrong.

    Attributes
    ----------
    spp : int, default 1
        ``-s``: camera rays per pixel; the maximum when adaptive sampling stops pixels early.
    light_samples : int, default 1
        ``-l``: shadow rays per area light at each shading point (CS184's ``ns_area_light``);
        with ``hemisphere`` the hemisphere sample count is ``light_samples`` x the light count.
    max_depth : int, default 1
        ``-m``: bounces; 0 renders emission only, 1 adds direct light.
    accumulate : bool, default True
        ``-o 1`` sums the light of bounces 0..m; ``-o 0`` (False) keeps only bounce m's.
    hemisphere : bool, default False
        ``-H``: uniform hemisphere sampling for direct light instead of light sampling.
    mode : {"cs184", "physical"}, default "cs184"
        CS184's estimator with its quirks, or the physically consistent one (README table).
    rr : float in (0, 1], "auto" or "cs184", default 0.7
        Russian roulette: a fixed continuation probability, the throughput-based rule, or the
        course's rule. Any choice leaves the expectation unchanged.
    mis : bool, default False
        Multiple importance sampling of lights and BSDFs (physical mode, light sampling only).
    forced_first_bounce : bool, default True
        CS184 always traces the bounce of the camera ray's hit when ``max_depth > 1`` (spec 5.5);
        False (``--roulette-first-bounce``) plays Russian roulette there too. Either is unbiased.
    resolution : (int, int), default (800, 600)
        ``-r W H`` in pixels.
    seed : int, default 0
        Random seed; the same seed and settings give the same bits on any thread count.
    sampler : {"sobol", "independent"}, default "sobol"
        ``--sampler``: Owen-scrambled padded Sobol' points (randomized quasi-Monte Carlo:
        unbiased, stratified per pixel; `gi_pathtracer.sobol`), or independent uniform numbers
        (`gi_pathtracer.sampling.Sampler`, the course renderer's kind).
    threads : int, default 0
        ``-t``: worker threads; 0 uses every usable core.
    integrator : "wavefront", "recursive" or an integrator class, default "wavefront"
        The vectorized wavefront, or the readable recursive reference (small images).
    camera : "cs184", "fit", "course", "file" or Camera, default "cs184"
        CS184's framing (a smaller ``-r`` crops the 800 x 600 view), the same placement with the
        whole framing at any ``-r``, CS184's 480 x 360 view (the write-up's) scaled to any ``-r``,
        the scene's camera as written, or a `Camera` of your own
        (e.g. `Camera.look_at`; its size must equal ``resolution``).
    camera_settings : str, optional
        ``-c``: a CS184 camera settings file (only with ``camera="cs184"``).
    lens_radius : float, default 0
        ``-b``: thin-lens aperture radius in scene units; 0 is a pinhole.
    focal_distance : float, default 4.7
        ``-d``: distance of the plane in focus, in scene units along the view axis.
    region : (x, y, dx, dy), optional
        ``-p``: render only this cell, in pixels, ``y`` counted from the bottom row.
    adaptive : (int, float), default (32, 0.05)
        ``-a BATCH TOL``: CS184's adaptive sampling, testing each pixel every ``BATCH`` samples
        for a 95 % confidence half-width below ``TOL`` x its mean illuminance; ``TOL`` 0 or a
        ``BATCH`` above ``spp`` turns it off. Under the Sobol' sampler the half-width comes from
        8 independent replicates per pixel (Student's t, 7 degrees of freedom; the test waits
        for equal replicate counts), with the independent sampler from CS184's per-sample variance.
    batch : int, default 0
        Camera paths per wavefront batch (memory, not results); 0 picks about 2^20 rays.
    aovs : str or sequence of str, default ()
        Extra outputs: any of "albedo", "normal", "depth", "coverage", "spp", "stderr" (see
        `driver.aovs` for their definitions and units); "depth,normal" works too.
    part : (int, int), optional
        ``--part I/N``: render only the I-th of N contiguous ranges of each pixel's sample
        indices (cut at passes of ``-a``'s BATCH; adaptive sampling off). The parts of one seed
        `merge` into the film of one render of all ``spp``, bit for bit (`driver.parts`).
    envmap : str or EnvironmentMap, optional
        ``-e``: a lat-long OpenEXR/HDR map of radiance at infinity (+Y up; the convention in docs/api.md).
    checkpoint : str, optional
        ``.npz`` path where the film is saved every ``checkpoint_every`` seconds and at the end.
    checkpoint_every : float, default 60
        Seconds between checkpoints.
    """

    spp: int = 1  # -s: camera rays per pixel (the maximum when adaptive stopping triggers)
    light_samples: int = 1  # -l
    max_depth: int = 1  # -m
    accumulate: bool = True  # -o 1 (True) sums bounces 0..m; -o 0 keeps only bounce m
    hemisphere: bool = False  # -H
    mode: str = "cs184"  # or "physical"
    rr: float | str = 0.7  # continuation probability, "auto" or "cs184"
    mis: bool = False  # multiple importance sampling (physical mode, light sampling)
    forced_first_bounce: bool = True  # CS184 traces the camera hit's bounce without roulette
    resolution: tuple[int, int] = (800, 600)  # -r W H
    seed: int = 0
    sampler: str = "sobol"  # or "independent" (--sampler)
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
    part: tuple[int, int] | None = None  # --part I/N: the I-th of N sample ranges (`driver.parts`)
    envmap: str | EnvironmentMap | None = None  # -e: an environment map (path or loaded map)
    checkpoint: str | None = None  # write the film here periodically and at the end
    checkpoint_every: float = 60.0  # seconds between checkpoints

    def __post_init__(self) -> None:
        self._check_numbers()

    def _check_numbers(self) -> None:
        """The checks that need no other setting (run on creation and by `validate`)."""
        need_int("spp (-s)", self.spp, 1, MAX_SPP)
        need_int("light samples (-l)", self.light_samples, 1, LIGHT_STRIDE - 1)
        need_int("max depth (-m)", self.max_depth, 0, 10000)
        need_int("threads (-t)", self.threads, 0, 4096)
        need_int("batch", self.batch, 0)
        need_int("seed", self.seed, 0, MAX_SEED)  # the samplers key on 32 bits: 2^32 would be seed 0
        if not (isinstance(self.resolution, (tuple, list, np.ndarray)) and len(self.resolution) == 2):
            raise ValueError(f"resolution (-r) must be (width, height), got {self.resolution!r}")
        need_int("width (-r)", self.resolution[0], 1, 65536)
        need_int("height (-r)", self.resolution[1], 1, 65536)

    def validate(self) -> RenderSettings:
        """Check every value; raises `ValueError` naming the offending setting."""
        self._check_numbers()
        if (
            check_sampler(self.sampler) == "sobol"
            and self.spp * (1 << (self.light_samples - 1).bit_length()) > MAX_INDEX
        ):
            raise ValueError(
                f"--sampler sobol needs spp x l (l rounded up to a power of 2) <= 2^32, got -s {self.spp} "
                f"-l {self.light_samples}"
            )
        w, h = self.resolution
        get_mode(self.mode)
        self.rr = check_rr(self.rr)
        if self.mis and (get_mode(self.mode).name != "physical" or self.hemisphere):
            raise ValueError(
                "--mis needs --physical and light sampling (not -H): in cs184 mode the lamp that rays "
                "hit is not the light that is sampled"
            )
        if not isinstance(self.forced_first_bounce, (bool, np.bool_)):
            raise ValueError(f"forced_first_bounce must be True or False, got {self.forced_first_bounce!r}")
        integrator_class(self.integrator)
        self._validate_camera(w, h)
        b, tol = self.adaptive
        need_int("adaptive batch (-a)", b, 1)
        if not (math.isfinite(tol) and tol >= 0):
            raise ValueError(f"adaptive tolerance (-a) must be >= 0, got {tol!r}")
        self.part = check_part(self.part, self.spp, self.pass_size, self.adaptive_on)
        passes = self.kept_passes
        need, have = film_bytes(w, h, len(self.aovs), passes), physical_memory()
        if have and need > 0.8 * have:
            raise ValueError(
                f"a {w}x{h} render needs about {need / 2**30:.1f} GiB for its film and images, more than "
                f"80% of this machine's {have / 2**30:.1f} GiB; use a smaller -r (or -p regions)"
                + (f", or fewer than {passes} passes per --part (a larger -a BATCH)" if passes else "")
            )
        if self.region is not None:
            x, y, dx, dy = self.region
            for name, v in (("x", x), ("y", y)):
                need_int(f"region {name} (-p)", v, 0)
            for name, v in (("dx", dx), ("dy", dy)):
                need_int(f"region {name} (-p)", v, 1)
            if x + dx > w or y + dy > h:
                raise ValueError(f"region (-p) {x} {y} {dx} {dy} does not fit in the {w}x{h} frame")
        if isinstance(self.aovs, str):  # "depth" or "albedo,normal": names, not letters
            self.aovs = tuple(a for a in self.aovs.replace(",", " ").split())
        self.aovs = tuple(dict.fromkeys(self.aovs))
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
            if (self.lens_radius, self.focal_distance) != (0.0, 4.7):
                raise ValueError(
                    "lens_radius/focal_distance (-b/-d) do not apply to a Camera object: give them to "
                    "Camera.look_at(..., lens_radius=..., focal_distance=...)"
                )
            if (self.camera.width, self.camera.height) != (w, h):
                raise ValueError(
                    f"the camera is {self.camera.width}x{self.camera.height} but the resolution is {w}x{h}"
                )
        elif self.camera not in CAMERAS:
            raise ValueError(f"camera must be one of {', '.join(CAMERAS)} or a Camera, got {self.camera!r}")
        if self.camera_settings is not None and self.camera != "cs184":
            what = "a Camera object" if isinstance(self.camera, Camera) else f"--camera {self.camera}"
            raise ValueError(f"-c {self.camera_settings} and {what} both give the camera: use one of them")
        if not (math.isfinite(self.lens_radius) and self.lens_radius >= 0):
            raise ValueError(f"lens radius (-b) must be >= 0, got {self.lens_radius!r}")
        if not (math.isfinite(self.focal_distance) and self.focal_distance > 0):
            raise ValueError(f"focal distance (-d) must be > 0, got {self.focal_distance!r}")

    @property
    def replicates(self) -> int:
        """Independent replicates per pixel (`gi_pathtracer.replicates`) in runs that need a
        standard error: the ``stderr`` AOV, or adaptive sampling under the Sobol' sampler (whose
        samples of a pixel are not independent); 0 otherwise (one sequence per pixel)."""
        needs = "stderr" in self.aovs or (self.adaptive_on and self.sampler == "sobol")
        return REPLICATES if needs else 0

    @property
    def pass_size(self) -> int:
        """Samples per pixel per pass (``-a``'s BATCH, at most spp when adaptive sampling is off)."""
        return pass_size(self.spp, self.adaptive, self.adaptive_on)

    @property
    def sample_range(self) -> tuple[int, int]:
        """The sample indices [start, end) this run takes: (0, spp), or its ``part``'s range."""
        return sample_range(self.spp, self.pass_size, self.part)

    @property
    def kept_passes(self) -> int:
        """Passes whose sums the film keeps: a part past sample 0 keeps each (`driver.parts`)."""
        start, end = self.sample_range
        return math.ceil((end - start) / self.pass_size) if start > 0 else 0

    @property
    def adaptive_on(self) -> bool:
        """CS184's adaptive stopping runs (a tolerance > 0 and a batch no larger than spp)."""
        b, tol = self.adaptive
        return tol > 0 and b <= self.spp

    def estimator_settings(self) -> dict:
        """The settings the integrators' `Context` takes, by their one name."""
        return {k: getattr(self, k) for k in ESTIMATOR_FIELDS}

    def resume_key(self) -> dict:
        """The settings a checkpoint records (JSON-friendly): every one that changes the
        estimator, with files (environment map, camera settings) by path and content digest."""
        out = {}
        for k in RESUME_KEYS:
            if k.endswith("_digest"):
                continue
            v = getattr(self, k)
            if k == "envmap" and v is not None:
                out["envmap_digest"] = _digest(v if isinstance(v, str) else v.name, v)
                v = os.path.abspath(v if isinstance(v, str) else v.name)
            elif k == "camera_settings" and v is not None:
                out["camera_settings_digest"] = _digest(v)
                v = os.path.abspath(v)
            elif k == "integrator" and isinstance(v, type):
                v = f"{v.__module__}.{v.__qualname__}"
            elif k == "camera" and isinstance(v, Camera):
                v = {f: np.asarray(getattr(v, f)).tolist() for f in Camera.__dataclass_fields__}
            out[k] = list(v) if isinstance(v, tuple) else v
        return out

    @classmethod
    def from_checkpoint(cls, source, **changes) -> RenderSettings:
        """The settings a checkpoint was rendered with, to resume it (``--resume``).

        Parameters
        ----------
        source : Film or str
            A loaded checkpoint (`Film.load`) or its path.
        **changes
            Settings that do not change the estimator: ``spp`` (at least the checkpoint's),
            ``threads``, ``batch``, ``checkpoint``, ``checkpoint_every``. Default spp: the
            checkpoint's own (finishing an interrupted render).

        Raises
        ------
        ValueError
            A change to a setting the checkpoint fixes, or an spp below its own.
        """
        from ..film import Film

        film = source if isinstance(source, Film) else Film.load(source)
        meta = film.meta.get("settings", {})
        fixed = sorted(set(changes) & set(RESUME_KEYS))
        if fixed:
            flags = ", ".join(f"{k} ({FLAGS[k]})" for k in fixed)
            raise ValueError(f"a checkpoint fixes {flags}: they cannot change on resume")
        spp = changes.pop("spp", film.meta.get("spp", 1))
        if spp < film.meta.get("spp", 1):
            raise ValueError(
                f"-s {spp} is below the checkpoint's -s {film.meta.get('spp')}: a resume may only raise -s"
            )
        values = {k: v for k, v in meta.items() if k in RESUME_KEYS and not k.endswith("_digest")}
        values = {**RECORDED_LATER, **values}  # an older checkpoint: the sampler it was rendered with
        if values.get("part") and spp != film.meta.get("spp", spp):
            raise ValueError(f"-s {spp}: a part's -s is fixed (it sets its samples), -s {film.meta['spp']}")
        for k in ("resolution", "region", "adaptive", "aovs", "part"):
            if values.get(k) is not None:
                values[k] = tuple(values[k])
        if isinstance(values.get("camera"), dict):
            cam = values["camera"]
            values["camera"] = Camera(
                **{k: np.asarray(v) if isinstance(v, list) else v for k, v in cam.items()}
            )
        if isinstance(values.get("integrator"), str) and "." in values["integrator"]:
            raise ValueError(
                f"the checkpoint was rendered with the integrator class {values['integrator']}: "
                "pass that class as integrator= in Python"
            )
        return cls(**values, spp=spp, **changes).validate()


def _digest(path: str, envmap=None) -> str:
    """A short content digest of a settings file (or of an in-memory environment map's pixels)."""
    import hashlib

    h = hashlib.sha256()
    if os.path.isfile(path):
        with open(path, "rb") as fh:
            h.update(fh.read())
    elif envmap is not None and not isinstance(envmap, str):
        h.update(np.ascontiguousarray(envmap.image).tobytes())
    return h.hexdigest()[:16]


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


def film_bytes(width: int, height: int, n_aovs: int = 0, passes: int = 0) -> int:
    """Memory a render of this size needs besides its batches: the film's float64 sums, counts and
    flags (49 B/pixel), AOV sums (24 B each), a --part's pass sums (40 B, and 24 per AOV, per
    pass) and the images made at the end (about 60 B/pixel)."""
    return width * height * (49 + 24 * n_aovs + passes * (40 + 24 * n_aovs) + 60)


def physical_memory() -> int:
    """Bytes of RAM on this machine (0 if the OS does not say)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 0
