"""The checkpoint file (``.npz``): its validated reader and the rules for combining checkpoints.

A checkpoint holds a film's per-pixel arrays and a JSON ``meta`` record (format version, the
settings the samples were taken with, the scene's content hash). `read_checkpoint` checks
everything a damaged or foreign file can get wrong -- not a zip, truncated, missing or extra
arrays, wrong shapes or dtypes, NaN or negative sums and counts, another format version -- and
turns each into one `SceneError` line naming the file. `mismatches` lists every difference that
makes two checkpoints (or a checkpoint and a new render) impossible to combine.
"""

from __future__ import annotations

import json
import os
import zipfile
import zlib

import numpy as np

from .errors import SceneError
from .replicates import REPLICATES

#: Version 2 added the scene's content hash; 3 the coverage sum (normal and depth are averaged
#: over the samples that hit) and the camera among the settings.
CHECKPOINT_VERSION = 3
AOV_CHANNELS = {"albedo": 3, "normal": 3, "depth": 1, "coverage": 1, "spp": 1}  # see driver.aovs
#: ``stderr``: the film keeps per-replicate RGB sums and counts; the AOV image is 3 channels.
AOV_CHANNELS["stderr"] = 4 * REPLICATES
#: AOVs averaged over the samples that hit (their sums are divided by the coverage sum).
PER_HIT = ("normal", "depth")
MAX_PIXELS = 65536 * 65536  # the largest -r allows

# (name, dtype kind, trailing shape after (H, W)); kinds: f float, i/u integer, b bool
_ARRAYS = {
    "sum": ("f", (3,)),
    "sum_illum": ("f", ()),
    "sum_illum_sq": ("f", ()),
    "count": ("iu", ()),
    "converged": ("b", ()),
}


#: What a file that is no checkpoint may be, by its first bytes (NumPy would call any of them
#: "pickled data", since it tries pickle for what is neither .npy nor .npz).
_MAGIC = {
    b"v/1\x01": "an OpenEXR image",
    b"\x89PNG": "a PNG image",
    b"\xff\xd8\xff": "a JPEG image",
    b"\x80": "a Python pickle",
}


def _not_npz(path: str) -> str | None:
    """None for a file that starts like a zip (.npz) or .npy; else what it seems to be."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError:
        return None  # np.load reports it
    if head.startswith((b"PK", b"\x93NUMPY")):
        return None
    for magic, what in _MAGIC.items():
        if head.startswith(magic):
            return what
    return "an empty file" if not head else "unknown content"


def read_checkpoint(path: str | os.PathLike) -> tuple[dict, dict[str, np.ndarray]]:
    """The validated ``(meta, arrays)`` of a checkpoint: arrays ``sum, sum_illum, sum_illum_sq``
    (float64), ``count`` (int64), ``converged`` (bool) and ``aov_<name>`` (float64).

    Raises
    ------
    SceneError
        One line naming the file and what is wrong with it.
    """
    from .errors import expect
    from .paths import check_input, shown

    expect(path, (str, bytes, os.PathLike), "load_checkpoint: path", "a file name (str or path-like)")
    check_input(path, "checkpoint", "checkpoint")  # a regular file, not over the byte limit
    p = shown(path)
    kind = _not_npz(os.fsdecode(path))
    if kind:
        raise SceneError(f"{p}: not a gi_pathtracer checkpoint ({kind}, not an .npz archive)")
    try:
        z = np.load(os.fsdecode(path), allow_pickle=False)
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise SceneError(f"{p}: not a gi_pathtracer checkpoint (a bare .npy array, not an .npz archive)")
        with z:
            names = set(z.files)
            if "meta" not in names:
                raise SceneError(f"{p}: not a gi_pathtracer checkpoint (no 'meta' record)")
            meta = _meta(p, z["meta"])
            missing = sorted(set(_ARRAYS) - names)
            if missing:
                raise SceneError(f"{p}: checkpoint lacks the arrays {', '.join(missing)}")
            known = set(_ARRAYS) | {"meta"} | {f"aov_{k}" for k in AOV_CHANNELS}
            known |= {f"pass_{k}" for k in known}  # a --part's pass sums (`driver.parts`)
            extra = sorted(names - known)
            if extra:
                raise SceneError(f"{p}: checkpoint has unknown arrays {', '.join(extra)}")
            arrays = {n: z[n] for n in sorted(names - {"meta"})}
    except SceneError:
        raise
    except (
        OSError,
        EOFError,
        ValueError,
        KeyError,
        zipfile.BadZipFile,
        zlib.error,
        NotImplementedError,
    ) as e:
        text = str(e)
        if "pickle" in text:
            why = "it holds pickled Python objects, which are never loaded"
        else:
            why = text.splitlines()[0].split(". ")[0][:100] if text.strip() else type(e).__name__
        raise SceneError(f"{p}: not a gi_pathtracer checkpoint ({why})") from None
    arrays = _check_arrays(p, arrays)
    _check_records(p, meta, arrays)
    return meta, arrays


def _meta(p: str, raw: np.ndarray) -> dict:
    if raw.dtype.kind not in "US" or raw.shape != ():
        raise SceneError(f"{p}: checkpoint 'meta' is not a JSON string")
    try:
        meta = json.loads(str(raw))
    except (json.JSONDecodeError, RecursionError):
        raise SceneError(f"{p}: checkpoint 'meta' is not valid JSON") from None
    if not isinstance(meta, dict):
        raise SceneError(f"{p}: checkpoint 'meta' is not a JSON object")
    if meta.get("version") != CHECKPOINT_VERSION:
        raise SceneError(
            f"{p}: checkpoint format version {meta.get('version')!r} is not {CHECKPOINT_VERSION} "
            "(written by another gi_pathtracer version)"
        )
    if not isinstance(meta.get("settings", {}), dict):
        raise SceneError(f"{p}: checkpoint settings are not a JSON object")
    meta.pop("version")
    return meta


def _check_arrays(p: str, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    count = arrays["count"]
    if count.ndim != 2 or min(count.shape) < 1 or count.size > MAX_PIXELS:
        raise SceneError(f"{p}: checkpoint 'count' has shape {count.shape}, not (height, width)")
    hw = count.shape
    out = {}
    for name, a in arrays.items():
        base = name[5:] if name.startswith("pass_") else name  # pass_<name>: a --part's pass sums
        kind, tail = _ARRAYS.get(base, ("f", (AOV_CHANNELS.get(base[4:], 0),)))
        shape = hw + tail
        if base != name:
            if kind != "f" or base not in arrays or a.ndim < 1 or a.shape[0] < 1:
                raise SceneError(f"{p}: checkpoint '{name}' is not the pass sums of a checkpoint array")
            shape = a.shape[:1] + shape
        if a.shape != shape:
            raise SceneError(f"{p}: checkpoint '{name}' has shape {a.shape}, expected {shape}")
        if a.dtype.kind not in kind:
            raise SceneError(f"{p}: checkpoint '{name}' has dtype {a.dtype}, expected {_KIND_NAMES[kind]}")
        if kind == "f" and not np.all(np.isfinite(a)):
            raise SceneError(f"{p}: checkpoint '{name}' holds NaN or infinite values")
        out[name] = a.astype({"f": np.float64, "iu": np.int64, "b": bool}[kind])
    if np.any(out["count"] < 0):
        raise SceneError(f"{p}: checkpoint 'count' holds negative sample counts")
    for name in ("sum", "sum_illum", "sum_illum_sq", "pass_sum", "pass_sum_illum", "pass_sum_illum_sq"):
        if name in out and np.any(out[name] < 0):
            raise SceneError(f"{p}: checkpoint '{name}' holds negative sums (radiance is never negative)")
    empty = out["count"] == 0
    if np.any(out["sum"][empty] != 0) or np.any(out["sum_illum"][empty] != 0):
        raise SceneError(f"{p}: checkpoint has radiance sums in pixels without samples")
    return out


def _check_records(p: str, meta: dict, arrays: dict[str, np.ndarray]) -> None:
    """The record must describe the arrays: its resolution (or -p cell) their shape, its -s
    (times the runs merged into it) the most samples a pixel holds, its settings their types."""
    settings = meta.get("settings", {})
    h, w = arrays["count"].shape

    def ints(key: str, n: int):
        v = settings.get(key)
        if v is None:
            return None
        if not (
            isinstance(v, list)
            and len(v) == n
            and all(isinstance(x, int) and not isinstance(x, bool) for x in v)
        ):
            raise SceneError(f"{p}: checkpoint records {key} {v!r}, not {n} integers")
        return v

    res, region = ints("resolution", 2), ints("region", 4)
    if res is not None and [w, h] != res:
        raise SceneError(f"{p}: checkpoint records resolution {res[0]}x{res[1]}, but its arrays are {w}x{h}")
    if region is not None and res is not None:
        x, y, dx, dy = region
        if min(region) < 0 or dx < 1 or dy < 1 or x + dx > w or y + dy > h:
            raise SceneError(f"{p}: checkpoint records region {region}, outside its {w}x{h} frame")
    for key in ("seed", "max_depth", "light_samples"):
        v = settings.get(key)
        if v is not None and not (isinstance(v, int) and not isinstance(v, bool) and 0 <= v < 1 << 32):
            raise SceneError(f"{p}: checkpoint records {key} {v!r}, not an integer in [0, 2^32)")
    spp, merged = meta.get("spp"), meta.get("merged", 1)
    for key, v in (("spp", spp), ("merged", merged)):
        if v is not None and not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
            raise SceneError(f"{p}: checkpoint records {key} {v!r}, not an integer >= 1")
    most = int(arrays["count"].max())
    _check_part_record(p, meta.get("samples"), arrays, most)
    if spp is not None and most > spp * merged:
        raise SceneError(
            f"{p}: checkpoint holds {most} samples in a pixel, more than its recorded -s {spp}"
            + (f" x {merged} merged runs" if merged > 1 else "")
        )


def _check_part_record(p: str, samples, arrays: dict[str, np.ndarray], most: int) -> None:
    """A --part's record [start, end) of sample indices, and its pass sums: one stack for each
    float sum, all of one length, present exactly when the part does not start at sample 0."""
    if samples is None:
        if any(k.startswith("pass_") for k in arrays):
            raise SceneError(f"{p}: checkpoint has pass sums but no sample range")
        return
    if not (
        isinstance(samples, list)
        and len(samples) == 2
        and all(isinstance(x, int) and not isinstance(x, bool) for x in samples)
        and 0 <= samples[0] < samples[1]
        and most <= samples[1] - samples[0]
    ):
        raise SceneError(f"{p}: checkpoint records samples {samples!r}, not the range of its counts")
    sums = [k for k in arrays if k.startswith(("sum", "aov_"))]
    passes = {arrays[f"pass_{k}"].shape[0] for k in sums if f"pass_{k}" in arrays}
    have = sum(f"pass_{k}" in arrays for k in sums)
    if (samples[0] > 0 and have != len(sums)) or len(passes) > 1 or (samples[0] == 0 and have):
        raise SceneError(f"{p}: checkpoint's pass sums do not match its sample range {samples}")


_KIND_NAMES = {"f": "floating point", "iu": "integer", "b": "bool"}


#: Settings that checkpoints written before they existed do not record, with the value those had.
RECORDED_LATER = {"sampler": "independent", "forced_first_bounce": True}


def mismatches(a: dict, b: dict, ignore: tuple[str, ...] = ()) -> list[str]:
    """Every difference between two checkpoints' `meta` records (or a checkpoint's and a new
    render's) that forbids combining their samples: the scene and each recorded setting except
    those in `ignore`. Keys one side does not record are not compared."""
    out = []
    sa, sb = a.get("scene"), b.get("scene")
    if sa is not None and sb is not None and sa != sb:
        out.append(f"scene (content hash {sa} vs {sb})")
    set_a = {**RECORDED_LATER, **a.get("settings", {})}
    set_b = {**RECORDED_LATER, **b.get("settings", {})}
    for k in sorted(set(set_a) & set(set_b)):
        va, vb = set_a[k], set_b[k]
        if k not in ignore and va != vb:
            out.append(f"{k} ({va!r} vs {vb!r})")
    return out
