"""Distributed rendering figures: speedup with 1 and 2 Dask workers, and the overhead per task.

    python benchmarks/dask_workers.py [--scene PATH]

The clusters are started before timing (their start-up is reported on its own). The workload is
the seed command's settings at -s 8 (-l 16 -m 5 -r 480 360: 180 tiles); the per-task overhead is
measured on emission-only tiles (-m 0 -s 1), where a task does almost no rendering.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import gi_pathtracer as gp
from gi_pathtracer.driver.settings import RenderSettings
from gi_pathtracer.driver.tiles import TileRenderer

HERE = os.path.dirname(os.path.abspath(__file__))


def main() -> None:
    from dask.distributed import Client, LocalCluster

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default=os.path.join(HERE, "..", "scenes", "cbox_spheres.dae"))
    a = ap.parse_args()
    scene = gp.load_scene(a.scene)
    work = dict(spp=8, light_samples=16, max_depth=5, resolution=(480, 360), adaptive=(32, 0.05), seed=1)
    tiny = dict(spp=1, max_depth=0, resolution=(480, 360), seed=1)
    t = time.perf_counter()
    ref = gp.render(scene, threads=1, **work)
    t_local = time.perf_counter() - t
    print(f"local, 1 thread: {t_local:.1f} s")
    for n in (1, 2):
        import dask

        from gi_pathtracer.driver.distributed import worker_environ

        t = time.perf_counter()
        with dask.config.set(worker_environ()):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
        startup = time.perf_counter() - t
        try:
            t = time.perf_counter()
            r = gp.render(scene, scheduler=cluster.scheduler_address, **work)
            wall = time.perf_counter() - t
            assert np.array_equal(r.image, ref.image), "distributed image differs from the local one"
            t = time.perf_counter()
            gp.render(scene, scheduler=cluster.scheduler_address, **tiny)
            overhead = (time.perf_counter() - t) / len(TileRenderer(scene, RenderSettings(**tiny)).tiles())
            print(
                f"{n} worker(s): {wall:.1f} s ({t_local / wall:.2f}x local 1 thread), "
                f"cluster start-up {startup:.1f} s, "
                f"about {overhead * 1000:.0f} ms per task (bit-identical: yes)"
            )
        finally:
            client.close()
            cluster.close()


if __name__ == "__main__":
    main()
