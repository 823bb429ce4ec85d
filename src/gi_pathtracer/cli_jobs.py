"""gi-render's jobs besides rendering a scene -- ``--merge`` of checkpoints, the settings of a
``--resume`` (taken from the checkpoint, every contradicting flag listed at once),
``--export-mitsuba`` -- its notes on stderr (default lights, a black scene, the thread cap, the
scene's warnings) and the summary line.
`cli.main` calls them; errors are one line, as everywhere in gi-render."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings

from .cli_common import failer

_fail = failer("gi-render")


def export_mitsuba(args, scene, settings) -> int:
    from .driver.tiles import make_camera
    from .interop.mitsuba_xml import write_xml

    written = write_xml(
        scene,
        args.export_mitsuba,
        make_camera(scene, settings),
        settings.max_depth,
        settings.spp,
        settings.seed,
        envmap=settings.envmap,
    )
    if settings.mode != "physical":
        sys.stderr.write(
            "gi-render: note: Mitsuba has no CS184 quirks: the XML is the --physical interpretation\n"
        )
    if not args.quiet:
        print(f"gi-render: wrote {written[0]} and {len(written) - 1} files in {os.path.dirname(written[-1])}")
    return 0


def check_render_paths(args, output: str, settings=None) -> None:
    """Every file this gi-render run writes, checked together before any work
    (`paths.check_outputs`); `settings` adds the files they imply (the ``_rate.png``)."""
    from .output import rate_path
    from .paths import check_outputs

    inputs = [args.scene, args.envmap, args.camera_settings, args.resume, *(args.merge or [])]
    if args.export_mitsuba:  # writes the XML and its assets folder instead of an image
        stem = os.path.splitext(args.export_mitsuba)[0]
        outputs = [("--export-mitsuba", args.export_mitsuba, "xml"), ("", stem + "_assets", "folder")]
    else:
        outputs = [("-f", output, "image")]
        if settings is not None and settings.adaptive_on:
            outputs.append(("", rate_path(output), "image"))
        if args.denoise:
            from .denoising import denoised_path

            outputs.append(("--denoise", denoised_path(output), "image"))
    if not args.merge:
        outputs.append(("--checkpoint", args.checkpoint, "checkpoint"))
    check_outputs(outputs, inputs, updates=args.resume)


def check_checkpoint_target(path: str | None, settings, scene_hash: str, resume: str | None) -> None:
    """An existing checkpoint at ``--checkpoint`` holds samples: it is only rewritten by the
    ``--resume`` that continues it (`ValueError` otherwise, naming what differs)."""
    from .checkpoint import mismatches, read_checkpoint
    from .errors import SceneError
    from .paths import shown

    if path is None or not os.path.exists(path):
        return
    if resume is not None and os.path.exists(resume) and os.path.samefile(path, resume):
        return
    try:
        meta, arrays = read_checkpoint(path)
    except SceneError as e:
        raise ValueError(
            f"--checkpoint {shown(path)}: exists and is not a readable checkpoint ({e})"
        ) from None
    samples = int(arrays["count"].sum())
    diff = mismatches(meta, {"settings": settings.resume_key(), "scene": scene_hash})
    what = f"of other settings ({', '.join(diff)})" if diff else "of this render"
    raise ValueError(
        f"--checkpoint {shown(path)}: already holds {samples} samples {what}; it is not overwritten "
        f"(continue it with --resume {shown(path)}, or remove it, or choose another name)"
    )


def explicit_flags(argv: list[str] | None, build_parser) -> set[str]:
    """The destinations of the options given on the command line (not left at a default)."""
    p = build_parser()
    for action in p._actions:
        action.default = argparse.SUPPRESS
    return set(vars(p.parse_args(argv)))


def resumed_settings(resume, asked, explicit: set[str], path: str, scene_hash: str | None = None):
    """The checkpoint's settings for ``--resume``; every flag given that contradicts them is
    listed in one error (`ValueError`)."""
    from .driver.settings import FLAGS, RenderSettings

    stored = resume.meta.get("settings", {})
    given = asked.resume_key()
    wrong = []
    if scene_hash and resume.meta.get("scene") not in (None, scene_hash):
        wrong.append(f"another scene (content hash {resume.meta['scene']}, not {scene_hash})")
    for key, value in sorted(stored.items()):
        named = key in explicit or (key == "mode" and "physical" in explicit)  # flag dests are field names
        if named and key in given and given[key] != value:
            wrong.append(f"{FLAGS.get(key, key)} {_shown(value)} (not {_shown(given[key])})")
    if wrong:
        raise ValueError(
            f"cannot resume {path}: it was rendered with {', '.join(wrong)}; a resume takes its settings "
            "from the checkpoint (give only -s, -t, --batch and output options)"
        )
    changes = {k: getattr(asked, k) for k in ("threads", "batch", "checkpoint", "checkpoint_every")}
    if "spp" in explicit:
        changes["spp"] = asked.spp
    return RenderSettings.from_checkpoint(resume, **changes)


def _shown(v) -> str:
    return " ".join(map(str, v)) if isinstance(v, list) else str(v)


def merge_checkpoints(args) -> int:
    """Merge checkpoints of independent runs (e.g. different --seed) into one image."""
    from .driver.result import RenderResult, save
    from .driver.settings import RenderSettings
    from .errors import SceneError
    from .film import Film, merge, merge_variance_note

    try:
        output = args.output or "merged.png"
        check_render_paths(args, output)
        films = [Film.load(p) for p in args.merge]
        film = merge(films, check=True)
        note = merge_variance_note(films)
        if note:
            print(f"gi-render: note: {note}", file=sys.stderr)
        meta = film.meta.get("settings", {})
        region = tuple(meta["region"]) if meta.get("region") else None
        settings = RenderSettings(
            resolution=(film.width, film.height),
            region=region,
            spp=max(1, int(film.count.max())),
            aovs=tuple(meta.get("aovs", ())),
            adaptive=(1, 0.0),
        )
        result = RenderResult(film.image(), film.counts(), settings, film=film, aovs=film.aovs())
        written = save(result, output, tonemap=args.tonemap)
    except (SceneError, ValueError) as e:
        return _fail(str(e))
    if not args.quiet:
        print(
            f"gi-render: merged {len(args.merge)} checkpoints ({int(film.count.sum())} samples) "
            f"-> {', '.join(written)}"
        )
    return 0


def is_plain_mesh(path: str) -> bool:
    """A mesh file (OBJ, PLY, STL, glTF, OFF), not a CS184 scene."""
    from .scene import MESH_EXTENSIONS

    return os.path.splitext(path)[1].lower() in MESH_EXTENSIONS


def light_the_scene(path: str, scene, settings):
    """A scene without light or environment map gets a warning that the image will be black (a
    plain mesh has the default lights already: `load_mesh` adds them and says so), and so does a
    cs184-mode scene lit only by emissive surfaces."""
    name = os.path.basename(path)
    if not scene.lights and scene.emits_light() and settings.mode == "cs184" and not settings.envmap:
        sys.stderr.write(
            f"gi-render: warning: {name}'s only light is emissive surfaces, which light nothing in cs184 "
            "mode (CS184 samples only the scene's lights): the image will be black but for the emitters; "
            "use --physical\n"
        )
        return scene
    if scene.emits_light() or settings.envmap:
        return scene
    sys.stderr.write(
        f"gi-render: warning: {name} has no light and no environment map (-e): the image will be black\n"
    )
    return scene


def note_thread_cap(args) -> None:
    """Say once that -t asks for more threads than there are cores (more would only be slower)."""
    from .driver.cores import worker_threads

    used = worker_threads(args.threads)
    if args.threads > used and not (args.workers or args.scheduler):
        sys.stderr.write(f"gi-render: -t {args.threads}: using {used} threads, the cores available\n")


def interrupted_early(received: list[int]) -> int:
    signum = received[0] if received else signal.SIGINT
    sys.stderr.write(
        f"gi-render: interrupted by {signal.Signals(signum).name} before any sample was taken; "
        "nothing written\n"
    )
    return 128 + int(signum)


def load_scene_noting_warnings(path: str, **options):
    """`load_scene`, with its SceneWarnings said once on stderr in gi-render's words."""
    from .errors import SceneWarning
    from .scene import load_scene

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SceneWarning)
        scene = load_scene(path, **options)
    for w in caught:
        if issubclass(w.category, SceneWarning):
            sys.stderr.write(f"gi-render: warning: {w.message}\n")
    return scene


def report(job, result, written: list[str], received: list[int]) -> int:
    """The summary line (or the interruption's note, with how to resume); the exit status."""
    settings = job.settings
    if result.interrupted:
        signum = received[0] if received else signal.SIGINT
        w, h = settings.resolution
        pixels = w * h if settings.region is None else settings.region[2] * settings.region[3]
        sys.stderr.write(
            f"gi-render: interrupted by {signal.Signals(signum).name}: saved {int(result.counts.sum())} of "
            f"{pixels * settings.spp} samples to {', '.join(written)}"
            + (f" (resume with --resume {settings.checkpoint})" if settings.checkpoint else "")
            + "\n"
        )
        return 128 + int(signum)
    if not job.args.quiet:
        (w, h), name = settings.resolution, os.path.basename(job.args.scene)
        print(
            f"gi-render: {name} {w}x{h} -s {settings.spp} -m {settings.max_depth} [{settings.mode}]"
            f": {result.stats.line()} -> {', '.join(written)}"
        )
    return 0
