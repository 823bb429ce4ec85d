"""Scaling: time and peak memory against resolution, spp, triangle count and threads.

Each point is a fresh process (`benchmarks.one`), so peak memory is that render's own. The
seed settings (``-l 16 -m 5``) with adaptive stopping off, so every point takes all its samples.
Triangle counts use `scenes/generate.py`'s `dense_mesh_scene` (a Cornell box with a wavy sphere of
about 10k, 100k and 1M triangles), written to a temporary folder.
"""

from __future__ import annotations

import importlib.util
import math
import os
import tempfile

from gi_pathtracer.driver.cores import usable_cores

from .common import ROOT, SCENE, run_json


def _generate():
    spec = importlib.util.spec_from_file_location(
        "scene_generate", os.path.join(ROOT, "scenes", "generate.py")
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _point(scene: str, spp: int, w: int, h: int, threads: int) -> dict:
    r = run_json("one", [scene, str(spp), str(w), str(h), str(threads)])
    if "error" not in r:
        used = r.get("threads_used") or threads  # -t above the cores runs the cores' number
        r["ns_per_path"] = r["seconds"] / (spp * w * h) * 1e9 * used  # thread-ns per camera path
    return {"spp": spp, "resolution": [w, h], "threads": threads, **r}


def scaling(
    base_res=(240, 180), base_spp: int = 4, triangles=(10_000, 100_000, 1_000_000), quick: bool = False
) -> dict:
    w, h = base_res
    out: dict = {}
    res_list = [(w // 2, h // 2), (w, h), (w * 2, h * 2)] if not quick else [(w // 2, h // 2), (w, h)]
    out["resolution"] = [_point(SCENE, base_spp, rw, rh, 2) for rw, rh in res_list]
    out["spp"] = [_point(SCENE, s, w, h, 2) for s in ((1, 4, 16) if not quick else (1, 4))]
    # threads on the seed settings at 480 x 360 (at 8 spp: big enough that start-up and the last
    # tile's tail do not hide the scaling)
    tw, th, ts = (w, h, base_spp) if quick else (480, 360, 8)
    # ... and -t 8, the course handout's, against -t cores: extra threads must cost nothing
    cores = usable_cores()
    out["cores"] = cores
    out["threads"] = [_point(SCENE, ts, tw, th, t) for t in sorted({1, 2, cores, 8})]
    gen = _generate()
    with tempfile.TemporaryDirectory() as tmp:
        pts = []
        for n in triangles:
            path = os.path.join(tmp, f"dense_{n}.dae")
            gen.dense_mesh_scene(path, n)
            pts.append(_point(path, base_spp, w, h, 2))
        out["triangles"] = pts
    for part in ("resolution", "spp"):
        pts = [p for p in out[part] if "error" not in p]
        # marginal thread-free cost of one more camera path between consecutive points: constant
        # if time is linear in pixels x spp (the first point also carries the start-up)
        out[f"{part}_marginal_us_per_path"] = [
            (b["seconds"] - a["seconds"])
            / (
                b["spp"] * b["resolution"][0] * b["resolution"][1]
                - a["spp"] * a["resolution"][0] * a["resolution"][1]
            )
            * 1e6
            for a, b in zip(pts[:-1], pts[1:], strict=True)
        ]
    t = {p["threads"]: p for p in out["threads"] if "error" not in p}
    if 1 in t and 2 in t:
        out["speedup_1_to_2_threads"] = t[1]["seconds"] / t[2]["seconds"]
    if cores in t and 8 in t:
        out["t8_over_tcores"] = t[8]["seconds"] / t[cores]["seconds"]
    tri = [p for p in out["triangles"] if "error" not in p]
    if len(tri) >= 2:
        # growth of the time over growth of log(triangles): <= 1 means at most logarithmic
        a, b = tri[0], tri[-1]
        out["triangle_time_ratio"] = b["seconds"] / a["seconds"]
        out["log_triangle_ratio"] = math.log(b["triangles"]) / math.log(a["triangles"])
    return out
