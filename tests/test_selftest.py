"""The shipped self-test (`python -m gi_pathtracer.selftest`): every check passes with the power
it promises, and the checks have teeth -- each of several plausible bugs makes one fail."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from gi_pathtracer import selftest
from gi_pathtracer.selftest.registry import power_ok


@pytest.mark.parametrize("check", selftest.CHECKS, ids=[c.name for c in selftest.CHECKS])
def test_check_passes_with_its_power(check):
    results = check.run()
    for r in results:
        print(r)
    failed = [str(r) for r in results if not r.passed]
    assert not failed, failed
    weak = [str(r) for r in results if not power_ok(r, check.max_bias)]
    assert not weak, f"weaker than {check.max_bias:.0%}: {weak}"


def test_the_table_is_covered():
    rows = " ".join(c.row for c in selftest.CHECKS)
    for needle in (
        "m = 0",
        "-H",
        "-o 0",
        "Russian-roulette",
        "area light",
        "point light",
        "spot light",
        "directional",
        "ambient",
        "emissive sphere",
        "emissive mesh",
        "environment map",
        "mirror",
        "glass and refraction",
        "microfacet",
        "thin lens",
        "adaptive",
        "recursive",
        "sampler",
    ):
        assert needle in rows, needle


def failing(name: str) -> bool:
    check = next(c for c in selftest.CHECKS if c.name == name)
    return not all(r.passed for r in check.run())


def test_teeth_area_light_pdf_quirk_in_physical_mode(monkeypatch):
    from gi_pathtracer.modes import Mode

    quirky = Mode.area_light_pdf

    def cs184_everywhere(self, dist, cos, area):
        return quirky(Mode("cs184", physical=False), dist, cos, area)

    monkeypatch.setattr(Mode, "area_light_pdf", cs184_everywhere)
    assert failing("area_light")


def test_teeth_russian_roulette_without_dividing(monkeypatch):
    from gi_pathtracer.integrators.roulette import RussianRoulette

    def no_division(self, p_continue):  # survivors not boosted: as if p were 1
        return np.ones_like(p_continue)

    monkeypatch.setattr(RussianRoulette, "roulette_weight", no_division)
    assert failing("furnace_rr_rules")


def test_teeth_glass_radiance_scaling_swapped(monkeypatch):
    from gi_pathtracer.bsdfs import dielectric, glass, refraction

    wrong = lambda eta, exact: dielectric.radiance_scale(eta, not exact)  # noqa: E731
    monkeypatch.setattr(glass, "radiance_scale", wrong)
    monkeypatch.setattr(refraction, "radiance_scale", wrong)
    assert failing("glass_slab")


def test_teeth_microfacet_lambda_constant(monkeypatch):
    from gi_pathtracer.bsdfs import microfacet

    real = microfacet.smith_lambda
    monkeypatch.setattr(microfacet, "smith_lambda", lambda w, a, exact: real(w, a, not exact))
    assert failing("microfacet")


def test_teeth_correlated_streams(monkeypatch):
    from gi_pathtracer import sampling

    real = sampling.stream_key
    monkeypatch.setattr(sampling, "stream_key", lambda b, p, i=0: real(b, sampling.Purpose.BSDF, i))
    from gi_pathtracer.selftest import samplers

    monkeypatch.setattr(samplers, "stream_key", sampling.stream_key)
    assert failing("sampler_independence")


def test_selftest_command_line():
    r = subprocess.run(
        [sys.executable, "-m", "gi_pathtracer.selftest", "-k", "point light"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "PASS point light" in r.stdout and "all 1 checks passed" in r.stdout
    listing = subprocess.run(
        [sys.executable, "-m", "gi_pathtracer.selftest", "--list"],
        capture_output=True,
        text=True,
        timeout=300,
    ).stdout
    assert len(listing.strip().splitlines()) == len(selftest.CHECKS)


def test_a_failing_check_fails_the_command(monkeypatch):
    lines = []
    from gi_pathtracer.selftest import registry
    from gi_pathtracer.stats import Result

    bad = registry.Check(
        "bad", "a bad row", "both", "nothing", lambda: [Result("x", np.ones(1) * 9, 1.0, 0, 0.01, 1)]
    )
    monkeypatch.setattr(selftest, "CHECKS", [bad])
    assert selftest.run(out=lines.append) is False
    assert lines[0].startswith("FAIL")


def test_teeth_sobol_points_not_uniform(monkeypatch):
    from gi_pathtracer import sobol

    real = sobol._to_float
    monkeypatch.setattr(sobol, "_to_float", lambda r: real(r) ** np.float32(1.02))  # a slight tilt
    assert failing("sobol_unbiased")
    assert failing("sobol_points")


def test_teeth_sobol_light_set_not_stratified(monkeypatch):
    """One vertex's -l samples drawn as one point each (the set's indices not strided): no
    longer nets, which the structure check sees (the estimate itself stays unbiased)."""
    from gi_pathtracer import sobol

    def unstrided(self, path_id, streams, dims):
        keys = np.asarray(streams, np.uint64)
        return self.uniform(np.repeat(path_id, keys.size), np.tile(keys, len(path_id)), dims)

    monkeypatch.setattr(sobol.SobolSampler, "uniform_samples", unstrided)
    assert failing("sobol_points")
