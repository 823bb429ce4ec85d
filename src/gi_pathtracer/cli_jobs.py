"""gi-render's jobs besides rendering a scene -- ``--merge`` of checkpoints, the settings of a
``--resume`` (taken from the checkpoint, every contradicting flag listed at once),
``--export-mitsuba`` -- and its notes on stderr (default lights, a black scene, the thread cap).
`cli.main` calls them; errors are one line, as everywhere in gi-render."""

from __future__ import annotations

import argparse
import os
import signal
import sys

from .cli_common import fail


def _fail(msg: str) -> int:
    return fail("gi-render", msg)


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
    dests = {"aovs": "aov", "mode": "mode"}
    wrong = []
    if scene_hash and resume.meta.get("scene") not in (None, scene_hash):
        wrong.append(f"another scene (content hash {resume.meta['scene']}, not {scene_hash})")
    for key, value in sorted(stored.items()):
        dest = dests.get(key, key)
        named = dest in explicit or (key == "mode" and "physical" in explicit)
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
    from .output import check_output_path

    try:
        output = args.output or "merged.png"
        check_output_path(output)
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
    """A plain mesh without lights gets the default sky and key light (one note on stderr); any
    other scene without light or environment map gets a warning that the image will be black."""
    from .scene.default_lights import default_lights, describe

    if scene.emits_light() or settings.envmap:
        return scene
    name = os.path.basename(path)
    if is_plain_mesh(path):
        sys.stderr.write(f"gi-render: {name} has no light: {describe()}\n")
        return scene.replace(lights=default_lights(scene))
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
