"""Mitsuba 3, the peer, on the same scene converted from our `Scene` (physical interpretation).

Run in a subprocess per variant (``python -m benchmarks.peers VARIANT ...``) so that a Dr.Jit
abort (e.g. ``llvm_ad_rgb`` with an unusable libLLVM) cannot take the benchmark down. Times
exclude the scene's conversion and loading; for ``llvm_ad_rgb`` the first render also compiles
its kernels, so the render is timed twice and both figures reported (``seconds`` is the warm one).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from .common import find_libllvm, run_json


def mitsuba_env(variant: str) -> tuple[dict, str | None]:
    """Environment for a Mitsuba subprocess, or a reason why the variant cannot run here."""
    if not variant.startswith("llvm"):
        return {}, None
    lib = find_libllvm()
    if lib is None:
        return {}, (
            "libLLVM not found: llvm_ad_rgb skipped (install Debian's libllvm19 or set "
            "DRJIT_LIBLLVM_PATH; libllvm15 aborts in Dr.Jit on this CPU)"
        )
    return {"DRJIT_LIBLLVM_PATH": lib}, None


def mitsuba(
    variant: str,
    scene_path: str,
    spp: list[int],
    width: int,
    height: int,
    max_depth: int,
    seed: int,
    save: str | None = None,
    sampler: str = "independent",
) -> dict:
    """Time Mitsuba renders of `scene_path` at each of `spp` in a subprocess (see `main`), with
    Mitsuba's sampler `sampler` (``independent``, ``ldsampler``, ``multijitter``, ...)."""
    env, why = mitsuba_env(variant)
    if why:
        return {"error": why}
    args = [variant, scene_path, ",".join(map(str, spp)), str(width), str(height), str(max_depth), str(seed)]
    if save:
        args += ["--save", save]
    args += ["--sampler", sampler]
    return run_json("peers", args, env=env)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("variant")
    ap.add_argument("scene")
    ap.add_argument("spp")
    ap.add_argument("width", type=int)
    ap.add_argument("height", type=int)
    ap.add_argument("max_depth", type=int)
    ap.add_argument("seed", type=int)
    ap.add_argument("--save", help="write the images to this .npz (key run<i> for the i-th spp)")
    ap.add_argument("--sampler", default="independent", help="Mitsuba's sampler plugin [independent]")
    a = ap.parse_args()
    import tempfile

    import mitsuba as mi

    import gi_pathtracer as gp
    from gi_pathtracer.interop import mitsuba as gm

    from .common import camera

    mi.set_variant(a.variant)
    mi.set_log_level(mi.LogLevel.Error)  # a warning (a sample count rounded) would precede the JSON
    scene = gp.load_scene(a.scene)
    cam = camera(scene, a.width, a.height)
    out: dict = {"variant": a.variant, "sampler": a.sampler, "runs": []}
    images = {}
    with tempfile.TemporaryDirectory() as folder:
        for i, spp in enumerate(int(x) for x in a.spp.split(",")):
            d = gm.scene_dict(scene, cam, a.max_depth, spp, folder, a.seed + i)
            d["sensor"]["sampler"]["type"] = a.sampler
            ms = mi.load_dict(d)
            spp = ms.sensors()[0].sampler().sample_count()  # what the sampler rounded it to
            t = time.perf_counter()
            img = mi.render(ms, spp=spp, seed=a.seed + i)
            img = np.asarray(img, np.float32)[..., :3]  # forces evaluation (Dr.Jit is lazy)
            first = time.perf_counter() - t
            run = {"spp": spp, "seconds": first}
            if a.variant.startswith("llvm"):
                t = time.perf_counter()
                img = np.asarray(mi.render(ms, spp=spp, seed=a.seed + i + 1000), np.float32)[..., :3]
                run = {"spp": spp, "seconds": time.perf_counter() - t, "first_seconds": first}
            run["samples_per_s"] = spp * a.width * a.height / run["seconds"]
            out["runs"].append(run)
            images[f"run{i}"] = img
    if a.save:
        np.savez(a.save, **images)
    out["threads"] = os.cpu_count()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
