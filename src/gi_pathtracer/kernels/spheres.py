"""The analytic spheres' halves of `Accel.occluded` and `Accel.intersect`."""

from __future__ import annotations

import numpy as np

from .base import _njit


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
