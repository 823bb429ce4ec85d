"""The limit: raw embreex throughput on the scene's own incoherent rays.

Rays leave points where camera rays hit the scene, in uniformly random directions: the kind of
rays a path tracer's bounces and shadow rays are. Every gi_pathtracer ray goes through these
calls, so their rate is the ceiling of the design.
"""

from __future__ import annotations

import threading
import time

import numpy as np


def embree_limit(scene, n: int = 1_000_000, threads=(1, 2)) -> dict:
    """Mrays/s of bare ``EmbreeScene.run`` calls (INTERSECT and OCCLUDED, 1 and N threads)."""
    from gi_pathtracer.camera import Camera
    from gi_pathtracer.integrators import make_context
    from gi_pathtracer.modes import CS184

    ctx = make_context(scene, CS184)
    cam = Camera.cs184(scene, 480, 360)
    rng = np.random.default_rng(0)
    o, d = cam.generate_rays(rng.integers(0, 480, n), rng.integers(0, 360, n), rng.uniform(size=(n, 2)))
    hits = ctx.accel.intersect(o, d, cam.znear, cam.zfar)
    p = hits.p[hits.hit]
    w = rng.normal(size=p.shape).astype(np.float32)
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    origins = ctx.accel.spawn(p, hits.ng[hits.hit], w)
    emb = ctx.accel._embree
    out = {"rays": int(len(origins))}
    for query in ("INTERSECT", "OCCLUDED"):
        for t in threads:
            edges = np.linspace(0, len(origins), t + 1).astype(int)
            chunks = [
                slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)
            ]  # contiguous views: no gather timed
            best = np.inf
            for _ in range(3):  # best of 3: the machine's other load only ever slows a run down

                def work(idx, q=query):
                    kw = {"output": 1} if q == "INTERSECT" else {"query": "OCCLUDED"}
                    emb.run(origins[idx], w[idx], dists=np.full(idx.stop - idx.start, 1e37, np.float32), **kw)

                start = time.perf_counter()
                pool = [threading.Thread(target=work, args=(c,)) for c in chunks]
                for x in pool:
                    x.start()
                for x in pool:
                    x.join()
                best = min(best, time.perf_counter() - start)
            out[f"{query.lower()}_{t}t_Mrays_s"] = len(origins) / best / 1e6
    return out
