"""`gi-check`: is a student's render right, where is it wrong, and which common mistake is it?

``check(image, scene, **settings)`` renders a reference with the student's settings (cached),
compares the two images block by block and region by region (`compare`), and when they differ
ranks the catalogue of common mistakes (`mistakes`, `fit`) against the difference.

The modules: `compare` (the statistics), `mistakes` (the catalogue of variant estimators),
`fit` (the ranking), `reference` (reference, catalogue, cache), `report` (PNG and JSON), `cli`.
"""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass, field

import numpy as np

from ..callable_module import make_callable
from ..driver.settings import RenderSettings
from ..errors import SceneError
from ..scene.model import Scene
from .combine import combined
from .compare import REGION_ORDER, Comparison, account, code_radiance, compare
from .fit import Fit, best, rank
from .joint import Diagnosis, Named, diagnose
from .mistakes import BY_NAME, CATALOGUE, Mistake
from .reference import REFERENCE_SEED, Reference, add_catalogue, add_combination, build

BLACK = "black-image"
BLACK_TEXT = (
    "the image is black: no light reaches the camera (is the radiance returned and added to the pixel? "
    "does zero_bounce_radiance or one_bounce_radiance return anything?)"
)

__all__ = ["CATALOGUE", "CheckResult", "Mistake", "check", "read_student_image"]


@dataclass
class CheckResult:
    """The outcome of `check`."""

    verdict: str  # "match" or "differs"
    comparison: Comparison
    ranking: list[Fit]  # every applicable mistake, best fit first (empty when the image matches)
    mistake: Fit | None  # the best fit, when it fits
    student: np.ndarray = field(repr=False)  # (H, W, 3) radiance (PNG codes decoded)
    reference: Reference = field(repr=False)
    code_space: bool = False  # the student's image was an 8-bit CS184 PNG
    settings: RenderSettings | None = field(repr=False, default=None)
    seconds: float = 0.0
    diagnosis: Diagnosis | None = None  # the joint fit: up to three mistakes (or a uniform scale)

    @property
    def mistakes(self) -> list:
        """The named set of the joint fit (`joint.Named`: name, description, size, alternatives);
        empty when the image matches or nothing in the catalogue fits."""
        return self.diagnosis.named if self.diagnosis is not None and self.diagnosis.fits else []

    @property
    def matches(self) -> bool:
        return self.verdict == "match"

    @property
    def zmap(self) -> np.ndarray:
        """(rows, cols) signed z of each block (student brighter > 0)."""
        return self.comparison.zmap

    def summary(self) -> str:
        """The verdict and a short per-region account (and the mistake it looks like)."""
        text = f"{self.verdict}: {account(self.comparison)}"
        if self.verdict == "differs":
            if self.mistakes:
                text += "\n" + describe(self.diagnosis, self.settings)
            elif self.mistake is not None and self.diagnosis is None:
                f = self.mistake
                text += (
                    f"\n  looks like '{f.mistake.name}': {f.mistake.description} "
                    f"(explains {min(f.explained, 1):.0%} of the difference, amplitude {f.amplitude:.2f})"
                )
            else:
                close = self.ranking[0] if self.ranking and self.ranking[0].visible else None
                text += "\n  no catalogued mistake fits" + (
                    f" (closest: '{close.mistake.name}', explains {max(close.explained, 0):.0%})"
                    if close
                    else ""
                )
        return text

    def as_dict(self) -> dict:
        c = self.comparison
        return {
            "verdict": self.verdict,
            "z_max": _finite(c.z_max),
            "z_threshold": round(c.z_threshold, 3),
            "comparisons": c.n_tests,
            "family_p": c.family_p,
            "block_size": c.block,
            "blocks": list(c.shape),
            "input": "cs184-png" if self.code_space else "linear",
            "regions": [
                {
                    "name": r.name,
                    "description": r.description,
                    "pixels": r.test.n,
                    "relative": _finite(r.relative),
                    "relative_se": _finite(r.relative_se),
                    "z": _finite(r.test.z),
                    "differs": bool(r.test.p < c.threshold_p),
                }
                for r in c.regions
            ],
            "mistake": (
                {**self.mistake.as_dict(), "fit": round(self.mistake.explained, 4)} if self.mistake else None
            ),
            "mistakes": [n.as_dict() for n in self.mistakes],
            "alternative_sets": self.diagnosis.alternative_sets if self.mistakes else [],
            "ambiguous": bool(self.mistakes) and self.diagnosis.ambiguous,
            "ranking": [f.as_dict() for f in self.ranking],
            "reference_seconds": round(self.reference.seconds, 2),
            "reference_cached": self.reference.cached,
            "seconds": round(self.seconds, 2),
        }


def _finite(x: float):
    return None if x is None or not np.isfinite(x) else round(float(x), 4)


def read_student_image(image, width: int, height: int) -> tuple[np.ndarray, bool]:
    """(radiance (H, W, 3) float64, is_cs184_png) from a path or an array.

    Paths: a CS184 8-bit PNG (its codes decoded by `compare.code_radiance`) or a linear
    EXR/HDR. Arrays: uint8 means PNG codes, floats mean radiance.
    """
    if isinstance(image, (str, os.PathLike)):
        from ..images import read_render

        px, is_8bit = read_render(image, width, height)
    else:
        arr = np.asarray(image)
        if arr.ndim == 2:
            arr = np.repeat(arr[..., None], 3, axis=2)
        if arr.ndim != 3 or arr.shape[2] not in (3, 4):
            raise SceneError(f"the image array has shape {arr.shape}; expected (H, W, 3)")
        if arr.shape[:2] != (height, width):
            raise SceneError(
                f"the image is {arr.shape[1]}x{arr.shape[0]}, but the render is {width}x{height}"
            )
        is_8bit = arr.dtype == np.uint8
        px = arr[..., :3].astype(np.float64)
        if not is_8bit and (not np.all(np.isfinite(px)) or np.any(px < 0)):
            raise SceneError("the image has NaN, infinite or negative pixels")
    if is_8bit:
        return code_radiance(px), True
    return np.asarray(px, np.float64), False


def check_settings(settings: RenderSettings | None = None, **kwargs) -> RenderSettings:
    """The reference's settings: the student's (CS184's defaults for the rest; cs184 mode unless
    they say otherwise), with the course's own roulette rule (least noise; any rule has the same
    expectation) and our reference seed, never the student's, unless `kwargs` name them. The
    sampler is the independent one, as the course renderer's: the statistics and their calibration
    model a student's image as independent samples."""
    base = {f.name: getattr(settings, f.name) for f in dataclasses.fields(RenderSettings)} if settings else {}
    merged = {**base, "rr": "cs184", "seed": REFERENCE_SEED, "sampler": "independent", **kwargs}
    return RenderSettings(**merged).validate()


def check(
    image,
    scene: Scene | str | os.PathLike,
    settings: RenderSettings | None = None,
    *,
    progress=None,
    use_cache: bool = True,
    **kwargs,
) -> CheckResult:
    """Check a student's render against the reference for the same settings.

    Parameters
    ----------
    image : path or ndarray
        The student's output: CS184's 8-bit PNG (or an ``uint8`` array of its codes), or a
        linear EXR/HDR (or a float array of radiance), (H, W, 3) top row first; with ``region``
        just that cell.
    scene : Scene or path
        The scene the student rendered.
    settings : RenderSettings, optional
        The student's settings; keyword arguments (`RenderSettings` fields: ``spp``,
        ``light_samples``, ``max_depth``, ``accumulate``, ``hemisphere``, ``resolution``,
        ``adaptive``, ``region``, ``envmap``, ``camera_settings``, ``lens_radius``,
        ``focal_distance``, ``mode``, ``seed``, ``threads`` ...) override its fields. Omitted ones
        take CS184's defaults (adaptive sampling on, as in the course).
    progress : callable(what), optional
        Called before each render of the reference and the catalogue, with what it renders.
    use_cache : bool
        Reuse (and store) the reference in the user's cache directory.

    Returns
    -------
    CheckResult
        ``verdict`` ("match" / "differs"), the comparison (`zmap`, regions), the catalogue's
        ranking and the mistake that fits, if any.
    """
    start = time.monotonic()
    s = check_settings(settings, **kwargs)
    if not isinstance(scene, Scene):
        from ..scene import load_scene

        scene = load_scene(scene)
    w, h = s.region[2:] if s.region else s.resolution
    student, code_space = read_student_image(image, w, h)
    ref = build(scene, s, progress=progress, use_cache=use_cache)
    comparison = compare(student, ref.image, code_space, regions=(ref.total, ref.direct))
    ranking: list[Fit] = []
    mistake = None
    diagnosis = None
    if comparison.differs:
        add_catalogue(ref, scene, s, progress=progress)
        catalogue = {
            m.name: (m, *_expected_change(ref.deltas[m.name], comparison, code_space))
            for m in CATALOGUE
            if m.name in ref.deltas
        }
        ranking = rank(comparison, catalogue)
        mistake = best(ranking)

        def combine(names: list[str]):
            joined = add_combination(ref, scene, s, [BY_NAME[n] for n in names], progress=progress)
            if joined is None:
                return None
            return (
                combined([BY_NAME[n] for n in names]),
                *_expected_change(ref.deltas[joined], comparison, code_space),
            )

        if not np.any(student > code_radiance(np.zeros(1))[0]):  # all-black (code 0 decodes above 0)
            diagnosis = Diagnosis([Named(BLACK, BLACK_TEXT, 0.0, [])], 1.0, 0.0, 1)
        else:
            diagnosis = diagnose(comparison, catalogue, combine)
        if not diagnosis.fits:
            mistake = None  # nothing named: the single best fit is no answer either
    return CheckResult(
        "differs" if comparison.differs else "match",
        comparison,
        ranking,
        mistake,
        student,
        ref,
        code_space,
        s,
        time.monotonic() - start,
        diagnosis,
    )


def _expected_change(delta: dict, comparison: Comparison, code_space: bool) -> tuple[np.ndarray, np.ndarray]:
    """A mistake's expected change of each block as the student's file can show it.

    A PNG clips at white, which changes a block's expectation where the block is near white
    with or without the mistake (the bright region, or where the variant or the correct
    estimator reach half of white): there the catalogue's clipped change is the model.
    Elsewhere clipping only trims noise, and the catalogue's few samples per pixel are far
    noisier than the student's: clipping them would shrink the change (a fainter copy of the
    mistake), so the linear change is the model there.
    """
    mean, var = delta["linear"]
    if not code_space:
        return mean, var
    white = delta["white"][0].astype(bool) | (comparison.block_region == REGION_ORDER.index("bright")).ravel()
    cmean, cvar = delta["clipped"]
    return np.where(white, cmean, mean), np.where(white, cvar, var)


make_callable(__name__, check)  # gp.check(...) calls check: the package and the function share the name


def describe(diagnosis: Diagnosis, settings: RenderSettings | None) -> str:
    """The named set in words: one mistake, several ("X and Y"), or equal candidates ("X or Y")
    with the render that would tell them apart; never a share explained for one of several
    equally good candidates."""
    from .combine import tell_apart
    from .mistakes import BY_NAME

    lines = []
    names = " and ".join(f"'{n.name}'" for n in diagnosis.named)
    if diagnosis.ambiguous:  # the share would be claimed for one of several equal answers
        lines.append(f"  looks like {names}, or as well an equal candidate below")
    else:
        share = min(diagnosis.explained, 1)
        lines.append(f"  looks like {names} (together they explain {share:.0%} of the difference)")
    for n in diagnosis.named:
        m = BY_NAME.get(n.name)
        size = ""
        if m is not None and m.sizes is not None:
            size = f" (factor {m.factor(n.size):.2f})" if m.factor else f" (size {n.size:.2f})"
        lines.append(f"    {n.name}: {n.description}{size}")
        if n.alternatives:
            alts = " or ".join(f"'{a}'" for a in n.alternatives)
            hint = tell_apart(n.name, n.alternatives, settings)
            lines.append(f"      or equally well {alts}: this image cannot tell them apart; {hint}")
    for other in diagnosis.alternative_sets:
        names = " and ".join(f"'{n}'" for n in other)
        lines.append(f"    or equally well {names} together: this image cannot tell the two sets apart")
    return "\n".join(lines)
