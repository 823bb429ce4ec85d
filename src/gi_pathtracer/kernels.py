"""Compiled kernels: a few hot NumPy expressions of the wavefront fused into one pass each.

A NumPy expression runs as a chain of whole-array passes, each reading and writing memory and
holding the GIL between them; a kernel compiled by numba (``@njit(nogil=True, cache=True)``)
runs the same arithmetic element by element in one loop, without the GIL, so threads scale.
Each kernel is named after what it computes, says in its docstring which NumPy expression it
replaces, and is tested equal to it bit for bit (`tests/test_kernels.py`): the Sobol' kernel is
integer arithmetic and table look-ups; the area-light kernel does the same float32 operations
in the same order as NumPy (its matrix products as OpenBLAS rounds them). So no image changes.

numba is a dependency; the NumPy expressions stay, as the readable reference: with
``GI_PATHTRACER_KERNELS=0`` in the environment (or without numba) they run instead. Compiled
code is cached on disk (numba's ``__pycache__``): the first process after an install compiles
(about 2 s on this 2-core machine), later ones load the cache (about 0.4 s), in `warm_up`,
before a render's clock starts.
"""

from __future__ import annotations

import os

import numpy as np

try:  # a dependency, but the NumPy expressions still run without it
    import numba
except ImportError:  # pragma: no cover - exercised by the NumPy fallback's tests
    numba = None

#: The kernels run: numba is installed and ``GI_PATHTRACER_KERNELS`` is not ``0``.
ENABLED = numba is not None and os.environ.get("GI_PATHTRACER_KERNELS", "1") != "0"


def _njit(fn):
    # error_model="numpy": a float division by zero gives inf or nan, as in NumPy, not an exception
    return numba.njit(nogil=True, cache=True, error_model="numpy")(fn) if numba is not None else fn


def originals(*places: tuple[object, str]) -> dict:
    """``{(owner, name): the attribute}`` of the NumPy functions a kernel fuses, taken when their
    module is imported, for `unchanged`."""
    return {(owner, name): getattr(owner, name) for owner, name in places}


def unchanged(fused: dict, *instances: object) -> bool:
    """Whether every NumPy function a kernel fuses is still the one it was written against: for a
    class, as the type of the matching one of `instances` sees it (a gi-check variant overrides
    a term in a subclass), else the module's own attribute (a test that mutates a function to
    see the self-test fail replaces it there). Otherwise the NumPy runs, with the change."""
    types_ = [type(x) for x in instances]
    for (owner, name), fn in fused.items():
        if isinstance(owner, type):
            seen = [t for t in types_ if issubclass(t, owner)]
            if any(getattr(t, name) is not fn for t in seen) or getattr(owner, name) is not fn:
                return False
        elif getattr(owner, name) is not fn:
            return False
    return True


#: Below this many rows a call runs the NumPy expressions: a kernel gains nothing there, and
#: NumPy's matrix products of one or two rows take other BLAS paths (other roundings).
MIN_ROWS = 64


if numba is not None:
    from llvmlite import ir
    from numba.core import types
    from numba.extending import intrinsic

    @intrinsic
    def _fma(typingctx, a, b, c):
        """``a b + c`` rounded once (float32): what OpenBLAS's matrix product does per term."""
        sig = types.float32(types.float32, types.float32, types.float32)

        def codegen(context, builder, signature, args):
            f32 = ir.FloatType()
            fn = builder.module.declare_intrinsic("llvm.fma", [f32], ir.FunctionType(f32, [f32, f32, f32]))
            return builder.call(fn, args)

        return sig, codegen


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


@_njit
def area_light_samples(
    p,
    nz,
    ng,
    u,
    n,
    axes,
    D,
    color,
    area,
    physical,
    sides,
    eps,
    weighted,
    wi,
    pdf_out,
    valid_out,
    ray_o,
    ray_d,
    ray_t,
    ray_idx,
):
    """The light-sampling half of `DirectLighting.estimate_direct_lighting_importance` for one
    area light, fused: for the n contiguous samples ``u`` (K n, 2) of each of the K points `p`
    (normals `nz`: the frames' z, `ng`: the viewer-side geometric normals), the NumPy expressions

    * ``AreaEmitter.sample_L``: ``q = affine(u, [dim_x, dim_y], corner)``, ``d = q - p``,
      ``dist = norm(d)``, ``wi = scale(d, 1 / max(dist, 1e-30))``, ``cos_light = wi @ D``,
      ``pdf = Mode.area_light_pdf(dist, cos_light, area)``, ``Li = outer(cos_light < 0, color)``;
    * ``cos_theta = light_cosine(...) = dot(wi, nz)``; ``valid = (cos_theta > 0) &
      (channel_sum(Li) > 0) & (pdf > 0)`` (and ``dot(ng, wi) > 0`` when the geometric side
      decides, `sides`); ``weighted = scale(Li, where(valid, cos_theta / (n pdf), 0))``
      (`light_sample_weight`);
    * ``shadow_ray(p, ng, wi, dist)`` of the valid samples: the origin ``spawn(p, ng, wi)``,
      the unnormalised direction ``p + wi dist - o`` and ``t_max = 1 - eps / dist``,

    in the same float32 operations and order (the matrix products as OpenBLAS rounds them:
    sums of rounded products for a vector, a chain of fused multiply-adds for `affine`), so the
    results are the same bits. Writes `weighted` and `wi` (K n, 3), `pdf_out` and `valid_out`
    (K n,), and the valid samples'
    rays into the first m rows of `ray_o`, `ray_d`, `ray_t` with their sample indices in
    `ray_idx`; returns m."""
    one, zero, nf = np.float32(1), np.float32(0), np.float32(n)
    color_sum = (color[0] + color[1]) + color[2]
    # first every sample, branch-free (so that LLVM vectorizes it), then the rays of the valid ones
    for k in range(p.shape[0]):
        px, py, pz = p[k, 0], p[k, 1], p[k, 2]
        for i in range(k * n, (k + 1) * n):
            u0, u1 = u[i, 0], u[i, 1]
            d0 = _fma(one, axes[2, 0], _fma(u1, axes[1, 0], u0 * axes[0, 0])) - px
            d1 = _fma(one, axes[2, 1], _fma(u1, axes[1, 1], u0 * axes[0, 1])) - py
            d2 = _fma(one, axes[2, 2], _fma(u1, axes[1, 2], u0 * axes[0, 2])) - pz
            dist = np.sqrt((d0 * d0 + d1 * d1) + d2 * d2)
            inv = one / max(dist, np.float32(1e-30))
            w0, w1, w2 = d0 * inv, d1 * inv, d2 * inv
            wi[i, 0], wi[i, 1], wi[i, 2] = w0, w1, w2
            cos_light = (w0 * D[0] + w1 * D[1]) + w2 * D[2]
            pdf = (dist * dist if physical else dist) / (area * abs(cos_light))
            lit = cos_light < 0
            cos_theta = (w0 * nz[k, 0] + w1 * nz[k, 1]) + w2 * nz[k, 2]
            side = (ng[k, 0] * w0 + ng[k, 1] * w1) + ng[k, 2] * w2
            valid = (cos_theta > 0) & lit & (color_sum > 0) & (pdf > 0) & ((side > 0) | (not sides))
            w = cos_theta / (nf * pdf) if valid else zero
            pdf_out[i] = pdf
            valid_out[i] = valid
            ray_t[i] = dist  # scratch: the distance, for the rays below
            weighted[i, 0] = (color[0] if lit else zero) * w
            weighted[i, 1] = (color[1] if lit else zero) * w
            weighted[i, 2] = (color[2] if lit else zero) * w
    m = 0
    for k in range(p.shape[0]):
        for i in range(k * n, (k + 1) * n):
            if not valid_out[i]:
                continue
            dist = ray_t[i]
            side = (ng[k, 0] * wi[i, 0] + ng[k, 1] * wi[i, 1]) + ng[k, 2] * wi[i, 2]
            push = eps if side >= 0 else -eps
            for c in range(3):
                o = p[k, c] + ng[k, c] * push
                ray_o[m, c] = o
                ray_d[m, c] = (p[k, c] + wi[i, c] * dist) - o
            ray_t[m] = one - eps / dist  # m <= i: the scratch of sample i is read before it is overwritten
            ray_idx[m] = i
            m += 1
    return m


@_njit
def spheres_block(o, d, t_min, t_max, center, radius2, candidates, culled, blocked):
    """The sphere half of `Accel.occluded`: sets ``blocked[i]`` where a sphere has a root of ray i
    in ``[t_min, t_max]``, testing the spheres s with ``candidates[s, i]`` (every sphere when
    not `culled`) of the rays not yet blocked. The NumPy expression is `Accel._sphere_roots`
    (float64: ``oc = o - c``, ``a = d.d``, ``b = oc.d``, ``c = oc.oc - r^2``, the stable roots
    ``q = -(b + sign(b) sqrt(b^2 - a c))``, ``q / a`` and ``c / q``, the nearer root if it is
    >= t_min, else the farther), with einsum's order of the three products ((x + z) + y). The
    float32 candidate test `Accel._sphere_candidates` is left out: it only passes over rays
    whose roots do not exist, so the result is the same."""
    for i in range(o.shape[0]):
        if blocked[i]:
            continue
        lo, hi = np.float64(t_min[i]), np.float64(t_max[i])
        for s in range(center.shape[0]):
            if culled and not candidates[s, i]:
                continue
            if _sphere_root(o, d, i, center, radius2, s, lo, hi) != np.inf:
                blocked[i] = True
                break


@_njit
def _sphere_root(o, d, i, center, radius2, s, lo, hi):
    """`Accel._sphere_roots` of ray i and sphere s in float64 (inf: no root in [lo, hi])."""
    dx, dy, dz = np.float64(d[i, 0]), np.float64(d[i, 1]), np.float64(d[i, 2])
    a = (dx * dx + dz * dz) + dy * dy
    ox = np.float64(o[i, 0]) - center[s, 0]
    oy = np.float64(o[i, 1]) - center[s, 1]
    oz = np.float64(o[i, 2]) - center[s, 2]
    b = (ox * dx + oz * dz) + oy * dy
    c = ((ox * ox + oz * oz) + oy * oy) - radius2[s]
    disc = b * b - a * c
    if not (disc >= 0 and a > 0):
        return np.inf
    q = -(b + np.copysign(np.sqrt(disc), b))
    r1 = q / a
    r2 = c / q if q != 0 else r1
    t0, t1 = min(r1, r2), max(r1, r2)
    root = t0 if t0 >= lo else t1
    return root if root >= lo and root <= hi else np.inf


@_njit
def spheres_nearest(
    o, d, t_min, t_max, center, radius, radius2, sphere_material, n_tri, t, prim, ng, ns, material
):
    """The sphere half of `Accel.intersect` (`Accel._intersect_spheres`): where a sphere's root
    of ray i (`_sphere_root`) is nearer than ``t[i]`` (the triangle hit, as float32), the hit
    becomes that sphere's: ``t = root``, its primitive ``n_tri + s``, its material and normal
    ``((o + root d) - c) / r`` in float64, rounded to float32. Spheres in order, a tie keeping the
    earlier, as the NumPy loop over spheres does."""
    for i in range(o.shape[0]):
        lo, hi = np.float64(t_min[i]), np.float64(t_max[i])
        for s in range(center.shape[0]):
            root = _sphere_root(o, d, i, center, radius2, s, lo, hi)
            if root < np.float64(t[i]):
                t[i] = np.float32(root)
                prim[i] = n_tri + s
                material[i] = sphere_material[s]
                for c in range(3):
                    nrm = np.float32(
                        ((np.float64(o[i, c]) + root * np.float64(d[i, c])) - center[s, c]) / radius[s]
                    )
                    ng[i, c] = nrm
                    ns[i, c] = nrm


@_njit
def take_rows3(a, idx, out):
    """``np.take(a, idx, axis=0)`` of an (N, 3) array into `out` (NumPy copies each 12-byte row
    through a general strided loop, about half as fast); False if an index is out of bounds."""
    n = a.shape[0]
    for i in range(idx.shape[0]):
        j = idx[i]
        if j < 0:
            j += n
        if j < 0 or j >= n:
            return False
        out[i, 0] = a[j, 0]
        out[i, 1] = a[j, 1]
        out[i, 2] = a[j, 2]
    return True


@_njit
def per_point_sums(x, n, out):
    """``np.einsum("knc->kc", x.reshape(k, n, 3))``, the (k, 3) sums of each point's n contiguous
    rows of `x` (k n, 3), added in einsum's order (row 0, then + row 1, ...)."""
    for k in range(out.shape[0]):
        s0, s1, s2 = x[k * n, 0], x[k * n, 1], x[k * n, 2]
        for i in range(k * n + 1, (k + 1) * n):
            s0 += x[i, 0]
            s1 += x[i, 1]
            s2 += x[i, 2]
        out[k, 0], out[k, 1], out[k, 2] = s0, s1, s2


@_njit
def scale_rows(a, s, out):
    """``a * s[:, None]`` for float32 (N, 3) rows and (N,) scalars (`vec.scale`'s three column
    passes in one)."""
    for i in range(a.shape[0]):
        out[i, 0] = a[i, 0] * s[i]
        out[i, 1] = a[i, 1] * s[i]
        out[i, 2] = a[i, 2] * s[i]


@_njit
def dot_rows(a, b, out):
    """``(a * b) @ [1, 1, 1]`` for float32 (N, 3) rows (`vec.dot`): the rounded products summed
    left to right, as OpenBLAS's matrix-vector product sums them."""
    for i in range(a.shape[0]):
        out[i] = (a[i, 0] * b[i, 0] + a[i, 1] * b[i, 1]) + a[i, 2] * b[i, 2]


@_njit
def add_rows(L, idx, x):
    """``L[:, idx] += x.T`` for (3, N) float32 sums `L`, distinct indices `idx` and (len(idx), 3)
    float32 `x` (`wavefront.add_rows`'s three channel passes in one); False if an index is out of
    bounds (nothing is added past it)."""
    n = L.shape[1]
    for i in range(idx.shape[0]):
        j = idx[i]
        if j < 0 or j >= n:
            return False
        L[0, j] += x[i, 0]
        L[1, j] += x[i, 1]
        L[2, j] += x[i, 2]
    return True


_warm = False


def warm_up() -> None:
    """Load every kernel (from numba's disk cache, or compile it the first time) by one call on
    tiny arrays of the types a render passes, so that the first render's timing does not pay it
    (about 0.4 s per process once cached; about 10 s the first time after an install)."""
    global _warm
    if _warm or not ENABLED:
        return
    u32, f32 = np.uint32, np.float32
    one = np.zeros(1, u32)
    tables = np.zeros((4, 256), u32), np.zeros((3, 256), f32)
    owen_sobol_points(one, one, one, 1, 3, *tables, np.zeros((1, 3), f32))
    v3, v = np.zeros((1, 3), f32), np.zeros(1, f32)
    area_light_samples(
        v3, v3, v3, np.zeros((1, 2), f32), 1, np.zeros((3, 3), f32), np.zeros(3, f32), np.zeros(3, f32),
        f32(1), False, False, f32(1), v3.copy(), v3.copy(), v.copy(), np.zeros(1, bool), v3.copy(), v3.copy(),
        v.copy(), np.zeros(1, np.int64),
    )  # fmt: skip
    c64 = np.zeros((1, 3))
    spheres_block(v3, v3, v, v, c64, np.ones(1), np.zeros((1, 1), bool), True, np.zeros(1, bool))
    i32 = np.zeros(1, np.int32)
    spheres_nearest(
        v3,
        v3,
        v,
        v,
        c64,
        np.ones(1),
        np.ones(1),
        i32,
        0,
        v.copy(),
        i32.copy(),
        v3.copy(),
        v3.copy(),
        i32.copy(),
    )
    take_rows3(v3, np.zeros(1, np.int64), v3.copy())
    per_point_sums(v3, 1, v3.copy())
    scale_rows(v3, v, v3.copy())
    dot_rows(v3, v3, v.copy())
    add_rows(np.zeros((3, 1), f32), np.zeros(1, np.int64), v3)
    _warm = True
