"""Several mistakes at once: the joint fit that names up to three (`diagnose`).

A student's build often has two or three slips. The candidates are the catalogue's mistakes a
view can show and a uniform scale of the whole image; a set of mistakes is modelled by its
members made at once (`combine.combined`, rendered: slips interact, they do not add), with the
members whose size the student's code sets free to move the set's change by their own changes.
The best set is grown one mistake at a time while the chi-square drops by a likelihood-ratio
threshold plus a penalty, improved by swapping a member for another, and a member whose place
another candidate fills within noise is reported with it ("X or Y"): the image cannot tell them
apart. A set whose members' changes are large and cancel is no explanation (two big slips do
not cancel to a small change by chance), nor is one with a member that changes nothing beside
the others (the set made without it is the same image).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .. import stats
from .compare import Comparison
from .fit import FREE_PENALTY, VAR_FLOOR, _residuals, explains, shows
from .mistakes import Mistake
from .parts import Term, fit_parts

MAX_MISTAKES = 3
#: chi-square an extra mistake must remove, beyond the likelihood-ratio threshold, to be named
#: (a penalty per extra mistake: a smaller set is preferred when it explains the image as well)
PENALTY = 8.0
#: a named mistake and an alternative whose chi-squares differ by less than this explain the
#: image equally well within noise (chi-square with 1 degree of freedom at 95 %)
AMBIGUOUS = 3.84
#: the named set must leave a chi-square per block this close to noise: our own renders of
#: catalogued mistakes leave 0.4-0.6 at 240 x 180, up to 2.3 with -H (whose one-sample catalogue
#: renders have heavy-tailed noise); real builds with a mistake outside the catalogue left 3.0-3.7
#: with wrongly named sets under the single fit's bound of 4
JOINT_MAX_CHI2_PER_BLOCK = 2.5
SCALE_NAME = "uniform-scale"
SCALE_RANGE = (-0.95, 20.0)  # s - 1 of a uniform scale s of the whole image
TOP = 6  # the sets rendered at each step, the most promising by `screen` ...
NEAREST = 8  # ... and the set grown (or a member swapped) by each of the best single mistakes
#: ... and the best set by the best of the others in shape (at any size in `SHAPE_RANGE`)
NEAREST_SHAPE = 3
SHAPE_RANGE = (0.05, 20.0)
#: the best sets of each size grown side by side (a greedy path misses a set whose smaller sets were not best)
BEAM = 3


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


def leaves_noise(explained: float, chi2: float, blocks: int) -> bool:
    """Whether a set that explains this share of the deviation, leaving `chi2` over `blocks`,
    fits: it `explains` the image and what is left is close to noise (`JOINT_MAX_CHI2_PER_BLOCK`)."""
    return explains(explained, chi2, blocks) and chi2 <= JOINT_MAX_CHI2_PER_BLOCK * blocks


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
    #: other whole sets that explain the image equally well (differing in more than one member)
    alternative_sets: list[list[str]] = field(default_factory=list)

    @property
    def fits(self) -> bool:
        return bool(self.named) and leaves_noise(self.explained, self.chi2, self.blocks)

    @property
    def ambiguous(self) -> bool:
        return any(n.alternatives for n in self.named) or bool(self.alternative_sets)


def diagnose(
    comparison: Comparison,
    catalogue: dict[str, tuple[Mistake, np.ndarray, np.ndarray]],
    combine: Callable[[list[str]], tuple[Mistake, np.ndarray, np.ndarray] | None] | None = None,
) -> Diagnosis:
    """Name up to `MAX_MISTAKES` mistakes that together explain the deviation.

    The candidates are the catalogue's mistakes this view can show and a uniform scale of the
    whole image. The best single candidate is named if it lowers the chi-square by more than the
    likelihood-ratio threshold (chi-square, 1 degree of freedom, Sidak over the candidates) plus
    `PENALTY`; while the named set does not fit, the `BEAM` best sets of its size are grown by
    one candidate (the `NEAREST` best singles, and the `TOP` sets most promising by `screen`),
    each set rendered as `combine` makes it (mistakes interact: two slips do not add), and a
    larger set is named only if it lowers the chi-square by the same threshold again. Each member
    is then swapped for the nearest candidates while that lowers the chi-square. A uniform scale
    combines by adding its term; parts that cancel are no explanation (`parts.CANCELS`), nor is
    a set with a member that changes nothing beside the others (`changes_the_set`). A named member
    whose place another candidate fills within noise (`AMBIGUOUS` plus twice the catalogue
    renders' own scatter of the gap) gets it as an alternative, and other whole sets as good are
    `Diagnosis.alternative_sets`: the image cannot tell them apart."""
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
        pool[SCALE_NAME] = Term(SCALE_NAME, None, ref, np.zeros_like(ref), SCALE_RANGE, 0.0)
    threshold = float(st.chi2.isf(stats.sidak(stats.FAMILY_ALPHA, max(len(pool), 1)), 1)) + PENALTY
    evaluated: dict[tuple[str, ...], tuple[float, dict[str, float], float]] = {}

    def evaluate(names: tuple[str, ...]) -> tuple[float, dict[str, float], float]:
        """(chi2, each member's fitted size, the chi-square's sd from the catalogue's noise) of
        the set `names`."""
        names = tuple(sorted(names))
        if names not in evaluated:
            mistakes = [n for n in names if n != SCALE_NAME]
            parts = [[pool[n]] for n in mistakes]
            at_once = len(mistakes) > 1 and combine is not None  # rendered as one set
            if at_once:
                made = made_at_once(tuple(mistakes))
                # made at once at the catalogue's sizes; a member whose size the student's code
                # sets moves the set's change by about its own change
                free = [pool[n] for n in mistakes if pool[n].sizes is not None]
                adjust = [
                    Term(t.name, t.mistake, t.delta, t.var, (t.sizes[0] - 1, t.sizes[1] - 1), 0.0)
                    for t in free
                ]
                parts = [[made, *adjust]] if made is not None else None
                if parts is not None and not all(changes_the_set(made, mistakes, n) for n in mistakes):
                    parts = None  # a member that changes nothing beside the others is not in the image
            if parts is None:  # they change one term: not one student's code
                evaluated[names] = (math.inf, {}, 0.0)
            else:
                if SCALE_NAME in names:
                    parts.append([pool[SCALE_NAME]])
                chi2, a, sd = fit_parts(r, var_r, parts)
                if at_once:
                    sizes = {n: 1.0 for n in mistakes} | {
                        t.name: 1 + x for t, x in zip(free, a[0][1:], strict=True)
                    }
                else:
                    sizes = {n: a[k][0] for k, n in enumerate(mistakes)}
                if SCALE_NAME in names:
                    sizes[SCALE_NAME] = a[-1][0]
                evaluated[names] = (chi2, sizes, sd)
        return evaluated[names]

    made_sets: dict[tuple[str, ...], Term | None] = {}

    def made_at_once(names: tuple[str, ...]) -> Term | None:
        """The mistakes `names` made at once (one alone: its own term); None if they cannot be."""
        if len(names) == 1:
            return pool[names[0]]
        if names not in made_sets:
            made = combine(list(names))
            made_sets[names] = None if made is None else term("+".join(names), *made)
        return made_sets[names]

    def changes_the_set(made: Term, names: list[str], name: str) -> bool:
        """Whether member `name` changes the set `names` (made: `made`) measurably: the set made
        without it differs (`shows`, with the noise of the member's own change: both sets draw the
        same random numbers). Beside `direct-only` no bounce is traced and a roulette slip changes
        nothing: the pair is no explanation, however well its members' changes add up."""
        without = made_at_once(tuple(n for n in names if n != name))
        return without is None or shows(made.delta - without.delta, pool[name].var)

    def fits(chi2: float) -> bool:
        return leaves_noise((chi2_0 - chi2) / excess, chi2, nb)

    ref_b = comparison.reference_blocks[tested] if comparison.reference_blocks is not None else None

    def screen(names: tuple[str, ...]) -> float:
        """A cheap chi-square of a set, before it is rendered: the better of its members'
        changes added and multiplied (factors of the reference: ``prod (1 + delta / ref) - 1``,
        how slips that scale a term combine)."""
        ts = [pool[n] for n in names]
        add = fit_parts(r, var_r, [[t] for t in ts])[0]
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

    def ranked(sets) -> list[tuple[float, tuple[str, ...]]]:
        sets = {tuple(sorted(x)) for x in sets if len(set(x)) == len(x)}
        return sorted((cost(x), x) for x in sets)

    def best_of(sets) -> tuple[float, tuple[str, ...]] | None:
        scored = ranked(sets)
        return scored[0] if scored else None

    singles = sorted(pool, key=lambda n: cost((n,)))

    def shape_cost(n: str) -> float:
        """The chi-square of candidate `n` at any positive size: how near its change's shape is,
        whatever its own size (a free-size partner, a stray factor, sets it in a set)."""
        t = pool[n]
        return fit_parts(r, var_r, [[dataclasses.replace(t, sizes=t.sizes or SHAPE_RANGE)]])[0]

    # the uniform scale takes no mistake's place among them (it is added, never rendered)
    nearest = [n for n in singles if n != SCALE_NAME][:NEAREST] + [n for n in singles if n == SCALE_NAME]
    # and the best set is grown by the nearest in shape too: a slip that scales direct light by pi
    # fits badly alone, but well beside a stray factor
    by_shape = sorted((n for n in pool if n not in nearest), key=shape_cost)[:NEAREST_SHAPE]
    chosen: tuple[str, ...] = ()
    chi2 = chi2_0
    if singles and chi2_0 - evaluate((singles[0],))[0] >= threshold:
        chosen, chi2 = (singles[0],), evaluate((singles[0],))[0]
    beam = [(n,) for n in singles[:BEAM]]  # the best sets of each size, grown side by side
    while chosen and not fits(chi2) and len(chosen) < MAX_MISTAKES:
        if len(chosen) == 1:
            candidates = [(a, b) for i, a in enumerate(singles) for b in singles[i + 1 :]]
        else:
            candidates = [(*base, c) for base in beam for c in singles if c not in base]
        grown = [(*base, c) for base in beam for c in nearest if c not in base]
        grown += [(*chosen, c) for c in by_shape if c not in chosen]
        scored = ranked(sorted(candidates, key=screen)[:TOP] + grown)
        if not scored or cost(chosen) - scored[0][0] < threshold:
            break
        chosen = scored[0][1]
        chi2 = evaluate(chosen)[0]
        beam = [x for _, x in scored[:BEAM]]
    if len(chosen) > 1:  # a member swapped for a nearer candidate while that fits better
        for _ in range(len(chosen)):
            swaps = []
            for name in chosen:
                rest = tuple(m for m in chosen if m != name)
                others = sorted((c for c in pool if c not in chosen), key=lambda c: screen((*rest, c)))
                swaps += [(*rest, c) for c in [*others[:TOP], *nearest]]
            found = best_of(swaps)
            if found is None or found[0] >= cost(chosen):
                break
            chosen = found[1]
        chi2 = evaluate(chosen)[0]
    if not chosen:
        return Diagnosis([], 0.0, chi2_0, nb)
    _, sizes, chosen_sd = evaluate(chosen)
    named = []
    for name in chosen:
        alts = []
        rest = tuple(n for n in chosen if n != name)
        for names, (c2, _, sd) in evaluated.items():
            if len(names) == len(chosen) and set(rest) <= set(names) and name not in names:
                # equally good within the student's noise and both catalogue renders' (2 sd)
                if c2 - chi2 < AMBIGUOUS + 2 * math.hypot(sd, chosen_sd):
                    alts.extend(n for n in names if n not in rest)
        size = sizes.get(name, 1.0)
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
    if chosen and len(chosen) < MAX_MISTAKES:  # sets one larger, without the named set: as good?
        pairs = [(a, b) for i, a in enumerate(singles) for b in singles[i + 1 :]] if len(chosen) == 1 else []
        larger = [(*base, c) for base in beam if base != chosen for c in nearest if c not in base]
        pairs = [x for x in pairs if not set(chosen) <= set(x)]
        ranked(sorted(pairs, key=screen)[:TOP] + [x for x in larger if not set(chosen) <= set(x)])
    others = []  # other sets as good, of any size (one member apart, same size: a member's alternative)
    for names, (c2, _, sd) in sorted(evaluated.items(), key=lambda kv: kv[1][0]):
        one_apart = len(names) == len(chosen) and len(set(names) - set(chosen)) == 1
        # the named set again (each member or one of its alternatives) with more: as good trivially
        again = all({n.name, *n.alternatives} & set(names) for n in named)
        if again or one_apart or set(names) <= {SCALE_NAME}:
            continue  # (the scale alone claims no mistake)
        if c2 - chi2 < AMBIGUOUS + 2 * math.hypot(sd, chosen_sd):
            others.append(list(names))
    others = [o for o in others if not any(set(x) < set(o) for x in others)][:2]  # the smallest sets
    return Diagnosis(named, float((chi2_0 - chi2) / excess), chi2, nb, others)
