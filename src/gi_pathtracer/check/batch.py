"""`gi-check --batch DIR` and `gi-check A.png B.png ... SCENE`: a class's renders at once.

How each image gets its settings (docs/check.md, "Checking a whole class"):

* without ``--renders``, every image (``.png``, ``.exr``, ``.hdr``) under DIR, and every IMAGE
  on the command line, is checked with the flags and the SCENE given once on the command line;
* ``--renders LIST`` names the required renders: one CS184 ``pathtracer`` command line per line
  (``./pathtracer`` itself optional, ``#`` starts a comment), whose ``-f NAME`` is the image to
  check and whose last word is the scene; its flags come after the command line's, so a line's
  flag wins. A relative scene, -e or -c path is relative to LIST's folder. A *submission* is DIR or
  any folder under it holding one of the named images; a required image a submission lacks is
  reported as missing.

Out: one line per image on stdout; ``--out FOLDER`` gets ``summary.csv``, ``index.html`` (every
link relative, nothing outside FOLDER) and ``reports/`` (each check's PNG report and JSON);
``--gradescope FILE`` writes Gradescope's autograder ``results.json``, one test per render.
Exit 0: every image matches; 1: one differs, is missing or cannot be read; 2: bad input of the
batch itself (its folder, LIST, a scene, a flag), found before anything is rendered.
"""

from __future__ import annotations

import argparse
import copy
import os
import re
import shlex
import sys
import time
import warnings

from ..cli_common import failer
from ..errors import SceneError, SceneWarning
from .batch_files import Job, Row, write_csv, write_gradescope, write_html

_fail = failer("gi-check")
IMAGE_EXTS = (".png", ".exr", ".hdr")
#: What a line of a render list may not set: where a batch's outputs go.
BATCH_ONLY = ("batch", "renders", "out", "gradescope", "report", "json")


class _LineError(Exception):
    pass


def add_batch_flags(p: argparse.ArgumentParser) -> None:
    """gi-check's batch flags (its parser calls this)."""
    b = p.add_argument_group(
        "a batch (course staff; see docs/check.md, 'Checking a whole class')"
    ).add_argument
    b("--batch", metavar="DIR", help="check every image under DIR (or the renders --renders names)")
    b("--renders", metavar="LIST", help="the required renders: a pathtracer command line each, -f the image")
    b(
        "--out",
        metavar="FOLDER",
        default="gi-check-batch",
        help="summary.csv, index.html, reports/ [%(default)s]",
    )
    b("--gradescope", metavar="JSON", help="also write Gradescope's results.json, one test per render")


def main(args: argparse.Namespace, parser: argparse.ArgumentParser, settings_of, stop) -> int:
    """Run a batch from `gi-check`'s parsed flags (`cli.main` hands it over); `settings_of(args)`
    is the CLI's flags -> `RenderSettings`, `stop` its Ctrl-C event. Returns the exit status."""
    try:
        jobs = plan(args, parser, settings_of)
    except (SceneError, ValueError, _LineError) as e:
        return _fail(str(e))
    from ..scene import load_scene

    scenes: dict = {}
    try:  # every scene loads before anything renders
        for job in jobs:
            if job.scene not in scenes:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always", SceneWarning)
                    scenes[job.scene] = load_scene(job.scene)
                for warn in caught:
                    if issubclass(warn.category, SceneWarning) and not args.quiet:
                        sys.stderr.write(f"gi-check: warning: {job.scene}: {warn.message}\n")
    except (SceneError, ValueError) as e:
        return _fail(str(e))
    start = time.monotonic()
    rows: list[Row] = []
    try:
        for job in jobs:
            if stop.is_set():  # a cached check renders nothing, so ask between images too
                raise KeyboardInterrupt
            row = run_one(job, scenes[job.scene], args, stop)
            rows.append(row)
            print(f"gi-check: {row.line}", flush=True)
    except KeyboardInterrupt:
        sys.stderr.write(
            f"gi-check: interrupted after {len(rows)} of {len(jobs)} images; no summary written\n"
        )
        return 130
    write_csv(rows, os.path.join(args.out, "summary.csv"))
    write_html(rows, os.path.join(args.out, "index.html"))
    if args.gradescope:
        os.makedirs(os.path.dirname(os.path.abspath(args.gradescope)), exist_ok=True)
        write_gradescope(rows, args.gradescope, time.monotonic() - start)
    counts = {v: sum(r.verdict == v for r in rows) for v in ("match", "differs", "missing", "unreadable")}
    told = ", ".join(f"{n} {v}" for v, n in counts.items() if n)
    print(f"gi-check: {len(rows)} images: {told}; summary in {os.path.join(args.out, 'index.html')}")
    return 0 if counts["match"] == len(rows) else 1


# -- what to check -------------------------------------------------------------------------------------
def plan(args, parser, settings_of) -> list[Job]:
    """Every job of the batch, with its settings; one-line errors for bad input (nothing run)."""
    for what in ("report", "json"):
        if getattr(args, what):
            raise SceneError(f"--{what} names one file; a batch writes every report into --out")
    if args.batch is not None and not os.path.isdir(args.batch):
        raise SceneError(f"--batch {args.batch}: no such folder")
    try:
        import matplotlib  # noqa: F401  (each report is a matplotlib figure)
    except ImportError:
        raise SceneError("a batch's reports need matplotlib: pip install 'gi_pathtracer[check]'") from None
    if args.renders is not None:
        if args.batch is None:
            raise SceneError("--renders needs --batch DIR: the folder of the renders it names")
        if len(args.paths) > 1:
            raise SceneError("with --renders, give at most one SCENE (for lines without one), no images")
        jobs = _listed_jobs(args, parser)
    else:
        if not args.paths:
            raise SceneError("a batch needs the SCENE its images render (or --renders LIST)")
        *images, scene = args.paths
        for image in images:
            if not os.path.isfile(image):
                raise SceneError(f"{image}: no such image")
        names = [(image, image) for image in images]
        if args.batch is not None:
            names += [(os.path.relpath(p, args.batch), p) for p in _images_under(args.batch, args.out)]
        if not names:
            raise SceneError(f"--batch {args.batch}: no .png, .exr or .hdr image under it")
        command = flags_of(args, scene)
        jobs = [Job(name, path, args, command, scene) for name, path in names]
    inputs = []
    for index, job in enumerate(jobs, 1):
        job.settings, job.index = settings_of(job.args), index
        for path, what in (
            (job.args.envmap, "environment map"),
            (job.args.camera_settings, "camera settings file"),
        ):
            if path and not os.path.isfile(path):
                raise SceneError(f"{path}: no such {what}")
        inputs += [job.path, job.scene, job.args.envmap, job.args.camera_settings]
    _check_outputs(args, inputs)
    return jobs


def _check_outputs(args, inputs: list) -> None:
    """The path policy (`paths.check_outputs`) for --out (a folder) and --gradescope (a JSON
    file, which may go into --out before that folder exists)."""
    from ..paths import check_outputs

    into_out = args.gradescope and os.path.dirname(os.path.abspath(args.gradescope)) == os.path.abspath(
        args.out
    )
    outputs = [("--out", args.out, "folder")]
    outputs += [("--gradescope", args.gradescope, "json")] if args.gradescope and not into_out else []
    check_outputs(outputs, inputs)
    if into_out and os.path.splitext(args.gradescope)[1].lower() != ".json":
        raise SceneError(f"--gradescope {args.gradescope}: the extension must be .json")


def _images_under(folder: str, out: str) -> list[str]:
    skip = os.path.abspath(out)
    found = []
    for root, dirs, files in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if os.path.abspath(os.path.join(root, d)) != skip and d[0] != ".")
        found += [os.path.join(root, f) for f in sorted(files) if f.lower().endswith(IMAGE_EXTS)]
    return found


def _listed_jobs(args, parser) -> list[Job]:
    """The render list's lines as jobs, for every submission under DIR."""
    try:
        with open(args.renders, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
    except OSError as e:
        raise SceneError(f"--renders {args.renders}: {e.strerror.lower()}") from None
    base = os.path.dirname(os.path.abspath(args.renders))
    renders = []  # (image name, namespace, line)
    for number, line in enumerate(lines, 1):
        where = f"{args.renders} line {number}"
        try:
            tokens = shlex.split(line, comments=True)
        except ValueError as e:
            raise _LineError(f"{where}: {e}") from None
        if not tokens:
            continue
        command = shlex.join(tokens)  # the line without its comment
        if os.path.basename(tokens[0]) == "pathtracer":
            tokens = tokens[1:]
        renders.append((*_parse_line(tokens, args, parser, base, where), command))
    if not renders:
        raise SceneError(f"--renders {args.renders}: no render listed")
    names = [name for name, _, _ in renders]
    submissions = sorted(
        {root for root, _, _ in os.walk(args.batch) for n in names if os.path.isfile(os.path.join(root, n))}
    ) or [args.batch]
    jobs = []
    for folder in submissions:
        for name, ns, line in renders:
            path = os.path.join(folder, name)
            shown = os.path.relpath(path, args.batch)
            jobs.append(Job(shown, path if os.path.isfile(path) else None, ns, line, ns.scene))
    return jobs


def _parse_line(tokens, args, parser, base, where):
    """A render list's line parsed by gi-check's own parser on top of the command line's flags."""

    def error(message):
        raise _LineError(f"{where}: {message}")

    line_parser = copy.copy(parser)
    line_parser.error = error  # a bad flag names the line, not the command
    ns = copy.copy(args)
    del ns.paths  # the line's own positionals (argparse sets no default over a namespace's value)
    try:
        ns = line_parser.parse_intermixed_args(tokens, namespace=ns)
    except SystemExit:  # --help / --version in a line
        error("--help and --version do not belong in a render list")
    for what in BATCH_ONLY:
        if getattr(ns, what) != getattr(args, what):
            error(f"--{what} is an option of the whole batch, not of one render")
    if not ns.output:
        error("no -f naming the image this render writes")
    if len(ns.paths) > 1:
        error(f"one scene expected, got {' '.join(ns.paths)}")

    def here(path):
        return path if path is None or os.path.isabs(path) else os.path.join(base, path)

    if ns.paths:
        ns.scene = here(ns.paths[0])
    elif args.paths:
        ns.scene = args.paths[0]
    else:
        error("no scene (give it at the end of the line, or once as the command line's SCENE)")
    ns.envmap, ns.camera_settings = here(ns.envmap), here(ns.camera_settings)
    return os.path.normpath(ns.output), ns


def flags_of(args, scene: str) -> str:
    """The command line's pathtracer flags in CS184's spelling (those that differ from the defaults)."""
    parts = [f"-s {args.spp}", f"-l {args.light_samples}", f"-m {args.max_depth}"]
    parts += [f"-o {args.accumulate}"] if args.accumulate != 1 else []
    parts += ["-H"] if args.hemisphere else []
    parts += [f"-a {' '.join(args.adaptive)}"] if list(args.adaptive) != ["32", "0.05"] else []
    parts += [f"-r {args.resolution[0]} {args.resolution[1]}"]
    parts += [f"-p {' '.join(map(str, args.region))}"] if args.region else []
    parts += [f"-e {args.envmap}"] if args.envmap else []
    parts += [f"-c {args.camera_settings}"] if args.camera_settings else []
    parts += [f"-b {args.lens_radius}", f"-d {args.focal_distance}"] if args.lens_radius else []
    parts += ["--physical"] if args.physical else []
    return " ".join(parts + [shlex.quote(os.path.basename(scene))])


# -- checking ------------------------------------------------------------------------------------------
def run_one(job: Job, scene, args, stop) -> Row:
    """Check one image; its report and JSON go to ``--out``/reports."""
    from . import check
    from .report import write_json, write_report

    if job.path is None:
        return Row(
            job, "missing", f"missing: no {os.path.basename(job.name)} (render it with: {job.command})"
        )
    start = time.monotonic()

    def progress(what: str) -> None:
        if stop.is_set():
            raise KeyboardInterrupt
        if not args.quiet:
            sys.stderr.write(f"gi-check: {job.name}: rendering {what} ({time.monotonic() - start:.0f} s)\n")

    try:
        result = check(job.path, scene, job.settings, progress=progress, use_cache=not args.no_cache)
    except (SceneError, ValueError) as e:
        return Row(job, "unreadable", f"unreadable: {e}", seconds=time.monotonic() - start)
    # a flat name of its own (a name from the command line may hold "..": never outside --out)
    stem = f"reports/{job.index:03d}-" + (re.sub(r"[^A-Za-z0-9._-]+", "_", job.name).strip("._") or "image")
    os.makedirs(os.path.join(args.out, "reports"), exist_ok=True)
    for rel, write in ((stem + ".png", write_report), (stem + ".json", write_json)):
        write(result, os.path.join(args.out, *rel.split("/")))
    z = result.comparison.z_max
    return Row(
        job,
        result.verdict,
        result.summary(),
        [n.name for n in result.mistakes],
        bool(result.mistakes) and result.diagnosis.ambiguous,
        None if z is None or z != z or abs(z) == float("inf") else round(float(z), 3),
        time.monotonic() - start,
        stem + ".png",
        stem + ".json",
    )
