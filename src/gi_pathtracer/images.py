"""Validated readers for the image files users hand us: environment maps (``-e``) and the
renders a student asks to have checked.

Every failure -- a missing, truncated or non-image file, a format that does not fit, a zero or
absurd size, a channel count that means nothing here, NaN or negative texels -- becomes one
`SceneError` line naming the file. OpenImageIO does the decoding; its header is read (and the
size checked) before any pixel is.
"""

from __future__ import annotations

import contextlib
import os
import warnings
from dataclasses import dataclass

import numpy as np

from .errors import SceneError, SceneWarning
from .paths import check_input, oiio_readable, shown

#: The largest image accepted (2^28 pixels: 16384 x 16384, 3 GiB as float32 RGB).
MAX_PIXELS = 1 << 28
LINEAR_FORMATS = ("openexr", "hdr")


@dataclass
class Pixels:
    data: np.ndarray  # (H, W, C) float32, top row first
    channels: list[str]
    format: str  # OpenImageIO format name: "openexr", "png", "hdr", ...
    bits: int  # bits per channel as stored


def read_pixels(path: str | os.PathLike, what: str) -> Pixels:
    """Decode an image file; `what` names it in messages ("environment map", "image")."""
    import OpenImageIO as oiio

    p = check_input(path, what, "image")  # a regular file of a sane size, or one line
    with oiio_readable(p) as name:
        px = _decode(oiio, name, shown(p), what)
    return px


def _decode(oiio, name: str, p: str, what: str) -> Pixels:
    config = oiio.ImageSpec()
    config.attribute("oiio:UnassociatedAlpha", 1)  # RGB as written, not multiplied by alpha
    with _quiet_c_stderr():  # libpng prints its own error lines; ours is the one line shown
        inp = oiio.ImageInput.open(name, config)
    if inp is None:
        raise SceneError(
            f"{p}: cannot read the {what} ({_oiio_error(oiio, 'not an image format OpenImageIO reads')})"
        )
    try:
        spec = inp.spec()
        w, h, c = spec.width, spec.height, spec.nchannels
        if w < 1 or h < 1 or c < 1:
            raise SceneError(f"{p}: the {what} is empty ({w}x{h}, {c} channels)")
        if w * h > MAX_PIXELS or w * h * c > 4 * MAX_PIXELS:
            raise SceneError(f"{p}: the {what} is {w}x{h}, larger than the {MAX_PIXELS} pixels accepted")
        names = list(spec.channelnames)
        fmt = inp.format_name()
        bits = int(spec.format.size()) * 8
        with _quiet_c_stderr():
            data = inp.read_image(format="float")
        if data is None:
            raise SceneError(f"{p}: the {what} is damaged or truncated ({_oiio_error(oiio, 'read failed')})")
    finally:
        inp.close()
    data = np.asarray(data, np.float32)
    if data.ndim == 2:
        data = data[..., None]
    if data.shape != (h, w, c):
        raise SceneError(f"{p}: the {what} decoded to {data.shape}, not {h}x{w}x{c}")
    return Pixels(data, names, fmt, bits)


@contextlib.contextmanager
def _quiet_c_stderr():
    """Send what C libraries write to file descriptor 2 to /dev/null for the duration."""
    try:
        saved = os.dup(2)
    except OSError:  # no stderr at all
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


def _oiio_error(oiio, default: str) -> str:
    text = (oiio.geterror() or "").strip().splitlines()
    return text[0][:160] if text else default


def rgb(px: Pixels, path: str, what: str) -> np.ndarray:
    """(H, W, 3): R, G, B by channel name, a gray channel repeated, or the first three of an
    RGB(A) image; any other layout is refused."""
    names, data = px.channels, px.data
    if all(ch in names for ch in "RGB"):
        return data[..., [names.index("R"), names.index("G"), names.index("B")]]
    c = data.shape[2]
    if c == 1 or (c == 2 and names[1:2] == ["A"]):  # gray, or gray + alpha
        return np.repeat(data[..., :1], 3, axis=2)
    if c in (3, 4):
        return data[..., :3]
    raise SceneError(f"{path}: the {what} has {c} channels ({', '.join(names)}); expected gray, RGB or RGBA")


def read_environment_map(path: str | os.PathLike) -> np.ndarray:
    """(H, W, 3) float32 pixels of a lat-long map: OpenEXR (CS184's format) or Radiance HDR;
    8-bit formats are refused (their values are tone-mapped, not radiance). `EnvironmentMap`
    refuses NaN, infinite and negative texels, for maps from files and arrays alike."""
    p = os.fspath(path)
    px = read_pixels(p, "environment map")
    if px.format not in LINEAR_FORMATS:
        raise SceneError(
            f"{p}: environment maps must be linear OpenEXR (or .hdr) images, not {px.format}: "
            "8-bit images hold tone-mapped values, not radiance"
        )
    return rgb(px, p, "environment map")  # its values are checked by `EnvironmentMap`


def read_render(path: str | os.PathLike, width: int, height: int) -> tuple[np.ndarray, bool]:
    """A render to compare with a reference: ``(pixels (H, W, 3) float32, is_8bit)``.

    8-bit PNGs (CS184's output, gray ones stored with one channel) come back as their 0-255
    codes; linear EXR/HDR files as radiance. The size must be `width` x `height`; 16-bit PNGs
    (which CS184 never writes) and other layouts are refused.
    """
    p = os.fspath(path)
    px = read_pixels(p, "image")
    h, w = px.data.shape[:2]
    if (w, h) != (width, height):
        raise SceneError(f"{p}: the image is {w}x{h}, but the render is {width}x{height} (check -r)")
    if px.format in LINEAR_FORMATS:
        img = rgb(px, p, "image")
        if not np.all(np.isfinite(img)) or np.any(img < 0):
            raise SceneError(f"{p}: the image has NaN, infinite or negative pixels")
        return img, False
    if px.format == "png":
        if "A" in px.channels and np.any(px.data[..., px.channels.index("A")] < 1):
            warnings.warn(
                f"{p}: the PNG's alpha channel is ignored (its RGB is read as written)",
                SceneWarning,
                stacklevel=3,
            )
        if px.bits != 8:
            raise SceneError(
                f"{p}: a {px.bits}-bit PNG; CS184 writes 8-bit PNGs (give that, or a linear EXR)"
            )
        return np.round(rgb(px, p, "image") * 255).astype(np.float32), True
    raise SceneError(f"{p}: a {px.format} image; expected CS184's 8-bit PNG or a linear EXR/HDR")
