"""`gi-check IMAGE [pathtracer options] SCENE`: is a student's render right?
(`gi-check --batch DIR ...` and several images: `batch`.)

The options are the flags the student gave CS184's ``pathtracer`` (``-s -l -m -o -H -a -r -t -e
-b -d -c -p``, and ``-f``, which is ignored), with CS184's defaults for those omitted. Exit 0: the
image has the reference's expectation; 1: it differs; 2: bad input (one line on stderr, no
traceback, no output file).
"""

from __future__ import annotations

import argparse
import sys
import time

from .. import __version__
from ..cli_common import (
    OneLineParser,
    adaptive_pair,
    failer,
    float_arg,
    install_signal_handlers,
    int_arg,
    settings_values,
)
from .batch import add_batch_flags

_fail = failer("gi-check")

EPILOG = """\
examples:
  gi-check spheres.png -t 8 -s 64 -l 16 -m 5 -r 480 360 CBspheres_lambertian.dae
  gi-check bunny.exr -s 2048 -a 64 0.05 -l 1 -m 5 -r 480 360 --report check.png CBbunny.dae
  gi-check --batch submissions/ -s 64 -l 16 -m 5 -r 480 360 --out class CBspheres_lambertian.dae
  gi-check --batch submission/ --renders renders.txt --gradescope results/results.json

Exit status: 0 consistent with the reference, 1 differs, 2 bad input.
The reference is rendered with the same settings (cs184 mode unless --physical) and cached in
$XDG_CACHE_HOME/gi_pathtracer/check (~/.cache/...), so a second check of the same scene and
settings takes seconds.
"""


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="gi-check",
        usage="%(prog)s [options] IMAGE [IMAGE ...] SCENE\n       %(prog)s --batch DIR [options] [SCENE]",
        description="Check a CS184 pathtracer render against a reference with the same settings.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    a = p.add_argument
    a(
        "paths",
        nargs="*",
        metavar="IMAGE/SCENE",
        help="the student's render (CS184's 8-bit PNG or a linear EXR/HDR; several for a batch), "
        "then the scene file the student rendered (.dae)",
    )
    a("-s", type=int_arg("-s", 1), default=1, dest="spp", help="camera rays per pixel [1]")
    a("-l", type=int_arg("-l", 1), default=1, dest="light_samples", help="samples per area light [1]")
    a("-t", type=int_arg("-t", 0), default=0, dest="threads", help="threads for the reference [all cores]")
    a("-m", type=int_arg("-m", 0), default=1, dest="max_depth", help="max ray depth [1]")
    a(
        "-o",
        type=int_arg("-o", 0),
        default=1,
        dest="accumulate",
        metavar="N",
        help="N > 0 sum bounces, 0 only bounce m [1]",
    )
    a("-e", dest="envmap", metavar="EXR", help="environment map")
    a("-b", type=float_arg("-b", 0.0), default=0.0, dest="lens_radius", help="lens radius [0]")
    a(
        "-d",
        type=float_arg("-d", 0.0, strict=True),
        default=4.7,
        dest="focal_distance",
        help="focal distance [4.7]",
    )
    a("-f", dest="output", metavar="FILE", help="the student's -f (ignored: IMAGE is what is checked)")
    a(
        "-r",
        nargs=2,
        type=int_arg("-r", 1),
        default=[800, 600],
        metavar=("W", "H"),
        dest="resolution",
        help="frame size [800 600]",
    )
    a(
        "-p",
        nargs=4,
        type=int_arg("-p", 0),
        metavar=("X", "Y", "DX", "DY"),
        dest="region",
        help="the cell rendered (Y from the bottom)",
    )
    a("-c", dest="camera_settings", metavar="FILE", help="camera settings file")
    a(
        "-a",
        nargs=2,
        default=["32", "0.05"],
        metavar=("BATCH", "TOL"),
        dest="adaptive",
        help="adaptive sampling [32 0.05]",
    )
    a("-H", action="store_true", dest="hemisphere", help="uniform hemisphere sampling for direct light")
    a("--physical", action="store_true", help="check against physical mode instead of cs184")
    a("--seed", type=int_arg("--seed", 0), default=None, help="the reference's seed [a fixed one]")
    a("--report", metavar="PNG", help="write student | reference | z-map of blocks here")
    a("--json", metavar="FILE", help="write the verdict, regions and mistake ranking as JSON")
    a("--no-cache", action="store_true", help="render the reference afresh and do not store it")
    a("-q", "--quiet", action="store_true", help="only the verdict line")
    add_batch_flags(p)
    a("--version", action="version", version=f"gi-check (gi_pathtracer) {__version__}")
    return p


def _check_inputs(args, w: int, h: int) -> None:
    """Read -e and -c once before the reference is rendered: a bad one is the first line shown."""
    if args.envmap:
        from ..lights.environment import EnvironmentMap

        EnvironmentMap.load(args.envmap)
    if args.camera_settings:
        from ..camera import Camera

        Camera.from_settings_file(args.camera_settings, w, h)


def main(argv: list[str] | None = None) -> int:
    """Entry point of `gi-check` and `python -m gi_pathtracer.check`; returns the exit status."""
    stop, _ = install_signal_handlers()
    parser = build_parser()
    args = parser.parse_intermixed_args(argv)  # images first or last, flags anywhere
    if args.batch is not None or args.renders is not None or len(args.paths) > 2:
        from .batch import main as batch_main

        return batch_main(args, parser, settings_of, stop)
    if len(args.paths) < 2:
        parser.error("the following arguments are required: " + ("scene" if args.paths else "image, scene"))
    args.image, args.scene = args.paths
    from ..errors import SceneError, SceneWarning
    from ..scene import load_scene
    from . import check
    from .report import write_json, write_report

    try:
        adaptive_pair(args.adaptive)  # a bad -a is the first line shown
        from ..paths import check_outputs

        check_outputs(  # every file written, before any work (paths.py)
            [("--report", args.report, "png"), ("--json", args.json, "json")],
            [args.image, args.scene, args.envmap, args.camera_settings],
        )
        settings = settings_of(args)
        w, h = settings.region[2:] if settings.region else settings.resolution
        import warnings

        from . import read_student_image

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", SceneWarning)
            read_student_image(args.image, w, h)  # a bad image fails before anything is rendered
            _check_inputs(args, w, h)  # so do -e and -c
            scene = load_scene(args.scene)
        for warn in caught:
            if issubclass(warn.category, SceneWarning) and not args.quiet:
                sys.stderr.write(f"gi-check: warning: {warn.message}\n")
        start = time.monotonic()

        def progress(what: str) -> None:
            if stop.is_set():
                raise KeyboardInterrupt
            if not args.quiet:
                sys.stderr.write(f"gi-check: rendering {what} ({time.monotonic() - start:.0f} s)\n")

        result = check(args.image, scene, settings, progress=progress, use_cache=not args.no_cache)
        if args.json:
            write_json(result, args.json)
        if args.report:
            write_report(result, args.report)
    except KeyboardInterrupt:
        sys.stderr.write("gi-check: interrupted; nothing written\n")
        return 130
    except (SceneError, ValueError) as e:
        return _fail(str(e))
    lines = result.summary().splitlines()
    print(f"gi-check: {lines[0]}")
    if not args.quiet:
        for line in lines[1:]:
            print(line)
        ref = result.reference
        src = "cached" if ref.cached else f"rendered in {ref.seconds:.0f} s"
        print(
            f"  ({result.comparison.n_tests} comparisons; reference {src}; check took {result.seconds:.1f} s)"
        )
    return 0 if result.matches else 1


#: The `RenderSettings` fields gi-check's flags give (its --physical is the mode; --batch is a
#: folder of images, not the renderer's batch size)
CHECK_FIELDS = (
    "spp",
    "light_samples",
    "max_depth",
    "accumulate",
    "hemisphere",
    "resolution",
    "threads",
    "camera_settings",
    "lens_radius",
    "focal_distance",
    "region",
    "adaptive",
    "envmap",
    "seed",
)


def settings_of(args: argparse.Namespace):
    """The reference's `RenderSettings` for the parsed flags (a one-line ValueError for a bad
    flag), read from the flag table as gi-render reads it (`cli_common.settings_values`); the
    files -e and -c name are checked by the caller."""
    from . import check_settings

    values = settings_values(args, CHECK_FIELDS)
    if values.get("seed") is None:  # no --seed: the reference's own
        values.pop("seed", None)
    return check_settings(**values, mode="physical" if args.physical else "cs184")


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
