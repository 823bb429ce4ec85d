"""A pure refactor leaves every image bit for bit unchanged: fixed-seed renders of every
estimator path against the golden file of this machine's instruction-set family
(`support.golden`: NumPy's and Embree's float paths differ between AVX2 and AVX-512)."""

from __future__ import annotations

import numpy as np
import pytest

from support.golden import CONFIGS, GOLDEN, GOLDEN_DIR, render_config


@pytest.fixture(scope="module")
def golden_files():
    """Every golden file's images, this platform's first."""
    paths = sorted(GOLDEN_DIR.glob("golden-*.npz"), key=lambda p: p != GOLDEN)
    out = {}
    for path in paths:
        with np.load(path) as z:
            out[path] = {k: z[k] for k in z.files}
    return out


def golden_for(files: dict, name: str) -> tuple[dict, bool]:
    """The golden images of configuration `name`, and whether they are this platform's own
    (bit-exact) or another family's (a CPU family without a file, or a configuration added
    after its file was made: then only float32 rounding may differ, 1e-5 relative)."""
    for path, images in files.items():
        if f"{name}/image" in images:
            return images, path == GOLDEN
    raise AssertionError(f"no golden file has {name}: python -m support.golden --write {name}")


@pytest.mark.parametrize("name", list(CONFIGS))
def test_render_is_bit_identical_to_the_golden_image(golden_files, name):
    ref_images, exact = golden_for(golden_files, name)
    got = render_config(name)
    assert set(ref_images) >= {f"{name}/image", f"{name}/counts"}
    # AOV images are compared where the file has them (their definition changed after the
    # AVX-512 file was made, see support.golden)
    mine = {k for k in ref_images if k.split("/")[0] == name}
    assert mine <= set(got), sorted(mine - set(got))
    for key in sorted(mine):
        value, ref = got[key], ref_images[key]
        assert value.dtype == ref.dtype and value.shape == ref.shape, key
        if exact:
            same = np.array_equal(value, ref, equal_nan=True)
        else:
            same = np.allclose(value, ref, rtol=1e-5, atol=1e-6, equal_nan=True)
        with np.errstate(invalid="ignore"):  # inf - inf where both depths are "no hit"
            diff = np.abs(np.nan_to_num(value.astype(np.float64) - ref.astype(np.float64)))
        assert same, (
            f"{key}: {int((diff > 0).sum())} values differ, the largest by {diff.max():.3g} "
            "(a deliberate change of the images regenerates the file: python -m support.golden --write)"
        )
