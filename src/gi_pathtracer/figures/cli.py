"""`gi-figures SCENE... --out DIR`: the write-up's figure set (see `gi_pathtracer.figures`).

Exit 0 when the set is complete, 130/143 when interrupted (finished images are kept; run the
same command again to resume), 2 for bad input (one line, no traceback).
"""

from __future__ import annotations

import argparse
import signal
import sys

from ..cli_common import OneLineParser, failer, install_signal_handlers, int_arg

_fail = failer("gi-figures")


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="gi-figures",
        description="Render every figure of the CS184 3-1 write-up (Parts 3-5) as one labelled set, "
        "with an index.html page.",
        epilog="example: gi-figures --quality preview --out figs CBbunny.dae CBspheres_lambertian.dae",
    )
    p.add_argument(
        "scenes", nargs="+", metavar="SCENE", help="scene files (CBbunny takes the bounce series when given)"
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (rerun to resume)")
    p.add_argument("--quality", choices=("draft", "preview", "course"), default="preview", help="[preview]")
    p.add_argument(
        "-r", "--resolution", nargs=2, type=int, metavar=("W", "H"), help="override the quality's size"
    )
    p.add_argument(
        "-t", "--threads", type=int_arg("-t", 0), default=0, help="local threads, 0 = all cores [0]"
    )
    p.add_argument("--seed", type=int_arg("--seed", 0), default=0, help="random seed of every image [0]")
    p.add_argument(
        "--workers",
        type=int_arg("--workers", 1),
        metavar="N",
        help="render on a local Dask cluster of N workers",
    )
    p.add_argument("--scheduler", metavar="ADDRESS", help="render on an existing Dask cluster")
    p.add_argument("-q", "--quiet", action="store_true", help="no estimate, progress bar or summary")
    return p


def main(argv: list[str] | None = None) -> int:
    stop, received = install_signal_handlers(hard_exit=False)  # the second signal still cleans up
    args = build_parser().parse_args(argv)
    from ..errors import SceneError
    from . import figures

    if args.workers and args.scheduler:
        return _fail("--workers starts a local cluster; --scheduler uses an existing one: give one of them")
    if args.resolution and min(args.resolution) < 1:
        return _fail(f"-r must be two positive integers, got {args.resolution}")
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=1000, desc="figure set", unit="‰", disable=not sys.stderr.isatty(), leave=False)
    last = [0]

    def progress(fraction: float) -> None:
        if bar is not None:
            step = int(fraction * 1000)
            bar.update(max(0, step - last[0]))
            last[0] = max(last[0], step)

    try:
        from ..paths import check_outputs

        check_outputs([("--out", args.out, "folder")], args.scenes)  # before any work (paths.py)
        result = figures(
            args.scenes,
            args.out,
            quality=args.quality,
            seed=args.seed,
            threads=args.threads,
            workers=args.workers,
            scheduler=args.scheduler,
            resolution=tuple(args.resolution) if args.resolution else None,
            progress=progress,
            stop=stop,
            estimate=None if args.quiet else (lambda line: print(f"gi-figures: {line}", flush=True)),
        )
    except (SceneError, ValueError, OSError) as e:
        return _fail(str(e))
    finally:
        if bar is not None:
            bar.close()
    if not result.complete:
        signum = received[0] if received else signal.SIGINT
        sys.stderr.write(
            f"gi-figures: interrupted: {len(result.records)} of {len(result.figures)} images done in "
            f"{args.out}; run the same command again to resume\n"
        )
        return 128 + int(signum)
    if not args.quiet:
        print(f"gi-figures: {len(result.figures)} images in {result.seconds:.1f} s -> {result.index}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
