"""Several mistakes at once, and telling candidates apart.

`combined` makes one `Mistake` of several: their variant classes joined into one (each override
in force), so the joint fit (`joint.diagnose`) can render a set made at once instead of adding the
members' changes (two slips interact). `tell_apart` says which render of the student's would
tell two equally good candidates apart; `showing` gives a scene and settings where one shows.
"""

from __future__ import annotations

import dataclasses

from ..driver.settings import RenderSettings
from .mistakes import BY_NAME, Mistake


def _overridden(terms: type) -> set[str]:
    """The estimator terms (and the constructor) a variant class changes."""
    from ..integrators import EstimatorTerms

    out = set()
    for cls in terms.__mro__:
        if (
            cls is EstimatorTerms
            or not issubclass(cls, EstimatorTerms)
            or cls.__module__.startswith("gi_pathtracer.integrators")
        ):
            continue
        out |= {k for k, v in vars(cls).items() if callable(v) and not k.startswith("__") or k == "__init__"}
    return out


#: Catalogued mistakes that are versions of one line of code: a build has at most one of each group
#: (f = albedo and f = albedo / (2 pi) are one wrong normalisation, not two slips that multiply)
EXCLUSIVE = (
    {"diffuse-without-pi", "diffuse-over-two-pi"},
    {"fov-without-tangent", "fov-half-tangent", "fov-axes-swapped"},
    {"sphere-far-root", "sphere-roots-behind-origin"},
    {"no-bsdf-pdf", "indirect-weight-is-pdf", "bsdf-uniform-pdf"},
    {"direct-only", "one-bounce-short", "one-bounce-extra", "depth-unbounded"},
)


def combined(mistakes: list[Mistake] | tuple[Mistake, ...]) -> Mistake | None:
    """The mistakes made at once, as one `Mistake` named ``a+b``: their variant classes joined
    (each override in force; a constructor's change of the context passed on to the next), and
    pixel-loop slips applied to that render. None when two change the same term, which one
    class cannot hold (the student's code then has one wrong term, itself a catalogue entry), or
    are two versions of one line (`EXCLUSIVE`)."""
    mistakes = sorted(mistakes, key=lambda m: m.name)
    if any(len(group & {m.name for m in mistakes}) > 1 for group in EXCLUSIVE):
        return None  # two versions of one line
    terms = [m.terms for m in mistakes if m.terms is not None]
    seen: set[str] = set()
    for t in terms:
        changed = _overridden(t) - {"__init__"}
        if changed & seen:
            return None
        seen |= changed
    pixel_rules = [m.pixel_value for m in mistakes if m.pixel_value is not None]
    if len(pixel_rules) > 1:
        return None
    name = "+".join(m.name for m in mistakes)
    joined = terms[0] if len(terms) == 1 else type(name, tuple(terms), {}) if terms else None
    return Mistake(
        name,
        max(m.part for m in mistakes),
        "; ".join(m.description for m in mistakes),
        joined,
        lambda s, n: all(m.applies(s, n) for m in mistakes),
        pixel_value=pixel_rules[0] if pixel_rules else None,
    )


#: Renders that change which mistakes apply: how a student can tell two candidates apart.
PROBES = (
    ("-H", {"hemisphere": True}),
    ("light sampling (no -H)", {"hemisphere": False}),
    ("-m 1", {"max_depth": 1}),
    ("-m 5", {"max_depth": 5}),
    ("-l 1", {"light_samples": 1}),
    ("-l 4", {"light_samples": 4}),
    ("-o 0", {"accumulate": False}),
    ("-a 8 0.05", {"adaptive": (8, 0.05)}),
    ("-m 0", {"max_depth": 0}),
)


def tell_apart(name: str, alternatives: list[str], settings: RenderSettings | None, n_lights: int = 1) -> str:
    """Which render would tell `name` from each of `alternatives`: a change of the student's
    settings under which one of the two changes the image and the other does not (a name not
    in the catalogue, the uniform scale, changes every render)."""

    base = settings or RenderSettings()

    def applies(n: str, s: RenderSettings) -> bool:
        return n not in BY_NAME or BY_NAME[n].applies(s, n_lights)

    found, left = [], []
    for alt in alternatives:
        for flag, change in PROBES:
            try:
                s = dataclasses.replace(base, **change).validate()
            except ValueError:
                continue
            if applies(name, s) != applies(alt, s):
                found.append(f"{flag} tells '{name}' from '{alt}'")
                break
        else:
            left.append(alt)
    if left:
        found.append(
            f"another view or scene tells '{name}' from {', '.join(repr(a) for a in left)} "
            "(a mirror, spheres, a light in view, two lights)"
        )
    return "; ".join(found)


def showing(name: str, scene, settings: dict) -> tuple:
    """(scene, settings) under which mistake `name` changes the image, at the depth its part
    renders with: Parts 3 (direct lighting) and 5 (adaptive sampling) at ``-m 1``, Part 4 at the
    smallest depth from 2 where it applies; a second light for the light count, ``-H`` for the
    hemisphere's pdf, ``-o 0`` for the ``-o`` slip, the lamp's quad tilted as the course's
    files have it for shadow rays that end on the light. `settings`: `RenderSettings` fields (the rest
    kept). Used by the catalogue's tests and benchmark (benchmarks/check_catalogue.py)."""
    import numpy as np

    from ..scene.model import Light, LightKind

    m = BY_NAME[name]
    extra: dict = {}
    if name == "hemisphere-pdf":
        extra = dict(hemisphere=True)
    elif name == "o0-accumulates":
        extra = dict(accumulate=False)
    elif name == "shadow-ray-reaches-light":  # the lamp's quad tilted, as in the course's files
        from .lamp import as_course_file

        scene = as_course_file(scene)
    elif name == "divided-by-light-count":
        point = Light(LightKind.POINT, np.float32([1.0, 1.0, 1.0]), position=np.float32([0.5, 1.2, 0.6]))
        scene = scene.replace(lights=[*scene.lights, point])
    # a stale max_t first bites on the second bounce ray: the first inherits the camera ray's
    # length, longer than any bounce inside the box
    depths = (3,) if name == "bounce-max-t-stale" else (1, 2, 3) if m.part in (3, 5) else (2, 3)
    for depth in depths:
        s = {**settings, **extra, "max_depth": depth}
        if m.applies(RenderSettings(**s).validate(), len(scene.lights)):
            return scene, s
    raise ValueError(f"{name} applies at no depth from {depths[0]} to {depths[-1]}")
