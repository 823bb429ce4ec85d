"""The Owen-scrambled Sobol' points of `gi_pathtracer.sobol`, in one pass."""

from __future__ import annotations

import numpy as np

from .base import _njit


@_njit
def _fmix32(x):
    x = np.uint32(x ^ (x >> np.uint32(16)))
    x = np.uint32(x * np.uint32(0x85EBCA6B))
    x = np.uint32(x ^ (x >> np.uint32(13)))
    x = np.uint32(x * np.uint32(0xC2B2AE35))
    return np.uint32(x ^ (x >> np.uint32(16)))


@_njit
def _reverse_bits(x):
    x = np.uint32((x >> np.uint32(16)) | (x << np.uint32(16)))
    x = np.uint32(
        ((x >> np.uint32(8)) & np.uint32(0x00FF00FF)) | ((x & np.uint32(0x00FF00FF)) << np.uint32(8))
    )
    x = np.uint32(
        ((x >> np.uint32(4)) & np.uint32(0x0F0F0F0F)) | ((x & np.uint32(0x0F0F0F0F)) << np.uint32(4))
    )
    x = np.uint32(
        ((x >> np.uint32(2)) & np.uint32(0x33333333)) | ((x & np.uint32(0x33333333)) << np.uint32(2))
    )
    return np.uint32(
        ((x >> np.uint32(1)) & np.uint32(0x55555555)) | ((x & np.uint32(0x55555555)) << np.uint32(1))
    )


@_njit
def _laine_karras(x, seed):
    x = np.uint32(x ^ np.uint32(x * np.uint32(0x3D20ADEA)))
    x = np.uint32(x + seed)
    x = np.uint32(x * np.uint32((seed >> np.uint32(16)) | np.uint32(1)))
    x = np.uint32(x ^ np.uint32(x * np.uint32(0x05526C56)))
    return np.uint32(x ^ np.uint32(x * np.uint32(0x53A22864)))


@_njit
def _derived_seed(seed, k_mix):
    s = np.uint32(seed ^ k_mix)
    s = np.uint32(np.uint32(s ^ (s >> np.uint32(15))) * np.uint32(0x2C1B3C6D))
    return np.uint32(s ^ (s >> np.uint32(12)))


@_njit
def _to_float(r, ftab):
    return (
        ftab[0, r & np.uint32(255)]
        + ftab[1, (r >> np.uint32(8)) & np.uint32(255)]
        + ftab[2, (r >> np.uint32(16)) & np.uint32(255)]
    )


@_njit
def _sobol1_reversed(i, sobol1):
    y = sobol1[0, i & np.uint32(255)] ^ sobol1[1, (i >> np.uint32(8)) & np.uint32(255)]
    y = y ^ sobol1[2, (i >> np.uint32(16)) & np.uint32(255)]
    return np.uint32(y ^ sobol1[3, i >> np.uint32(24)])


@_njit
def owen_sobol_points(index_rev, pixel_hash, dim_hash, repeat, dims, sobol1, ftab, out):
    """Owen-scrambled padded 2D Sobol' points, (M, dims) float32 into `out`: the fused form of
    `sobol.SobolSampler._points` with its seeds ``_pair_seed(repeat_rows(pixel_hash, repeat),
    dim_hash, pair)`` -- per dimension pair, ``_fmix32`` of the seed, ``_laine_karras`` of the
    index and of each coordinate, ``_sobol1_reversed`` and ``_to_float`` -- for element i of
    `index_rev` (uint32, the bit-reversed sequence indices) with ``pixel_hash[i // repeat]``
    and ``dim_hash[i // repeat]`` (or ``dim_hash[0]`` when it has one entry)."""
    m = index_rev.shape[0]
    one_dim = dim_hash.shape[0] == 1
    mix1 = np.uint32(0x68E31DA4)  # _derived_seed(seed, k): seed ^ (0x68E31DA4 k)
    mix2 = np.uint32((0x68E31DA4 * 2) & 0xFFFFFFFF)
    for j in range(m // repeat):  # nested loops, not i // repeat: a 64-bit division costs ~40 cycles
        ph = pixel_hash[j]
        dh = dim_hash[0] if one_dim else dim_hash[j]
        for pair in range(0, dims, 2):
            seed = _fmix32(np.uint32(ph ^ np.uint32(dh + np.uint32((pair * 0x9E3779B9) & 0xFFFFFFFF))))
            seed1, seed2 = _derived_seed(seed, mix1), _derived_seed(seed, mix2)
            for i in range(j * repeat, (j + 1) * repeat):
                idx = _reverse_bits(_laine_karras(index_rev[i], seed))
                out[i, pair] = _to_float(_laine_karras(idx, seed1), ftab)
                if pair + 1 < dims:
                    out[i, pair + 1] = _to_float(_laine_karras(_sobol1_reversed(idx, sobol1), seed2), ftab)
