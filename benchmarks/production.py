"""Production-rendering figures: 1 -> 2 thread scaling and peak memory of a 4K render.

    python benchmarks/production.py [--scene PATH] [--seconds 90]

Thread scaling renders the seed command's settings (-l 16 -m 5 -r 480 360) at -s 8 with -t 1 and
-t 2. Memory runs ``gi-render -r 3840 2160 -s 64 -l 16 -m 5`` in a child process, stops it with
SIGINT after --seconds (the partial 4K image is still written), and reports the child's peak
resident set size: the film plus one batch, which does not grow with spp.
"""

from __future__ import annotations

import argparse
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time

import gi_pathtracer as gp

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_SCENE = os.path.join(HERE, "..", "scenes", "cbox_spheres.dae")


def thread_scaling(scene_path: str) -> dict:
    scene = gp.load_scene(scene_path)
    times = {}
    for t in (1, 2):
        r = gp.render(
            scene, spp=8, light_samples=16, max_depth=5, resolution=(480, 360), threads=t, adaptive=(32, 0.05)
        )
        times[t] = r.stats.seconds
        print(f"threads {t}: {r.stats.line()}")
    print(f"1 -> 2 thread speedup: {times[1] / times[2]:.2f}x")
    return times


def peak_memory(scene_path: str, seconds: float) -> float:
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "uhd.exr")
        cmd = [
            sys.executable,
            "-m",
            "gi_pathtracer",
            "-r",
            "3840",
            "2160",
            "-s",
            "64",
            "-l",
            "16",
            "-m",
            "5",
            "-t",
            "2",
            "-f",
            out,
            scene_path,
        ]
        t0 = time.time()
        proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
        try:
            proc.wait(timeout=seconds)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGINT)
        _, err = proc.communicate()
        rss_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        print(err.strip().splitlines()[-1] if err.strip() else "")
        print(
            f"3840x2160 -s 64 -l 16 -m 5: peak RSS {rss_mib:.0f} MiB after {time.time() - t0:.0f} s "
            f"(exit {proc.returncode}, image written: {os.path.exists(out)})"
        )
        return rss_mib


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default=DEFAULT_SCENE)
    ap.add_argument("--seconds", type=float, default=90)
    a = ap.parse_args()
    thread_scaling(a.scene)
    peak_memory(a.scene, a.seconds)
