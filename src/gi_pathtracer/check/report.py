"""`gi-check --report out.png` and `--json out.json`: the check's outcome as files.

The PNG shows three labelled panels, student | reference | the signed z of every block (red:
the student's image is brighter there, blue: darker; blocks beyond the threshold are outlined),
with the verdict above them. It needs matplotlib (the ``check`` extra).
"""

from __future__ import annotations

import json
import os
import textwrap

import numpy as np

from ..errors import SceneError
from ..output import atomic_path, cs184_tonemap
from . import CheckResult


def write_json(result: CheckResult, path: str) -> None:
    data = result.as_dict()
    with atomic_path(path) as tmp:
        with open(tmp, "w") as fh:
            json.dump(data, fh, indent=2)
            fh.write("\n")


def settings_flags(s) -> str:
    """The ``pathtracer`` flags that change the expected image (``-s -l -m -o -H -a -r``), so
    that two reports of different settings never carry the same title."""
    words = [f"-s {s.spp}", f"-l {s.light_samples}", f"-m {s.max_depth}"]
    if not s.accumulate:
        words.append("-o 0")
    if s.hemisphere:
        words.append("-H")
    b, tol = s.adaptive
    words.append(f"-a {b} {tol:g}")
    words.append(f"-r {s.resolution[0]} {s.resolution[1]}")
    return " ".join(words)


def write_report(result: CheckResult, path: str) -> None:
    try:
        from matplotlib.figure import Figure  # not pyplot: the caller's backend stays as it was
        from matplotlib.patches import Rectangle
    except ImportError:
        raise SceneError("--report needs matplotlib: pip install 'gi_pathtracer[check]'") from None
    c = result.comparison
    student = cs184_tonemap(result.student)
    reference = cs184_tonemap(result.reference.image)
    h, w = student.shape[:2]
    z = c.zmap
    lim = max(2 * c.z_threshold, float(np.nanmax(np.abs(np.clip(z, -50, 50)))) if np.isfinite(z).any() else 1)
    # constrained layout sizes the headline's band to its lines (a fixed band left an empty strip)
    fig = Figure(figsize=(15, 4.9), dpi=100, layout="constrained")
    axes = fig.subplots(1, 3)
    s = result.settings
    axes[0].imshow(student, interpolation="nearest")
    axes[0].set_title("student\n", fontsize=11)
    axes[1].imshow(reference, interpolation="nearest")
    axes[1].set_title(f"reference: gi_pathtracer {s.mode}\n{settings_flags(s)}", fontsize=11)
    im = axes[2].imshow(
        np.clip(np.nan_to_num(z, nan=0.0), -lim, lim),
        cmap="RdBu_r",
        vmin=-lim,
        vmax=lim,
        extent=(0, c.shape[1] * c.block, c.shape[0] * c.block, 0),
        interpolation="nearest",
    )
    for i, t in enumerate(c.blocks):
        if t.n >= 8 and t.p < c.threshold_p:
            r, col = divmod(i, c.shape[1])
            axes[2].add_patch(
                Rectangle((col * c.block, r * c.block), c.block, c.block, fill=False, lw=0.8, ec="black")
            )
    axes[2].set_xlim(0, w)
    axes[2].set_ylim(h, 0)
    axes[2].set_title(
        f"z of {c.block}x{c.block} blocks, student - reference\n(|z| > {c.z_threshold:.1f} outlined)",
        fontsize=11,
    )
    fig.colorbar(im, ax=axes[2], fraction=0.035, pad=0.01, label="z")
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    headline = "\n".join(textwrap.fill(line, 170) for line in result.summary().splitlines())
    fig.suptitle(
        headline,
        fontsize=10,
        x=0.01,
        ha="left",
        color="darkred" if result.verdict == "differs" else "darkgreen",
    )
    ext = os.path.splitext(path)[1] or ".png"
    with atomic_path(path) as tmp:
        fig.savefig(
            tmp,
            format=ext.lstrip(".").lower() if ext.lower() in (".png", ".pdf", ".svg") else "png",
            bbox_inches="tight",
            pad_inches=0.1,
        )
