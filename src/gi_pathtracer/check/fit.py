"""Which catalogued mistake explains a differing image: a weighted least-squares fit per mistake.

For every block b the student's mean residual ``r_b`` (student - reference) is modelled as
``a delta_b``, where ``delta_b`` is the mistake's expected change of that block (its variant's
render minus the correct estimator's, both from the catalogue) and ``a`` its size: 1 (a mistake
of fixed size is fitted at its own size) except for the few whose size the student's code sets
(another roulette constant, another offset: `Mistake.sizes`). The fit's chi-square, with both
sides' variances, ranks the mistakes (`rank`); `joint.diagnose` names up to three at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import stats
from .compare import Comparison
from .mistakes import Mistake

AMPLITUDE = (0.5, 2.0)
#: chi-square a fitted size must save to be preferred to a mistake of fixed size (one parameter more)
FREE_PENALTY = 8.0
EXPLAINED = 0.8  # share of the deviation's excess chi-square a named mistake must explain
MAX_CHI2_PER_BLOCK = 4.0  # ... while leaving at most this chi-square per block
VAR_FLOOR = 1e-8  # radiance^2: quantisation-scale floor under blocks with no measured scatter
#: ... or at least this share, when what it leaves is noise (a small deviation's excess is mostly
#: noise: a faceted sphere at 120 x 90 moves chi2 from 964 to 728 over 666 blocks, 79 %)
EXPLAINED_TO_NOISE = 0.5


def explains(explained: float, chi2: float, blocks: int) -> bool:
    """Whether a fit leaving `chi2` over `blocks` accounts for the deviation: `EXPLAINED` of its
    excess, or `EXPLAINED_TO_NOISE` of it with a remainder the noise explains (chi-square test at
    the family's false-alarm rate)."""
    from scipy import stats as st

    if explained >= EXPLAINED:
        return True
    return bool(explained >= EXPLAINED_TO_NOISE and st.chi2.sf(chi2, max(blocks, 1)) >= stats.FAMILY_ALPHA)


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
        return (
            self.visible
            and explains(self.explained, self.chi2, self.blocks)
            and self.chi2 <= MAX_CHI2_PER_BLOCK * self.blocks
        )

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
    r: np.ndarray,
    var_r: np.ndarray,
    delta: np.ndarray,
    var_delta: np.ndarray,
    sizes: tuple[float, float] | None = AMPLITUDE,
) -> tuple[float, float]:
    """(a, chi2) minimising ``sum (r - a delta)^2 / (var_r + a^2 var_delta)`` over a in `sizes`
    (a few fixed-point steps of the weighted least-squares solution); a = 1 when `sizes` is None
    (a mistake of fixed size)."""
    a = 1.0
    for _ in range(6 if sizes is not None else 0):
        w = 1 / (var_r + a * a * var_delta)
        den = float(np.sum(w * delta * delta))
        a = float(np.clip(np.sum(w * r * delta) / den, *sizes)) if den > 0 else 1.0
    chi2 = float(np.sum((r - a * delta) ** 2 / (var_r + a * a * var_delta)))
    return a, chi2


def _residuals(comparison: Comparison):
    """(tested blocks, their residuals r and variances, count, chi2 of r against 0, its excess
    over the count): what both fits start from."""
    tested = np.array([t.n >= 8 and math.isfinite(t.se) for t in comparison.blocks])
    r = comparison.residual_blocks[tested]
    var_r = np.maximum(comparison.residual_var[tested], VAR_FLOOR)
    nb = int(tested.sum())
    chi2_0 = float(np.sum(r * r / var_r))
    return tested, r, var_r, nb, chi2_0, max(chi2_0 - nb, 1e-12)


def shows(delta: np.ndarray, var_delta: np.ndarray) -> bool:
    """Whether a mistake's expected block changes are visible in this view: all blocks together
    (a chi-square over them), or its largest block alone (Sidak over the blocks: a change confined
    to a few blocks, a faceted sphere, drowns in the sum of hundreds)."""
    from scipy import stats as st

    z2 = delta * delta / var_delta
    nb = max(len(z2), 1)
    if st.chi2.sf(float(np.sum(z2)), nb) < stats.FAMILY_ALPHA:
        return True
    return bool(len(z2) and st.chi2.sf(float(z2.max()), 1) < stats.sidak(stats.FAMILY_ALPHA, nb))


def rank(comparison: Comparison, catalogue: dict[str, tuple[Mistake, np.ndarray, np.ndarray]]) -> list[Fit]:
    """Fits of every mistake of `catalogue` (name -> (mistake, delta_b, var_delta_b) per block),
    best first."""
    tested, r, var_r, nb, chi2_0, excess = _residuals(comparison)
    out = []
    for mistake, delta, var_delta in catalogue.values():
        dlt, vd = delta[tested], np.maximum(var_delta[tested], VAR_FLOOR)
        visible = shows(dlt, vd)
        a, chi2 = fit_one(r, var_r, dlt, vd, mistake.sizes)  # its own size unless the student's code sets it
        explained = (chi2_0 - chi2) / excess
        out.append(Fit(mistake, a, chi2, nb, float(explained), visible))
    # a fitted size is a parameter more: it must earn its place (a fixed-size mistake that explains
    # the image as well is the better answer, e.g. "divided by the light count" over "a stray factor")
    out.sort(key=lambda f: (not f.visible, f.chi2 + (FREE_PENALTY if f.mistake.sizes is not None else 0)))
    return out


def best(fits: list[Fit]) -> Fit | None:
    """The best-ranked fit, if it fits."""
    return fits[0] if fits and fits[0].fits else None
