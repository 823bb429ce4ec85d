"""The film: per-pixel sums of radiance, of illuminance and its square, sample counts, the
adaptive-sampling state and optional AOV sums. Checkpoints are these arrays in an ``.npz``.

Buffers are stored the way CS184 stores them, row 0 at the **bottom**; `image()` and friends
return top-row-first arrays like the files. Sums are float64, so merging runs (adding their sums
and counts) is exact up to float64 rounding, and a run resumed from a checkpoint continues the very
same sums.
"""

from __future__ import annotations

import json
import os
import threading
from dataclasses import dataclass, field

import numpy as np

from .errors import SceneError
from .output import atomic_path

AOV_CHANNELS = {"albedo": 3, "normal": 3, "depth": 1, "spp": 1}
CHECKPOINT_VERSION = 1


@dataclass
class Film:
    """Accumulated samples of a W x H frame (buffers row 0 = bottom)."""

    width: int
    height: int
    sum: np.ndarray = field(init=False)  # (H, W, 3) float64 radiance sums
    sum_illum: np.ndarray = field(init=False)  # (H, W) float64 sums of illuminance
    sum_illum_sq: np.ndarray = field(init=False)  # (H, W) float64 sums of squared illuminance
    count: np.ndarray = field(init=False)  # (H, W) int64 samples taken
    converged: np.ndarray = field(init=False)  # (H, W) bool: adaptive sampling stopped the pixel
    aov_sums: dict = field(default_factory=dict)  # name -> (H, W, C) float64 sums over samples
    meta: dict = field(default_factory=dict)  # settings the samples were taken with

    def __post_init__(self) -> None:
        h, w = self.height, self.width
        self.sum = np.zeros((h, w, 3), np.float64)
        self.sum_illum = np.zeros((h, w), np.float64)
        self.sum_illum_sq = np.zeros((h, w), np.float64)
        self.count = np.zeros((h, w), np.int64)
        self.converged = np.zeros((h, w), bool)
        self.lock = threading.Lock()

    def add_aov(self, name: str) -> None:
        if name not in AOV_CHANNELS:
            raise ValueError(f"unknown AOV '{name}' (choose from {', '.join(AOV_CHANNELS)})")
        if name != "spp" and name not in self.aov_sums:
            self.aov_sums[name] = np.zeros((self.height, self.width, AOV_CHANNELS[name]), np.float64)

    # -- results (top row first) -------------------------------------------------------------
    def image(self) -> np.ndarray:
        """(H, W, 3) float32 mean radiance; pixels without samples are 0."""
        n = self.count[..., None]
        mean = np.divide(self.sum, n, out=np.zeros((self.height, self.width, 3)), where=n > 0)
        return mean[::-1].astype(np.float32)

    def counts(self) -> np.ndarray:
        return self.count[::-1].astype(np.int32)

    def aovs(self) -> dict[str, np.ndarray]:
        out = {}
        n = self.count[..., None]
        for name, s in self.aov_sums.items():
            mean = np.divide(s, n, out=np.zeros_like(s), where=n > 0)[::-1].astype(np.float32)
            out[name] = mean[..., 0] if mean.shape[2] == 1 else mean
        if "spp" in self.meta.get("aovs", []):
            out["spp"] = self.counts().astype(np.float32)
        return out

    # -- combining ---------------------------------------------------------------------------
    def merge(self, other: Film) -> Film:
        """Add another film's samples (independent runs, e.g. different seeds): exact, weighted by
        sample counts. Both must have the same size and AOVs."""
        if (other.width, other.height) != (self.width, self.height):
            raise ValueError(
                f"cannot merge a {other.width}x{other.height} film into a {self.width}x{self.height} one"
            )
        if set(other.aov_sums) != set(self.aov_sums):
            raise ValueError("cannot merge films with different AOVs")
        self.sum += other.sum
        self.sum_illum += other.sum_illum
        self.sum_illum_sq += other.sum_illum_sq
        self.count += other.count
        self.converged &= other.converged
        for k in self.aov_sums:
            self.aov_sums[k] += other.aov_sums[k]
        return self

    # -- checkpoints -------------------------------------------------------------------------
    def save(self, path: str | os.PathLike) -> str:
        """Write the film to an ``.npz`` checkpoint atomically (temporary file + rename)."""
        p = os.fspath(path)
        folder = os.path.dirname(os.path.abspath(p))
        if not os.path.isdir(folder):
            raise SceneError(f"{p}: folder '{folder}' does not exist")
        with self.lock:
            arrays = dict(
                sum=self.sum.copy(),
                sum_illum=self.sum_illum.copy(),
                sum_illum_sq=self.sum_illum_sq.copy(),
                count=self.count.copy(),
                converged=self.converged.copy(),
                **{f"aov_{k}": v.copy() for k, v in self.aov_sums.items()},
            )
        meta = json.dumps({"version": CHECKPOINT_VERSION, **self.meta})
        with atomic_path(p) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, meta=np.array(meta), **arrays)
        return p

    @classmethod
    def load(cls, path: str | os.PathLike) -> Film:
        """Read a checkpoint written by `save`; raises `SceneError` for a missing or bad file."""
        p = os.fspath(path)
        try:
            with np.load(p, allow_pickle=False) as z:
                meta = json.loads(str(z["meta"]))
                h, w = z["count"].shape
                film = cls(int(w), int(h))
                film.sum[...] = z["sum"]
                film.sum_illum[...] = z["sum_illum"]
                film.sum_illum_sq[...] = z["sum_illum_sq"]
                film.count[...] = z["count"]
                film.converged[...] = z["converged"]
                for k in z.files:
                    if k.startswith("aov_"):
                        film.aov_sums[k[4:]] = np.array(z[k], np.float64)
        except FileNotFoundError:
            raise SceneError(f"{p}: no such checkpoint") from None
        except (OSError, ValueError, KeyError, json.JSONDecodeError) as e:
            raise SceneError(f"{p}: not a gi_pathtracer checkpoint ({type(e).__name__})") from None
        if meta.get("version") != CHECKPOINT_VERSION:
            raise SceneError(f"{p}: checkpoint version {meta.get('version')} is not {CHECKPOINT_VERSION}")
        meta.pop("version")
        film.meta = meta
        return film


def merge(films: list[Film]) -> Film:
    """Merge independent runs into a new film (see `Film.merge`)."""
    if not films:
        raise ValueError("nothing to merge")
    out = Film(films[0].width, films[0].height)
    for k in films[0].aov_sums:
        out.add_aov(k)
    out.converged[...] = True
    for f in films:
        out.merge(f)
    out.meta = dict(films[0].meta, merged=len(films))
    return out
