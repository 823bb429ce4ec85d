"""The slips of CS184's pixel loop (`raytrace_pixel`, Part 5) in gi-check's catalogue: each a
function of the correct render's result (its image, its pixels' counts and adaptive outcome), so
the catalogue applies it to the reference instead of rendering a variant estimator."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def _scaled_by_counts(scale: Callable, doc: str) -> Callable:
    """A pixel-loop slip: the correct image times ``scale(n, result)`` of each pixel's count n
    (`result` the correct render's, for its settings and its adaptive outcome)."""

    def pixel_value(result) -> np.ndarray:
        from ..driver.result import crop

        n = crop(result.counts, result.settings.region).astype(np.float32)
        return result.region_image * np.asarray(scale(n, result), np.float32)[..., None]

    pixel_value.__doc__ = doc
    return pixel_value


divided_by_spp = _scaled_by_counts(
    lambda n, r: n / np.float32(r.settings.spp),
    "Pixels that adaptive sampling stopped early: too dark by taken / -s.",
)
over_n_plus_1 = _scaled_by_counts(
    lambda n, r: n / (n + 1), "A pixel's sum over its count + 1 (an off-by-one)."
)


def _unless_converged(n: np.ndarray, result) -> np.ndarray:
    from ..driver.result import crop

    return np.where(crop(result.film.converged, result.settings.region), 1, n / (n + 1))


full_run_over_n_plus_1 = _scaled_by_counts(
    _unless_converged,
    "A pixel whose adaptive test never passed over its count + 1: the loop counter runs from 1 to -s "
    "and a break leaves it at the count, a loop run to its end at -s + 1 (a pixel that passes the "
    "test at its last sample breaks there, and is right).",
)


over_n_minus_1 = _scaled_by_counts(
    lambda n, r: n / np.maximum(n - 1, 1), "A pixel's sum over its count - 1 (the variance's denominator)."
)
