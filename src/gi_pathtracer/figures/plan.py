"""The figure set of the CS184 3-1 write-up (Parts 3-5) as a list of `Figure`s: what each image
is, the settings it is rendered with, and the exact ``pathtracer`` command it corresponds to.

The write-up asks for (in substance):

* Part 3: both direct-lighting implementations (``-H`` and light sampling) on each scene; one
  scene with an area light at 1 sample per pixel with 1, 4, 16 and 64 light rays.
* Part 4: global illumination at 1024 spp; one scene with only direct and only indirect light;
  for CBbunny the light of exactly the m-th bounce (``-o 0``) and the accumulated image for
  m = 0..5; Russian roulette with max depth 0, 1, 2, 3, 4 and 100; one scene at 1, 2, 4, 8, 16,
  64 and 1024 spp with 4 light rays.
* Part 5: two scenes at 2048 spp with 1 light sample and max depth 5 (adaptive sampling), each
  with its sample-rate image.

Quality levels scale that set: ``course`` renders the write-up's own sample counts at 480 x 360;
``preview`` renders at 240 x 180 with spp capped at 64 (minutes on a laptop); ``draft`` at
160 x 120 with spp capped at 16 (the notebook and the tests).

Framing (`FRAMING`): ``course`` frames as CS184 does (``-r 480 360``: the whole box, lamp
included). Below it, CS184's rule would crop the centre of that view (no lamp, no walls, no
floor at 240 x 180), so ``preview`` and ``draft`` show the same 480 x 360 view scaled down
(``camera="course"``, ``gi-render --camera course``): every quality shows the same picture.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from ..camera import COURSE_FRAME

#: Quality level -> (resolution, spp cap, adaptive batch of Part 5)
QUALITIES = {
    "course": ((480, 360), None, 64),
    "preview": ((240, 180), 64, 16),
    "draft": ((160, 120), 16, 4),
}

PART3_DIRECT = dict(spp=64, light_samples=32, max_depth=1)
SOFT_SHADOW_LIGHT_RAYS = (1, 4, 16, 64)
GI = dict(spp=1024, light_samples=4, max_depth=5)
BOUNCES = tuple(range(6))
RR_DEPTHS = (0, 1, 2, 3, 4, 100)
SPP_SERIES = (1, 2, 4, 8, 16, 64, 1024)
PART5 = dict(spp=2048, light_samples=1, max_depth=5)
#: Quality -> the camera its images use (see the module docstring)
FRAMING = {"course": "cs184", "preview": "course", "draft": "course"}


@dataclass
class Figure:
    """One image of the set.

    Attributes
    ----------
    key : str
        Unique file stem, e.g. ``part4-gi-CBbunny``.
    part, series, label : str
        Where it goes on the page (``"Part 4"``, ``"bounces"``) and its caption title.
    scene : str
        Path of the scene file.
    settings : dict
        `RenderSettings` fields (besides resolution, seed and threads, which the set gives).
    derived : tuple of (str, str), optional
        For an image computed from two others (``a - b``), their keys; it renders nothing.
    """

    key: str
    part: str
    series: str
    label: str
    scene: str
    settings: dict = field(default_factory=dict)
    derived: tuple[str, str] | None = None

    def command(self, resolution: tuple[int, int], seed: int = 0) -> str:
        """The CS184 ``pathtracer`` command of this image's view: the course renderer's image of
        it has the same expectation. An image framed with ``camera="course"`` shows the 480 x 360
        course view at a smaller size, which ``pathtracer`` renders only at 480 x 360 (its ``-r``
        crops): the command says ``-r 480 360``. (``--seed`` is ours, shown when not 0.)"""
        if self.derived:
            return f"{self.derived[0]} minus {self.derived[1]} (same seed: the same camera paths)"
        if self.settings.get("camera") == "course":
            resolution = COURSE_FRAME
        parts = ["./pathtracer", *self._flags(resolution, seed)]
        return " ".join(parts + [os.path.basename(self.scene)])

    def gi_render_command(self, resolution: tuple[int, int], seed: int = 0, threads: int = 0) -> str:
        """The ``gi-render`` command that reproduces this image bit for bit (any ``-t``: the
        threads change the time, not the bits); `threads` is the count it ran on."""
        if self.derived:
            return self.command(resolution, seed)
        parts = ["gi-render", "-t", str(threads), *self._flags(resolution, seed)]
        if self.settings.get("camera", "cs184") != "cs184":
            parts += ["--camera", self.settings["camera"]]
        return " ".join(parts + [os.path.basename(self.scene)])

    def _flags(self, resolution: tuple[int, int], seed: int) -> list[str]:
        s = self.settings
        parts = ["-s", str(s["spp"]), "-l", str(s.get("light_samples", 1)), "-m", str(s.get("max_depth", 1))]
        if not s.get("accumulate", True):
            parts += ["-o", "0"]
        if s.get("hemisphere"):
            parts.append("-H")
        if "adaptive" in s:
            b, tol = s["adaptive"]
            parts += ["-a", str(b), f"{tol:g}"]
        parts += ["-r", str(resolution[0]), str(resolution[1]), "-f", f"{self.key}.png"]
        if seed:
            parts += ["--seed", str(seed)]
        return parts


def _stem(path: str) -> str:
    return os.path.splitext(os.path.basename(path))[0]


def _prefer(scenes: list[str], stem: str) -> str:
    """The scene named `stem` if given (the course's choice), else the first one."""
    return next((s for s in scenes if _stem(s).lower() == stem.lower()), scenes[0])


def make_plan(
    scenes: list[str], quality: str = "preview", area_light_scene: str | None = None
) -> list[Figure]:
    """The figure set for `scenes` at `quality` (see the module docstring).

    Parameters
    ----------
    scenes : list of str
        Scene files; Part 3's direct lighting and Part 4's 1024-spp image are rendered for each,
        the single-scene series use CBbunny where the course names it, else the first scene.
    quality : {"course", "preview", "draft"}
    area_light_scene : str, optional
        The scene of the soft-shadow series (default: the first scene; the caller picks one
        with an area light).
    """
    if quality not in QUALITIES:
        raise ValueError(f"quality must be one of {', '.join(QUALITIES)}, got {quality!r}")
    if not scenes:
        raise ValueError("give at least one scene")
    _, cap, batch = QUALITIES[quality]

    def spp(n: int) -> int:
        return min(n, cap) if cap else n

    figs: list[Figure] = []
    first, bunny = scenes[0], _prefer(scenes, "CBbunny")
    for sc in scenes:
        n = _stem(sc)
        d = dict(PART3_DIRECT, spp=spp(PART3_DIRECT["spp"]))
        figs.append(
            Figure(
                f"part3-hemisphere-{n}",
                "Part 3",
                "direct",
                f"{n}: uniform hemisphere sampling",
                sc,
                dict(d, hemisphere=True),
            )
        )
        figs.append(Figure(f"part3-importance-{n}", "Part 3", "direct", f"{n}: light sampling", sc, d))
    soft = area_light_scene or first
    for rays in SOFT_SHADOW_LIGHT_RAYS:
        figs.append(
            Figure(
                f"part3-soft-l{rays}-{_stem(soft)}",
                "Part 3",
                "soft shadows",
                f"1 spp, {rays} light rays",
                soft,
                dict(spp=1, light_samples=rays, max_depth=1),
            )
        )
    for sc in scenes:
        n = _stem(sc)
        figs.append(
            Figure(
                f"part4-gi-{n}",
                "Part 4",
                "global illumination",
                f"{n}: {spp(GI['spp'])} spp",
                sc,
                dict(GI, spp=spp(GI["spp"])),
            )
        )
    # direct and indirect: the same seed and no adaptive stopping, so their difference is the
    # indirect light of the very same camera paths
    n = _stem(first)
    fixed = dict(GI, spp=spp(GI["spp"]), adaptive=(32, 0.0))
    figs.append(
        Figure(
            f"part4-direct-{n}",
            "Part 4",
            "direct and indirect",
            "only direct light (m = 1)",
            first,
            dict(fixed, max_depth=1),
        )
    )
    figs.append(
        Figure(
            f"part4-gi-fixed-{n}", "Part 4", "direct and indirect", "direct + indirect (m = 5)", first, fixed
        )
    )
    figs.append(
        Figure(
            f"part4-indirect-{n}",
            "Part 4",
            "direct and indirect",
            "only indirect light (m = 5 minus m = 1)",
            first,
            derived=(f"part4-gi-fixed-{n}", f"part4-direct-{n}"),
        )
    )
    nb = _stem(bunny)
    for m in BOUNCES:
        bs = dict(GI, spp=spp(GI["spp"]), max_depth=m)
        figs.append(
            Figure(
                f"part4-bounce{m}-{nb}",
                "Part 4",
                "bounces",
                f"only bounce {m} (-o 0 -m {m})",
                bunny,
                dict(bs, accumulate=False),
            )
        )
    for m in BOUNCES:
        bs = dict(GI, spp=spp(GI["spp"]), max_depth=m)
        figs.append(
            Figure(
                f"part4-upto{m}-{nb}", "Part 4", "accumulated bounces", f"bounces 0..{m} (-m {m})", bunny, bs
            )
        )
    for m in RR_DEPTHS:
        figs.append(
            Figure(
                f"part4-rr-m{m}-{nb}",
                "Part 4",
                "russian roulette",
                f"max depth {m}",
                bunny,
                dict(GI, spp=spp(GI["spp"]), max_depth=m),
            )
        )
    seen = set()
    for n_spp in SPP_SERIES:
        k = spp(n_spp)
        if k in seen:
            continue
        seen.add(k)
        figs.append(
            Figure(
                f"part4-spp{k}-{_stem(first)}",
                "Part 4",
                "samples per pixel",
                f"{k} spp, 4 light rays",
                first,
                dict(GI, spp=k),
            )
        )
    for sc in ([bunny] + [s for s in scenes if s != bunny])[:2]:
        n = _stem(sc)
        p5 = dict(PART5, spp=spp(PART5["spp"]), adaptive=(batch, 0.05))
        figs.append(
            Figure(
                f"part5-adaptive-{n}",
                "Part 5",
                "adaptive sampling",
                f"{n}: up to {p5['spp']} spp, adaptive",
                sc,
                p5,
            )
        )
    if FRAMING[quality] != "cs184":
        for f in figs:
            if not f.derived:
                f.settings = {**f.settings, "camera": FRAMING[quality]}
    keys = [f.key for f in figs]
    if len(set(keys)) != len(keys):  # two scenes with the same file name
        raise ValueError("scene files must have different names (their figures are named after them)")
    return figs
