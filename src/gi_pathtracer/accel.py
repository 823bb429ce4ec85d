"""Ray-scene intersection for whole batches: one Embree scene over all triangles (embreex) plus
analytic ray-sphere roots in NumPy, merged by nearest distance.

Ray segments and self-intersection
----------------------------------
embreex always starts rays at t = 0 (it exposes no `tnear`), so a segment ``[t_min, t_max]`` is
traced as the ray from ``o + t_min d`` over ``t_max - t_min`` and the distance shifted back;
in exact arithmetic that is the same segment.

Rays leaving a surface start from `spawn`: the hit point pushed along the *geometric* normal, to
the side the new direction leaves on, by `Accel.epsilon` (1e-4 x the scene's size, at least 1e-4).
Offsetting along the normal rather than along the ray keeps grazing rays from re-hitting their own
surface in float32, which a plain ``t_min`` (CS184's ``EPS_F = 1e-5`` in double precision) does not.
Shadow rays stop `epsilon` short of the light sample point.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import numpy as np

from . import kernels
from .scene.model import Scene
from .vec import dot, normalize, scale, take

_FAR = np.float32(1e37)  # embreex's "no limit"


@dataclass
class Hits:
    """Result of `Accel.intersect` for N rays (arrays of length N)."""

    hit: np.ndarray  # (N,) bool
    t: np.ndarray  # (N,) float32, inf where missed
    p: np.ndarray  # (N, 3) float32 hit points (origin where missed)
    ng: np.ndarray  # (N, 3) float32 unit geometric normal (triangle winding / sphere outward)
    ns: np.ndarray  # (N, 3) float32 unit shading normal (interpolated vertex normals)
    material: np.ndarray  # (N,) int32 material id, -1 where missed
    prim: np.ndarray  # (N,) int32 primitive id (triangles 0..F-1, spheres F..F+S-1), -1 where missed

    def __len__(self) -> int:
        return int(self.hit.shape[0])

    def take(self, idx: np.ndarray) -> Hits:
        """The hits of a subset of rays (index or mask)."""
        if not isinstance(idx, slice):
            idx = np.asarray(idx)
            idx = np.flatnonzero(idx) if idx.dtype == bool else idx
        return Hits(
            *(take(a, idx) for a in (self.hit, self.t, self.p, self.ng, self.ns, self.material, self.prim))
        )


class Accel:
    """Intersection structure of a `Scene`, built once and shared by all threads.

    Parameters
    ----------
    scene : Scene
        The scene whose triangles go into Embree and whose spheres are intersected analytically.
    texels : textures.Texels, optional
        Where the texels of textured materials are (`textures.with_texels`).
    """

    def __init__(self, scene: Scene, texels=None) -> None:
        self.scene = scene
        self.texels = texels  # textures.Texels: hits on textured faces get a texel's material
        self.n_tri = scene.n_triangles
        self.vertices = np.ascontiguousarray(scene.vertices, np.float32)
        self.faces = np.ascontiguousarray(scene.faces, np.int32)
        self.vnormals = np.ascontiguousarray(scene.normals, np.float32)
        self.face_material = np.ascontiguousarray(scene.face_material, np.int32)
        v = self.vertices.astype(np.float64)
        if self.n_tri:
            a, b, c = v[self.faces[:, 0]], v[self.faces[:, 1]], v[self.faces[:, 2]]
            self.face_ng = normalize(np.cross(b - a, c - a)).astype(np.float32)
        else:
            self.face_ng = np.zeros((0, 3), np.float32)
        # Faces whose three vertex normals are equal (flat walls: most hits in box scenes) shade
        # with that normal as is; only the others interpolate.
        vn = self.vnormals[self.faces] if self.n_tri else np.zeros((0, 3, 3), np.float32)
        self.face_curved = ~(np.all(vn[:, 0] == vn[:, 1], axis=1) & np.all(vn[:, 0] == vn[:, 2], axis=1))
        flat_n = vn[:, 0].astype(np.float64) if self.n_tri else np.zeros((0, 3))
        length = np.linalg.norm(flat_n, axis=1, keepdims=True)
        self.face_flat_ns = np.where(length > 1e-12, flat_n / np.maximum(length, 1e-30), self.face_ng).astype(
            np.float32
        )
        self.sphere_center = scene.sphere_center.astype(np.float64)
        self.sphere_radius = scene.sphere_radius.astype(np.float64)
        self.sphere_material = scene.sphere_material.astype(np.int32)
        # float32 copies for the candidate test of all rays against all spheres (`_sphere_candidates`)
        self._c32 = self.sphere_center.astype(np.float32)
        self._cc = np.sum(self.sphere_center**2, axis=1).astype(np.float32)[:, None]
        self._r2 = (self.sphere_radius**2).astype(np.float32)[:, None]
        self._radius2 = self.sphere_radius**2  # float64, as `_sphere_roots` squares it
        self._spheres = (self.sphere_center, self.sphere_radius, self._radius2, self.sphere_material)
        lo, hi = scene.bounds()
        size = float(max(np.max(np.abs(lo)), np.max(np.abs(hi)), 1.0))
        #: Spawn/shadow offset, relative to the scene's coordinate magnitude (float32 safety).
        self.epsilon = np.float32(1e-4 * size)
        #: Rays traced so far (intersect + occluded), for the summary line and benchmarks.
        self.rays_traced = 0
        #: Thread-seconds spent inside intersect/occluded (Embree + spheres), for the time split.
        self.seconds = 0.0
        #: The part of `seconds` spent inside embreex's own calls.
        self.embree_seconds = 0.0
        self._count_lock = threading.Lock()
        self._embree = None
        if self.n_tri:
            from embreex import mesh_construction, rtcore_scene

            self._embree = rtcore_scene.EmbreeScene()
            mesh_construction.TriangleMesh(self._embree, self.vertices, self.faces)
            # embreex commits lazily on the first query: do it now, not racing in worker threads.
            one = np.zeros((1, 3), np.float32)
            self._embree.run(one, one + np.float32([0, 0, 1]), query="OCCLUDED")

    # ----------------------------------------------------------------------------------------
    def intersect(
        self,
        origins: np.ndarray,
        dirs: np.ndarray,
        t_min: float | np.ndarray = 0.0,
        t_max: float | np.ndarray = np.inf,
    ) -> Hits:
        """Nearest hit of each ray ``o + t d`` with ``t_min <= t <= t_max``.

        Parameters
        ----------
        origins, dirs : (N, 3) float arrays
            Ray origins and directions (directions need not be unit; t is in units of |d|).
        t_min, t_max : float or (N,) arrays
            The ray segment.

        Returns
        -------
        Hits
        """
        start = time.perf_counter()
        o, d, t_min, t_max = self._rays(origins, dirs, t_min, t_max)
        n = o.shape[0]
        if self._embree is not None and n:
            # Gather per-face data for every ray (most rays hit a triangle) and blank the misses:
            # cheaper than scattering the hits into blank arrays.
            r = self._embree_query(o, d, t_min, t_max, output=1)
            tri = r["primID"]
            got = (tri >= 0) & (r["geomID"] >= 0)
            f = np.where(got, tri, 0)
            t = np.where(got, r["tfar"] + t_min, np.float32(np.inf)).astype(np.float32, copy=False)
            prim = np.where(got, tri, -1).astype(np.int32, copy=False)
            material = np.where(got, np.take(self.face_material, f), -1).astype(np.int32, copy=False)
            if self.texels is not None:
                material = self.texels.pick(material, f, r["u"], r["v"], o, d).astype(np.int32, copy=False)
            ng = np.take(self.face_ng, f, axis=0)
            ns = np.take(self.face_flat_ns, f, axis=0)
            curved = np.nonzero(got & np.take(self.face_curved, f))[0]
            if curved.size:
                ns[curved] = self._interpolated_normals(
                    np.take(f, curved),
                    np.take(r["u"], curved),
                    np.take(r["v"], curved),
                    np.take(ng, curved, axis=0),
                )
            if not np.all(got):
                ng[~got] = 0
                ns[~got] = 0
        else:
            t = np.full(n, np.inf, np.float32)
            prim = np.full(n, -1, np.int32)
            ng = np.zeros((n, 3), np.float32)
            ns = np.zeros((n, 3), np.float32)
            material = np.full(n, -1, np.int32)

        if self.sphere_radius.size and n:
            if self._compiled_sphere_tests(n):
                lo, hi = np.ascontiguousarray(t_min, np.float32), np.ascontiguousarray(t_max, np.float32)
                kernels.spheres_nearest(o, d, lo, hi, *self._spheres, self.n_tri, t, prim, ng, ns, material)
            else:
                self._intersect_spheres(o, d, t_min, t_max, t, prim, ng, ns, material)

        hit = prim >= 0
        p = o + scale(d, np.where(hit, t, 0).astype(np.float32))
        self._timed(start)
        return Hits(hit, t, p.astype(np.float32), ng, ns, material, prim)

    def _interpolated_normals(
        self, f: np.ndarray, u: np.ndarray, w: np.ndarray, face_ng: np.ndarray
    ) -> np.ndarray:
        """Unit shading normals at barycentrics (u, w) of faces f: the vertex normals
        interpolated, or the face normal where they cancel."""
        fv = np.take(self.faces, f, axis=0)
        vn = self.vnormals
        interp = (
            scale(np.take(vn, fv[:, 0], axis=0), 1 - u - w)
            + scale(np.take(vn, fv[:, 1], axis=0), u)
            + scale(np.take(vn, fv[:, 2], axis=0), w)
        )
        nrm = np.sqrt(dot(interp, interp))
        good = nrm > 1e-12
        shading = scale(interp, 1 / np.where(good, nrm, 1))
        if not np.all(good):  # degenerate vertex normals: fall back to the face normal
            shading[~good] = face_ng[~good]
        return shading

    def _sphere_candidates(self, o: np.ndarray, d: np.ndarray, spheres=slice(None)) -> np.ndarray:
        """(S, N) bool: may ray n hit sphere s (of `spheres`, default all)? A float32
        discriminant test of every ray against every sphere, cheap enough to run on all rays,
        that keeps borderline rays.

        It expands ``|o - c|^2`` and ``(o - c) . d`` so that the per-sphere work is two matrix
        products (``C @ o.T``, ``C @ d.T``) instead of (N, 3) arithmetic per sphere. The expansion
        cancels in float32, hence the tolerance: 1e-5 of the terms' size, far above their rounding.
        """
        c32, cc, r2 = self._c32[spheres], self._cc[spheres], self._r2[spheres]
        od, oo, dd = dot(o, d), dot(o, o), dot(d, d)
        b = od - c32 @ d.T  # (o - c) . d
        c = oo - 2 * (c32 @ o.T) + (cc - r2)  # |o - c|^2 - r^2
        disc = b * b - dd * c
        return disc >= np.float32(-1e-5) * (b * b + dd * (oo + cc + r2))

    def _sphere_roots(
        self, o: np.ndarray, d: np.ndarray, s: int, t_min: np.ndarray, t_max: np.ndarray
    ) -> np.ndarray:
        """Nearest root in [t_min, t_max] of each ray with sphere s (inf if none), in float64.

        As in CS184: the nearer root if it is >= t_min, else the farther one. The rays given are
        the candidates of `_sphere_candidates`; the roots use the numerically stable formula.
        """
        oc64 = o.astype(np.float64) - self.sphere_center[s]
        d64 = d.astype(np.float64)
        a64 = np.einsum("ij,ij->i", d64, d64)
        b64 = np.einsum("ij,ij->i", oc64, d64)
        c64 = np.einsum("ij,ij->i", oc64, oc64) - self.sphere_radius[s] ** 2
        disc64 = b64 * b64 - a64 * c64
        ok = (disc64 >= 0) & (a64 > 0)
        sq = np.sqrt(np.where(ok, disc64, 0.0))
        # Stable roots: q = -(b + sign(b) sqrt(disc)); t = q / a and c / q.
        q = -(b64 + np.copysign(sq, b64))
        with np.errstate(divide="ignore", invalid="ignore"):
            r1 = q / a64
            r2 = np.where(q != 0, c64 / q, r1)
        t0 = np.minimum(r1, r2)
        t1 = np.maximum(r1, r2)
        lo = t_min.astype(np.float64)
        hi = t_max.astype(np.float64)
        root = np.where(t0 >= lo, t0, t1)
        return np.where(ok & (root >= lo) & (root <= hi), root, np.inf)

    def _intersect_spheres(self, o, d, t_min, t_max, t, prim, ng, ns, material) -> None:
        candidates = self._sphere_candidates(o, d)
        for s in range(self.sphere_radius.size):  # spheres are few; the ray loop is vectorized
            cand = np.nonzero(candidates[s])[0]
            if cand.size == 0:
                continue
            root = self._sphere_roots(
                np.take(o, cand, axis=0),
                np.take(d, cand, axis=0),
                s,
                np.take(t_min, cand),
                np.take(t_max, cand),
            )
            closer = root < np.take(t, cand)
            if not np.any(closer):
                continue
            idx = cand[closer]
            root = root[closer]
            t[idx] = root
            prim[idx] = self.n_tri + s
            pt = np.take(o, idx, axis=0).astype(np.float64) + root[:, None] * np.take(d, idx, axis=0).astype(
                np.float64
            )
            nrm = ((pt - self.sphere_center[s]) / self.sphere_radius[s]).astype(np.float32)
            ng[idx] = nrm
            ns[idx] = nrm
            material[idx] = self.sphere_material[s]

    # ----------------------------------------------------------------------------------------
    def occluded(
        self,
        origins: np.ndarray,
        dirs: np.ndarray,
        t_max: float | np.ndarray = np.inf,
        t_min: float | np.ndarray = 0.0,
        sphere_candidates: np.ndarray | None = None,
    ) -> np.ndarray:
        """(N,) bool: does anything lie on the segment ``o + t d``, ``t_min <= t <= t_max``?

        `sphere_candidates` (S, N) bool, if given, says which rays may hit which sphere (a
        conservative cull such as `spheres_near_segments`); by default every ray is tested.
        """
        start = time.perf_counter()
        o, d, t_min, t_max = self._rays(origins, dirs, t_min, t_max)
        n = o.shape[0]
        blocked = np.zeros(n, bool)
        if self._embree is not None and n:
            blocked |= self._embree_query(o, d, t_min, t_max, query="OCCLUDED") != -1
        if self.sphere_radius.size and n and self._compiled_sphere_tests(n):
            culled = sphere_candidates is not None
            cand = np.ascontiguousarray(sphere_candidates) if culled else np.zeros((1, 1), bool)
            lo, hi = np.ascontiguousarray(t_min, np.float32), np.ascontiguousarray(t_max, np.float32)
            kernels.spheres_block(o, d, lo, hi, self.sphere_center, self._radius2, cand, culled, blocked)
        elif self.sphere_radius.size and n:
            candidates = self._sphere_candidates(o, d) if sphere_candidates is None else sphere_candidates
            for s in range(self.sphere_radius.size):
                idx = np.nonzero(candidates[s] & ~blocked)[0]
                if idx.size and sphere_candidates is not None:  # a coarse cull: refine per ray
                    idx = idx[
                        self._sphere_candidates(np.take(o, idx, axis=0), np.take(d, idx, axis=0), [s])[0]
                    ]
                if idx.size == 0:
                    continue
                root = self._sphere_roots(
                    np.take(o, idx, axis=0),
                    np.take(d, idx, axis=0),
                    s,
                    np.take(t_min, idx),
                    np.take(t_max, idx),
                )
                blocked[idx[np.isfinite(root)]] = True
        self._timed(start)
        return blocked

    def _compiled_sphere_tests(self, n: int) -> bool:
        """Whether `intersect` and `occluded` may test their n rays against the spheres by
        `kernels.spheres_nearest` and `kernels.spheres_block`: the kernels run, the batch is large
        enough, and the sphere tests are not overridden (gi-check's root mistakes)."""
        return kernels.ENABLED and n >= kernels.MIN_ROWS and kernels.unchanged(_SPHERE_TESTS, self)

    def spheres_near_segments(self, p: np.ndarray, center: np.ndarray, radius: float) -> np.ndarray:
        """(S, K) bool: may sphere s block a shadow ray from (near) p[k] to any point of the ball
        (center, radius)? A conservative cull, run once per shading point for all its shadow
        rays toward one light instead of on every ray.

        Such a ray lies within ``radius + epsilon`` of the segment from p to the center (a point
        a fraction t along it is within ``t radius`` of the same fraction along the central
        segment, and its origin within epsilon of p), so a sphere farther than its own radius
        plus that (and a margin for float32 rays) from the central segment cannot block it.
        """
        # With w = c - p and a = center - p, the squared distance from c to the point a fraction
        # t along the segment is |w|^2 - 2 t w.a + t^2 |a|^2, minimal at t = w.a / |a|^2 clamped
        # to [0, 1]. All dot products come from one float64 matrix product of the points with
        # the sphere centres and the light's centre (cancellation there is far below the margin).
        p64 = p.astype(np.float64)
        center = np.asarray(center, np.float64)
        c = self.sphere_center  # (S, 3)
        cp = c @ p64.T  # (S, K): c . p
        pl = p64 @ center  # (K,): p . center
        pp = np.einsum("ij,ij->i", p64, p64)
        ww = (c * c).sum(axis=1)[:, None] - 2 * cp + pp  # |w|^2
        wa = (c @ center)[:, None] - cp - pl + pp  # w . a
        aa = np.maximum(center @ center - 2 * pl + pp, 1e-300)  # |a|^2
        t = np.clip(wa / aa, 0, 1)
        reach = (self.sphere_radius + radius + 4 * float(self.epsilon))[:, None]
        return ww - t * (2 * wa - t * aa) <= reach * reach

    def _rays(self, origins, dirs, t_min, t_max):
        """float32 contiguous rays and (N,) segment bounds; counts the rays."""
        o = np.ascontiguousarray(origins, np.float32)
        d = np.ascontiguousarray(dirs, np.float32)
        n = o.shape[0]
        with self._count_lock:
            self.rays_traced += n
        return (
            o,
            d,
            np.broadcast_to(np.asarray(t_min, np.float32), (n,)),
            np.broadcast_to(np.asarray(t_max, np.float32), (n,)),
        )

    def _timed(self, start: float) -> None:
        with self._count_lock:
            self.seconds += time.perf_counter() - start

    def _embree_query(self, o, d, t_min, t_max, **kwargs):
        """embreex rays start at t = 0: trace the segment from o + t_min d over t_max - t_min."""
        shifted = np.ascontiguousarray(o + t_min[:, None] * d, np.float32) if np.any(t_min) else o
        dists = np.minimum(t_max - t_min, _FAR).astype(np.float32)  # a fresh array: embreex writes into it
        start = time.perf_counter()
        out = self._embree.run(shifted, d, dists=dists, **kwargs)
        with self._count_lock:
            self.embree_seconds += time.perf_counter() - start
        return out

    def spawn(self, p: np.ndarray, ng: np.ndarray, w: np.ndarray) -> np.ndarray:
        """Origins for rays leaving surface points `p` along `w`: pushed off the surface along
        the geometric normal `ng`, to the side `w` points to."""
        side = np.where(dot(ng, w) >= 0, self.epsilon, -self.epsilon).astype(np.float32, copy=False)
        return (p + scale(ng, side)).astype(np.float32, copy=False)


#: What `kernels.spheres_block` and `kernels.spheres_nearest` compute, as written here.
_SPHERE_TESTS = kernels.originals(
    (Accel, "_sphere_roots"), (Accel, "_sphere_candidates"), (Accel, "_intersect_spheres")
)
