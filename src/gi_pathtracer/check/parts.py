"""A set of candidates as the joint fit models it: its parts and their weighted least squares.

A part is one candidate's change: a mistake's (or a set of mistakes made at once, with the moves
of its members whose size the student's code sets), or the uniform scale. `fit_parts` fits the
student's block residual by the parts' sum, each free size in its range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .mistakes import Mistake

#: a set's parts (a rendered combination, the scale, a mistake added) may not cancel: the sum of
#: their own chi-squares at most this times the chi-square of their sum
CANCELS = 4.0


@dataclass
class Term:
    """One candidate of the joint fit: a mistake's expected block changes (or the uniform scale)."""

    name: str
    mistake: Mistake | None  # None: the uniform scale of the whole image
    delta: np.ndarray
    var: np.ndarray
    sizes: tuple[float, float] | None  # None: fitted at its own size, amplitude 1
    start: float = 1.0  # its amplitude when fixed, where a fit starts when free


def fit_parts(
    r: np.ndarray, var_r: np.ndarray, parts: list[list[Term]]
) -> tuple[float, list[list[float]], float]:
    """(chi2, sizes, sd) of ``r ~ sum_k a_k delta_k`` over the terms of `parts` (a part: one
    candidate's terms): fixed-size terms at their `start`, the others fitted in their ranges by
    coordinate descent on the weighted least squares; infinite when the terms cancel (`CANCELS`).
    `sd` is the standard deviation the catalogue renders' own noise gives the chi-square: with
    ``u`` a block's standardised residual and ``w`` the catalogue's share of its variance,
    ``var = sum 4 u^2 w + 2 w^2``."""
    terms = [t for p in parts for t in p]
    a = [t.start for t in terms]
    for _ in range(4 if any(t.sizes is not None for t in terms) else 0):
        for k, t in enumerate(terms):
            if t.sizes is None:
                continue
            rest = r - sum(a[j] * terms[j].delta for j in range(len(terms)) if j != k)
            w = 1 / (var_r + sum(a[j] ** 2 * terms[j].var for j in range(len(terms))))
            den = float(np.sum(w * t.delta * t.delta))
            a[k] = float(np.clip(np.sum(w * rest * t.delta) / den, *t.sizes)) if den > 0 else t.start
    model = sum((a[k] * t.delta for k, t in enumerate(terms)), np.zeros_like(r))
    var = var_r + sum((a[k] ** 2 * t.var for k, t in enumerate(terms)), np.zeros_like(r))
    chi2 = float(np.sum((r - model) ** 2 / var))
    w = 1 - var_r / var
    sd = math.sqrt(float(np.sum(4 * (r - model) ** 2 / var * w + 2 * w * w)))
    sizes, k = [], 0
    for p in parts:
        sizes.append(a[k : k + len(p)])
        k += len(p)
    # every term on its own (a combination and the moves of its members too): they may not cancel
    own = sum(float(np.sum((a[k] * t.delta) ** 2 / var_r)) for k, t in enumerate(terms) if a[k] != 0)
    if len(terms) > 1 and own > CANCELS * max(float(np.sum(model * model / var_r)), 1e-300):
        chi2 = math.inf
    return chi2, sizes, sd
