"""``index.html`` of a figure set: the images laid out by part and series as the write-up
orders them, each captioned with its command, spp, time and samples/s, and per-series plots
(image mean and RMSE per spp on log-log axes; the share of light per bounce)."""

from __future__ import annotations

import html
import os

import numpy as np

from .plan import Figure

PARTS = {
    "Part 3": "Direct illumination: uniform hemisphere sampling against light sampling, and soft "
    "shadows as the light rays per pixel grow.",
    "Part 4": "Global illumination: the full estimate, direct and indirect light apart, each bounce's "
    "light and their sums, Russian roulette at several depths, and noise as spp grows.",
    "Part 5": "Adaptive sampling: pixels stop when their 95 % confidence interval is within 5 % of "
    "their mean; the rate image shows where samples went (blue few, red all).",
}


#: What each framing shows, said under the page's title
FRAMINGS = {
    "cs184": "Framed as CS184 frames it (its -r rule): at 480 x 360 the whole Cornell box, lamp included.",
    "course": "Every image shows CS184's 480 x 360 course view (the whole box, lamp included) scaled "
    "down to this size: CS184's own -r rule would crop its centre (gi-render --camera course).",
}


def write_page(
    figs: list[Figure], records: dict[str, dict], out: str, title: str, ran: str = "", framing: str = ""
) -> str:
    """Write ``out/index.html`` (and the plots beside it); returns its path. `ran` is the command
    that made the set, `framing` a key of `FRAMINGS`."""
    from ..output import atomic_path

    plots = series_plots(figs, records, out)
    body = [f"<h1>{html.escape(title)}</h1>"]
    if ran:
        body.append(f"<p class='ran'>Made by <code>{html.escape(ran)}</code></p>")
    if framing in FRAMINGS:
        body.append(f"<p class='framing'>{html.escape(FRAMINGS[framing])}</p>")
    for part, blurb in PARTS.items():
        in_part = [f for f in figs if f.part == part]
        if not in_part:
            continue
        body.append(f"<h2>{part}</h2><p>{html.escape(blurb)}</p>")
        for series in dict.fromkeys(f.series for f in in_part):
            body.append(f"<h3>{html.escape(series)}</h3><div class='row'>")
            for f in (f for f in in_part if f.series == series):
                body.append(_figure_html(f, records.get(f.key)))
            body.append("</div>")
            for png, caption in plots.get(series, []):
                body.append(
                    f"<figure class='plot'><img src='{png}' alt='{html.escape(caption)}'>"
                    f"<figcaption>{html.escape(caption)}</figcaption></figure>"
                )
    page = (
        "<!doctype html><html><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
        + "\n".join(body)
        + "</body></html>\n"
    )
    path = os.path.join(out, "index.html")
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(page)
    return path


def _figure_html(f: Figure, rec: dict | None) -> str:
    if rec is None:
        missing = "<div class='missing'>not rendered yet</div>"
        return f"<figure>{missing}<figcaption>{html.escape(f.label)}</figcaption></figure>"
    imgs = f"<img src='{f.key}.png' alt='{html.escape(f.label)}'>"
    rate = f"{f.key}_rate.png"
    has_rate = rate in rec.get("files", [])
    if has_rate and f.part == "Part 5":  # the write-up asks for the rate image here: full size
        imgs += f"<img src='{rate}' alt='sample rate of {html.escape(f.label)}'>"
    if f.derived:
        facts = "computed, not rendered"
        commands = f"<code>{html.escape(rec['command'])}</code>"
    else:
        ran_on = html.escape(rec.get("ran_on", "?"))
        facts = (
            f"{rec['mean_spp']:g} spp (mean), {rec['seconds']:.1f} s on {ran_on}, "
            f"{rec['samples_per_second'] / 1e3:.1f} k samples/s"
        )
        if has_rate and f.part != "Part 5":
            facts += (
                f" <a href='{rate}' class='thumb' title='sample rate'>"
                f"<img src='{rate}' alt='sample rate of {html.escape(f.label)}'></a>"
            )
        commands = (
            f"reproduce: <code>{html.escape(rec.get('gi_render', ''))}</code><br>"
            f"course renderer: <code>{html.escape(rec['command'])}</code>"
        )
    return (
        f"<figure>{imgs}<figcaption><b>{html.escape(f.label)}</b><br>"
        f"{commands}<br>{facts}</figcaption></figure>"
    )


def series_plots(figs: list[Figure], records: dict[str, dict], out: str) -> dict[str, list]:
    """The plots of the series that have one: {series: [(png name, caption)]}. Needs
    matplotlib (the ``figures`` extra); without it the page has images only."""
    try:  # Figure objects, not pyplot: a notebook's backend stays as it was (its plots still show)
        from matplotlib.figure import Figure as Plot
    except ImportError:
        return {}
    from ..output import read_image

    plots: dict[str, list] = {}
    spp = [f for f in figs if f.series == "samples per pixel" and f.key in records]
    if len(spp) >= 3:
        imgs = [read_image(os.path.join(out, f"{f.key}.exr"))[..., :3].astype(np.float64) for f in spp]
        n = np.array([f.settings["spp"] for f in spp], float)
        ref = imgs[int(np.argmax(n))]
        means = np.array([im.mean() for im in imgs])
        rmse = np.array([np.sqrt(np.mean((im - ref) ** 2)) for im in imgs])
        keep = n < n.max()
        fig = Plot(figsize=(9, 3.4))
        ax = fig.subplots(1, 2)
        ax[0].semilogx(n, means, "o-")
        ax[0].set_ylim(0, 1.2 * means.max())
        ax[0].set(xlabel="samples per pixel", ylabel="image mean", title="the mean does not move")
        ax[1].loglog(n[keep], rmse[keep], "o-", label="RMSE vs the largest spp")
        ax[1].loglog(n[keep], rmse[keep][0] * np.sqrt(n[keep][0] / n[keep]), "--", label="1/sqrt(spp)")
        ax[1].set(xlabel="samples per pixel", ylabel="RMSE", title="noise falls as 1/sqrt(spp)")
        ax[1].legend()
        fig.tight_layout()
        fig.savefig(os.path.join(out, "plot-spp.png"), dpi=90)
        plots["samples per pixel"] = [
            (
                "plot-spp.png",
                "Image mean and RMSE per spp (log-log). The RMSE is against the largest-spp image of the "
                "same seed, whose first samples are the smaller images' own: the last points fall faster.",
            )
        ]
    bounce = [f for f in figs if f.series == "bounces" and f.key in records]
    if bounce:
        m = [f.settings["max_depth"] for f in bounce]
        share = np.array([records[f.key]["mean"] for f in bounce])
        fig = Plot(figsize=(4.5, 3.2))
        ax = fig.subplots()
        ax.bar(m, share / max(share.sum(), 1e-12))
        ax.set(xlabel="bounce m", ylabel="share of the light", title="light of exactly m bounces")
        fig.tight_layout()
        fig.savefig(os.path.join(out, "plot-bounces.png"), dpi=90)
        plots["bounces"] = [("plot-bounces.png", "Share of the image's light carried by each bounce")]
    return plots


_CSS = """
body { font-family: sans-serif; margin: 2em; max-width: 1400px; }
.row { display: flex; flex-wrap: wrap; gap: 1em; }
figure { margin: 0; width: 260px; }
figure img { width: 100%; image-rendering: pixelated; }
figure a.thumb img { width: 48px; vertical-align: middle; }
.ran, .framing { font-size: 0.9em; color: #444; }
figure.plot { width: 640px; }
figcaption { font-size: 0.8em; }
code { font-size: 0.85em; word-break: break-all; }
.missing { width: 100%; aspect-ratio: 4/3; background: #eee; display: flex; align-items: center;
  justify-content: center; color: #888; }
"""
