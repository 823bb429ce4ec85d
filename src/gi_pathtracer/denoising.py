"""Denoising with Intel Open Image Denoise (the ``denoise`` extra: `pyoidn`, whose wheel ships
OIDN's CPU library), fed with the render's own albedo and normal AOVs.

A denoised image is a *preview*: it is biased (it trades noise for blur). `gi-render --denoise`
therefore writes it beside the unbiased render (``out.png`` stays the render; the denoised image is
``out_denoised.png``), and nothing the statistical tests or `gi-check` read is ever denoised.
"""

from __future__ import annotations

import os

import numpy as np

#: The AOVs a render needs for the best denoising (OIDN's "RT" filter with auxiliary images).
DENOISE_AOVS = ("albedo", "normal")


def _pyoidn():
    try:
        import pyoidn
    except ImportError:
        raise ValueError("denoising needs Open Image Denoise: pip install 'gi_pathtracer[denoise]'") from None
    return pyoidn


def denoise(result, quality: str = "high") -> np.ndarray:
    """The denoised image of a render.

    Parameters
    ----------
    result : RenderResult
        A render; with its ``albedo`` and ``normal`` AOVs (``aovs=("albedo", "normal")``) OIDN
        keeps edges and textures sharp, without them it denoises the colour alone.
    quality : {"high", "balanced", "fast"}
        OIDN's filter quality.

    Returns
    -------
    (H, W, 3) float32 array
        Linear radiance, top row first, like ``result.image`` (cropped to a ``-p`` region).

    Raises
    ------
    ValueError
        The ``denoise`` extra (pyoidn) is not installed, or the quality is unknown.
    """
    from .driver.result import RenderResult, crop
    from .errors import expect

    expect(result, RenderResult, "denoise: result", "a RenderResult (what gp.render returns)")
    if quality not in ("high", "balanced", "fast"):
        raise ValueError(f"denoise quality must be high, balanced or fast, got {quality!r}")
    pyoidn = _pyoidn()

    color = np.ascontiguousarray(result.region_image, np.float32)
    region = result.settings.region
    albedo = normal = None
    if "albedo" in result.aovs and "normal" in result.aovs:
        albedo = np.ascontiguousarray(np.clip(crop(result.aovs["albedo"], region), 0, 1), np.float32)
        # misses have no normal (NaN); OIDN wants a vector there: zero, as for the sky
        normal = np.ascontiguousarray(np.nan_to_num(crop(result.aovs["normal"], region), nan=0.0), np.float32)
    elif "albedo" in result.aovs:
        albedo = np.ascontiguousarray(np.clip(crop(result.aovs["albedo"], region), 0, 1), np.float32)
    out = pyoidn.denoise(color, albedo, normal, hdr=True, quality=quality)
    return np.maximum(np.asarray(out, np.float32), 0)


def denoised_path(path: str | os.PathLike) -> str:
    """Where `gi-render --denoise` writes the denoised image: ``out.png`` -> ``out_denoised.png``."""
    stem, ext = os.path.splitext(os.fspath(path))
    return f"{stem}_denoised{ext}"
