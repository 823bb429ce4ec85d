"""The film: per-pixel sums of radiance, of illuminance and its square, sample counts, the
adaptive-sampling state and optional AOV sums. Checkpoints are these arrays in an ``.npz``.

Buffers are stored the way CS184 stores them, row 0 at the **bottom**; `image()` and friends
return top-row-first arrays like the files. Sums are float64, so merging runs (adding their sums
and counts) is exact up to float64 rounding, and a run resumed from a checkpoint continues the very
same sums.
"""

from __future__ import annotations

import copy
import json
import os
import threading
from dataclasses import dataclass, field

import numpy as np

from .checkpoint import AOV_CHANNELS, CHECKPOINT_VERSION, PER_HIT, mismatches, read_checkpoint
from .errors import SceneError
from .output import atomic_path
from .replicates import pixel_se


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
    passes: dict = field(default_factory=dict)  # a --part's pass sums: name -> (passes, H, W, ...)
    meta: dict = field(default_factory=dict)  # settings the samples were taken with

    def __post_init__(self) -> None:
        h, w = self.height, self.width
        self.sum = np.zeros((h, w, 3), np.float64)
        self.sum_illum = np.zeros((h, w), np.float64)
        self.sum_illum_sq = np.zeros((h, w), np.float64)
        self.count = np.zeros((h, w), np.int64)
        self.converged = np.zeros((h, w), bool)
        self.lock = threading.Lock()

    def __getstate__(self) -> dict:  # picklable (Dask results): the lock is per process
        state = dict(self.__dict__)
        state.pop("lock", None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.lock = threading.Lock()

    def add_aov(self, name: str) -> None:
        """Start summing AOV `name` (``spp`` needs no sum: it is the counts)."""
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
        """(H, W) int32 samples per pixel, top row first."""
        return self.count[::-1].astype(np.int32)

    def aovs(self) -> dict[str, np.ndarray]:
        """The requested AOV images, top row first, float32 (definitions: `driver.aovs`):
        albedo and coverage averaged over all samples, normal and depth over the samples that
        hit (NaN and +inf where none did), stderr the standard error of each pixel's radiance
        from its replicates (`gi_pathtracer.replicates`; NaN below 8 samples)."""
        requested = self.meta.get("aovs", list(self.aov_sums))
        n = self.count[..., None].astype(np.float64)
        hits = self.aov_sums.get("coverage")
        out = {}
        for name in requested:
            s = self.aov_sums.get(name)
            if s is None:
                continue
            if name == "stderr":  # the standard error of each pixel's mean (`replicates`)
                mean = pixel_se(s)[1]
            elif name in PER_HIT and hits is not None:
                fill = np.nan if name == "normal" else np.inf
                mean = np.divide(s, hits, out=np.full_like(s, fill), where=hits > 0)
            else:
                mean = np.divide(s, n, out=np.zeros_like(s), where=n > 0)
            img = mean[::-1].astype(np.float32)
            out[name] = img[..., 0] if img.shape[2] == 1 else img
        if "spp" in requested:
            out["spp"] = self.counts().astype(np.float32)
        return out

    # -- combining ---------------------------------------------------------------------------
    def copy(self) -> Film:
        """A copy: its arrays, AOV and pass sums and record (nothing shared with this film)."""
        out = Film(self.width, self.height)
        for name in ("sum", "sum_illum", "sum_illum_sq", "count", "converged"):
            getattr(out, name)[...] = getattr(self, name)
        out.aov_sums = {k: v.copy() for k, v in self.aov_sums.items()}
        out.passes = {k: v.copy() for k, v in self.passes.items()}
        out.meta = copy.deepcopy(self.meta)
        return out

    def merge(self, other: Film) -> Film:
        """A new film holding both films' samples (independent runs, e.g. different seeds).

        Neither film changes. Refused (`ValueError`, every reason listed) for films of other
        sizes, AOVs, scenes or settings, or of the same seed (not independent samples: so
        ``f.merge(f)`` is refused). See `merge` for many films.
        """
        return merge([self, other], check=True)

    def add_samples(self, other: Film) -> Film:
        """Add another film's samples to this one, **in place** (exact, weighted by sample
        counts); returns self. Only size and AOVs are checked: `merge` is the checked way."""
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

    def __repr__(self) -> str:
        n = self.count
        spp = f"{int(n.min())}-{int(n.max())}" if n.min() != n.max() else f"{int(n.max())}"
        aovs = f", AOVs {', '.join(self.aov_sums)}" if self.aov_sums else ""
        seed = self.meta.get("settings", {}).get("seed")
        return f"<Film {self.width}x{self.height}, {spp} spp, {int(n.sum())} samples{aovs}, seed {seed}>"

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
                **{f"pass_{k}": v.copy() for k, v in self.passes.items()},
            )
        meta = json.dumps({"version": CHECKPOINT_VERSION, **self.meta})
        with atomic_path(p) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, meta=np.array(meta), **arrays)
        return p

    @classmethod
    def load(cls, path: str | os.PathLike) -> Film:
        """Read a checkpoint written by `save`; raises `SceneError` (one line naming the file)
        for a missing, damaged or foreign file (`checkpoint.read_checkpoint`)."""
        meta, arrays = read_checkpoint(path)
        h, w = arrays["count"].shape
        film = cls(int(w), int(h))
        for name in ("sum", "sum_illum", "sum_illum_sq", "count", "converged"):
            getattr(film, name)[...] = arrays[name]
        film.aov_sums = {k[4:]: v for k, v in arrays.items() if k.startswith("aov_")}
        film.passes = {k[5:]: v for k, v in arrays.items() if k.startswith("pass_")}
        film.meta = meta
        return film


def merge(films: list[Film], check: bool = True) -> Film:
    """Merge independent runs into a new film; the films given do not change.

    Parameters
    ----------
    films : list of Film
        Checkpoints (`load_checkpoint`) or `RenderResult.film` of runs with different seeds, or
        parts (``--part``, `RenderSettings.part`) of one seed: those are joined into the film of
        one render of their samples, bit for bit (`driver.parts`).
    check : bool
        Refuse films that do not belong together, with every reason at once: another size,
        scene or setting that changes the estimator (all but the seed and the part), the same
        seed twice (not parts), parts whose samples overlap or leave a gap, or the same film
        twice (those samples are not independent). Default True. ``check=False``
        is for experts and **unsafe**: it adds any films of the same size, and the mean of
        correlated or mismatched samples is wrong without a word.

    Returns
    -------
    Film
        Sums and counts added (exact up to float64 rounding); its `image()` is the merged mean.
    """
    from .driver.parts import merge_range
    from .errors import expect

    if isinstance(films, Film) or not isinstance(films, (list, tuple)):
        expect(films, (list, tuple), "merge: films", "a list of Film (checkpoints or RenderResult.film)")
    for i, f in enumerate(films, start=1):
        expect(f, Film, f"merge: films[{i - 1}]", "a Film (load_checkpoint, or a RenderResult's .film)")
    if not films:
        raise ValueError("nothing to merge")
    sizes = {(f.width, f.height) for f in films}
    if len(sizes) > 1:  # never mergeable, checked or not
        raise ValueError(
            "cannot merge: "
            + "; ".join(
                f"film {i} is {f.width}x{f.height}, film 1 {films[0].width}x{films[0].height}"
                for i, f in enumerate(films[1:], start=2)
                if (f.width, f.height) != (films[0].width, films[0].height)
            )
        )
    if check:
        reasons = []
        for i, f in enumerate(films[1:], start=2):
            diff = mismatches(films[0].meta, f.meta, ignore=("seed", "part"))
            if diff:
                reasons.append(f"checkpoint {i} differs from checkpoint 1 in " + ", ".join(diff))
        ids = [id(f) for f in films]
        if len(set(ids)) < len(ids):
            reasons.append("the same film is given twice (its samples would count double)")
        seeds = [f.meta.get("settings", {}).get("seed") for f in films]
        dup = sorted({s for s in seeds if s is not None and seeds.count(s) > 1})
        for s in dup:  # one seed's films must be the parts (disjoint sample ranges) of one render
            same = [f for f, fs in zip(films, seeds, strict=True) if fs == s]
            if not all("samples" in f.meta for f in same):
                reasons.append(
                    f"seed {s} appears twice (not independent samples: use other --seed, or --part)"
                )
        if reasons:
            raise ValueError("cannot merge: " + "; ".join(reasons))
    groups: dict = {}
    for f in films:  # one seed's parts are one render (`driver.parts`); seeds are independent runs
        part = "samples" in f.meta  # a --part: grouped with its seed's other parts
        groups.setdefault(f.meta.get("settings", {}).get("seed") if part else id(f), []).append(f)
    runs = [merge_range(g) if len(g) > 1 else g[0] for g in groups.values()]
    if len(runs) == 1:  # one render (a film, or the parts of one): new, with pass sums and range
        return runs[0] if len(films) > 1 else runs[0].copy()
    out = Film(films[0].width, films[0].height)
    for k in films[0].aov_sums:
        out.add_aov(k)
    out.converged[...] = True
    for f in runs:
        out.add_samples(f)
    spps = [f.meta["spp"] for f in runs if isinstance(f.meta.get("spp"), int)]
    merged = sum(int(f.meta.get("merged", 1)) for f in runs)  # a merge of merges counts its runs
    meta = {k: v for k, v in films[0].meta.items() if k != "samples"}
    out.meta = dict(meta, merged=merged, **({"spp": max(spps)} if spps else {}))
    return out


def merge_variance_note(films: list[Film]) -> str | None:
    """What merging these films costs, when it costs variance: Sobol' runs of different seeds
    are independent sequences per pixel, so their merge has more variance than one render of
    the same total spp (the stratification across each pixel's samples is lost between runs).
    None when nothing is lost (the independent sampler, or a single film)."""
    settings = [f.meta.get("settings", {}) for f in films]
    sobol = [s for s in settings if s.get("sampler") == "sobol"]
    if len(films) < 2 or len(sobol) < 2 or len({s.get("seed") for s in sobol}) < 2:
        return None
    return (
        f"merging {len(sobol)} Sobol' runs of different seeds: each pixel gets {len(sobol)} independent "
        "sequences, with more variance than one render of the total spp (-s); render one run, or "
        "resume a checkpoint with a higher -s, to keep the sampler's gain"
    )


def load_checkpoint(path: str | os.PathLike) -> Film:
    """Read a checkpoint (a ``--checkpoint`` / ``checkpoint=`` file).

    Parameters
    ----------
    path : str or path-like
        The ``.npz`` file.

    Returns
    -------
    Film
        Its sums, counts and ``meta`` (settings, scene hash); resume it with
        ``render(scene, RenderSettings.from_checkpoint(film, spp=N), resume=film)``.

    Raises
    ------
    SceneError
        One line naming the file for a missing, damaged or foreign file.
    """
    return Film.load(path)
