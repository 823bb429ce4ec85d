"""A pure refactor leaves every image bit for bit unchanged: fixed-seed renders of every
estimator path against `tests/data/golden.npz` (see `tests/golden.py`)."""

from __future__ import annotations

import numpy as np
import pytest

from support.golden import CONFIGS, GOLDEN, render_config


@pytest.fixture(scope="module")
def golden():
    with np.load(GOLDEN) as z:
        return {k: z[k] for k in z.files}


@pytest.mark.parametrize("name", list(CONFIGS))
def test_render_is_bit_identical_to_the_golden_image(golden, name):
    got = render_config(name)
    assert set(got) == {k for k in golden if k.split("/")[0] == name}
    for key, value in got.items():
        ref = golden[key]
        assert value.dtype == ref.dtype and value.shape == ref.shape, key
        diff = np.abs(value.astype(np.float64) - ref.astype(np.float64))
        assert np.array_equal(value, ref), (
            f"{key}: {int((diff > 0).sum())} values differ, the largest by {diff.max():.3g} "
            "(a deliberate change of the images regenerates the golden file: python tests/golden.py --write)"
        )
