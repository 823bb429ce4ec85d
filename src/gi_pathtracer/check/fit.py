"""Which catalogued mistake explains a differing image: a weighted least-squares fit per mistake.

For every block b the student's mean residual ``r_b`` (student - reference) is modelled as
``a delta_b``, where ``delta_b`` is the mistake's expected change of that block (its variant's
render minus the correct estimator's, both from the catalogue) and ``a`` an amplitude allowed in
[1/2, 2] (a student's slip need not have exactly the catalogue's size: another roulette
constant, another offset). The fit's chi-square, with both sides' variances, ranks the mistakes;
the best is named only when it explains most of the deviation (`EXPLAINED`) with a chi-square per
block not far above what noise gives (`MAX_CHI2_PER_BLOCK`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import stats
from .compare import Comparison
from .mistakes import Mistake

AMPLITUDE = (0.5, 2.0)
EXPLAINED = 0.8  # share of the deviation's excess chi-square a named mistake must explain
MAX_CHI2_PER_BLOCK = 4.0  # ... while leaving at most this chi-square per block
VAR_FLOOR = 1e-8  # radiance^2: quantisation-scale floor under blocks with no measured scatter


@dataclass
class Fit:
    """How well one mistake explains the student's deviation."""

    mistake: Mistake
    amplitude: float  # a: the student's deviation ~ a x the mistake's
    chi2: float  # of the residual after the fit
    blocks: int
    explained: float  # share of the deviation's excess chi-square this mistake accounts for
    visible: bool  # the mistake changes this view measurably at all

    @property
    def fits(self) -> bool:
        return self.visible and self.explained >= EXPLAINED and self.chi2 <= MAX_CHI2_PER_BLOCK * self.blocks

    def as_dict(self) -> dict:
        return {
            "name": self.mistake.name,
            "description": self.mistake.description,
            "amplitude": round(self.amplitude, 3),
            "explained": round(self.explained, 4),
            "chi2_per_block": round(self.chi2 / max(self.blocks, 1), 3),
            "fits": self.fits,
        }


def fit_one(
    r: np.ndarray, var_r: np.ndarray, delta: np.ndarray, var_delta: np.ndarray
) -> tuple[float, float]:
    """(a, chi2) minimising ``sum (r - a delta)^2 / (var_r + a^2 var_delta)`` over a in AMPLITUDE
    (a few fixed-point steps of the weighted least-squares solution)."""
    a = 1.0
    for _ in range(6):
        w = 1 / (var_r + a * a * var_delta)
        den = float(np.sum(w * delta * delta))
        a = float(np.clip(np.sum(w * r * delta) / den, *AMPLITUDE)) if den > 0 else 1.0
    chi2 = float(np.sum((r - a * delta) ** 2 / (var_r + a * a * var_delta)))
    return a, chi2


def rank(comparison: Comparison, catalogue: dict[str, tuple[Mistake, np.ndarray, np.ndarray]]) -> list[Fit]:
    """Fits of every mistake of `catalogue` (name -> (mistake, delta_b, var_delta_b) per block),
    best first."""
    tested = np.array([t.n >= 8 and math.isfinite(t.se) for t in comparison.blocks])
    r = comparison.residual_blocks[tested]
    var_r = np.maximum(comparison.residual_var[tested], VAR_FLOOR)
    nb = int(tested.sum())
    chi2_0 = float(np.sum(r * r / var_r))
    excess = max(chi2_0 - nb, 1e-12)
    out = []
    from scipy import stats as st

    for mistake, delta, var_delta in catalogue.values():
        dlt, vd = delta[tested], np.maximum(var_delta[tested], VAR_FLOOR)
        visible = bool(st.chi2.sf(float(np.sum(dlt * dlt / vd)), max(nb, 1)) < stats.FAMILY_ALPHA)
        a, chi2 = fit_one(r, var_r, dlt, vd)
        explained = (chi2_0 - chi2) / excess
        out.append(Fit(mistake, a, chi2, nb, float(explained), visible))
    out.sort(key=lambda f: (not f.visible, f.chi2))
    return out


def best(fits: list[Fit]) -> Fit | None:
    """The best-ranked fit, if it fits."""
    return fits[0] if fits and fits[0].fits else None
