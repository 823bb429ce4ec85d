"""What the benchmark parts share: the scenes, the camera, running a part in a subprocess, the
flags and output of a seeded measurement, and a cache of their own for gi-check's references."""

from __future__ import annotations

import argparse
import contextlib
import glob
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCENE = os.path.join(ROOT, "scenes", "CBspheres_lambertian.dae")
#: The CS184 course scenes, where a checkout has them beside it (CI does; a pip user does not).
SHARED_SCENES = os.path.join(os.path.dirname(ROOT), "shared", "scenes", "cs184")


def camera(scene, width: int, height: int):
    """The course's 480 x 360 framing of `scene`, at width x height (so that every resolution
    and both renderers see the same view)."""
    from gi_pathtracer.camera import Camera

    view = Camera.cs184(scene, 480, 360)
    return Camera(view.position, view.c2w, view.hfov, view.vfov, width, height, view.znear, view.zfar)


def find_libllvm() -> str | None:
    """Path of a libLLVM that Dr.Jit's LLVM backend works with here (Debian's libllvm19), or None.

    ``DRJIT_LIBLLVM_PATH`` wins if set. libLLVM 15 is not offered: Dr.Jit aborts with it on this CPU.
    """
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return os.environ["DRJIT_LIBLLVM_PATH"]
    for pattern in (
        "/usr/lib/*-linux-gnu/libLLVM-19.so*",
        "/usr/lib/*-linux-gnu/libLLVM.so.19*",
        "/usr/lib/llvm-19/lib/libLLVM*.so*",
    ):
        found = sorted(glob.glob(pattern))
        if found:
            return found[0]
    return None


def run_json(module: str, args: list[str], env: dict | None = None, timeout: float = 3600) -> dict:
    """Run ``python -m benchmarks.<module> args`` and return the JSON it prints last.

    Parts run in their own process when they measure peak memory, or when they may abort the
    interpreter (Dr.Jit without a usable libLLVM). A failure becomes ``{"error": ...}``.
    """
    cmd = [sys.executable, "-m", f"benchmarks.{module}", *args]
    try:
        out = subprocess.run(
            cmd, cwd=ROOT, env={**os.environ, **(env or {})}, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return {"error": f"timed out after {timeout:.0f} s"}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode != 0 or not lines:
        tail = (out.stderr.strip().splitlines() or ["no output"])[-1]
        return {"error": f"exit {out.returncode}: {tail}"}
    return json.loads(lines[-1])


def seeded_args(doc: str, name: str, seeds: int) -> argparse.Namespace:
    """The flags of a seeded measurement: ``--quick`` (tiny sizes, a smoke run), ``--json``
    (default ``<name>.json``) and ``--seeds`` (default `seeds`)."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="tiny sizes (a smoke run, not for figures)")
    ap.add_argument("--json", default=f"{name}.json", help=f"where to write the results [{name}.json]")
    ap.add_argument("--seeds", type=int, default=seeds)
    return ap.parse_args()


def write_results(out, path: str) -> None:
    """Write a measurement's JSON to `path` and print it (`run_json` reads the printed line)."""
    with open(path, "w") as fh:
        json.dump(out, fh, indent=2)
    print(json.dumps(out))


@contextlib.contextmanager
def own_cache(folder: str | None = None):
    """gi-check's cache (``XDG_CACHE_HOME``) in `folder`, or in a temporary folder removed after:
    a measurement never reuses, nor leaves, a reference in the user's cache."""
    before = os.environ.get("XDG_CACHE_HOME")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["XDG_CACHE_HOME"] = folder or tmp
        try:
            yield
        finally:
            if before is None:
                os.environ.pop("XDG_CACHE_HOME", None)
            else:
                os.environ["XDG_CACHE_HOME"] = before
