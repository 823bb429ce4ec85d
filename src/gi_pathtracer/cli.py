"""`gi-render`: CS184's `pathtracer` command line (spec section 6), plus long options.

User mistakes (bad flags, unreadable or invalid scenes, unusable output paths) print one line
``gi-render: error: ...`` on stderr and exit with status 2, without a traceback and without
creating an output file.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import threading
import warnings

from . import __version__
from .cli_common import (
    OneLineParser,
    failer,
    float_arg,
    install_signal_handlers,
    int_arg,
    part_arg,
    settings_values,
)
from .flags import flags

EPILOG = """\
examples:
  gi-render -t 2 -s 64 -l 16 -m 5 -r 480 360 -f spheres.png scenes/cbox_spheres.dae
  gi-render --physical -s 256 -m 5 -r 320 240 -f physical.exr scenes/cbox_spheres.dae
  gi-render -m 0 -s 4 -r 480 360 -f emission.exr scene.dae      (emission only)

Defaults follow CS184: -s 1 -l 1 -t all cores (CS184: 1) -m 1 -r 800 600 -a 32 0.05 -d 4.7.
Adaptive sampling is on as in CS184; '-a B 0' or a batch B larger than -s turns it off.
"""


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
    a(*flags("spp"), type=int_arg("-s", 1), default=1, help="camera rays per pixel (max with adaptive) [1]")
    a(
        *flags("light_samples"),
        type=int_arg("-l", 1),
        default=1,
        help="samples per area light; -H sample factor [1]",
    )
    a(*flags("threads"), type=int_arg("-t", 0), default=0, help="worker threads, 0 = all cores [0]")
    a(*flags("max_depth"), type=int_arg("-m", 0), default=1, help="max ray depth = number of bounces [1]")
    a(
        *flags("accumulate"),
        type=int_arg("-o", 0),
        default=1,
        metavar="N",
        help="N > 0: sum bounces 0..m; 0: only light of exactly m bounces [1]",
    )
    a(*flags("envmap"), metavar="EXR", help="environment map (lat-long OpenEXR, +Y up)")
    a(*flags("lens_radius"), type=float_arg("-b", 0.0), default=0.0, help="thin-lens aperture radius [0]")
    a(
        *flags("focal_distance"),
        type=float_arg("-d", 0.0, strict=True),
        default=4.7,
        help="focal distance [4.7]",
    )
    a("-f", "--output", metavar="FILE", help="output image (.png/.exr/.hdr/.tif) [<scene name>.png]")
    a(
        *flags("resolution"),
        nargs=2,
        type=int_arg("-r", 1),
        metavar=("W", "H"),
        default=[800, 600],
        help="frame size in pixels [800 600]",
    )
    a(
        *flags("region"),
        nargs=4,
        type=int_arg("-p", 0),
        metavar=("X", "Y", "DX", "DY"),
        help="render only this cell (Y from the bottom); the image written is DX x DY",
    )
    a(*flags("camera_settings"), metavar="FILE", help="CS184 camera settings file")
    a(
        *flags("adaptive"),
        nargs=2,
        metavar=("BATCH", "TOL"),
        default=["32", "0.05"],
        help="adaptive sampling: samples per batch, tolerance [32 0.05]; TOL 0 turns it off",
    )
    a(*flags("hemisphere"), action="store_true", help="uniform hemisphere sampling for direct light")
    a("--physical", action="store_true", help="physically consistent mode (fixes CS184's quirks)")
    a(
        *flags("mode"),
        choices=("cs184", "physical"),
        help="rendering mode (default cs184; --physical = --mode physical)",
    )
    a(*flags("rr"), default="0.7", help="Russian roulette: continuation probability, 'auto' or 'cs184' [0.7]")
    a(
        *flags("mis"),
        action="store_true",
        help="multiple importance sampling of lights and BSDFs (needs --physical)",
    )
    a(
        *flags("forced_first_bounce"),
        dest="forced_first_bounce",
        action="store_false",
        help="Russian roulette at the camera ray's hit too (CS184 always traces that bounce when -m > 1)",
    )
    a(
        *flags("integrator"),
        choices=("wavefront", "recursive"),
        default="wavefront",
        help="wavefront (fast) or recursive (the readable reference; small images only) [wavefront]",
    )
    a(
        *flags("camera"),
        choices=("cs184", "file", "fit", "course"),
        default="cs184",
        help="cs184: CS184's framing (a smaller -r crops it); fit: the same placement showing the whole "
        "800x600 framing at any -r; course: CS184's 480x360 view (the write-up's) at any -r; "
        "file: the scene's camera as written [cs184]",
    )
    a(*flags("seed"), type=int_arg("--seed", 0), default=0, help="random seed [0]")
    a(
        *flags("sampler"),
        choices=("sobol", "independent"),
        default="sobol",
        help="random numbers: Owen-scrambled Sobol' points (stratified, less noise) or independent [sobol]",
    )
    a(
        *flags("batch"),
        type=int_arg("--batch", 0),
        default=0,
        help="camera paths per wavefront batch; 0 = auto, about 2^20 rays per bounce [0]",
    )
    a(
        *flags("part"),
        type=part_arg,
        metavar="I/N",
        help="render only the I-th of N sample ranges (needs -a BATCH 0); --merge joins parts bit for bit",
    )
    a("--tonemap", choices=("cs184", "srgb"), default="cs184", help="8-bit conversion [cs184]")
    a(
        *flags("aovs"),
        dest="aovs",
        default="",
        metavar="LIST",
        help="EXR channels, comma list: albedo,normal,depth,coverage,spp,stderr",
    )
    a(
        *flags("checkpoint"),
        metavar="NPZ",
        help="save per-pixel sums here periodically, on interrupt and at the end",
    )
    a(
        *flags("checkpoint_every"),
        type=float_arg("--checkpoint-every", 0.0, strict=True),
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
        help="merge checkpoints of independent runs (other --seed) or of --part runs into -f (no scene)",
    )
    a(
        "--workers",
        type=int_arg("--workers", 1),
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


_fail = failer("gi-render")


@dataclasses.dataclass
class Job:
    """A planned render: everything `run` needs, checked before any sample is taken."""

    args: argparse.Namespace
    scene: object  # gi_pathtracer.scene.Scene
    settings: object  # gi_pathtracer.driver.settings.RenderSettings
    output: str
    resume: object | None = None  # the checkpoint's Film, for --resume


def main(argv: list[str] | None = None) -> int:
    """Entry point of `gi-render` and `python -m gi_pathtracer`; returns the exit status:
    parse the flags, plan the job (every check before any work), run it."""
    stop, received = install_signal_handlers()  # before the heavy imports: Ctrl-C never shows a traceback
    args = build_parser().parse_args(argv)
    from .errors import SceneError

    if args.merge:
        from .cli_jobs import merge_checkpoints

        return merge_checkpoints(args)
    try:
        job = plan(args, argv)
    except (SceneError, ValueError) as e:
        return _fail(str(e))
    return run(job, stop, received)


def settings_from_args(args: argparse.Namespace):
    """The `RenderSettings` the flags name, validated: each field read from its flag's
    destination, which is the field's own name (`gi_pathtracer.flags`)."""
    from .driver.settings import RenderSettings

    if args.physical and args.mode == "cs184":
        raise ValueError("--physical contradicts --mode cs184")
    envmap = None
    if args.envmap:
        from .lights.environment import EnvironmentMap

        envmap = EnvironmentMap.load(args.envmap)  # a bad map fails before the scene loads
    values = {
        **settings_values(args),
        "mode": args.mode or ("physical" if args.physical else "cs184"),
        "checkpoint": args.checkpoint or args.resume,
        "envmap": envmap,  # loaded: a bad map fails before the scene loads
    }
    return RenderSettings(**values).validate()


def plan(args: argparse.Namespace, argv: list[str] | None) -> Job:
    """Check the flags, load the checkpoint to resume and the scene, and settle the settings
    (the checkpoint's on --resume; a plain mesh's default light and framing). Raises
    `SceneError` or `ValueError` with the one-line message."""
    from .cli_jobs import (
        check_checkpoint_target,
        check_render_paths,
        explicit_flags,
        is_plain_mesh,
        light_the_scene,
        load_scene_noting_warnings,
        resumed_settings,
    )
    from .film import Film

    resume = Film.load(args.resume) if args.resume else None
    if resume is not None and not args.scene:  # the checkpoint knows its scene file
        args.scene = resume.meta.get("scene_path")
        if not args.scene:
            raise ValueError(f"{args.resume}: the checkpoint does not record its scene file: give it")
    if not args.scene:
        raise ValueError("the scene file is missing (gi-render [options] scene.dae)")
    output = args.output or os.path.splitext(os.path.basename(args.scene))[0] + ".png"
    settings = settings_from_args(args)
    check_render_paths(args, output, settings)  # every file written, before any work (paths.py)
    if settings.aovs and not output.lower().endswith(".exr"):
        raise ValueError("--aov needs an .exr output")
    if args.denoise:  # the denoiser's inputs, traced in the camera pass (not written to a PNG)
        from .denoising import DENOISE_AOVS, _pyoidn

        _pyoidn()  # a clear error before the render if the extra is missing
        settings.aovs = tuple(dict.fromkeys(settings.aovs + DENOISE_AOVS))
    if args.workers and args.scheduler:
        raise ValueError(
            "--workers starts a local cluster; --scheduler uses an existing one: give one of them"
        )

    own_sky = settings.envmap is not None and is_plain_mesh(args.scene)  # -e lights a mesh: no defaults
    scene = load_scene_noting_warnings(args.scene, lights=[] if own_sky else None)
    scene = light_the_scene(args.scene, scene, settings)
    explicit = explicit_flags(argv, build_parser)
    if scene.framing and "camera" not in explicit:
        settings.camera = scene.framing  # a plain mesh: the whole object at any -r (`default_lights`)
    if resume is not None:  # the checkpoint's settings, with the flags that may change
        settings = resumed_settings(resume, settings, explicit, args.resume, scene.content_hash())
        if settings.aovs and not output.lower().endswith(".exr"):
            raise ValueError(
                f"the checkpoint has AOVs ({', '.join(settings.aovs)}): resume into an .exr output"
            )
    if not args.export_mitsuba:  # an existing checkpoint's samples are rewritten only by its --resume
        check_checkpoint_target(settings.checkpoint, settings, scene.content_hash(), args.resume)
    return Job(args, scene, settings, output, resume)


def run(job: Job, stop: threading.Event, received: list[int]) -> int:
    """Render the planned job (or export it), write its images and say what was done."""
    from .cli_jobs import export_mitsuba, interrupted_early, note_thread_cap, report
    from .driver.result import save
    from .errors import SceneError, SceneWarning
    from .progress import terminal_progress_bar
    from .renderer import render

    args, settings, output = job.args, job.settings, job.output
    try:
        if args.export_mitsuba:
            return export_mitsuba(args, job.scene, settings)
        if stop.is_set():
            return interrupted_early(received)
        note_thread_cap(args)
        bar = terminal_progress_bar(args.quiet)
        try:
            warnings.simplefilter("ignore", SceneWarning)  # said once in plan, in gi-render's words
            result = render(
                job.scene,
                settings,
                progress=bar.update if bar else None,
                stop=stop,
                resume=job.resume,
                workers=args.workers,
                scheduler=args.scheduler,
            )
        finally:
            if bar:
                bar.close()
        if result.interrupted and int(result.counts.sum()) == 0:
            return interrupted_early(received)
        asked = [a for a in args.aovs.split(",") if a]  # --denoise's own AOVs are inputs, not outputs
        shown = dataclasses.replace(result, aovs={k: v for k, v in result.aovs.items() if k in asked})
        written = save(shown if args.denoise else result, output, tonemap=args.tonemap, aovs=bool(asked))
        if args.denoise:
            from .denoising import denoise, denoised_path
            from .output import write_image

            written.append(write_image(denoised_path(output), denoise(result), tonemap=args.tonemap))
    except (SceneError, ValueError) as e:
        return _fail(str(e))
    return report(job, result, written, received)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
