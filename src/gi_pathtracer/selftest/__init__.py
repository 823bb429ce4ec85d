"""The unbiasedness self-test: an independent ground truth for every configuration, shipped
with the package.

Run it after a plain ``pip install gi_pathtracer``::

    python -m gi_pathtracer.selftest            # every check (about 2 minutes on 2 cores)
    python -m gi_pathtracer.selftest -k glass   # the checks whose name or row contains "glass"
    python -m gi_pathtracer.selftest --list     # what is checked, against what

Each check compares renders of small scenes built in code with closed forms or quadratures (the
furnace, lit planes under every light kind, a mirror, an open glass slab, the microfacet
formulas, skies of known integral, the lens disk, the random streams); `gi_pathtracer.stats`
does the statistics: z-tests on measured standard errors, Sidak-corrected so that each check
raises a false alarm with probability 1e-3, each printed with its |z|, its family p-value and
the smallest relative bias it detects with 90 % probability. The seeds are fixed: a run that
passes passes every time. The test suite runs the same checks (``tests/test_selftest.py``).
"""

from __future__ import annotations

import time

from . import estimator, lights, materials, samplers, sobol  # noqa: F401  (they register their checks)
from .registry import CHECKS, Check, power_ok

__all__ = ["CHECKS", "Check", "run"]


def run(pattern: str = "", out=print) -> bool:
    """Run the checks whose name or row contains `pattern`; print each result; True if all
    pass with the power each check promises."""
    import warnings

    ok = True
    chosen = [c for c in CHECKS if pattern.lower() in (c.name + " " + c.row).lower()]
    t_all = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for c in chosen:
            t0 = time.perf_counter()
            results = c.run()
            good = all(r.passed and power_ok(r, c.max_bias) for r in results)
            ok &= good
            seconds = time.perf_counter() - t0
            out(f"{'PASS' if good else 'FAIL'} {c.row} [{c.modes}] vs {c.truth} ({seconds:.1f} s)")
            for r in results:
                weak = (
                    ""
                    if power_ok(r, c.max_bias)
                    else f"  <- weaker than the {100 * c.max_bias:.0f} % promised"
                )
                out(f"    {r}{weak}")
    out(
        f"{'all' if ok else 'NOT all'} {len(chosen)} checks passed in {time.perf_counter() - t_all:.0f} s "
        f"(each check: false-alarm probability 1e-3)"
    )
    return ok
