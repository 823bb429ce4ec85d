"""The documentation's example outputs, made by the docs build itself (never pasted by hand).

At ``builder-inited`` this writes into ``docs/_generated/``:

* ``check-console.txt``, ``check-report.png``: a real ``gi-check`` run (its console output and
  its ``--report``) on a PNG rendered with a catalogued mistake (``no-bsdf-pdf``);
* ``figures-page.png``: a screenshot of a ``gi-figures --quality preview`` page for the project's
  Cornell box (the set is rendered into ``build/docs-examples/``, where a later build reuses the
  finished images, as a rerun of ``gi-figures`` does), taken with a headless Chromium
  (``chromium-headless-shell``; CI installs it). Without a browser the build says so and shows the
  page's images as a contact sheet instead, marked as such.

`screenshot` is also used by `site_checks` to look at the built pages.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1]
ROOT = DOCS.parent
GENERATED = DOCS / "_generated"
WORK = ROOT / "build" / "docs-examples"
BROWSERS = ("chromium-headless-shell", "chromium", "chromium-browser", "google-chrome", "headless_shell")
CHECK_FLAGS = ["-s", "8", "-l", "4", "-m", "3", "-r", "320", "240"]
CHECK_SCENE = ROOT / "scenes" / "CBspheres_lambertian.dae"
FIGURES_SCENE = ROOT / "scenes" / "cbox_spheres.dae"


def browser() -> str | None:
    """The first headless-capable Chromium on the PATH, or None."""
    return next((b for b in map(shutil.which, BROWSERS) if b), None)


def screenshot(page: str | os.PathLike, png: str | os.PathLike, size=(1280, 1600)) -> bool:
    """Screenshot the HTML file `page` into `png` with a headless Chromium; False without one."""
    exe = browser()
    if exe is None:
        return False
    with tempfile.TemporaryDirectory(prefix="chromium-") as profile:
        cmd = [
            exe,
            "--headless",
            "--no-sandbox",  # CI runs as root
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            f"--screenshot={os.fspath(png)}",
            Path(page).resolve().as_uri(),
        ]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    return done.returncode == 0 and Path(png).exists()


def check_example(out: Path) -> None:
    """A student's PNG with a catalogued mistake, checked by gi-check as a student would run it."""
    from gi_pathtracer.check import cli
    from gi_pathtracer.check.mistakes import BY_NAME, render_mistake
    from gi_pathtracer.output import write_image
    from gi_pathtracer.scene import load_scene

    WORK.mkdir(parents=True, exist_ok=True)
    student = WORK / "spheres.png"
    img = render_mistake(
        load_scene(CHECK_SCENE),
        BY_NAME["no-bsdf-pdf"],
        spp=8,
        light_samples=4,
        max_depth=3,
        resolution=(320, 240),
        seed=77,
    )
    write_image(student, img)
    argv = [str(student), *CHECK_FLAGS, "--no-cache", "--report", str(out / "check-report.png")]
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
        status = cli.main([*argv, str(CHECK_SCENE)])
    if status != 1:
        from sphinx.errors import ExtensionError

        raise ExtensionError(f"the gi-check example should say 'differs' (exit 1), got exit {status}")
    shown = f"gi-check spheres.png {' '.join(CHECK_FLAGS)} --report check.png {CHECK_SCENE.name}"
    (out / "check-console.txt").write_text(f"$ {shown}\n{buf.getvalue()}", encoding="utf-8")


def figures_example(out: Path) -> str:
    """The preview figure set of the project's Cornell box, and a screenshot of its page."""
    import gi_pathtracer as gp

    target = WORK / "figures-preview"
    here = os.getcwd()
    os.chdir(ROOT)  # the page's "made by" line with the repository's relative paths
    try:
        fs = gp.figures(
            str(FIGURES_SCENE.relative_to(ROOT)), str(target.relative_to(ROOT)), quality="preview"
        )
    finally:
        os.chdir(here)
    if not fs.complete:
        from sphinx.errors import ExtensionError

        raise ExtensionError(f"the preview figure set in {target} is incomplete")
    if screenshot(ROOT / fs.index, out / "figures-page.png", size=(1200, 1500)):
        return "screenshot"
    _contact_sheet(fs, ROOT / fs.out, out / "figures-page.png")
    return "contact sheet (no headless Chromium found)"


def _contact_sheet(fs, folder: Path, png: Path) -> None:
    """The first images of the page, labelled, for a build without a browser."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen = [f for f in fs.figures if f.part == "Part 3"][:8]
    fig, axes = plt.subplots(2, 4, figsize=(12, 5.4))
    for ax, f in zip(axes.ravel(), chosen, strict=False):
        ax.imshow(plt.imread(folder / f"{f.key}.png"))
        ax.set_title(f.label, fontsize=8)
    for ax in axes.ravel():
        ax.axis("off")
    fig.suptitle("no headless Chromium on this machine: the page's first images, not a screenshot")
    fig.savefig(png, dpi=90)
    plt.close(fig)


def _generate(app) -> None:
    from sphinx.util import logging

    log = logging.getLogger(__name__)
    GENERATED.mkdir(exist_ok=True)
    log.info("examples: gi-check on a PNG with a catalogued mistake ...")
    check_example(GENERATED)
    log.info("examples: the preview figure set (reused from build/docs-examples when finished) ...")
    how = figures_example(GENERATED)
    log.info(f"examples: figure page as a {how}")


def setup(app):
    app.connect("builder-inited", _generate)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
