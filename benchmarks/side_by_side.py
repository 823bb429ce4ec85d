"""Time per sample of this checkout against another one, measured side by side in one run.

``python -m benchmarks.side_by_side --base ../main-before/src [--runs 3] [--scale 1]`` renders,
each in a fresh process and each the fastest of ``--runs``:

* the seed command (``-t 2 -s 64 -l 16 -m 5 -r 480 360``, CBspheres_lambertian, cs184 mode;
  ``--scale`` shrinks its spp);
* the 240 x 180 equal-quality render (``--physical --mis -l 1 -m 5``, 64 spp, 2 threads, the
  course's framing, adaptive sampling off), as `benchmarks.quality` renders it,

with three builds: the baseline checkout (its ``src`` first on ``PYTHONPATH``), this checkout
with the compiled kernels (`gi_pathtracer.kernels`) and this checkout with
``GI_PATHTRACER_KERNELS=0`` (the NumPy expressions). Alternating the builds run by run keeps the
machine's drift out of the ratios. Each run also checks that all builds rendered the same image
bits (a kernel must change no image; a baseline that renders other bits is reported). The
seconds are the render's own (`RenderStats.seconds`: scene loading, imports and the kernels'
one-time loading are outside); each process's wall time and peak memory (``VmHWM``) are
printed too. ``--only "seed command -t 1"`` gives the one-thread time for the thread speed-up.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import time

from .common import SCENE, run_json, write_results

SETTINGS = {
    "seed command": dict(spp=64, light_samples=16, max_depth=5, resolution=(480, 360), threads=2, seed=1),
    "240x180 equal quality": dict(
        spp=64,
        light_samples=1,
        max_depth=5,
        resolution=(240, 180),
        threads=2,
        mode="physical",
        mis=True,
        adaptive=(64, 0.0),
        seed=101,
        framing=(240, 180),
    ),
    # not run by default (--only): with "seed command", the 1 -> 2 thread speed-up
    "seed command -t 1": dict(
        spp=64, light_samples=16, max_depth=5, resolution=(480, 360), threads=1, seed=1
    ),
}
DEFAULT = ("seed command", "240x180 equal quality")


def render_once(name: str, spp: int) -> dict:
    """Render setting `name` at `spp` in this process; its seconds, rays and image hash."""
    import gi_pathtracer as gp

    kw = dict(SETTINGS[name], spp=spp)
    scene = gp.load_scene(SCENE)
    framing = kw.pop("framing", None)
    if framing is not None:
        from .common import camera

        kw["camera"] = camera(scene, *framing)
    r = gp.render(scene, **kw)
    from .one import peak_rss_mib

    return {
        "peak_MiB": peak_rss_mib(),
        "seconds": r.stats.seconds,
        "rays": r.stats.rays,
        "samples": r.stats.camera_samples,
        "image": hashlib.sha256(r.image.tobytes()).hexdigest()[:16],
    }


def _run(build: str, base_src: str, name: str, spp: int) -> dict:
    """Render setting `name` with `build` in a fresh process (`common.run_json`), timed whole."""
    env = {"GI_PATHTRACER_KERNELS": "0" if build == "numpy" else "1"}
    if build == "base":
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [base_src, os.environ.get("PYTHONPATH")]))
    t = time.perf_counter()
    r = run_json("side_by_side", ["--one", name, "--spp", str(spp)], env=env)
    return r if "error" in r else {**r, "wall": time.perf_counter() - t}


def compare(base: str | None, runs: int, spp: int, names=DEFAULT) -> dict:
    """Render each setting of `names` at `spp` with each build (the checkout at `base`, if
    given, this one with the kernels and without), `runs` times alternating, fresh processes;
    print and return the fastest of each and whether all rendered the same bits."""
    builds = (["base"] if base else []) + ["kernels", "numpy"]
    out: dict = {"base": base, "spp": spp, "runs": runs, "settings": {}}
    for name in names:
        per_build = {b: [] for b in builds}
        for _ in range(runs):
            for b in builds:  # alternating: drift hits every build alike
                per_build[b].append(_run(b, base, name, spp))
        best = {}
        for b, rs in per_build.items():
            ok = [r for r in rs if "error" not in r]
            if not ok:
                best[b] = {"error": rs[0]["error"]}
                continue
            r = min(ok, key=lambda r: r["seconds"])
            best[b] = {
                **r,
                "us_per_sample": 1e6 * r["seconds"] / r["samples"],
                "all_seconds": [x["seconds"] for x in ok],
            }
        images = {b: r.get("image") for b, r in best.items()}
        out["settings"][name] = {"best": best, "same_image": len(set(images.values())) == 1, "images": images}
        print(f"\n{name} ({spp} spp), fastest of {runs}:")
        ref = best.get("base") or best["numpy"]
        for b, r in best.items():
            if "error" in r:
                print(f"  {b:8s} error: {r['error']}")
                continue
            ratio = ref["seconds"] / r["seconds"] if "seconds" in ref else float("nan")
            print(
                f"  {b:8s} {r['seconds']:7.2f} s  {r['us_per_sample']:6.3f} us/sample  "
                f"{r['rays'] / r['seconds'] / 1e6:5.2f} Mrays/s  wall {r['wall']:6.2f} s  "
                f"{r['peak_MiB']:5.0f} MiB  "
                f"{ratio:4.2f}x faster than {'base' if 'base' in best else 'numpy'}  image {r['image']}"
            )
        print(f"  same image bits in every build: {out['settings'][name]['same_image']}")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", help="the baseline checkout's src directory (e.g. ../main-before/src)")
    ap.add_argument("--runs", type=int, default=3, help="runs per build and setting; the fastest counts [3]")
    ap.add_argument("--scale", type=float, default=1.0, help="fraction of the settings' 64 spp [1]")
    ap.add_argument("--only", choices=list(SETTINGS), help="one setting only")
    ap.add_argument("--quick", action="store_true", help="1 spp, one run each (a smoke run, not for figures)")
    ap.add_argument("--json", default="side_by_side.json", help="where to write the results")
    ap.add_argument("--one", help=argparse.SUPPRESS)  # internal: one render in this process
    ap.add_argument("--spp", type=int, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        print(json.dumps(render_once(a.one, a.spp)))
        return
    if a.quick:
        a.scale, a.runs = 1 / 64, 1
    spp = max(1, round(64 * a.scale))
    write_results(compare(a.base, a.runs, spp, [a.only] if a.only else DEFAULT), a.json)


if __name__ == "__main__":
    main()
