"""Parts: one render split by sample ranges (``--part I/N``), and their exact merge.

A pixel's samples are a single sequence (sample index 0, 1, ... of one seed; under Sobol' one
stratified sequence). ``--part I/N`` renders the I-th of N contiguous ranges of those indices,
cut at pass boundaries (a pass is ``-a``'s BATCH samples), so the parts of one seed hold exactly
the samples of one long render: merged, they keep the sampler's gain, which a merge of runs with
different seeds loses.

Bit for bit, too. A render adds each pass's per-pixel sum to the film's running sum,
``S = (((p0 + p1) + p2) + ...)``; floating-point addition is not associative, so adding a later
part's total to an earlier one's would differ in the last bits. A part that does not start at
sample 0 therefore keeps each of its pass sums (``Film.passes``, a few arrays of the film's size
per pass) and `merge_range` adds them to the earlier part's running sum in order: the same
additions as the long render. Adaptive sampling is refused with parts: where a pixel stops
depends on its earlier samples, which another part takes.
"""

from __future__ import annotations

import math

import numpy as np

#: The film's per-pixel float64 sums, by their checkpoint names (AOV sums are ``aov_<name>``).
SUMS = ("sum", "sum_illum", "sum_illum_sq")


def pass_size(spp: int, adaptive: tuple[int, float], adaptive_on: bool) -> int:
    """Samples per pass: ``-a``'s BATCH (at most spp when adaptive sampling is off)."""
    return adaptive[0] if adaptive_on else min(adaptive[0], spp)


def sample_range(spp: int, size: int, part: tuple[int, int] | None) -> tuple[int, int]:
    """The sample indices [start, end) of `part` (I, N) of a render of `spp` samples in passes of
    `size`: the passes are cut into N contiguous runs as even as whole passes allow."""
    if part is None:
        return 0, spp
    i, n = part
    passes = math.ceil(spp / size)
    return (i - 1) * passes // n * size, min(i * passes // n * size, spp)


def check_part(part, spp: int, size: int, adaptive_on: bool) -> tuple[int, int] | None:
    """`part` as an (I, N) tuple, or `ValueError` naming what is wrong with it."""
    if part is None:
        return None
    if not (isinstance(part, (tuple, list)) and len(part) == 2) or not all(
        isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in part
    ):
        raise ValueError(f"part (--part) must be (I, N), two integers, got {part!r}")
    i, n = int(part[0]), int(part[1])
    if not 1 <= i <= n:
        raise ValueError(f"--part {i}/{n}: I must be in 1..{max(n, 1)}")
    passes = math.ceil(spp / size)
    if n > passes:
        raise ValueError(
            f"--part {i}/{n}: -s {spp} is {passes} pass{'es' if passes > 1 else ''} of {size} samples "
            f"(-a's BATCH), fewer than {n} parts (a part is at least one pass)"
        )
    if adaptive_on:
        raise ValueError(
            f"--part {i}/{n} needs adaptive sampling off (-a {size} 0): where a pixel stops depends "
            "on its earlier samples, which another part takes"
        )
    return i, n


def film_range(film) -> tuple[int, int]:
    """The sample indices [start, end) a film holds (a film without a record starts at 0)."""
    rec = film.meta.get("samples")
    if rec is not None:
        return int(rec[0]), int(rec[1])
    n = int(film.count.max()) if film.count.size else 0
    return 0, n


def merge_range(films: list) -> object:
    """One seed's films of disjoint, contiguous sample ranges as one film, bit for bit the film
    of one render of their union: each later film's pass sums are added, pass by pass, to the
    running sums of the films before it. `ValueError` for overlapping ranges or a gap."""
    films = sorted(films, key=lambda f: film_range(f)[0])
    reasons = []
    for a, b in zip(films, films[1:], strict=False):
        a1, (b0, b1) = film_range(a)[1], film_range(b)
        if b0 < a1:
            reasons.append(f"samples {b0}-{min(a1, b1) - 1} twice (one part given twice?)")
        elif b0 > a1:
            reasons.append(f"samples {a1}-{b0 - 1} missing (merge the part that renders them too)")
        elif not b.passes:
            reasons.append(f"the film of samples {b0}-{b1 - 1} keeps no pass sums (not a --part)")
    if reasons:
        seed = films[0].meta.get("settings", {}).get("seed")
        raise ValueError(f"cannot merge the parts of seed {seed}: " + "; ".join(reasons))
    out = films[0].copy()
    start = film_range(out)[0]
    keep = start > 0  # a union that does not start at 0 is itself a part: it keeps its passes
    out.passes = {k: [v] for k, v in out.passes.items()} if keep else {}
    for f in films[1:]:
        for name, stack in f.passes.items():
            total = sum_array(out, name)
            for p in stack:  # the long render's additions, in its order
                total += p
            if keep:
                out.passes[name].append(stack)
        out.count += f.count
        out.converged &= f.converged
    out.passes = {k: np.concatenate(v) for k, v in out.passes.items()}
    end = film_range(films[-1])[1]
    spp = max(int(f.meta.get("spp", end)) for f in films)
    out.meta = dict(out.meta, samples=[start, end], spp=spp)
    return out


def sum_array(film, name: str) -> np.ndarray:
    """The film's running sum of checkpoint name `name` (``sum``, ..., ``aov_<name>``)."""
    return film.aov_sums[name[4:]] if name.startswith("aov_") else getattr(film, name)


def pass_names(film) -> list[str]:
    """The checkpoint names of every per-pixel float sum of `film`, in a fixed order."""
    return [*SUMS, *(f"aov_{k}" for k in film.aov_sums)]
