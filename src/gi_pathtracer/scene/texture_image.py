"""Texture images as the renderer stores them: (H, W, 3) float32 linear albedo, read once when a
`Material` is created with ``texture=`` (files through OpenImageIO). `textures.py` (above the
scene layer) maps them onto hits."""

from __future__ import annotations

import os

import numpy as np

#: Textures are reduced (box filter) to at most this many texels per side: each texel becomes a
#: material of the render's table (about 75 bytes each).
MAX_SIDE = 1024


def read_texture(source, name: str = "texture") -> np.ndarray:
    """(H, W, 3) float32 linear albedo from an image file (read with OpenImageIO), a PIL image or
    an array. 8-bit images (PNG, JPEG) are sRGB-encoded and decoded here; float files (EXR, HDR)
    and float arrays are linear as they are. Larger than `MAX_SIDE` texels: box-filtered down."""
    from ..errors import SceneError

    if isinstance(source, (str, os.PathLike)):
        import OpenImageIO as oiio

        path = os.fspath(source)
        buf = oiio.ImageBuf(path)
        if buf.has_error or buf.spec().width == 0:
            why = buf.geterror().splitlines()[0] if buf.has_error else "no pixels"
            raise SceneError(f"{path}: cannot read the texture ({why})")
        eight_bit = buf.spec().format.basetype in (oiio.UINT8, oiio.INT8, oiio.UINT16)
        img = np.asarray(buf.get_pixels(oiio.FLOAT), np.float64)
        srgb = eight_bit
        name = path
    elif type(source).__module__.startswith("PIL"):
        img = np.asarray(source.convert("RGB"), np.float64) / 255.0
        srgb = True
    else:
        img = np.asarray(source, np.float64)
        srgb = np.asarray(source).dtype.kind in "ui"
        if srgb:
            img = img / 255.0
    if img.ndim == 2:
        img = img[..., None]
    if img.ndim != 3 or img.shape[0] < 1 or img.shape[1] < 1:
        raise SceneError(f"{name}: a texture needs H x W pixels, got shape {img.shape}")
    img = np.repeat(img, 3, axis=2) if img.shape[2] in (1, 2) else img[..., :3]
    if not np.all(np.isfinite(img)) or img.min() < 0:
        raise SceneError(f"{name}: the texture has negative, NaN or infinite texels")
    if srgb:
        import colour

        img = np.asarray(colour.cctf_decoding(np.clip(img, 0, 1), function="sRGB"), np.float64)
    factor = -(-max(img.shape[:2]) // MAX_SIDE)
    if factor > 1:  # box filter: the mean of factor x factor blocks
        h, w = (img.shape[0] // factor) * factor, (img.shape[1] // factor) * factor
        img = img[:h, :w].reshape(h // factor, factor, w // factor, factor, 3).mean(axis=(1, 3))
    return np.ascontiguousarray(img, np.float32)
