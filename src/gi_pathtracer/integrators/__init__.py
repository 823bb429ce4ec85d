"""Integrators: one estimator (`terms.EstimatorTerms`: direct light, BSDF sample, Russian
roulette, bounce rays) walked two ways -- the recursive reference (one path at a time, CS184's
function names) and the wavefront (all paths of a batch at once). Same terms, same expectation,
the very same paths for the same seed."""

from __future__ import annotations

import functools

from .common import Context, make_context
from .recursive import RecursiveIntegrator
from .terms import EstimatorTerms
from .wavefront import WavefrontIntegrator

#: The two walks, by their ``--integrator`` name.
INTEGRATORS = {"wavefront": WavefrontIntegrator, "recursive": RecursiveIntegrator}


@functools.cache
def on_walk(terms: type, walk: str = "wavefront") -> type:
    """The integrator that walks paths the way `walk` names with the terms of `terms`, a
    subclass of `EstimatorTerms` that overrides some of them (a mistake of gi-check's
    catalogue): ``class X(terms, INTEGRATORS[walk])``, made once per pair."""
    base = INTEGRATORS[walk]
    if not (isinstance(terms, type) and issubclass(terms, EstimatorTerms)):
        raise TypeError(f"terms must be a subclass of EstimatorTerms, got {terms!r}")
    if issubclass(terms, base):
        return terms
    return type(f"{terms.__name__}[{walk}]", (terms, base), {"__module__": terms.__module__})


__all__ = [
    "Context",
    "EstimatorTerms",
    "INTEGRATORS",
    "RecursiveIntegrator",
    "WavefrontIntegrator",
    "make_context",
    "on_walk",
]
