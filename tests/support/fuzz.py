"""Fuzzing of every kind of file the project reads, run in a worker process of its own.

``python -m support.fuzz KIND EXAMPLES`` (from ``tests/``) builds a small valid file of KIND,
then feeds the kind's reader (1) the file truncated at every length (every length up to 512
bytes, then every 7th), and (2) `EXAMPLES` hypothesis-generated mutations: byte flips anywhere,
byte flips in the header, and (for checkpoints and camera files) mutated values. Each input must
either load or raise the project's one-line error (`SceneError` or `ValueError`, one line); any
other exception fails. It prints one JSON line: ``{"kind", "inputs", "loaded", "refused",
"failures"}``. Running in its own process means a crash of a C library (OpenImageIO, numpy's
zip reader) shows as the worker's exit status instead of killing the test run, and a hang as its
timeout.

``GI_FUZZ_EXAMPLES=5000 python -m pytest tests/test_input_files.py -k fuzz`` fuzzes longer.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import traceback

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gi_pathtracer.errors import SceneError

KINDS = ("checkpoint", "envmap", "camera", "obj", "ply", "stl", "glb", "png", "exr")

#: Numbers at and beyond the float32 limits (max 3.4028235e38, smallest subnormal 1.4e-45).
LIMITS = ["3.4028235e38", "3.5e38", "-3.4e38", "1e38", "1e30", "1e19", "1e-38", "1e-45", "1e39", "65504"]

CAMERA_TEXT = "49.1 37.8 1.3333 0.001 1000\n0 0.75 4.8\n0 0.75 0\n0 0 4.8 0.1 100\n1 0 0 0 1 0 0 0 1\n"


def good_file(kind: str, folder: str) -> str:
    """A small valid file of `kind` in `folder`."""
    ext = {"checkpoint": "npz", "envmap": "exr", "camera": "txt"}.get(kind, kind)
    path = os.path.join(folder, f"good.{ext}")
    rng = np.random.default_rng(0)
    if kind == "checkpoint":
        from gi_pathtracer.film import Film

        film = Film(6, 4)
        film.add_aov("depth")
        film.count[...] = rng.integers(1, 9, film.count.shape)
        film.sum[...] = rng.uniform(0, 2, film.sum.shape) * film.count[..., None]
        film.sum_illum[...] = film.sum.mean(axis=2)
        film.sum_illum_sq[...] = film.sum_illum**2
        film.aov_sums["depth"][...] = 1.0
        film.meta = {"settings": {"resolution": [6, 4], "seed": 1, "mode": "cs184"}, "spp": 8, "scene": "abc"}
        film.save(path)
    elif kind in ("envmap", "exr", "png"):
        from gi_pathtracer.output import write_image

        write_image(path, rng.uniform(0, 3, (4, 8, 3)).astype(np.float32))
    elif kind == "camera":
        with open(path, "w") as fh:
            fh.write(CAMERA_TEXT)
    else:
        import trimesh

        trimesh.creation.icosahedron().export(path)
    return path


def reader(kind: str):
    """The validated reader of `kind`: a function of a path."""
    if kind == "checkpoint":
        from gi_pathtracer.film import Film

        return Film.load
    if kind == "envmap":
        from gi_pathtracer.lights.environment import EnvironmentMap

        return EnvironmentMap.load
    if kind == "camera":
        from gi_pathtracer.camera import Camera

        return lambda p: Camera.from_settings_file(p, 64, 48)
    if kind in ("png", "exr"):
        from gi_pathtracer.images import read_render

        return lambda p: read_render(p, 8, 4)
    from gi_pathtracer.scene import load_mesh

    return load_mesh


class Outcome:
    def __init__(self, kind: str, folder: str, good: str) -> None:
        self.kind, self.folder, self.good, self.read = kind, folder, good, reader(kind)
        self.inputs = self.loaded = self.refused = 0
        self.failures: list[str] = []

    def feed(self, data: bytes, how: str) -> None:
        path = os.path.join(self.folder, "input" + os.path.splitext(self.good)[1])
        with open(path, "wb") as fh:
            fh.write(data)
        self.inputs += 1
        try:
            self.read(path)
            self.loaded += 1
        except (SceneError, ValueError) as e:
            if "\n" in str(e) or not str(e):
                self.failures.append(f"{how}: a multi-line or empty message: {str(e)[:200]!r}")
            self.refused += 1
        except Exception:  # anything else is a bug: a traceback a user would see
            self.failures.append(f"{how}: {traceback.format_exc().strip().splitlines()[-1]}")


def value_mutations(kind: str, good: str) -> st.SearchStrategy | None:
    """Structured mutations that keep the container valid but break a value."""
    if kind == "camera":
        tokens = open(good).read().split()
        bad = st.sampled_from(
            ["nan", "inf", "-inf", "1e400", "-0", "0", "180", "-5", "x", "1e-300", ""] + LIMITS
        )

        def edited(edits) -> bytes:
            new = dict(edits)
            return " ".join(new.get(i, t) for i, t in enumerate(tokens)).encode()

        return st.lists(st.tuples(st.integers(0, len(tokens) - 1), bad), min_size=1, max_size=4).map(edited)
    if kind == "obj":  # numbers at and beyond the float32 limits
        tokens = open(good).read().split(" ")
        spots = [i for i, t in enumerate(tokens) if t.strip().replace(".", "").replace("-", "").isdigit()]

        def numbered(edits) -> bytes:
            new = dict(edits)
            return " ".join(new.get(i, t) for i, t in enumerate(tokens)).encode()

        pick = st.tuples(st.sampled_from(spots), st.sampled_from(LIMITS))
        return st.lists(pick, min_size=1, max_size=3).map(numbered)
    if kind == "checkpoint":
        return st.one_of(
            st.tuples(
                st.sampled_from(["spp", "resolution", "region", "seed", "merged"]),
                st.sampled_from(
                    [0, 1, 4, 8, -1, 2**32, 2**64, 10**6, "abc", [6, 4], [4, 6], [0, 0, 6, 4], None]
                ),
            ).map(lambda m: _contradicting_checkpoint(good, *m)),
            _checkpoint_values(good),
        )
    return None


def _contradicting_checkpoint(good: str, key: str, value) -> bytes:
    """The valid checkpoint with one record changed: it must load only if it still describes
    the arrays (count <= spp, resolution = the arrays' shape, ...)."""
    import io

    with np.load(good) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"]))
    if key in ("spp", "merged"):
        meta[key] = value
    else:
        meta["settings"][key] = value
    arrays["meta"] = np.array(json.dumps(meta))
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _checkpoint_values(good: str):
    """Structurally valid checkpoints with broken array values."""
    return st.tuples(
        st.sampled_from(
            ["sum", "sum_illum", "sum_illum_sq", "count", "converged", "aov_depth", "meta", "extra"]
        ),
        st.sampled_from(["nan", "negative", "dtype", "shape", "drop", "object"]),
    ).map(lambda m: _mutated_checkpoint(good, *m))


def _mutated_checkpoint(good: str, name: str, how: str) -> bytes:
    import io

    with np.load(good) as z:
        arrays = {k: z[k] for k in z.files}
    if name == "extra":
        arrays["extra"] = np.zeros(3)
    elif name == "meta":
        arrays["meta"] = {
            "nan": np.array("{not json"),
            "negative": np.array('{"version": 1}'),
            "dtype": np.zeros(3),
            "shape": np.array(["a", "b"]),
            "drop": None,
            "object": np.array('["a list"]'),
        }[how]
        if arrays["meta"] is None:
            del arrays["meta"]
    else:
        a = arrays[name]
        if how == "nan":
            a = a.astype(np.float64)
            a.flat[0] = np.nan
        elif how == "negative":
            a = a.astype(np.int64) * -1 - 1 if a.dtype.kind in "iub" else -np.abs(a) - 1
        elif how == "dtype":
            a = a.astype(np.complex64)
        elif how == "shape":
            a = a.reshape(-1)
        elif how == "drop":
            a = None
        else:
            a = np.array(["x"] * a.size).reshape(a.shape)
        if a is None:
            del arrays[name]
        else:
            arrays[name] = a
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def run(kind: str, examples: int) -> dict:
    with tempfile.TemporaryDirectory(prefix=f"fuzz-{kind}-") as folder:  # removed afterwards
        return _run_in(kind, examples, folder)


def _run_in(kind: str, examples: int, folder: str) -> dict:
    good = good_file(kind, folder)
    data = open(good, "rb").read()
    out = Outcome(kind, folder, good)
    out.feed(data, "the valid file")
    if out.loaded != 1:
        out.failures.append("the valid base file did not load")
    lengths = list(range(min(len(data), 512))) + list(range(512, len(data), 7))
    for n in lengths:
        out.feed(data[:n], f"truncated to {n} bytes")

    header = min(len(data), 64)
    flips = st.lists(st.tuples(st.integers(0, len(data) - 1), st.integers(0, 255)), min_size=1, max_size=8)
    head_flips = st.lists(st.tuples(st.integers(0, header - 1), st.integers(0, 255)), min_size=1, max_size=4)

    def flipped(edits) -> bytes:
        b = bytearray(data)
        for i, v in edits:
            b[i] = v
        return bytes(b)

    strategies = [flips.map(flipped), head_flips.map(flipped)]
    values = value_mutations(kind, good)
    if values is not None:
        strategies.append(values)

    @settings(
        max_examples=examples,
        database=None,
        derandomize=True,
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(st.one_of(*strategies))
    def fuzz(blob: bytes) -> None:
        out.feed(blob, f"mutation of {len(blob)} bytes")

    fuzz()
    return {
        "kind": kind,
        "inputs": out.inputs,
        "loaded": out.loaded,
        "refused": out.refused,
        "failures": out.failures[:20],
    }


if __name__ == "__main__":
    kind, examples = sys.argv[1], int(sys.argv[2])
    print(json.dumps(run(kind, examples)))
