"""Scene builders for the tests: those of the shipped self-test (`gi_pathtracer.selftest.scenes`)
and a hard-to-sample sky."""

from __future__ import annotations

import numpy as np

from gi_pathtracer.selftest.scenes import (  # noqa: F401  (re-exported for the tests)
    box_enclosure,
    build,
    glow,
    horizontal_quad,
    plane_scene,
    rectangle_form_factor,
    samples_along,
)


def sky(h: int = 32, w: int = 64, seed: int = 0) -> np.ndarray:
    """A bright 'sun' blob plus a gradient sky, with a fully black band: a hard map to sample."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:h, 0:w]
    img = np.zeros((h, w, 3), np.float32)
    img[...] = (0.2 + 0.8 * (1 - y / h))[..., None] * np.array([0.4, 0.6, 1.0])
    img[(y - 6) ** 2 + (x - 40) ** 2 < 6] = (50, 45, 40)
    img[20:24] = 0  # black texels next to lit ones: bilinear look-ups still glow there
    img *= rng.uniform(0.8, 1.2, (h, w, 1))
    return img.astype(np.float32)
