"""An area light's samples, their weights and shadow rays (`integrators.direct`), and the sums
over each point's samples."""

from __future__ import annotations

import numpy as np
from llvmlite import ir  # (this module is imported by `kernels.warm_up` only: numba is there)
from numba.core import types
from numba.extending import intrinsic

from .base import _njit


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
def _light_points(p, k0, step, u, i0, i1, axes, wi, dist_out):
    # samples i0..i1: the light point affine(u, axes) (a chain of fused multiply-adds, as OpenBLAS),
    # d = q - p (sample i's point: row k0 + step (i - i0) of p), dist = |d|, wi = d / max(dist, 1e-30)
    one = np.float32(1)
    a00, a01, a02, a10, a11, a12 = axes[0, 0], axes[0, 1], axes[0, 2], axes[1, 0], axes[1, 1], axes[1, 2]
    a20, a21, a22 = axes[2, 0], axes[2, 1], axes[2, 2]
    for i in range(i0, i1):
        k = k0 + step * (i - i0)
        u0, u1 = u[2 * i], u[2 * i + 1]
        d0 = _fma(one, a20, _fma(u1, a10, u0 * a00)) - p[3 * k]
        d1 = _fma(one, a21, _fma(u1, a11, u0 * a01)) - p[3 * k + 1]
        d2 = _fma(one, a22, _fma(u1, a12, u0 * a02)) - p[3 * k + 2]
        dist = np.sqrt((d0 * d0 + d1 * d1) + d2 * d2)
        inv = one / max(dist, np.float32(1e-30))
        wi[3 * i], wi[3 * i + 1], wi[3 * i + 2] = d0 * inv, d1 * inv, d2 * inv
        dist_out[i] = dist


@_njit
def _light_weights(
    nz, ng, k0, step, i0, i1, wi, dist_in, nf, D, color_sum, area, physical, sides, pdf_out, valid_out, w_out
):
    # samples i0..i1 (sample i's normals: row k0 + step (i - i0)): cos_light, the pdf, validity and
    # the weight cos_theta / (n pdf) (0 where not valid)
    zero = np.float32(0)
    D0, D1, D2 = D[0], D[1], D[2]
    for i in range(i0, i1):
        k = k0 + step * (i - i0)
        w0, w1, w2 = wi[3 * i], wi[3 * i + 1], wi[3 * i + 2]
        dist = dist_in[i]
        cos_light = (w0 * D0 + w1 * D1) + w2 * D2
        pdf = (dist * dist if physical else dist) / (area * abs(cos_light))
        cos_theta = (w0 * nz[3 * k] + w1 * nz[3 * k + 1]) + w2 * nz[3 * k + 2]
        side = (ng[3 * k] * w0 + ng[3 * k + 1] * w1) + ng[3 * k + 2] * w2
        valid = (cos_theta > 0) & (cos_light < 0) & (color_sum > 0) & (pdf > 0) & ((side > 0) | (not sides))
        pdf_out[i] = pdf
        valid_out[i] = valid
        w_out[i] = cos_theta / (nf * pdf) if valid else zero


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
    nf = np.float32(n)
    color_sum = (color[0] + color[1]) + color[2]
    # First every sample, in three flat loops of few arrays each, through flat views (a row
    # stride known only at run time, or one loop over all ten arrays, keeps LLVM from turning
    # them into SIMD code: 4x slower). Then the rays of the valid samples.
    samples = u.shape[0]
    uf, wf, weightedf = u.reshape(u.size), wi.reshape(wi.size), weighted.reshape(weighted.size)
    w = np.empty(samples, np.float32)
    pf, nzf, ngf = p.reshape(p.size), nz.reshape(nz.size), ng.reshape(ng.size)
    # The two branches differ only in constants, written out so that each loop is compiled with
    # its step known: one call with the step chosen at run time leaves the n = 1 loop scalar
    # (346k samples: 4.6 -> 8.9 ms).
    if n == 1:  # one flat loop over all points: sample i is point i
        _light_points(pf, 0, 1, uf, 0, samples, axes, wf, ray_t)
        _light_weights(nzf, ngf, 0, 1, 0, samples, wf, ray_t, nf, D, color_sum, area, physical, sides,
                       pdf_out, valid_out, w)  # fmt: skip
    else:  # a loop over each point's n samples
        for k in range(p.shape[0]):
            i0, i1 = k * n, (k + 1) * n
            _light_points(pf, k, 0, uf, i0, i1, axes, wf, ray_t)
            _light_weights(nzf, ngf, k, 0, i0, i1, wf, ray_t, nf, D, color_sum, area, physical, sides,
                           pdf_out, valid_out, w)  # fmt: skip
    c0, c1, c2 = color[0], color[1], color[2]
    for i in range(samples):  # (color where cos_light < 0) x w: w is 0 unless valid, hence lit
        weightedf[3 * i], weightedf[3 * i + 1], weightedf[3 * i + 2] = c0 * w[i], c1 * w[i], c2 * w[i]
    one = np.float32(1)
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
