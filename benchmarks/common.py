"""What the benchmark parts share: the scenes, the camera and running a part in a subprocess."""

from __future__ import annotations

import glob
import json
import os
import subprocess
import sys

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
