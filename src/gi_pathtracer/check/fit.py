"""Which catalogued mistake explains a differing image: a weighted least-squares fit per mistake.

For every block b the student's mean residual ``r_b`` (student - reference) is modelled as
``a delta_b``, where ``delta_b`` is the mistake's expected change of that block (its variant's
render minus the correct estimator's, both from the catalogue) and ``a`` its size: 1 (a mistake
of fixed size is fitted at its own size) except for the few whose size the student's code sets
(another roulette constant, another offset: `Mistake.sizes`). The fit's chi-square, with both
sides' variances, ranks the mistakes (`rank`); `diagnose` names up to three at once, and only
when together they explain most of the deviation (`EXPLAINED`) with a chi-square per block
close to what noise gives (`JOINT_MAX_CHI2_PER_BLOCK`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import stats
from .compare import Comparison
from .mistakes import Mistake

AMPLITUDE = (0.5, 2.0)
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


# -- several mistakes at once ---------------------------------------------------------------------
MAX_MISTAKES = 3
#: chi-square an extra mistake must remove, beyond the likelihood-ratio threshold, to be named
#: (a penalty per extra mistake: a smaller set is preferred when it explains the image as well)
PENALTY = 8.0
#: a named mistake and an alternative whose chi-squares differ by less than this explain the
#: image equally well within noise (chi-square with 1 degree of freedom at 95 %)
AMBIGUOUS = 3.84
#: chi-square a fitted size must save to be preferred to a mistake of fixed size (one parameter more)
FREE_PENALTY = 8.0
#: the named set must leave a chi-square per block this close to noise: our own renders of
#: catalogued mistakes leave 0.4-0.6 at 240 x 180, up to 2.3 with -H (whose one-sample catalogue
#: renders have heavy-tailed noise); real builds with a mistake outside the catalogue left 3.0-3.7
#: with wrongly named sets under the single fit's bound of 4
JOINT_MAX_CHI2_PER_BLOCK = 2.5
SCALE_NAME = "uniform-scale"
SCALE_RANGE = (-0.95, 20.0)  # s - 1 of a uniform scale s of the whole image


@dataclass
class Term:
    """One candidate of the joint fit: a mistake's expected block changes (or the uniform scale)."""

    name: str
    mistake: Mistake | None  # None: the uniform scale of the whole image
    delta: np.ndarray
    var: np.ndarray
    sizes: tuple[float, float] | None  # None: fitted at its own size, amplitude 1


def same_shape(a: Term, b: Term) -> bool:
    """Whether this view cannot tell mistake `b` from `a` at any size either may take: b's block
    changes are ``s`` times a's within their noise (a chi-square test at the family's rate), with
    s = 1 when both have fixed sizes, and otherwise any ratio of their sizes (at -m 3 the
    roulette weight multiplied, roulette not divided and one bounce short all scale the last
    bounce's light). The noise of two catalogue renders is what a chi-square gap between their
    fits to one image is made of, so an equivalence is tested on the changes themselves."""
    from scipy import stats as st

    if a.mistake is None or b.mistake is None:
        return False  # the uniform scale is a model of its own
    # a student's change is t_a a or t_b b (t in the mistake's range, 1 when fixed): they are one
    # image when b = s a with s = t_a / t_b
    (la, ha), (lb, hb) = a.sizes or (1.0, 1.0), b.sizes or (1.0, 1.0)
    lo, hi = la / hb, ha / lb
    scale = 1.0
    for _ in range(3):  # weighted least squares of b ~ s a, its variance depending on s
        w = 1 / (b.var + scale * scale * a.var)
        den = float(np.sum(w * a.delta * a.delta))
        scale = float(np.clip(np.sum(w * a.delta * b.delta) / den, lo, hi)) if den > 0 else 1.0
    chi2 = float(np.sum((b.delta - scale * a.delta) ** 2 / (b.var + scale * scale * a.var)))
    return bool(st.chi2.sf(chi2, max(len(a.delta) - (lo < hi), 1)) >= stats.FAMILY_ALPHA)


def scales_alike(t: Term, ref: np.ndarray, size: float, var_r: np.ndarray) -> bool:
    """Whether mistake `t`'s change is a uniform scale (blocks ``k ref`` within their noise, at the
    family's rate) reaching the fitted scale `size` (s - 1) at a size it may take, within 4
    standard errors: at -m 1 a stray factor on direct light is a uniform scale of the image."""
    from scipy import stats as st

    den = float(np.sum(ref * ref / t.var))
    k = float(np.sum(ref * t.delta / t.var)) / den if t.mistake is not None and den > 0 else 0.0
    if (
        k == 0
        or st.chi2.sf(float(np.sum((t.delta - k * ref) ** 2 / t.var)), max(len(ref) - 1, 1))
        < stats.FAMILY_ALPHA
    ):
        return False
    lo, hi = sorted(k * v for v in (t.sizes or (1.0, 1.0)))
    se = math.hypot(
        1 / math.sqrt(float(np.sum(ref * ref / var_r))), max(abs(lo), abs(hi)) / abs(k) / math.sqrt(den)
    )
    return lo - 4 * se <= size <= hi + 4 * se


@dataclass
class Named:
    """A mistake (or the uniform scale) of the named set, with its fitted size and the
    alternatives that explain the image equally well in its place."""

    name: str
    description: str
    size: float
    alternatives: list[str]

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "description": self.description,
            "size": round(self.size, 3),
            "alternatives": self.alternatives,
        }


@dataclass
class Diagnosis:
    """The joint fit: the named set (up to three), how much of the deviation it explains and
    whether what is left is noise."""

    named: list[Named]
    explained: float
    chi2: float
    blocks: int

    @property
    def fits(self) -> bool:
        return (
            bool(self.named)
            and explains(self.explained, self.chi2, self.blocks)
            and self.chi2 <= JOINT_MAX_CHI2_PER_BLOCK * self.blocks
        )

    @property
    def ambiguous(self) -> bool:
        return any(n.alternatives for n in self.named)


def _joint_chi2(r: np.ndarray, var_r: np.ndarray, terms: list[Term]) -> tuple[float, list[float]]:
    """(chi2, sizes) of ``r ~ sum a_k delta_k``: fixed-size terms at a = 1, the others fitted in
    their ranges by coordinate descent on the weighted least squares."""
    a = [1.0 for _ in terms]
    for _ in range(4):
        for k, t in enumerate(terms):
            if t.sizes is None:
                continue
            rest = r - sum(a[j] * terms[j].delta for j in range(len(terms)) if j != k)
            w = 1 / (var_r + sum(a[j] ** 2 * terms[j].var for j in range(len(terms))))
            den = float(np.sum(w * t.delta * t.delta))
            a[k] = float(np.clip(np.sum(w * rest * t.delta) / den, *t.sizes)) if den > 0 else 1.0
    model = sum((a[k] * t.delta for k, t in enumerate(terms)), np.zeros_like(r))
    var = var_r + sum((a[k] ** 2 * t.var for k, t in enumerate(terms)), np.zeros_like(r))
    return float(np.sum((r - model) ** 2 / var)), a


TOP = 6  # the sets rendered together at each step, the most promising by `screen`


def diagnose(
    comparison: Comparison,
    catalogue: dict[str, tuple[Mistake, np.ndarray, np.ndarray]],
    combine: Callable[[list[str]], tuple[Mistake, np.ndarray, np.ndarray] | None] | None = None,
) -> Diagnosis:
    """Name up to `MAX_MISTAKES` mistakes that together explain the deviation.

    The candidates are the catalogue's mistakes this view can show and a uniform scale of the
    whole image. The best single candidate is named if it lowers the chi-square by more than the
    likelihood-ratio threshold (chi-square, 1 degree of freedom, Sidak over the candidates) plus
    `PENALTY`; while the named set does not fit, pairs of the `TOP` single candidates and then
    the best pair with a third are tried, each a set `combine` renders made at once (mistakes
    interact: two slips do not add), and a larger set is named only if it lowers the chi-square
    by the same threshold again. A uniform scale combines by adding its term. A named member
    whose place another candidate fills within `AMBIGUOUS` gets it as an alternative: the image
    cannot tell them apart."""
    from scipy import stats as st

    tested, r, var_r, nb, chi2_0, excess = _residuals(comparison)

    def term(name: str, m: Mistake, d: np.ndarray, v: np.ndarray) -> Term:
        return Term(name, m, d[tested], np.maximum(v[tested], VAR_FLOOR), m.sizes)

    pool = {
        name: term(name, m, d, v)
        for name, (m, d, v) in catalogue.items()
        if shows(d[tested], np.maximum(v[tested], VAR_FLOOR))  # only mistakes this view can show
    }
    if comparison.reference_blocks is not None:
        ref = comparison.reference_blocks[tested]
        pool[SCALE_NAME] = Term(SCALE_NAME, None, ref, np.zeros_like(ref), SCALE_RANGE)
    threshold = float(st.chi2.isf(stats.sidak(stats.FAMILY_ALPHA, max(len(pool), 1)), 1)) + PENALTY
    evaluated: dict[tuple[str, ...], tuple[float, list[float]]] = {}

    def evaluate(names: tuple[str, ...]) -> tuple[float, list[float]]:
        names = tuple(sorted(names))
        if names not in evaluated:
            mistakes = [n for n in names if n != SCALE_NAME]
            terms = [pool[n] for n in mistakes]
            if len(mistakes) > 1 and combine is not None:
                made = combine(mistakes)
                terms = [term("+".join(mistakes), *made)] if made is not None else None
            if terms is None:  # they change one term: not one student's code
                evaluated[names] = (math.inf, [])
            else:
                if SCALE_NAME in names:
                    terms.append(pool[SCALE_NAME])
                evaluated[names] = _joint_chi2(r, var_r, terms)
        return evaluated[names]

    def fits(chi2: float) -> bool:
        return explains((chi2_0 - chi2) / excess, chi2, nb) and chi2 <= JOINT_MAX_CHI2_PER_BLOCK * nb

    ref_b = comparison.reference_blocks[tested] if comparison.reference_blocks is not None else None

    def screen(names: tuple[str, ...]) -> float:
        """A cheap chi-square of a set, before it is rendered: the better of its members'
        changes added and multiplied (factors of the reference: ``prod (1 + delta / ref) - 1``,
        how slips that scale a term combine)."""
        ts = [pool[n] for n in names]
        add = _joint_chi2(r, var_r, ts)[0]
        if ref_b is None:
            return add
        lit = ref_b > 1e-3
        factor = np.ones_like(r)
        for t in ts:
            factor = factor * np.where(lit, 1 + t.delta / np.where(lit, ref_b, 1), 1)
        mult = np.where(lit, ref_b * (factor - 1), sum(t.delta for t in ts))
        var = var_r + sum(t.var for t in ts)
        return min(add, float(np.sum((r - mult) ** 2 / var)))

    def cost(names: tuple[str, ...]) -> float:
        """The chi-square of a set plus `FREE_PENALTY` for each fitted size in it."""
        return evaluate(names)[0] + FREE_PENALTY * sum(pool[n].sizes is not None for n in names)

    singles = sorted(pool, key=lambda n: cost((n,)))
    chosen: tuple[str, ...] = ()
    chi2 = chi2_0
    if singles and chi2_0 - evaluate((singles[0],))[0] >= threshold:
        chosen, chi2 = (singles[0],), evaluate((singles[0],))[0]
    while chosen and not fits(chi2) and len(chosen) < MAX_MISTAKES:
        if len(chosen) == 1:
            candidates = [(a, b) for i, a in enumerate(singles) for b in singles[i + 1 :]]
        else:
            candidates = [(*chosen, c) for c in singles if c not in chosen]
        sets = sorted(candidates, key=screen)[:TOP]  # rendered: the most promising by the screen
        scored = sorted((cost(x), tuple(sorted(x))) for x in sets)
        if not scored or cost(chosen) - scored[0][0] < threshold:
            break
        chosen = scored[0][1]
        chi2 = evaluate(chosen)[0]
    if not chosen:
        return Diagnosis([], 0.0, chi2_0, nb)
    sizes = evaluate(chosen)[1]
    named = []
    for name in chosen:
        alts = []
        for names, (c2, _) in evaluated.items():
            rest = tuple(n for n in chosen if n != name)
            if len(names) == len(chosen) and set(rest) <= set(names) and name not in names:
                if c2 - chi2 < AMBIGUOUS:
                    alts.extend(n for n in names if n not in rest)
        size = sizes[-1] if name == SCALE_NAME else sizes[0]  # a combination has one amplitude
        for c in pool:  # candidates whose change is this one's at some size
            if c not in chosen and c not in alts:
                if (
                    same_shape(pool[name], pool[c])
                    if name != SCALE_NAME
                    else scales_alike(pool[c], pool[name].delta, size, var_r)
                ):
                    alts.append(c)
        if name == SCALE_NAME:
            named.append(
                Named(
                    name,
                    f"the whole image is {1 + size:.2f} times the reference: a uniform scale",
                    1 + size,
                    alts,
                )
            )
        else:
            named.append(Named(name, pool[name].mistake.description, size, alts))
    return Diagnosis(named, float((chi2_0 - chi2) / excess), chi2, nb)
