"""Environment map light (``-e file.exr``, spec 4.2): a lat-long image of radiance at infinity.

Direction <-> map (CS184's convention): ``theta = acos(w.y)`` (row 0 is +Y), ``phi = atan2(-w.z, w.x)
+ pi``; pixel coordinates ``x = phi / (2 pi) W``, ``y = theta / pi H``. Look-ups interpolate the four
nearest texel centres bilinearly, wrapping horizontally and clamping vertically.

Importance sampling picks a texel with probability proportional to ``illum x sin(theta)`` (marginal
over rows, then conditional over columns) and a uniform point inside it, so the density is
``p(i, j) W H / (2 pi^2 sin(theta))`` per solid angle. The table is built from each texel's 3x3
neighbourhood maximum, because bilinear look-ups make a black texel next to a bright one glow:
every direction with radiance keeps a positive pdf (no bias).
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import SceneError
from ..sampling import illum
from ..scene.numbers import RADIANCE_LIMIT
from .base import Emitter


class EnvironmentMap:
    """A lat-long radiance map with its sampling distribution.

    Parameters
    ----------
    image : (H, W, 3) array
        Linear RGB radiance, row 0 = +Y (the top of the file).
    name : str
        For messages.
    """

    def __init__(self, image: np.ndarray, name: str = "<array>") -> None:
        img = np.asarray(image, np.float32)
        if img.ndim != 3 or img.shape[2] < 3 or img.shape[0] < 1 or img.shape[1] < 1:
            raise SceneError(f"{name}: an environment map needs H x W x 3 pixels, got shape {img.shape}")
        img = img[..., :3]
        if not np.all(np.isfinite(img)):
            raise SceneError(f"{name}: the environment map has NaN or infinite texels")
        if np.any(img < 0):
            raise SceneError(f"{name}: the environment map has negative texels")
        if np.any(img > RADIANCE_LIMIT):  # the numeric policy of scenes (scene/numbers.py)
            raise SceneError(
                f"{name}: the environment map has a texel of {float(img.max()):g}, over the renderer's "
                f"radiance limit {RADIANCE_LIMIT:g}"
            )
        self.image = np.ascontiguousarray(img)
        self.name = name
        h, w = img.shape[:2]
        self.h, self.w = h, w
        lum = illum(img).astype(np.float64)
        padded = np.pad(lum, 1, mode="edge")
        padded[:, 0], padded[:, -1] = padded[:, -2], padded[:, 1]  # wrap horizontally
        neigh = np.max(
            np.stack(
                [padded[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w] for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
            ),
            axis=0,
        )
        sin_t = np.sin(np.pi * (np.arange(h) + 0.5) / h)
        weight = neigh * sin_t[:, None]
        total = weight.sum()
        if total <= 0:  # an all-black map: nothing to sample
            weight = np.ones_like(weight) * sin_t[:, None]
            total = weight.sum()
            self.black = True
        else:
            self.black = False
        self.p = weight / total  # (H, W) discrete texel probabilities
        row = self.p.sum(axis=1)
        self.row_cdf = np.cumsum(row)
        self.row_cdf /= self.row_cdf[-1]
        self.col_cdf = np.cumsum(self.p, axis=1) / np.maximum(row[:, None], 1e-300)

    @classmethod
    def load(cls, path: str | os.PathLike) -> EnvironmentMap:
        """Read a lat-long map (OpenEXR, as CS184 uses, or Radiance HDR; channels R, G, B by
        name); every problem with the file is one `SceneError` line (`images.read_environment_map`)."""
        from ..images import read_environment_map

        p = os.fspath(path)
        ext = os.path.splitext(p)[1].lower()
        if os.path.isfile(p) and ext not in (".exr", ".hdr"):  # e.g. a float TIFF OIIO would read
            raise SceneError(
                f"{p}: an environment map must be linear OpenEXR (.exr) or Radiance (.hdr) radiance "
                f"in lat-long layout, not a '{ext or 'extensionless'}' file"
            )
        return cls(read_environment_map(p), p)

    def __repr__(self) -> str:
        return f"<EnvironmentMap {self.name!r} {self.w}x{self.h}>"

    # -- mapping -----------------------------------------------------------------------------
    def to_pixel(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        theta = np.arccos(np.clip(d[:, 1], -1, 1))
        phi = np.arctan2(-d[:, 2], d[:, 0]) + np.pi
        return phi / (2 * np.pi) * self.w, theta / np.pi * self.h

    def to_direction(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        theta = y / self.h * np.pi
        phi = x / self.w * 2 * np.pi
        st = np.sin(theta)
        return np.stack([np.cos(phi - np.pi) * st, np.cos(theta), -np.sin(phi - np.pi) * st], axis=1).astype(
            np.float32
        )

    def radiance(self, d: np.ndarray) -> np.ndarray:
        """(N, 3) bilinear radiance arriving from directions d (toward the environment)."""
        x, y = self.to_pixel(d)
        xs, ys = x - 0.5, y - 0.5
        i0 = np.floor(xs).astype(np.int64)
        j0 = np.floor(ys).astype(np.int64)
        fx = (xs - i0)[:, None].astype(np.float32)
        fy = (ys - j0)[:, None].astype(np.float32)
        i0w, i1w = i0 % self.w, (i0 + 1) % self.w
        j0c, j1c = np.clip(j0, 0, self.h - 1), np.clip(j0 + 1, 0, self.h - 1)
        img = self.image
        top = img[j0c, i0w] * (1 - fx) + img[j0c, i1w] * fx
        bottom = img[j1c, i0w] * (1 - fx) + img[j1c, i1w] * fx
        return (top * (1 - fy) + bottom * fy).astype(np.float32)

    # -- sampling ----------------------------------------------------------------------------
    def sample(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Directions (N, 3) and their solid-angle pdfs (N,) from uniforms u (N, 2)."""
        j = np.minimum(np.searchsorted(self.row_cdf, u[:, 0], side="right"), self.h - 1)
        lo = np.where(j > 0, self.row_cdf[np.maximum(j - 1, 0)], 0.0)
        fy = (u[:, 0] - lo) / np.maximum(self.row_cdf[j] - lo, 1e-300)  # position inside the row
        cdf = self.col_cdf[j]
        i = np.minimum((cdf < u[:, 1:2]).sum(axis=1), self.w - 1)
        lo_c = np.where(i > 0, cdf[np.arange(len(i)), np.maximum(i - 1, 0)], 0.0)
        fx = (u[:, 1] - lo_c) / np.maximum(cdf[np.arange(len(i)), i] - lo_c, 1e-300)
        x = i + np.clip(fx, 0, 1 - 1e-7)
        y = j + np.clip(fy, 0, 1 - 1e-7)
        d = self.to_direction(x, y)
        # The density of the texel actually drawn (a round trip through `pdf(d)` could land in a
        # neighbouring texel at a boundary).
        sin_t = np.sin(np.pi * y / self.h)
        pdf = self.p[j, i] * self.w * self.h / (2 * np.pi**2 * np.maximum(sin_t, 1e-12))
        return d, pdf.astype(np.float32)

    def pdf(self, d: np.ndarray) -> np.ndarray:
        """Solid-angle pdf of `sample` producing direction d."""
        x, y = self.to_pixel(d)
        i = np.clip(np.floor(x).astype(np.int64), 0, self.w - 1)
        j = np.clip(np.floor(y).astype(np.int64), 0, self.h - 1)
        sin_t = np.sqrt(np.maximum(0, 1 - d[:, 1].astype(np.float64) ** 2))
        with np.errstate(divide="ignore", invalid="ignore"):
            p = self.p[j, i] * self.w * self.h / (2 * np.pi**2 * sin_t)
        return np.where(sin_t > 0, p, 0).astype(np.float32)


class EnvironmentEmitter(Emitter):
    """The environment map as a light: importance-sampled directions, radiance at infinity."""

    at_infinity = True

    def __init__(self, light, scene, mode) -> None:
        super().__init__(light, scene, mode)
        # no map: a uniform sky of radiance `color` all around (the plain-mesh default sky)
        self.envmap: EnvironmentMap = light.envmap or EnvironmentMap(
            np.broadcast_to(np.asarray(light.color, np.float32), (2, 4, 3)), name=light.name or "sky"
        )

    def sample_L(self, p: np.ndarray, u: np.ndarray):
        k = p.shape[0]
        wi, pdf = self.envmap.sample(u)
        L = self.envmap.radiance(wi)
        return L, wi, np.full(k, np.inf, np.float32), np.where(pdf > 0, pdf, 1).astype(np.float32)

    def pdf_escaped(self, wi: np.ndarray) -> np.ndarray:
        return self.envmap.pdf(wi)

    def radiance(self, d: np.ndarray) -> np.ndarray:
        return self.envmap.radiance(d)
