"""What a check compares against, rendered once per scene and settings and then cached.

* the **reference**: the student's settings in cs184 mode (their -s, -l, -m, -o, -H, -a ...), a
  full-resolution image whose per-pixel noise enters the residuals;
* two renders with *another seed* that name the regions (so that which pixels count as, say,
  bright does not depend on the reference's own noise, which would bias the test there): the
  whole image and its direct light (light of exactly one bounce), at the catalogue's settings;
* the **catalogue**: for each applicable mistake, the block means of its variant's image minus
  the correct estimator's, both rendered with the same random numbers (so that what differs is
  the mistake, not the noise) at `catalogue_spp` samples per pixel without adaptive stopping.

The cache lives in ``$XDG_CACHE_HOME/gi_pathtracer/check`` (``~/.cache/...``), one ``.npz`` per
key: the scene's content hash, every setting that changes the expectation, the files ``-e`` and
``-c`` name (by content), `CACHE_VERSION` and `code_fingerprint` (the source of the code that
renders references and mistakes: an edited variant never meets its old cached change).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import time
import warnings
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from ..driver.result import RenderResult, crop
from ..driver.settings import RenderSettings
from ..errors import SceneWarning
from ..output import atomic_path
from ..renderer import render
from ..scene.model import Scene
from .combine import combined
from .compare import CLIP, block_labels, block_size
from .mistakes import applicable, integrator_of

CACHE_VERSION = 6  # 6: the reference's adaptive outcome (Part 5's loop-counter slip)
#: The seed of the references (any seed would do; a student's own seed is never ours).
REFERENCE_SEED = 184_2023


def cache_dir() -> str:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "gi_pathtracer", "check")


def catalogue_spp(s: RenderSettings) -> int:
    """Samples per pixel of the catalogue's renders: an eighth of the student's, 4 to 16."""
    return int(min(16, max(4, s.spp // 8)))


def _file_digest(path) -> str:
    if not isinstance(path, str):
        return repr(path)
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


@functools.cache
def code_fingerprint() -> str:
    """A hash of the source files whose code decides the cached images: the integrators, the
    mistakes and their variants (so a cache never outlives a change to them, released or not)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    h = hashlib.sha256()
    for sub in ("integrators", "check"):
        for name in sorted(os.listdir(os.path.join(root, sub))):
            if name.endswith(".py"):
                with open(os.path.join(root, sub, name), "rb") as fh:
                    h.update(name.encode() + b"\0" + fh.read())
    return h.hexdigest()[:16]


def cache_key(scene: Scene, s: RenderSettings) -> str:
    fields = {k: v for k, v in s.resume_key().items() if k not in ("envmap",)}
    fields["camera_settings"] = _file_digest(s.camera_settings) if s.camera_settings else None
    fields["envmap"] = _file_digest(s.envmap) if s.envmap else None
    fields["camera"] = s.camera if isinstance(s.camera, str) else repr(s.camera)
    key = {"v": CACHE_VERSION, "code": code_fingerprint(), "scene": scene.content_hash(), "settings": fields}
    if scene.course_doubles is not None:  # no render reads them, but a catalogue entry does (`lamp`)
        key["doubles"] = hashlib.sha256(
            np.ascontiguousarray(scene.course_doubles.vertices, np.float64).tobytes()
            + repr(
                [None if f is None else [a.tolist() for a in f] for f in scene.course_doubles.light_frames]
            ).encode()
        ).hexdigest()
    text = json.dumps(key, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


@dataclass
class Reference:
    image: np.ndarray  # (H, W, 3) float32: the reference render (region only with -p)
    total: np.ndarray  # (H, W, 3) float32: an independent render at the catalogue's settings
    direct: np.ndarray  # (H, W, 3) float32: its light of exactly one bounce
    counts: np.ndarray  # (H, W) int32: the reference's samples per pixel
    # mistake name -> {"clipped" | "linear": (delta_b, var_delta_b), "white": (near_white_b, None)}
    deltas: dict
    seconds: float  # rendering time when it was made
    cached: bool = False  # read from the cache
    has_catalogue: bool = False
    path: str | None = None  # its cache file (None: not cached)
    #: (H, W) bool: the pixels whose adaptive test passed (at their last sample too)
    converged: np.ndarray | None = None

    def save(self) -> None:
        if self.path is not None:
            _save(self.path, self)


def _settings_for(s: RenderSettings, **changes) -> RenderSettings:
    return dataclasses.replace(s, checkpoint=None, aovs=(), **changes)


def _delta_blocks(v: np.ndarray, c: np.ndarray, clip: bool) -> tuple[np.ndarray, np.ndarray]:
    """Block means of the variant-minus-correct luminance and the variance of those means."""
    from .compare import luminance

    if clip:
        v, c = np.minimum(v, CLIP), np.minimum(c, CLIP)
    d = luminance(v) - luminance(c)
    h, w = d.shape
    labels, shape = block_labels(w, h, block_size(w, h))
    nb = shape[0] * shape[1]
    n = np.bincount(labels.ravel(), minlength=nb).astype(np.float64)
    s1 = np.bincount(labels.ravel(), d.ravel(), minlength=nb)
    s2 = np.bincount(labels.ravel(), (d * d).ravel(), minlength=nb)
    mean = s1 / n
    var = np.maximum(s2 / n - mean * mean, 0) * n / np.maximum(n - 1, 1) / n
    return mean, var


def _near_white(img: np.ndarray) -> np.ndarray:
    """Blocks whose mean (brightest channel) is at least half of PNG white: there clipping
    changes the expectation, not only the noise."""
    h, w = img.shape[:2]
    labels, shape = block_labels(w, h, block_size(w, h))
    nb = shape[0] * shape[1]
    n = np.bincount(labels.ravel(), minlength=nb)
    return np.bincount(labels.ravel(), img.max(axis=-1).ravel(), minlength=nb) / n >= 0.5 * CLIP


def build(scene: Scene, s: RenderSettings, progress=None, use_cache: bool = True) -> Reference:
    """The reference and the region renders for `scene` under the student's settings `s` (validated
    `RenderSettings`), from the cache when it has them. The catalogue comes later, and only
    when needed (`add_catalogue`)."""
    path = os.path.join(cache_dir(), cache_key(scene, s) + ".npz")
    if use_cache and os.path.exists(path):
        try:
            return _load(path)
        except (OSError, ValueError, KeyError):
            pass  # a damaged cache entry is rebuilt
    start = time.monotonic()
    _report(progress, "reference")
    first = render(scene, _settings_for(s))
    image = first.region_image
    counts = crop(first.counts, s.region).astype(np.int32)
    converged = crop(first.film.converged, s.region).astype(bool)
    _report(progress, "regions")
    cat = _catalogue_settings(s)
    total = render(scene, cat).region_image
    direct = render(scene, _settings_for(cat, max_depth=1, accumulate=False)).region_image
    ref = Reference(
        image,
        total,
        direct,
        counts,
        {},
        time.monotonic() - start,
        path=path if use_cache else None,
        converged=converged,
    )
    ref.save()
    return ref


def add_catalogue(ref: Reference, scene: Scene, s: RenderSettings, progress=None) -> None:
    """Render the catalogue of `ref` (the mistakes that apply to `s`), unless it has one."""
    if ref.has_catalogue:
        return
    start = time.monotonic()
    for m in applicable(s, len(scene.lights)):
        _report(progress, f"catalogue: {m.name}")
        ref.deltas[m.name] = _mistake_delta(ref, scene, s, m)
    ref.has_catalogue = True
    ref.seconds += time.monotonic() - start
    ref.save()


def add_combination(ref: Reference, scene: Scene, s: RenderSettings, mistakes, progress=None) -> str | None:
    """The expected change of several mistakes made at once (`mistakes.combined`: their
    overrides together, rendered, not added), stored in `ref` under their joined name; None
    when they cannot be made together (they change the same term)."""
    m = combined(mistakes)
    if m is None:
        return None
    if m.name not in ref.deltas:
        start = time.monotonic()
        _report(progress, f"combination: {m.name}")
        ref.deltas[m.name] = _mistake_delta(ref, scene, s, m)
        ref.seconds += time.monotonic() - start
        ref.save()
    return m.name


def _mistake_delta(ref: Reference, scene: Scene, s: RenderSettings, m) -> dict:
    """A mistake's expected change of each block: its variant's render at the catalogue's
    settings minus the correct estimator's (the reference's `total`, same settings and seed)."""
    if m.pixel_value is not None and m.terms is None:  # a slip of the pixel loop: applied to the reference
        v, base = _pixel_loop(m.pixel_value, ref.image, ref, s), ref.image
    else:
        cs = _catalogue_settings(s)
        base = ref.total
        if m.samples > 1:  # more samples of both estimators (the same random numbers again)
            cs = dataclasses.replace(cs, spp=cs.spp * m.samples)
            base = _quiet_render(scene, cs).region_image
        ms = _settings_for(cs, integrator=integrator_of(m))
        if {"light-samples-not-averaged", "light-samples-over-n-plus-1"} & set(m.name.split("+")):
            ms = dataclasses.replace(ms, light_samples=s.light_samples)  # its error grows with -l
        result = _quiet_render(scene, ms)
        v = result.region_image
        if m.pixel_value is not None:  # with the estimator's slips: the rule as the reference's pixels ran
            v = _pixel_loop(m.pixel_value, v, ref, s)
    return {
        "clipped": _delta_blocks(v, base, True),
        "linear": _delta_blocks(v, base, False),
        "white": (_near_white(v) | _near_white(base), None),
    }


def _pixel_loop(rule, image: np.ndarray, ref: Reference, s: RenderSettings) -> np.ndarray:
    """A pixel-loop slip's `rule` applied to `image` with the counts and the adaptive test's
    outcome of the reference's pixels (the student's settings), not of the catalogue's render,
    whose pixels all take its few samples."""
    film = SimpleNamespace(converged=ref.converged)  # the rules read the film's `converged` only
    return rule(RenderResult(image, ref.counts, dataclasses.replace(s, region=None), film=film))


def _quiet_render(scene: Scene, s: RenderSettings) -> RenderResult:
    with warnings.catch_warnings():  # a variant may well render black: that is its change
        warnings.simplefilter("ignore", SceneWarning)
        return render(scene, s)


def _catalogue_settings(s: RenderSettings) -> RenderSettings:
    # one light sample: no mistake's expectation depends on -l but the one that is given it;
    # another seed than the reference's: independent of its noise
    return _settings_for(s, spp=catalogue_spp(s), adaptive=(1, 0.0), light_samples=1, seed=s.seed + 1)


def _report(progress, what: str) -> None:
    if progress is not None:
        progress(what)


def _save(path: str, ref: Reference) -> None:
    os.makedirs(os.path.dirname(path), exist_ok=True)
    arrays = {
        "image": ref.image,
        "total": ref.total,
        "direct": ref.direct,
        "counts": ref.counts,
        "converged": ref.converged,
        "seconds": np.float64(ref.seconds),
        "has_catalogue": np.bool_(ref.has_catalogue),
    }
    for name, kinds in ref.deltas.items():
        for kind, (mean, var) in kinds.items():
            arrays[f"delta/{name}/{kind}/mean"] = mean
            arrays[f"delta/{name}/{kind}/var"] = np.zeros(0) if var is None else var
    try:
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, **arrays)
    except OSError:
        pass  # an unwritable cache only costs time


def _load(path: str) -> Reference:
    with np.load(path) as z:
        deltas: dict = {}
        for k in z.files:
            if k.startswith("delta/") and k.endswith("/mean"):
                _, name, kind, _ = k.split("/")
                deltas.setdefault(name, {})[kind] = (z[k], z[k[: -len("mean")] + "var"])
        return Reference(
            z["image"],
            z["total"],
            z["direct"],
            z["counts"],
            deltas,
            float(z["seconds"]),
            cached=True,
            has_catalogue=bool(z["has_catalogue"]),
            path=path,
            converged=z["converged"],
        )
