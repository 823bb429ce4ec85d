"""gi-check's false-alarm rate counted in independent trials, at its design rate's scale.

``python -m benchmarks.check_false_alarms [--trials N] [--size W H] [--spp S] [--json FILE] [--quick]``

Each **trial** is one correct student image (our estimator, the trial's own student seed,
roulette constant 0.7, the course renderer's independent samples) checked as CS184's PNG against
a reference of **its own** (reference seed and catalogue seed of the trial's own, nothing
cached): a trial is one draw of both images, so trials are independent, unlike images checked
against one shared reference (whose noise all of them share) or a PNG and its EXR twin (one
image). The design rate is the family's 1e-3 (`gi_pathtracer.stats.FAMILY_ALPHA`); seeing it
needs thousands of trials, so the size is small (48 x 36 by default, CS184's course box framed
whole, ``-s 16 -l 1 -m 5``: about half a second a trial on 2 cores). Printed: the false alarms,
the rate with its 95 % Clopper-Pearson interval, and whether the interval holds the design rate;
the family p-values' uniformity (a Kolmogorov-Smirnov test: a correct check's family p-value is
uniform when its statistics are right, not only its tail).

Nothing here is a test; CI runs ``--quick`` (a few trials) only to keep it working.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

from .common import SCENE, own_cache


def trials(n: int, size: tuple[int, int], spp: int, first: int = 0) -> dict:
    """Run `n` independent trials (numbered from `first`); the counts and each trial's p-value."""
    import warnings

    import numpy as np
    from scipy import stats

    import gi_pathtracer as gp
    from gi_pathtracer.check import check
    from gi_pathtracer.output import cs184_tonemap
    from gi_pathtracer.stats import FAMILY_ALPHA
    from gi_pathtracer.teaching import course_view

    scene = gp.load_scene(SCENE)
    cam = course_view(scene, *size)
    settings = dict(spp=spp, light_samples=1, max_depth=5, resolution=size, camera=cam)
    rows = []
    start = time.monotonic()
    for i in range(first, first + n):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            img = gp.render(scene, seed=1_000_000 + i, rr=0.7, sampler="independent", **settings).image
            res = check(cs184_tonemap(img), scene, use_cache=False, seed=2_000_000 + i, **settings)
        rows.append({"trial": i, "verdict": res.verdict, "family_p": res.comparison.family_p})
    alarms = sum(r["verdict"] != "match" for r in rows)
    ci = stats.binomtest(alarms, n).proportion_ci(0.95) if n else None
    p = np.array([r["family_p"] for r in rows])
    return {
        "trials": n,
        "size": list(size),
        "spp": spp,
        "false_alarms": alarms,
        "rate": alarms / max(n, 1),
        "rate_low_95": None if ci is None else float(ci.low),
        "rate_high_95": None if ci is None else float(ci.high),
        "design_rate": FAMILY_ALPHA,
        "design_rate_inside": None if ci is None else bool(ci.low <= FAMILY_ALPHA <= ci.high),
        "family_p_uniform_ks_p": float(stats.kstest(p, "uniform").pvalue) if n > 1 else None,
        "seconds_per_trial": round((time.monotonic() - start) / max(n, 1), 3),
        "rows": rows,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=3000, help="independent trials [3000]")
    ap.add_argument("--size", type=int, nargs=2, default=(48, 36), metavar=("W", "H"), help="[48 36]")
    ap.add_argument("--spp", type=int, default=16, help="samples per pixel of both images [16]")
    ap.add_argument("--first", type=int, default=0, help="the first trial's number (to extend a run)")
    ap.add_argument("--json", help="write the figures here")
    ap.add_argument("--quick", action="store_true", help="a smoke run: 4 trials")
    a = ap.parse_args()
    if a.quick:
        a.trials = 4
    with own_cache():  # nothing is cached (use_cache=False), never the user's
        out = trials(a.trials, tuple(a.size), a.spp, a.first)
    print(
        f"{out['trials']} independent trials ({a.size[0]} x {a.size[1]}, -s {a.spp} -l 1 -m 5, PNG): "
        f"{out['false_alarms']} false alarms, rate {out['rate']:.4f} "
        f"[95 %: {out['rate_low_95']:.4f}, {out['rate_high_95']:.4f}] against the design rate "
        f"{out['design_rate']:g} ({'inside' if out['design_rate_inside'] else 'outside'}); family p-values "
        f"uniform: KS p = {out['family_p_uniform_ks_p']}; {out['seconds_per_trial']} s per trial"
    )
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
