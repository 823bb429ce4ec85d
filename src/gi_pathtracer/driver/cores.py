"""How many cores this process may use: the CPU affinity mask, capped by a cgroup CPU quota.

The wavefront is CPU-bound: a thread beyond the usable cores adds no throughput, only contention
for the GIL and for memory: each thread holds a batch in flight, so on 2 cores ``-t 8`` kept
2.7x the memory of ``-t 2`` (785 vs 289 MiB peak) and took 1.13-1.41x its time
(CBspheres, ``-s 16 -l 16 -m 5 -r 480 360``). The local backend therefore runs at most
`usable_cores()` threads, whatever ``-t`` asks for; the image does not depend on the thread count.
"""

from __future__ import annotations

import math
import os


def usable_cores() -> int:
    """Cores available to this process (at least 1)."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not on Linux
        n = os.cpu_count() or 1
    quota = cgroup_cpu_quota()
    if quota is not None:
        n = min(n, max(1, math.ceil(quota)))
    return max(1, n)


def cgroup_cpu_quota(root: str = "/sys/fs/cgroup") -> float | None:
    """CPUs allowed by the cgroup's CFS quota (v2 ``cpu.max``, or v1 ``cpu.cfs_quota_us`` over
    ``cpu.cfs_period_us``), or None when no quota is set or none can be read."""
    try:
        with open(os.path.join(root, "cpu.max")) as fh:
            quota, period = fh.read().split()[:2]
        return None if quota == "max" else int(quota) / int(period)
    except (OSError, ValueError):
        pass
    try:
        with open(os.path.join(root, "cpu", "cpu.cfs_quota_us")) as fh:
            quota_us = int(fh.read())
        with open(os.path.join(root, "cpu", "cpu.cfs_period_us")) as fh:
            period_us = int(fh.read())
        return None if quota_us <= 0 or period_us <= 0 else quota_us / period_us
    except (OSError, ValueError):
        return None


def worker_threads(requested: int) -> int:
    """Threads the local backend runs for ``-t requested`` (0: all usable cores)."""
    cores = usable_cores()
    return cores if requested <= 0 else min(requested, cores)
