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
def _to_float(r):
    # `sobol._to_float` without its tables: the reversed number's top 24 bits times 2^-24 (exact)
    return np.float32(_reverse_bits(r) >> np.uint32(8)) * np.float32(1.0 / (1 << 24))


@_njit
def _sobol1_reversed(i):
    # `sobol._sobol1_reversed` without its tables: bit j of rev(C1 i) is the XOR of the bits k
    # of i with binom(k, j) odd, i.e. (Lucas) with j a subset of k: a superset-XOR transform
    # over the five bits of the position, five masked shift-XORs. Both are linear over GF(2),
    # so agreeing on the 32 unit vectors makes them equal (tests/test_kernels.py checks it).
    y = np.uint32(i ^ ((i >> np.uint32(1)) & np.uint32(0x55555555)))
    y = np.uint32(y ^ ((y >> np.uint32(2)) & np.uint32(0x33333333)))
    y = np.uint32(y ^ ((y >> np.uint32(4)) & np.uint32(0x0F0F0F0F)))
    y = np.uint32(y ^ ((y >> np.uint32(8)) & np.uint32(0x00FF00FF)))
    return np.uint32(y ^ ((y >> np.uint32(16)) & np.uint32(0x0000FFFF)))


@_njit
def _pair_seeds(pixel_hash, dim_hash, add, seeds):
    # `SobolSampler._pair_seed` per path: _fmix32(pixel_hash ^ (dim_hash + add))
    if dim_hash.shape[0] == 1:  # one dimension for all: a scalar, so that the loop vectorizes
        dh = np.uint32(dim_hash[0] + add)
        for j in range(pixel_hash.shape[0]):
            seeds[j] = _fmix32(np.uint32(pixel_hash[j] ^ dh))
    else:
        for j in range(pixel_hash.shape[0]):
            seeds[j] = _fmix32(np.uint32(pixel_hash[j] ^ np.uint32(dim_hash[j] + add)))


@_njit
def owen_sobol_points(index_rev, pixel_hash, dim_hash, repeat, dims, out):
    """Owen-scrambled padded 2D Sobol' points, (M, dims) float32 into `out`: the fused form of
    `sobol.SobolSampler._points` with its seeds ``_pair_seed(repeat_rows(pixel_hash, repeat),
    dim_hash, pair)`` -- per dimension pair, ``_fmix32`` of the seed, ``_laine_karras`` of the
    index and of each coordinate, ``_sobol1_reversed`` and ``_to_float`` -- for element i of
    `index_rev` (uint32, the bit-reversed sequence indices) with ``pixel_hash[i // repeat]``
    and ``dim_hash[i // repeat]`` (or ``dim_hash[0]`` when it has one entry).

    Written for SIMD: each step is a flat loop of integer arithmetic into a contiguous scratch
    array (the tables' look-ups replaced by their exact arithmetic forms; a strided store, or
    a look-up, in the loop would keep it scalar, about 10x slower), then copied into its column."""
    m, k = index_rev.shape[0], pixel_hash.shape[0]
    path_seeds = np.empty(k, np.uint32)
    seeds = path_seeds if repeat == 1 else np.empty(m, np.uint32)
    indices = np.empty(m, np.uint32)
    column = np.empty(m, np.float32)
    mix1 = np.uint32(0x68E31DA4)  # _derived_seed(seed, k): seed ^ (0x68E31DA4 k)
    mix2 = np.uint32((0x68E31DA4 * 2) & 0xFFFFFFFF)
    for pair in range(0, dims, 2):  # padding: every further pair is one more dimension
        _pair_seeds(pixel_hash, dim_hash, np.uint32((pair * 0x9E3779B9) & 0xFFFFFFFF), path_seeds)
        if repeat > 1:  # nested loops, not i // repeat: a 64-bit division costs ~40 cycles
            for j in range(k):
                for i in range(j * repeat, (j + 1) * repeat):
                    seeds[i] = path_seeds[j]
        for i in range(m):
            indices[i] = _reverse_bits(_laine_karras(index_rev[i], seeds[i]))
        for i in range(m):
            column[i] = _to_float(_laine_karras(indices[i], _derived_seed(seeds[i], mix1)))
        for i in range(m):
            out[i, pair] = column[i]
        if pair + 1 < dims:
            for i in range(m):
                y = _laine_karras(_sobol1_reversed(indices[i]), _derived_seed(seeds[i], mix2))
                column[i] = _to_float(y)
            for i in range(m):
                out[i, pair + 1] = column[i]


@_njit
def path_hashes(pid, seed_hash, shift, rep_bits, pixel_hash, index_rev):
    """`SobolSampler._pixel_hash` and ``_reverse_bits(_sequence_index(pid))`` of uint64 path ids
    `pid`, in one pass: ``fmix32(uint32(pid >> shift) ^ seed_hash)`` (with replicates, K =
    2^rep_bits > 1, then ``fmix32(h ^ fmix32(uint32(pid & (K - 1)) + 0x2545F491))``) and the
    bit-reversed ``uint32((pid & (2^shift - 1)) >> rep_bits)``."""
    low = np.uint64((1 << shift) - 1)
    sh = np.uint64(shift)
    rb = np.uint64(rep_bits)
    rep_mask = np.uint64((1 << rep_bits) - 1)
    for i in range(pid.shape[0]):
        p = pid[i]
        h = _fmix32(np.uint32(np.uint32((p >> sh) & np.uint64(0xFFFFFFFF)) ^ seed_hash))
        if rep_bits:
            r = np.uint32(np.uint32(p & rep_mask) + np.uint32(0x2545F491))
            h = _fmix32(np.uint32(h ^ _fmix32(r)))
        pixel_hash[i] = h
        index_rev[i] = _reverse_bits(np.uint32(((p & low) >> rb) & np.uint64(0xFFFFFFFF)))
