"""`gi-render`: CS184's `pathtracer` command line (spec section 6), plus long options.

User mistakes (bad flags, unreadable or invalid scenes, unusable output paths) print one line
``gi-render: error: ...`` on stderr and exit with status 2, without a traceback and without
creating an output file.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import signal
import sys
import threading
import warnings

from . import __version__
from .cli_common import OneLineParser, fail

EPILOG = """\
examples:
  gi-render -t 2 -s 64 -l 16 -m 5 -r 480 360 -f spheres.png scenes/cbox_spheres.dae
  gi-render --physical -s 256 -m 5 -r 320 240 -f physical.exr scenes/cbox_spheres.dae
  gi-render -m 0 -s 4 -r 480 360 -f emission.exr scene.dae      (emission only)

Defaults follow CS184: -s 1 -l 1 -t all cores (CS184: 1) -m 1 -r 800 600 -a 32 0.05 -d 4.7.
Adaptive sampling is on as in CS184; '-a B 0' or a batch B larger than -s turns it off.
"""


def _int(name: str, lo: int):
    """An argparse type: an integer >= lo, with a message naming the flag."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got '{text}'") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"{name} must be >= {lo}, got {v}")
        return v

    return parse


def _float(name: str, lo: float | None = None, strict: bool = False):
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got '{text}'") from None
        if v != v or v in (float("inf"), float("-inf")):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got '{text}'")
        if lo is not None and (v < lo or (strict and v == lo)):
            raise argparse.ArgumentTypeError(f"{name} must be {'>' if strict else '>='} {lo}, got {v}")
        return v

    return parse


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="gi-render",
        description="Render a CS184 COLLADA scene (or a mesh) with global illumination.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "scene", nargs="?", help="scene file (.dae in the CS184 format; .obj/.ply/.stl/.glb meshes)"
    )
    a = p.add_argument
    a("-s", "--spp", type=_int("-s", 1), default=1, help="camera rays per pixel (max with adaptive) [1]")
    a(
        "-l",
        "--light-samples",
        type=_int("-l", 1),
        default=1,
        help="samples per area light; -H sample factor [1]",
    )
    a("-t", "--threads", type=_int("-t", 0), default=0, help="worker threads, 0 = all cores [0]")
    a("-m", "--max-depth", type=_int("-m", 0), default=1, help="max ray depth = number of bounces [1]")
    a(
        "-o",
        "--accumulate",
        type=int,
        default=1,
        metavar="N",
        help="N > 0: sum bounces 0..m; 0: only light of exactly m bounces [1]",
    )
    a("-e", "--envmap", metavar="EXR", help="environment map (lat-long OpenEXR, +Y up)")
    a("-b", "--lens-radius", type=_float("-b", 0.0), default=0.0, help="thin-lens aperture radius [0]")
    a("-d", "--focal-distance", type=_float("-d", 0.0, strict=True), default=4.7, help="focal distance [4.7]")
    a("-f", "--output", metavar="FILE", help="output image (.png/.exr/.hdr/.tif) [<scene name>.png]")
    a(
        "-r",
        "--resolution",
        nargs=2,
        type=_int("-r", 1),
        metavar=("W", "H"),
        default=[800, 600],
        help="frame size in pixels [800 600]",
    )
    a(
        "-p",
        "--region",
        nargs=4,
        type=_int("-p", 0),
        metavar=("X", "Y", "DX", "DY"),
        help="render only this cell (Y from the bottom); the image written is DX x DY",
    )
    a("-c", "--camera-settings", metavar="FILE", help="CS184 camera settings file")
    a(
        "-a",
        "--adaptive",
        nargs=2,
        metavar=("BATCH", "TOL"),
        default=["32", "0.05"],
        help="adaptive sampling: samples per batch, tolerance [32 0.05]; TOL 0 turns it off",
    )
    a("-H", "--hemisphere", action="store_true", help="uniform hemisphere sampling for direct light")
    a("--physical", action="store_true", help="physically consistent mode (fixes CS184's quirks)")
    a(
        "--mode",
        choices=("cs184", "physical"),
        help="rendering mode (default cs184; --physical = --mode physical)",
    )
    a("--rr", default="0.7", help="Russian roulette: continuation probability, 'auto' or 'cs184' [0.7]")
    a(
        "--mis",
        action="store_true",
        help="multiple importance sampling of lights and BSDFs (needs --physical)",
    )
    a(
        "--integrator",
        choices=("wavefront", "recursive"),
        default="wavefront",
        help="wavefront (fast) or recursive (the readable reference; small images only) [wavefront]",
    )
    a(
        "--camera",
        choices=("cs184", "file", "fit"),
        default="cs184",
        help="cs184: CS184's framing (a smaller -r crops it); fit: the same placement showing the whole "
        "800x600 framing at any -r; file: the scene's camera as written [cs184]",
    )
    a("--seed", type=_int("--seed", 0), default=0, help="random seed [0]")
    a(
        "--sampler",
        choices=("sobol", "independent"),
        default="sobol",
        help="random numbers: Owen-scrambled Sobol' points (stratified, less noise) or independent [sobol]",
    )
    a(
        "--batch",
        type=_int("--batch", 0),
        default=0,
        help="camera paths per wavefront batch; 0 = auto, about 2^20 rays per bounce [0]",
    )
    a("--tonemap", choices=("cs184", "srgb"), default="cs184", help="8-bit conversion [cs184]")
    a(
        "--aov",
        default="",
        metavar="LIST",
        help="extra EXR channels: comma list of albedo,normal,depth,coverage,spp,stderr",
    )
    a(
        "--checkpoint",
        metavar="NPZ",
        help="save per-pixel sums here periodically, on interrupt and at the end",
    )
    a(
        "--checkpoint-every",
        type=_float("--checkpoint-every", 0.0, strict=True),
        default=60.0,
        metavar="SECONDS",
        help="seconds between checkpoints [60]",
    )
    a(
        "--resume",
        metavar="NPZ",
        help="continue a checkpointed render up to -s (same settings; keeps checkpointing there)",
    )
    a(
        "--merge",
        nargs="+",
        metavar="NPZ",
        help="merge checkpoints of independent runs into -f (no scene, no render)",
    )
    a(
        "--workers",
        type=_int("--workers", 1),
        metavar="N",
        help="render on a local Dask cluster of N worker processes",
    )
    a(
        "--denoise",
        action="store_true",
        help="also write a denoised image, <output>_denoised.<ext> (Open Image Denoise on the albedo and "
        "normal AOVs; the 'denoise' extra); -f stays the unbiased render",
    )
    a(
        "--export-mitsuba",
        metavar="XML",
        help="write the scene as a Mitsuba 3 XML file (its physical interpretation, meshes beside it) "
        "with this view, -s and -m, instead of rendering",
    )
    a("--scheduler", metavar="ADDRESS", help="render on an existing Dask cluster (e.g. tcp://host:8786)")
    a("-q", "--quiet", action="store_true", help="no summary line")
    a("--version", action="version", version=f"gi-render (gi_pathtracer) {__version__}")
    return p


def _fail(msg: str) -> int:
    return fail("gi-render", msg)


def main(argv: list[str] | None = None) -> int:
    """Entry point of `gi-render` and `python -m gi_pathtracer`; returns the exit status."""
    stop, received = _install_signal_handlers()  # before the heavy imports: Ctrl-C never shows a traceback
    args = build_parser().parse_args(argv)
    from .cli_jobs import (
        explicit_flags,
        export_mitsuba,
        interrupted_early,
        is_plain_mesh,
        light_the_scene,
        merge_checkpoints,
        note_thread_cap,
        resumed_settings,
    )
    from .driver.result import save
    from .driver.settings import RenderSettings
    from .errors import SceneError, SceneWarning
    from .film import Film
    from .output import check_output_path
    from .progress import terminal_progress_bar
    from .renderer import render
    from .scene import load_scene

    if args.merge:
        return merge_checkpoints(args)
    resume = None
    if args.resume:
        try:
            resume = Film.load(args.resume)
        except SceneError as e:
            return _fail(str(e))
        if not args.scene:  # the checkpoint knows its scene file
            args.scene = resume.meta.get("scene_path")
            if not args.scene:
                return _fail(f"{args.resume}: the checkpoint does not record its scene file: give it")
    if not args.scene:
        return _fail("the scene file is missing (gi-render [options] scene.dae)")
    try:
        batch_text, tol_text = args.adaptive
        try:
            adaptive = (int(batch_text), float(tol_text))
        except ValueError:
            return _fail(f"-a needs an integer batch and a number tolerance, got '{batch_text} {tol_text}'")
        mode = args.mode or ("physical" if args.physical else "cs184")
        if args.physical and args.mode == "cs184":
            return _fail("--physical contradicts --mode cs184")
        output = args.output or os.path.splitext(os.path.basename(args.scene))[0] + ".png"
        check_output_path(output)
        envmap = None
        if args.envmap:
            from .lights.environment import EnvironmentMap

            envmap = EnvironmentMap.load(args.envmap)  # a bad map fails before the scene loads
        settings = RenderSettings(
            spp=args.spp,
            light_samples=args.light_samples,
            max_depth=args.max_depth,
            accumulate=args.accumulate > 0,
            hemisphere=args.hemisphere,
            mode=mode,
            rr=args.rr,
            mis=args.mis,
            resolution=tuple(args.resolution),
            seed=args.seed,
            sampler=args.sampler,
            threads=args.threads,
            integrator=args.integrator,
            camera=args.camera,
            camera_settings=args.camera_settings,
            lens_radius=args.lens_radius,
            focal_distance=args.focal_distance,
            region=tuple(args.region) if args.region else None,
            adaptive=adaptive,
            batch=args.batch,
            aovs=tuple(a for a in args.aov.split(",") if a),
            checkpoint=args.checkpoint or args.resume,
            envmap=envmap,
            checkpoint_every=args.checkpoint_every,
        ).validate()
        if settings.aovs and not output.lower().endswith(".exr"):
            return _fail("--aov needs an .exr output")
        if args.denoise:  # the denoiser's inputs, traced in the camera pass (not written to a PNG)
            from .denoising import DENOISE_AOVS, _pyoidn

            _pyoidn()  # a clear error before the render if the extra is missing
            settings.aovs = tuple(dict.fromkeys(settings.aovs + DENOISE_AOVS))
        if args.workers and args.scheduler:
            return _fail(
                "--workers starts a local cluster; --scheduler uses an existing one: give one of them"
            )

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", SceneWarning)
            scene = load_scene(args.scene)
        for w in caught:
            if issubclass(w.category, SceneWarning):
                sys.stderr.write(f"gi-render: warning: {w.message}\n")
        scene = light_the_scene(args.scene, scene, settings)
        explicit = explicit_flags(argv, build_parser)
        if is_plain_mesh(args.scene) and "camera" not in explicit:
            settings.camera = "fit"  # no course image to match: show the whole object at any -r

        if resume is not None:  # the checkpoint's settings, with the flags that may change
            settings = resumed_settings(resume, settings, explicit, args.resume, scene.content_hash())
            mode = settings.mode
            if settings.aovs and not output.lower().endswith(".exr"):
                return _fail(
                    f"the checkpoint has AOVs ({', '.join(settings.aovs)}): resume into an .exr output"
                )
        if args.export_mitsuba:
            return export_mitsuba(args, scene, settings)
        if stop.is_set():
            return interrupted_early(received)
        note_thread_cap(args)
        bar = terminal_progress_bar(args.quiet)
        try:
            warnings.simplefilter("ignore", SceneWarning)  # said once above, in gi-render's words
            result = render(
                scene,
                settings,
                progress=bar.update if bar else None,
                stop=stop,
                resume=resume,
                workers=args.workers,
                scheduler=args.scheduler,
            )
        finally:
            if bar:
                bar.close()
        if result.interrupted and int(result.counts.sum()) == 0:
            return interrupted_early(received)
        asked = [a for a in args.aov.split(",") if a]  # --denoise's own AOVs are inputs, not outputs
        shown = dataclasses.replace(result, aovs={k: v for k, v in result.aovs.items() if k in asked})
        written = save(shown if args.denoise else result, output, tonemap=args.tonemap)
        if args.denoise:
            from .denoising import denoise, denoised_path
            from .output import write_image

            written.append(write_image(denoised_path(output), denoise(result), tonemap=args.tonemap))
    except (SceneError, ValueError) as e:
        return _fail(str(e))
    w, h = settings.resolution
    if result.interrupted:
        signum = received[0] if received else signal.SIGINT
        total = (
            int(result.counts.size if settings.region is None else settings.region[2] * settings.region[3])
            * settings.spp
        )
        sys.stderr.write(
            f"gi-render: interrupted by {signal.Signals(signum).name}: saved {int(result.counts.sum())} of "
            f"{total} samples to {', '.join(written)}"
            + (f" (resume with --resume {settings.checkpoint})" if settings.checkpoint else "")
            + "\n"
        )
        return 128 + int(signum)
    if not args.quiet:
        print(
            f"gi-render: {os.path.basename(args.scene)} {w}x{h} -s {settings.spp} -m {settings.max_depth} "
            f"[{mode}]: {result.stats.line()} -> {', '.join(written)}"
        )
    return 0


def _install_signal_handlers():
    """SIGINT and SIGTERM ask the render to stop after the passes in flight (the image of the
    samples taken so far is then saved); a second signal ends the process at once."""
    stop = threading.Event()
    received: list[int] = []

    def handler(signum, frame):
        if stop.is_set():
            os._exit(128 + signum)
        received.append(signum)
        stop.set()

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, handler)
        signal.signal(signal.SIGTERM, handler)
    return stop, received


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
