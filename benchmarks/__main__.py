"""Benchmark suite, first part: ``python -m benchmarks [--scale 0.125] [--json out.json]``.

Prints a table and writes JSON with, in one run on one machine:

1. the limit: raw embreex throughput (INTERSECT and OCCLUDED, 1 and 2 threads) on incoherent rays
   from the scene's own surfaces;
2. gi_pathtracer on the seed command (CBspheres_lambertian layout, ``-l 16 -m 5 -r 480 360``) with
   spp scaled by ``--scale`` (1 = the full ``-s 64``), and the ``-l 1`` path-tracing setting;
3. Mitsuba 3 ``scalar_rgb`` on the same scene converted from our Scene, same view and depth.

The time split so far is ray queries (Embree + analytic spheres) vs everything else.
Still to come (issue 6): a finer split, Mitsuba ``llvm_ad_rgb``, RMSE-vs-time curves, scaling.
"""

from __future__ import annotations

import argparse
import json
import os
import threading
import time

import numpy as np

import gi_pathtracer as gp
from gi_pathtracer.camera import Camera
from gi_pathtracer.integrators import make_context
from gi_pathtracer.modes import CS184

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(HERE, "..", "scenes", "CBspheres_lambertian.dae")


def embree_limit(scene, n: int = 1_000_000) -> dict:
    """Mrays/s of bare embreex calls on incoherent rays leaving the scene's surfaces."""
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
    out = {}
    for query in ("INTERSECT", "OCCLUDED"):
        for threads in (1, 2):
            chunks = np.array_split(np.arange(len(origins)), threads)

            def work(idx, q=query):
                kw = {"output": 1} if q == "INTERSECT" else {"query": "OCCLUDED"}
                emb.run(origins[idx], w[idx], dists=np.full(len(idx), 1e37, np.float32), **kw)

            t = time.perf_counter()
            ts = [threading.Thread(target=work, args=(c,)) for c in chunks]
            for x in ts:
                x.start()
            for x in ts:
                x.join()
            out[f"{query.lower()}_{threads}t_Mrays_s"] = len(origins) / (time.perf_counter() - t) / 1e6
    return out


def ours(scene, spp: int, light_samples: int) -> dict:
    r = gp.render(scene, spp=spp, light_samples=light_samples, max_depth=5, resolution=(480, 360), threads=2,
                  adaptive=(32, 0.0), seed=1)
    threads = 2
    return {"seconds": r.stats.seconds, "samples_per_s": r.stats.camera_samples / r.stats.seconds,
            "Mrays_s": r.stats.rays / r.stats.seconds / 1e6, "rays": r.stats.rays,
            # thread-seconds in ray queries over the thread-seconds available
            "ray_query_share": r.stats.intersect_seconds / (threads * r.stats.seconds)}


def mitsuba(scene, spp: int) -> dict:
    try:
        from gi_pathtracer.interop import mitsuba as gm
    except ImportError:
        return {"error": "mitsuba not installed (pip install mitsuba)"}
    cam = Camera.cs184(scene, 480, 360)
    t = time.perf_counter()
    gm.render(scene, cam, max_depth=5, spp=spp, seed=1, variant="scalar_rgb")
    return {"seconds": time.perf_counter() - t, "variant": "scalar_rgb", "mode": "physical"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scale", type=float, default=0.125, help="fraction of the seed command's 64 spp [0.125]")
    ap.add_argument("--json", default="benchmark.json")
    a = ap.parse_args()
    scene = gp.load_scene(SCENE)
    spp = max(1, round(64 * a.scale))
    results = {"machine_cores": os.cpu_count(), "spp": spp, "scale": a.scale}
    results["embree"] = embree_limit(scene)
    results["ours_l16"] = ours(scene, spp, 16)
    results["ours_l1"] = ours(scene, spp, 1)
    results["mitsuba_scalar_rgb"] = mitsuba(scene, spp)
    print(f"{'what':44s} {'figure':>14s}")
    for k, v in results["embree"].items():
        print(f"{'embree ' + k:44s} {v:14.2f}")
    for k in ("ours_l16", "ours_l1"):
        r = results[k]
        print(f"{k + f' (-s {spp} -m 5 -t 2) seconds':44s} {r['seconds']:14.2f}")
        print(f"{k + ' Mrays/s':44s} {r['Mrays_s']:14.2f}")
        print(f"{k + ' share of time in ray queries':44s} {r['ray_query_share']:14.2f}")
    m = results["mitsuba_scalar_rgb"]
    print(f"{'mitsuba scalar_rgb (physical) seconds':44s} {m.get('seconds', float('nan')):14.2f}")
    with open(a.json, "w") as fh:
        json.dump(results, fh, indent=2)
    print(f"written {a.json}")


if __name__ == "__main__":
    main()
