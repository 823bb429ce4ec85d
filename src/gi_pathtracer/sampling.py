"""Random streams and the warps that turn uniform numbers into directions and points.

Random numbers are *counter based*: every number is a hash of (seed, path id, stream key, dim),
where the path id names one camera sample (pixel x samples + sample index) and the stream key
names what the number is for (bounce, purpose, index). A path therefore sees the same numbers
whatever batch, tile or thread it is traced in, which makes renders bit-reproducible for any
``--threads`` and ``--batch``. The hash is SplitMix64's finalizer (Steele, Lea & Flood 2014),
a well-tested 64-bit mixer; numbers are its top 24 bits, so they are exact float32 in [0, 1).
"""

from __future__ import annotations

import enum
import sys

import numpy as np

from . import kernels
from .vec import affine, dot, normalize, repeat_rows, rows3, scale, take

_M64 = (1 << 64) - 1
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_K1 = np.uint64(0xBF58476D1CE4E5B9)
_K2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31 = np.uint64(30), np.uint64(27), np.uint64(31)
_S40 = np.uint64(40)
_INV24 = np.float32(1.0 / (1 << 24))


class Purpose(enum.IntEnum):
    """What a stream of numbers is used for (part of the stream key)."""

    PIXEL = 0  # position inside the pixel
    LENS = 1  # thin-lens point
    LIGHT = 2  # light sample (index: `light_sample_index`)
    HEMISPHERE = 3  # uniform-hemisphere direct lighting sample
    BSDF = 4  # BSDF direction sample
    RR = 5  # Russian roulette decision
    LIGHT_PICK = 6  # discrete choices inside a light (triangle of an emissive mesh)


def _mix(x: np.ndarray) -> np.ndarray:
    """SplitMix64 finalizer on a uint64 array (wrapping arithmetic)."""
    x = x ^ (x >> _S30)
    x = x * _K1
    x = x ^ (x >> _S27)
    x = x * _K2
    return x ^ (x >> _S31)


def stream_key(bounce: int, purpose: Purpose, index: int | np.ndarray = 0) -> np.ndarray:
    """Stream key of (bounce, purpose, index) as uint64 (index may be an array)."""
    base = (int(bounce) & 0xFFFF) << 48 | (int(purpose) & 0xFF) << 40
    return np.uint64(base) + np.asarray(index, dtype=np.uint64)


#: Path ids: pixel index x PIXEL_STRIDE + sample index (so at most 2^24 samples per pixel).
PIXEL_STRIDE = 1 << 24
#: Light-sample stream indices: light index x LIGHT_STRIDE + sample index (``-l`` < 2^16).
LIGHT_STRIDE = 1 << 16


def path_ids(pixel: np.ndarray, sample: np.ndarray) -> np.ndarray:
    """uint64 path ids of camera sample `sample` of pixel `pixel` (``y * width + x``): the name
    from which every random number of that path is derived."""
    return np.asarray(pixel, np.uint64) * np.uint64(PIXEL_STRIDE) + np.asarray(sample).astype(np.uint64)


def light_sample_index(light: int, sample: int | np.ndarray) -> int | np.ndarray:
    """Stream index of sample `sample` of light `light` at one shading point (Purpose.LIGHT)."""
    return light * LIGHT_STRIDE + sample


class Sampler:
    """Counter-based uniform numbers keyed by seed, path id and stream.

    Parameters
    ----------
    seed : int
        Any integer; different seeds give independent images.
    """

    def __init__(self, seed: int = 0) -> None:
        self.seed = int(seed)
        self._seed_key = _mix(np.array([(self.seed * 0x632BE59BD9B4E019 + 1) & _M64], dtype=np.uint64))

    def uniform(self, path_id: np.ndarray, stream: int | np.ndarray, dims: int) -> np.ndarray:
        """(N, dims) float32 uniforms in [0, 1) for paths `path_id` (N,) and stream key(s).

        `stream` is a scalar or an (N,) array of `stream_key` values.
        """
        pid = np.asarray(path_id, dtype=np.uint64)
        with np.errstate(over="ignore"):
            h = _mix(self._seed_key ^ (pid * _GOLDEN))
            return _uniforms(_mix(h ^ (np.asarray(stream, dtype=np.uint64) * _K2 + _GOLDEN)), dims)

    def uniform_samples(self, path_id: np.ndarray, streams: np.ndarray, dims: int) -> np.ndarray:
        """``uniform(repeat(path_id, n), tile(streams, k), dims)`` for k paths and n streams each:
        (k n, dims) float32, path-major (row ``j n + s`` is path j's stream s).

        The same numbers, but the per-path and per-stream halves of the hash are computed once
        each (k and n values) and combined by broadcasting.
        """
        pid = np.asarray(path_id, dtype=np.uint64)
        keys = np.asarray(streams, dtype=np.uint64)
        with np.errstate(over="ignore"):
            h_path = _mix(self._seed_key ^ (pid * _GOLDEN))
            return _uniforms(_mix((h_path[:, None] ^ (keys * _K2 + _GOLDEN)[None, :]).ravel()), dims)


def _uniforms(h: np.ndarray, dims: int) -> np.ndarray:
    """(N, dims) float32 uniforms from the (seed, path, stream) hashes h: one more mix per dim."""
    out = np.empty((h.shape[0], dims), np.float32)
    for k in range(dims):
        out[:, k] = (_mix(h + np.uint64(k + 1) * _GOLDEN) >> _S40).astype(np.float32) * _INV24
    return out


# --------------------------------------------------------------------------------------------
# warps (local shading frame: normal = +z)


def uniform_hemisphere(u: np.ndarray) -> np.ndarray:
    """Uniform directions on the +z hemisphere: ``cos(theta) = u0``, ``phi = 2 pi u1``; pdf 1/(2 pi)."""
    z = u[:, 0]
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = np.float32(2 * np.pi) * u[:, 1]
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1).astype(np.float32)


UNIFORM_HEMISPHERE_PDF = np.float32(1.0 / (2.0 * np.pi))


def cosine_hemisphere(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cosine-weighted +z hemisphere (CS184's warp): ``r = sqrt(u0)``, ``phi = 2 pi u1``.

    Returns the directions and their pdf ``cos(theta) / pi``.
    """
    u = np.asarray(u, np.float32)
    r = np.sqrt(u[:, 0])
    phi = np.float32(2 * np.pi) * u[:, 1]
    z = np.sqrt(np.maximum(np.float32(0), 1 - u[:, 0]))
    w = np.empty((u.shape[0], 3), np.float32)
    w[:, 0], w[:, 1], w[:, 2] = r * np.cos(phi), r * np.sin(phi), z
    return w, z * np.float32(1 / np.pi)


def uniform_sphere(u: np.ndarray) -> np.ndarray:
    """Uniform directions on the unit sphere; pdf 1/(4 pi)."""
    z = 1.0 - 2.0 * u[:, 0]
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = np.float32(2 * np.pi) * u[:, 1]
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1).astype(np.float32)


def uniform_parallelogram(
    center: np.ndarray, dim_x: np.ndarray, dim_y: np.ndarray, u: np.ndarray
) -> np.ndarray:
    """Uniform points ``center + (u0 - 1/2) dim_x + (u1 - 1/2) dim_y``; pdf 1/area."""
    return affine(u[:, :2], np.stack([dim_x, dim_y]), parallelogram_corner(center, dim_x, dim_y))


def parallelogram_corner(center: np.ndarray, dim_x: np.ndarray, dim_y: np.ndarray) -> np.ndarray:
    """The corner ``center - (dim_x + dim_y) / 2`` where `uniform_parallelogram`'s u = (0, 0) lands
    (float64)."""
    return np.asarray(center, np.float64) - 0.5 * (
        np.asarray(dim_x, np.float64) + np.asarray(dim_y, np.float64)
    )


def uniform_triangle(u: np.ndarray) -> np.ndarray:
    """Uniform barycentric coordinates (b0, b1, b2) on a triangle; pdf 1/area."""
    s = np.sqrt(u[:, 0])
    b0 = 1.0 - s
    b1 = u[:, 1] * s
    return np.stack([b0, b1, 1.0 - b0 - b1], axis=1).astype(np.float32)


# --------------------------------------------------------------------------------------------
# shading frames


class Frame:
    """Orthonormal frames (x, y, z) for a batch of normals; z is the normal.

    Built with the branchless construction of Duff et al., "Building an Orthonormal Basis,
    Revisited" (JCGT 2017): a handful of per-component operations, no cross products. CS184 builds
    a different (equally valid) frame; any orthonormal frame gives the same distributions, since
    every BSDF here is isotropic about the normal.
    """

    __slots__ = ("x", "y", "z")

    def __init__(self, n: np.ndarray) -> None:
        z = normalize(np.asarray(n, np.float32))
        nx, ny, nz = z[:, 0], z[:, 1], z[:, 2]
        sign = np.where(nz >= 0, np.float32(1), np.float32(-1))
        a = -1 / (sign + nz)
        b = nx * ny * a
        x = np.empty_like(z)
        y = np.empty_like(z)
        x[:, 0], x[:, 1], x[:, 2] = 1 + sign * nx * nx * a, sign * b, -sign * nx
        y[:, 0], y[:, 1], y[:, 2] = b, sign + ny * ny * a, -ny
        self.x, self.y, self.z = x, y, z

    def to_local(self, w: np.ndarray, n: int = 1) -> np.ndarray:
        """World directions `w` in the local frames, n consecutive rows per frame (n samples per
        shading point: the frames are not repeated first)."""
        out = np.empty((w.shape[0], 3), np.float32)
        if self._compiled(w, n):
            kernels.frames_to_local(self.x, self.y, self.z, w, n, out)  # the same sums, one pass
            return out
        f = self.repeat(n)
        out[:, 0], out[:, 1], out[:, 2] = dot(w, f.x), dot(w, f.y), dot(w, f.z)
        return out

    def to_world(self, w: np.ndarray, n: int = 1) -> np.ndarray:
        """Local directions `w` in world space, n consecutive rows per frame (see `to_local`)."""
        if self._compiled(w, n):
            out = np.empty((w.shape[0], 3), np.float32)
            kernels.frames_to_world(self.x, self.y, self.z, w, n, out)  # the same sums, one pass
            return out
        f = self.repeat(n)
        return scale(f.x, w[:, 0]) + scale(f.y, w[:, 1]) + scale(f.z, w[:, 2])

    def _compiled(self, w: np.ndarray, n: int) -> bool:
        """Whether `kernels.frames_to_world` / `frames_to_local` may run: float32 rows, the row
        operations they fuse as written (`kernels.unchanged`)."""
        return (
            w.shape == (self.x.shape[0] * n, 3)
            and rows3(w)
            and rows3(self.x, self.y, self.z)
            and kernels.unchanged(_FRAME_FUSES)
        )

    def cos_theta(self, w_world: np.ndarray) -> np.ndarray:
        """cos(theta) = w . n of world directions (the local z coordinate)."""
        return dot(w_world, self.z)

    def take(self, idx: np.ndarray) -> Frame:
        """The frames of a subset of points (index or mask)."""
        f = Frame.__new__(Frame)
        f.x, f.y, f.z = take(self.x, idx), take(self.y, idx), take(self.z, idx)
        return f

    def repeat(self, n: int) -> Frame:
        """Each frame repeated n times consecutively (for n samples per shading point)."""
        f = Frame.__new__(Frame)
        f.x, f.y, f.z = (repeat_rows(a, n) for a in (self.x, self.y, self.z))
        return f


#: What the frames' kernels compute, as written here (`kernels.unchanged`).
_FRAME_FUSES = kernels.originals((sys.modules[__name__], "dot"), (sys.modules[__name__], "scale"))


def illum(c: np.ndarray) -> np.ndarray:
    """Illuminance (Rec. 709 luminance) of RGB rows, in single precision as CS184 computes it."""
    c = np.asarray(c, np.float32)
    return c[..., 0] * np.float32(0.2126) + c[..., 1] * np.float32(0.7152) + c[..., 2] * np.float32(0.0722)
