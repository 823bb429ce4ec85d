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
