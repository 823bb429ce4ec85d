"""Distributed rendering on Dask: bit-identical to a local render, even when a worker dies."""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest

import gi_pathtracer as gp

from support.paths import SCENES

distributed = pytest.importorskip("distributed")

SETTINGS = dict(spp=48, max_depth=3, light_samples=2, resolution=(128, 96), adaptive=(16, 0.05), seed=5)


@pytest.fixture(scope="module")
def scene():
    return gp.load_scene(SCENES / "cbox_spheres.dae")


@pytest.fixture(scope="module")
def local(scene):
    return gp.render(scene, threads=1, **SETTINGS)


def test_local_cluster_is_bit_identical_with_adaptive_sampling(scene, local):
    remote = gp.render(scene, workers=2, **SETTINGS)
    assert np.array_equal(remote.image, local.image)
    assert np.array_equal(remote.counts, local.counts)  # adaptive stopping decided per tile, identically
    assert remote.counts.min() < remote.counts.max()  # ... and it did stop some pixels early
    assert remote.stats.rays == local.stats.rays


def test_a_killed_worker_loses_only_its_tiles(scene, local):
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    client = distributed.Client(cluster)
    try:
        pids = list(gp.driver.distributed.worker_pids(client).values())
        done = []
        result = {}
        thread = threading.Thread(
            target=lambda: result.update(
                r=gp.render(
                    scene,
                    scheduler=cluster.scheduler_address,
                    progress=lambda d, t: done.append(d),
                    **SETTINGS,
                )
            )
        )
        thread.start()
        deadline = time.monotonic() + 120
        while len(done) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(done) < 12, "the render finished before a worker could be killed"
        os.kill(pids[0], signal.SIGKILL)  # mid-render: its in-flight tile is lost and rerun
        thread.join(timeout=300)
        assert not thread.is_alive()
        remote = result["r"]
        assert np.array_equal(remote.image, local.image)
        assert np.array_equal(remote.counts, local.counts)
    finally:
        client.close()
        cluster.close()


def test_bad_scheduler_address_is_a_clear_error(scene):
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler"):
        gp.render(scene, scheduler="tcp://127.0.0.1:9", spp=1, resolution=(32, 24))
