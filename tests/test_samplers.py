"""The two samplers as a user meets them: ``--sampler sobol`` (default) and ``independent`` render
the same image in expectation, Sobol' with less error; the choice is validated, recorded in
checkpoints, and old checkpoints (which predate it) resume as the independent renders they were.
The sampler's own ground truths (nets, uniformity, unbiasedness by t-tests over scramblings) are
the self-test's (`gi_pathtracer.selftest.sobol`)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer.checkpoint import mismatches
from gi_pathtracer.driver.settings import RenderSettings

from support.paths import SCENES
from support.stats import assert_images_agree

VIEW = dict(resolution=(48, 36), max_depth=3, light_samples=2, threads=2)


def replicates(scene, sampler: str, reps: int, spp: int, seed0: int, **kw) -> np.ndarray:
    return np.array(
        [
            gp.render(
                scene, spp=spp, seed=seed0 + r, sampler=sampler, adaptive=(spp, 0.0), **{**VIEW, **kw}
            ).image.astype(np.float64)
            for r in range(reps)
        ]
    )


@pytest.mark.parametrize("mode", ["cs184", "physical"])
def test_sobol_and_independent_images_agree_in_expectation(cbox, mode):
    """Welch t on 6 x 6-pixel block means of 12 renders each (Sidak over the blocks) and on the
    image mean: the randomized quasi-Monte Carlo image has the independent image's expectation."""
    kw = dict(mode=mode, mis=mode == "physical")
    sob = replicates(cbox, "sobol", 12, 16, 100, **kw)
    ind = replicates(cbox, "independent", 12, 16, 200, **kw)
    assert_images_agree(f"sobol vs independent ({mode})", sob, ind, block=6)


def test_sobol_has_less_error_at_equal_spp(cbox):
    """Against a 1024-spp Sobol' reference (its own seed), 16-spp Sobol' renders have well under
    half the squared error of independent ones (measured: 10x on this box; the benchmark has the
    figures). A sampler that lost its stratification (a broken shuffle, numbers reused across
    pixels) would fall to about 1x."""
    ref = replicates(cbox, "sobol", 1, 1024, 9000)[0]
    mse = {s: float(np.mean((replicates(cbox, s, 3, 16, 10) - ref) ** 2)) for s in ("sobol", "independent")}
    assert mse["sobol"] < 0.5 * mse["independent"], mse


def test_the_default_is_sobol_and_the_choice_is_validated():
    assert RenderSettings().sampler == "sobol"
    with pytest.raises(ValueError, match="sampler must be one of independent, sobol"):
        RenderSettings(sampler="halton").validate()
    with pytest.raises(ValueError, match="spp x l"):
        RenderSettings(sampler="sobol", spp=1 << 24, light_samples=300).validate()
    RenderSettings(sampler="independent", spp=1 << 24, light_samples=300).validate()  # no such limit


def test_cli_sampler_flag_and_its_error(tmp_path, capsys):
    from gi_pathtracer.cli import main
    from gi_pathtracer.output import read_image

    cbox_path = str(SCENES / "cbox_spheres.dae")
    out = tmp_path / "ind.exr"
    args = ["-s", "4", "-r", "24", "18", "-m", "2", "-t", "1", "--seed", "3", "-q"]
    assert main([*args, "--sampler", "independent", "-f", str(out), cbox_path]) == 0
    api = gp.render(
        gp.load_scene(cbox_path),
        spp=4,
        resolution=(24, 18),
        max_depth=2,
        threads=1,
        seed=3,
        sampler="independent",
    )
    assert np.array_equal(read_image(str(out)), api.image)
    with pytest.raises(SystemExit) as e:
        main([*args, "--sampler", "halton", "-f", str(tmp_path / "x.exr"), cbox_path])
    assert e.value.code == 2 and "--sampler" in capsys.readouterr().err
    assert not (tmp_path / "x.exr").exists()


def test_checkpoints_record_the_sampler_and_old_ones_resume_as_independent(cbox, tmp_path):
    from gi_pathtracer.film import Film

    ck = tmp_path / "ck.npz"
    gp.render(cbox, spp=4, seed=2, sampler="independent", checkpoint=str(ck), **VIEW)
    film = Film.load(ck)
    assert film.meta["settings"]["sampler"] == "independent"
    # a checkpoint from before --sampler existed: no record, rendered with independent numbers
    del film.meta["settings"]["sampler"]
    old = tmp_path / "old.npz"
    film.save(old)
    assert RenderSettings.from_checkpoint(str(old)).sampler == "independent"
    new = {"settings": RenderSettings(**VIEW).resume_key()}
    assert any(m.startswith("sampler") for m in mismatches(json.loads(json.dumps(film.meta)), new))
