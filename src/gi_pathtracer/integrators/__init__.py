"""Integrators: the recursive reference (one path at a time, CS184's function names) and the
wavefront (all paths of a batch at once). Same estimator, same expectation."""

from .common import Context, make_context
from .recursive import RecursiveIntegrator
from .wavefront import WavefrontIntegrator

INTEGRATORS = {"wavefront": WavefrontIntegrator, "recursive": RecursiveIntegrator}

__all__ = ["Context", "INTEGRATORS", "RecursiveIntegrator", "WavefrontIntegrator", "make_context"]
