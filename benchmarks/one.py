"""One render in a fresh process, for the scaling runs: prints its time, rays and peak memory.

``python -m benchmarks.one SCENE SPP W H THREADS [LIGHT_SAMPLES] [MAX_DEPTH]``
"""

from __future__ import annotations

import json
import resource
import sys


def peak_rss_mib() -> float:
    """This process's peak resident set size, MiB.

    Linux's ``VmHWM`` (the high-water mark of this process's own memory), not ``ru_maxrss``:
    that survives ``exec`` and so starts at the RSS of the parent that forked this process (the
    benchmark driver, ~490 MiB), which made every earlier scaling point read the same.
    """
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB elsewhere too (not macOS)


def main() -> None:
    scene_path, spp, w, h, threads = sys.argv[1], *map(int, sys.argv[2:6])
    light_samples = int(sys.argv[6]) if len(sys.argv) > 6 else 16
    max_depth = int(sys.argv[7]) if len(sys.argv) > 7 else 5
    import gi_pathtracer as gp

    from .common import camera

    scene = gp.load_scene(scene_path)
    before = peak_rss_mib()
    r = gp.render(
        scene,
        spp=spp,
        light_samples=light_samples,
        max_depth=max_depth,
        resolution=(w, h),
        camera=camera(scene, w, h),
        threads=threads,
        adaptive=(32, 0.0),
        seed=1,
    )
    peak = peak_rss_mib()
    print(
        json.dumps(
            {
                "seconds": r.stats.seconds,
                "threads_used": r.stats.threads,
                "rays": r.stats.rays,
                "samples": r.stats.camera_samples,
                "triangles": scene.n_triangles,
                "peak_MiB": peak,
                "loaded_MiB": before,
            }
        )
    )


if __name__ == "__main__":
    main()
