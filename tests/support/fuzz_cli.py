"""In-process fuzzing of the three command lines (`gi-render`, `gi-check`, `gi-figures`): their
``main`` is called once per mutated input, in this interpreter.

Every input kind is mutated -- scenes, meshes, camera files, environment maps and checkpoints
(numbers set to values at and beyond the float32 limits, byte flips, truncation; checkpoint
records and arrays that contradict each other) -- and so are the output paths (wrong
extensions, existing files of every kind, inputs of the same run, folders, missing folders,
devices, non-UTF-8 names). Each call must

* return 0 (or 1 from gi-check: "differs") or 2 with exactly one ``error:`` line, never raise;
* leave every file that existed before byte-identical, except the output the run named and
  rewrote with a file of the same kind (same first bytes: an image over an image, a re-run);
* write no image with a NaN or infinite pixel, and discard no non-finite sample.

``python -m support.fuzz_cli N [SEED]`` (from ``tests/``) prints one JSON line: ``{"inputs",
"by_kind", "accepted", "refused", "seconds", "failures"}``.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shutil
import sys
import tempfile
import time

import numpy as np

from .daegen import cgl_effect, document, geometry_node, material, mesh_geometry
from .fuzz import CAMERA_TEXT, good_file

LIMITS = [
    "3.4028235e38", "3.5e38", "-3.4e38", "1e38", "1e30", "1e19", "1e18", "-1e18", "1e15", "1e-38",
    "1e-45", "1e-300", "0", "-0", "1e300", "1e39", "nan", "inf", "-1", "65504", "2", "0.5",
]  # fmt: skip
KINDS = ("scene", "mesh", "camera", "envmap", "checkpoint", "output", "check", "figures")
FAST = ["-r", "8", "6", "-s", "1", "-m", "2"]  # no -q: the summary line reports discarded samples
_LIGHT = (
    '<light id="lt"><extra><technique profile="CGL"><area><color>4 4 4</color>'
    "</area></technique></extra></light>"
)


def scene_text() -> str:
    """A small lit scene: a floor quad (mirror material), a sphere, an area light."""
    ball = (
        '<geometry id="ball"><extra><technique profile="CGL"><sphere><radius>0.4</radius>'
        "</sphere></technique></extra></geometry>"
    )
    light_node = (
        '<node id="L"><matrix>1 0 0 0 0 1 0 1.5 0 0 1 0 0 0 0 1</matrix><instance_light url="#lt"/></node>'
    )
    return document(
        mesh_geometry() + ball,
        geometry_node(material="mat")
        + geometry_node("ball", matrix="1 0 0 0 0 1 0 0.5 0 0 1 0 0 0 0 1")
        + light_node,
        effects=cgl_effect("eff", "<mirror><reflectance>0.8 0.8 0.8</reflectance></mirror>"),
        materials=material("mat", "eff"),
        lights=_LIGHT.replace("<area>", "<area>").replace("</color>", "</color>"),
    )


_NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:e-?\d+)?")


class Fuzzer:
    def __init__(self, folder: str, seed: int) -> None:
        self.dir, self.rng = folder, np.random.default_rng(seed)
        self.inputs = self.accepted = self.refused = 0
        self.by_kind = dict.fromkeys(KINDS, 0)
        self.failures: list[str] = []
        from gi_pathtracer.output import write_image

        self.scene = self._put("scene.dae", scene_text().encode())
        self.meshes = [good_file(ext, folder) for ext in ("obj", "ply", "stl", "glb")]
        self.camera = self._put("cam.txt", CAMERA_TEXT.encode())
        self.env = os.path.join(folder, "env.exr")
        write_image(self.env, np.random.default_rng(1).uniform(0, 2, (8, 16, 3)).astype(np.float32))
        self.image = os.path.join(folder, "good.png")
        write_image(self.image, np.full((6, 8, 3), 0.2, np.float32))
        self.ck = good_file("checkpoint", folder)  # good.npz: 6x4, spp 8
        self._put("notes.txt", b"my notes\n")
        os.mkdir(os.path.join(folder, "sub"))
        self.xml_home = os.path.join(folder, "cache")
        os.environ["XDG_CACHE_HOME"] = self.xml_home  # gi-check's reference cache, in here

    def _put(self, name: str, data: bytes) -> str:
        p = os.path.join(self.dir, name)
        with open(p, "wb") as fh:
            fh.write(data)
        return p

    # -- mutations ----------------------------------------------------------------------------
    def numbers(self, data: bytes, k: int) -> bytes:
        """`data` with up to `k` of its numbers replaced by values at the float32 limits."""
        spans = [m.span() for m in _NUMBER.finditer(data)]
        if not spans:
            return data
        picks = sorted(self.rng.choice(len(spans), size=min(k, len(spans)), replace=False), reverse=True)
        out = bytearray(data)
        for i in picks:
            a, b = spans[i]
            out[a:b] = LIMITS[self.rng.integers(len(LIMITS))].encode()
        return bytes(out)

    def bytes_(self, data: bytes) -> bytes:
        r = self.rng.random()
        if r < 0.3:
            return data[: int(self.rng.integers(0, len(data)))]
        out = bytearray(data)
        for _ in range(int(self.rng.integers(1, 6))):
            out[int(self.rng.integers(len(out)))] = int(self.rng.integers(256))
        return bytes(out)

    def mutate_text(self, path: str) -> bytes:
        data = open(path, "rb").read()
        return (
            self.numbers(data, int(self.rng.integers(1, 4))) if self.rng.random() < 0.7 else self.bytes_(data)
        )

    def checkpoint(self) -> bytes:
        """good.npz with a record and its arrays made to disagree, or values at the limits."""
        with np.load(self.ck) as z:
            a = {k: z[k] for k in z.files}
        meta = json.loads(str(a["meta"]))
        r = self.rng.integers(6)
        big = [10**6, 2**31, 2**63 - 1, 0, -1, 8, 9][self.rng.integers(7)]
        if r == 0:
            a["count"] = np.full(a["count"].shape, big, np.int64)
        elif r == 1:
            meta["spp"] = [1, 2, 4, 8, "x", None, 0, -3, 2**40][self.rng.integers(9)]
        elif r == 2:
            choices = [[6, 4], [4, 6], "abc", [6], [6.5, 4], [0, 0], [65536, 65536], None]
            meta["settings"]["resolution"] = choices[self.rng.integers(len(choices))]
        elif r == 3:
            meta["settings"]["seed"] = [2**32, 2**64, -1, "1", 1.5, 0][self.rng.integers(6)]
        elif r == 4:
            a["sum"] = a["sum"] * float(LIMITS[self.rng.integers(len(LIMITS))])
        else:
            meta["settings"]["region"] = [[0, 0, 6, 4], [5, 3, 2, 2], [-1, 0, 1, 1], "r"][
                self.rng.integers(4)
            ]
            meta["merged"] = [1, 2, 0, "two"][self.rng.integers(4)]
        a["meta"] = np.array(json.dumps(meta))
        buf = io.BytesIO()
        np.savez(buf, **a)
        return buf.getvalue()

    def envmap(self) -> str:
        from gi_pathtracer.output import write_image

        px = self.rng.uniform(0, 2, (4, 8, 3)).astype(np.float32)
        if self.rng.random() < 0.6:
            with np.errstate(over="ignore"):
                px.flat[int(self.rng.integers(px.size))] = np.float32(
                    float(LIMITS[self.rng.integers(len(LIMITS))])
                )
        p = os.path.join(self.dir, "in_env.exr")
        if os.path.lexists(p):  # the last one may be garbage now: the output policy keeps those
            os.unlink(p)
        write_image(p, px)
        if self.rng.random() < 0.3:
            self._put("in_env.exr", self.bytes_(open(p, "rb").read()))
        return p

    def output_name(self, ext_for: str) -> str:
        """An output path: usually sane, often hostile."""
        names = [
            f"out.{ext_for}", "out.png", "out.exr", "out.npz", "out.xml", "out.json", "out.txt", "out",
            "good.png", "good.npz", "notes.txt", "scene.dae", "env.exr", "cam.txt", "sub", "no/such/out.png",
            "o\udcff." + ext_for, "sub/o." + ext_for, "/dev/null", "link." + ext_for,
        ]  # fmt: skip
        name = names[self.rng.integers(len(names))]
        if name.startswith("link."):
            target = [self.image, self.ck, self.scene, "/dev/null"][self.rng.integers(4)]
            p = os.path.join(self.dir, name)
            if not os.path.lexists(p):
                os.symlink(target, p)
            return p
        return name if name.startswith("/") else os.path.join(self.dir, name)

    # -- one input --------------------------------------------------------------------------
    def one(self, kind: str) -> None:
        from gi_pathtracer.check.cli import main as check_main
        from gi_pathtracer.cli import main
        from gi_pathtracer.figures.cli import main as figures_main

        exr = os.path.join(self.dir, "result.exr")
        run, args, named = main, None, None
        if kind == "scene":
            args = FAST + ["-f", exr, self._put("in.dae", self.mutate_text(self.scene))]
            if self.rng.random() < 0.3:
                args.insert(0, "--physical")
        elif kind == "mesh":
            mesh = self.meshes[self.rng.integers(len(self.meshes))]
            args = FAST + ["-f", exr, self._put("in" + os.path.splitext(mesh)[1], self.mutate_text(mesh))]
        elif kind == "camera":
            args = FAST + [
                "-c",
                self._put("in_cam.txt", self.mutate_text(self.camera)),
                "-f",
                exr,
                self.scene,
            ]
        elif kind == "envmap":
            args = FAST + ["-e", self.envmap(), "-f", exr, self.scene]
        elif kind == "checkpoint":
            ck = self._put("in.npz", self.checkpoint())
            args = (
                ["-q", "--resume", ck, "-f", exr, self.scene]
                if self.rng.random() < 0.6
                else ["-q", "--merge", ck, self.ck, "-f", exr]
            )
        elif kind == "output":
            flag = ["-f", "--checkpoint", "--export-mitsuba"][self.rng.integers(3)]
            named = self.output_name({"-f": "exr", "--checkpoint": "npz", "--export-mitsuba": "xml"}[flag])
            args = FAST + [flag, named] + (["-f", exr] if flag == "--checkpoint" else []) + [self.scene]
            if flag == "-f":
                named_f = named
            else:
                named_f = exr if flag == "--checkpoint" else None
            named = named_f
        elif kind == "check":
            run = check_main
            img = (
                self.image
                if self.rng.random() < 0.5
                else self._put("in.png", self.bytes_(open(self.image, "rb").read()))
            )
            flag = ["--report", "--json"][self.rng.integers(2)]
            out = self.output_name({"--report": "png", "--json": "json"}[flag])
            args = [img, "-q", "-r", "8", "6", "-s", "1", "-m", "1", flag, out, self.scene]
            named = out
        else:  # figures: only output folders that must be refused (a valid one renders a figure set)
            run = figures_main
            out = [self.image, self.ck, "/dev/null", os.path.join(self.dir, "no", "such", "dir")][
                self.rng.integers(4)
            ]
            args = ["-q", "--quality", "draft", "--out", out, self.scene]
        self.call(kind, run, args, named)

    def call(self, kind: str, run, args: list[str], named: str | None) -> None:
        before = _snapshot(self.dir)
        exr = os.path.join(self.dir, "result.exr")
        if os.path.exists(exr):
            os.unlink(exr)
            before.pop("result.exr", None)
        out, err = io.StringIO(), io.StringIO()
        self.inputs += 1
        self.by_kind[kind] += 1
        what = f"{kind}: {' '.join(map(str, args))[:300]}"
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    code = run(args)
                except SystemExit as e:
                    code = e.code
        except Exception as e:  # a traceback a user would see
            self.failures.append(f"{what}: {type(e).__name__}: {str(e)[:200]}")
            return
        errors = [x for x in err.getvalue().splitlines() if ": error:" in x]
        if code == 2:
            self.refused += 1
            if len(errors) != 1:
                self.failures.append(
                    f"{what}: exit 2 with {len(errors)} error lines: {err.getvalue()[:300]!r}"
                )
        elif code in (0, 1) and not errors:
            self.accepted += 1
        else:
            self.failures.append(f"{what}: exit {code}: {err.getvalue()[:300]!r}")
        if "non-finite" in out.getvalue() + err.getvalue():
            self.failures.append(f"{what}: non-finite samples: {out.getvalue()[:200]!r}")
        after = _snapshot(self.dir)
        for name, data in before.items():
            if after.get(name) != data:
                p = os.path.join(self.dir, name)
                rewritten = named is not None and os.path.exists(p) and _same(p, named) and code in (0, 1)
                if not (rewritten and after.get(name, b"")[:4] == data[:4]):  # same kind: a re-run
                    self.failures.append(
                        f"{what}: {name} was {'removed' if name not in after else 'changed'}"
                    )
                    self._restore(name, data)
        if code == 0 and os.path.exists(exr):
            from gi_pathtracer.output import read_image

            if not np.isfinite(read_image(exr)).all():
                self.failures.append(f"{what}: NaN or infinite pixel in the image")
        for name in set(after) - set(before):  # keep the folder as it started
            if name not in ("result.exr",) and not name.startswith(("in", "cache")):
                p = os.path.join(self.dir, name)
                os.unlink(p) if os.path.isfile(p) or os.path.islink(p) else shutil.rmtree(p, True)

    def _restore(self, name: str, data: bytes) -> None:
        p = os.path.join(self.dir, name)
        if os.path.isdir(p):
            shutil.rmtree(p)
        with open(p, "wb") as fh:
            fh.write(data)


def _snapshot(folder: str) -> dict[str, bytes]:
    out = {}
    for name in os.listdir(folder):
        p = os.path.join(folder, name)
        if os.path.isfile(p) and not os.path.islink(p):
            with open(p, "rb") as fh:
                out[name] = fh.read()
    return out


def _same(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def run(n: int, seed: int = 0, progress: bool = False) -> dict:
    """`n` mutated inputs spread evenly over `KINDS` (in a scratch folder, removed afterwards)."""
    t0 = time.perf_counter()
    saved = os.environ.get("XDG_CACHE_HOME")
    with tempfile.TemporaryDirectory(prefix="fuzz-cli-") as folder:
        fz = Fuzzer(folder, seed)
        try:
            for i in range(n):
                fz.one(KINDS[i % len(KINDS)])
                if progress and (i + 1) % 500 == 0:
                    print(f"{i + 1} inputs, {len(fz.failures)} failures", file=sys.stderr, flush=True)
        finally:
            if saved is None:
                os.environ.pop("XDG_CACHE_HOME", None)
            else:
                os.environ["XDG_CACHE_HOME"] = saved
    return {
        "inputs": fz.inputs,
        "by_kind": fz.by_kind,
        "accepted": fz.accepted,
        "refused": fz.refused,
        "seconds": round(time.perf_counter() - t0, 1),
        "failures": fz.failures[:30],
        "n_failures": len(fz.failures),
    }


if __name__ == "__main__":
    import warnings

    warnings.simplefilter("ignore")
    n, seed = int(sys.argv[1]), int(sys.argv[2]) if len(sys.argv) > 2 else 0
    print(json.dumps(run(n, seed, progress=True)))
