"""Tone mapping and image files (OpenImageIO), written atomically.

* PNG: CS184's tone map (spec 5.7) ``v = clamp((c sqrt 2)^(1/2.2), 0, 1)``, ``byte = floor(255 v)``,
  8-bit RGBA with alpha 255, or the sRGB transfer function (colour-science) with ``tonemap="srgb"``.
* EXR / HDR / TIFF: linear float radiance.

Images are top row first (the renderer's buffer has row 0 at the bottom; the film flips it).
A file is written to a temporary name in the target folder and renamed into place, so a failed or
interrupted write never leaves a truncated image behind.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import warnings

import numpy as np

from .errors import SceneError
from .paths import oiio_writable, shown


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_FILE_MODE = 0o666 & ~_umask()

LDR_FORMATS = {".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg", ".bmp": "bmp"}
HDR_FORMATS = {".exr": "openexr", ".hdr": "hdr", ".tif": "tiff", ".tiff": "tiff"}
TONEMAPS = ("cs184", "srgb")


class OutputError(SceneError):
    """The output path or format is unusable."""


def cs184_tonemap(rgb: np.ndarray) -> np.ndarray:
    """CS184's conversion to bytes: exposure sqrt(2), gamma 2.2, truncation (spec 5.7).

    Negative and NaN values map to 0. Reference points: 0.01 -> 36, 0.1 -> 104, 0.5 -> 217.
    """
    c = np.nan_to_num(np.asarray(rgb, np.float64), nan=0.0, posinf=1e30, neginf=0.0)
    v = np.clip(np.power(np.maximum(c, 0) * np.sqrt(2.0), 1 / 2.2), 0, 1)
    return np.floor(255 * v).astype(np.uint8)


def srgb_tonemap(rgb: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1, via colour-science), clipped, rounded."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # colour warns about optional SciPy/Matplotlib on import
        import colour
    c = np.clip(np.nan_to_num(np.asarray(rgb, np.float64), nan=0.0), 0, 1)
    return np.round(255 * np.clip(colour.cctf_encoding(c, function="sRGB"), 0, 1)).astype(np.uint8)


def check_output_path(path: str | os.PathLike) -> str:
    """Validate an image output path before rendering (`paths.check_outputs`): a known image
    extension, an existing writable folder, not a folder, no existing file of another kind."""
    from .paths import check_outputs

    p = os.fsdecode(path)
    check_outputs([("", p, "image")], [])
    return p


@contextlib.contextmanager
def atomic_path(path: str):
    """Yield a temporary path beside `path`; on success it is renamed onto `path`, on any error
    (or interruption) it is removed, so `path` is either untouched or complete."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=folder)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, _FILE_MODE)  # mkstemp makes 0600 files; give the umask's usual mode
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def remove_stale_temporaries(path: str, older_than: float = 2.0) -> int:
    """Delete the temporary files `atomic_path` left beside `path` when a writer was killed
    (SIGKILL, power loss) mid-write: those not touched for `older_than` seconds, since a live
    writer holds its own for milliseconds. Returns how many were removed."""
    import glob
    import time

    folder, name = os.path.split(os.path.abspath(path))
    removed = 0
    for tmp in glob.glob(os.path.join(glob.escape(folder), "." + glob.escape(name) + ".*.tmp")):
        try:
            if time.time() - os.path.getmtime(tmp) > older_than:
                os.unlink(tmp)
                removed += 1
        except OSError:
            pass  # gone already, or not ours to remove
    return removed


def _write_atomic(
    path: str, fmt: str, pixels: np.ndarray, oiio_type, channel_names: tuple[str, ...], window=None
) -> None:
    import OpenImageIO as oiio

    h, w, c = pixels.shape
    with atomic_path(path) as tmp:
        spec = oiio.ImageSpec(w, h, c, oiio_type)
        spec.channelnames = channel_names
        if "A" in channel_names:
            spec.alpha_channel = channel_names.index("A")
        if window is not None:  # a -p cell: its place (data window) in the whole frame (display window)
            spec.x, spec.y = window[0], window[1]
            spec.full_x, spec.full_y, spec.full_width, spec.full_height = 0, 0, window[2], window[3]
        with oiio_writable(tmp) as name:  # a name OpenImageIO can encode
            out = oiio.ImageOutput.create(fmt)
            if out is None or not out.open(name, spec):
                err = (out.geterror() if out else oiio.geterror()) or "unknown error"
                raise OutputError(f"{shown(path)}: cannot write ({err})")
            ok = out.write_image(np.ascontiguousarray(pixels))
            err = out.geterror()
            out.close()
            if not ok:
                raise OutputError(f"{shown(path)}: write failed ({err})")


def write_image(
    path: str | os.PathLike,
    rgb: np.ndarray,
    tonemap: str = "cs184",
    extra: dict[str, np.ndarray] | None = None,
    window: tuple[int, int, int, int] | None = None,
) -> str:
    """Write a linear HxWx3 image (top row first).

    Parameters
    ----------
    path : output file; its extension picks the format.
    rgb : (H, W, 3) linear radiance.
    tonemap : "cs184" or "srgb", for 8-bit formats.
    extra : for EXR, additional named channels ``{"albedo": (H, W, 3), "depth": (H, W), ...}``;
        ``coverage`` is written as the alpha channel ``A``, the others as ``name.R/G/B``,
        ``normal.X/Y/Z`` and ``name.Y``.
    window : (x, y, full_width, full_height), optional
        For EXR, where the image sits in a larger frame (x, y of its top-left pixel from the
        frame's top-left): the file's data window, with the frame as display window.
    """
    p = check_output_path(path)
    ext = os.path.splitext(p)[1].lower()
    import OpenImageIO as oiio

    if ext in LDR_FORMATS:
        if tonemap not in TONEMAPS:
            raise OutputError(f"unknown tone map '{tonemap}' (use one of {', '.join(TONEMAPS)})")
        rgb8 = cs184_tonemap(rgb) if tonemap == "cs184" else srgb_tonemap(rgb)
        if ext == ".png":
            alpha = np.full(rgb8.shape[:2] + (1,), 255, np.uint8)
            _write_atomic(p, "png", np.concatenate([rgb8, alpha], axis=2), oiio.UINT8, ("R", "G", "B", "A"))
        else:
            _write_atomic(p, LDR_FORMATS[ext], rgb8, oiio.UINT8, ("R", "G", "B"))
        return p
    planes = [np.asarray(rgb, np.float32)]
    names = ["R", "G", "B"]
    if extra and ext == ".exr":
        for name, arr in extra.items():
            a = np.asarray(arr, np.float32)
            if a.ndim == 2:
                a = a[..., None]
            planes.append(a)
            if name == "coverage":
                names.append("A")
                continue
            if a.shape[2] == 1:
                suffixes = ("Y",)
            else:
                suffixes = ("X", "Y", "Z") if name == "normal" else ("R", "G", "B")
            names += [f"{name}.{s}" for s in suffixes]
    _write_atomic(
        p,
        HDR_FORMATS[ext],
        np.concatenate(planes, axis=2),
        oiio.FLOAT,
        tuple(names),
        window=window if ext == ".exr" else None,
    )
    return p


def rate_image(counts: np.ndarray, ns_aa: int) -> np.ndarray:
    """CS184's sample-rate colour ramp (spec 5.9): blue (few samples) - green - red (all)."""
    rho = np.asarray(counts, np.float64) / max(ns_aa, 1)
    blue, green, red = np.array([0, 0, 1.0]), np.array([0, 1.0, 0]), np.array([1.0, 0, 0])
    lo = rho <= 0.5
    t_lo = ((0.5 - rho) / 0.5)[..., None]
    t_hi = ((1 - rho) / 0.5)[..., None]
    c = np.where(lo[..., None], t_lo * blue + (1 - t_lo) * green, t_hi * green + (1 - t_hi) * red)
    return np.floor(255 * np.clip(c, 0, 1)).astype(np.uint8)


def rate_path(path: str) -> str:
    """CS184's name: output name minus its last 4 characters, plus ``_rate.png``."""
    return path[:-4] + "_rate.png"


def write_rate_image(path: str, counts: np.ndarray, ns_aa: int) -> str:
    import OpenImageIO as oiio

    rgb8 = rate_image(counts, ns_aa)
    alpha = np.full(rgb8.shape[:2] + (1,), 255, np.uint8)
    _write_atomic(path, "png", np.concatenate([rgb8, alpha], axis=2), oiio.UINT8, ("R", "G", "B", "A"))
    return path


def read_image(path: str | os.PathLike) -> np.ndarray:
    """Read an image as float32 H x W x C (tests, tools); damaged files give one `SceneError`
    line (`images.read_pixels`)."""
    from .images import read_pixels

    return read_pixels(path, "image").data
