"""Russian roulette: where paths end at random, and what the survivors are multiplied by.

A path continues past a vertex with probability ``p_continue`` and is then divided by it, so the
expectation is unchanged for any rule (spec 5.5). The rule (``--rr``) is resolved once per render
(`roulette_rule`); the two estimator terms that use it, `RussianRoulette.russian_roulette` and
`RussianRoulette.roulette_weight`, are called by both walks (and overridden by gi-check's
"roulette not divided" mistake).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..sampling import Purpose, illum

#: ``p_continue(f, weight, throughput) -> (K,) float32`` for K paths at one vertex.
ContinuationRule = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def check_rr(rule: float | str) -> float | str:
    """Validate an RR rule (see `roulette_rule`)."""
    if rule in ("auto", "cs184"):
        return rule
    try:
        p = float(rule)
    except (TypeError, ValueError):
        raise ValueError(f"--rr must be a probability in (0, 1], 'auto' or 'cs184', got {rule!r}") from None
    if not 0 < p <= 1:
        raise ValueError(f"--rr must be a probability in (0, 1], 'auto' or 'cs184', got {rule!r}")
    return p


def course_rule(f: np.ndarray, weight: np.ndarray, throughput: np.ndarray) -> np.ndarray:
    """``--rr cs184``: the course reference's ``clamp(10 illum(f), 0, 1)`` (spec 5.5)."""
    return np.clip(10 * illum(f), 0, 1).astype(np.float32)


def throughput_rule(f: np.ndarray, weight: np.ndarray, throughput: np.ndarray) -> np.ndarray:
    """``--rr auto``: ``min(1, max channel of throughput x f cos / pdf)``: paths that carry
    little keep going rarely, but their survivors are not boosted above ~1."""
    return np.minimum(1, np.max(throughput * weight, axis=1)).astype(np.float32)


def roulette_rule(rule: float | str) -> ContinuationRule:
    """The continuation probability of `rule` as a function of (f, weight, throughput), chosen
    once per render instead of dispatching on the rule's name at every vertex: a number p is
    the constant p (the handout suggests 0.6-0.7; default 0.7), ``"cs184"`` `course_rule`,
    ``"auto"`` `throughput_rule`. Any rule is unbiased, since the survivors are divided by it."""
    rule = check_rr(rule)
    if rule == "cs184":
        return course_rule
    if rule == "auto":
        return throughput_rule
    p = np.float32(rule)
    return lambda f, weight, throughput: np.full(f.shape[0], p, np.float32)


def continuation_probability(
    rule: float | str, f: np.ndarray, weight: np.ndarray, throughput: np.ndarray
) -> np.ndarray:
    """Russian-roulette continuation probability of each path under `rule` (`roulette_rule`)."""
    return roulette_rule(rule)(f, weight, throughput)


class RussianRoulette:
    """The roulette terms of the estimator (a mixin of `terms.EstimatorTerms`)."""

    def russian_roulette(
        self, sp, f: np.ndarray, weight: np.ndarray, throughput: np.ndarray, ok: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(p_continue, survive) of the K paths at the shading points `sp` whose BSDF sample is
        usable (`ok`). The camera ray's hit always continues when ``-m > 1`` (the forced first
        bounce of spec 5.5, a setting: ``forced_first_bounce``): no number is drawn there."""
        ctx = self.ctx
        if ctx.forced_first_bounce and ctx.max_depth > 1 and sp.bounce == 0:
            return np.ones(len(sp), np.float32), ok
        p_continue = ctx.continuation(f, weight, throughput)
        u_rr = self.uniform(sp, Purpose.RR, 1)[:, 0]
        return p_continue, ok & (u_rr < p_continue)

    def roulette_weight(self, p_continue: np.ndarray) -> np.ndarray:
        """What a path that survived Russian roulette is multiplied by: ``1 / p_continue``."""
        return 1 / p_continue
