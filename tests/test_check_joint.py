"""gi-check's joint fit of several mistakes (`check.joint.diagnose`) on synthetic block changes:
no render, so each rule is tested on the case it is for, with the noise known."""

from __future__ import annotations

import numpy as np
import pytest

from gi_pathtracer.check import describe
from gi_pathtracer.check.combine import combined
from gi_pathtracer.check.compare import Comparison, Residual
from gi_pathtracer.check.joint import SCALE_NAME, diagnose
from gi_pathtracer.check.mistakes import BY_NAME

NB = 600
SE = 1e-3  # each block's standard error, student and catalogue alike


def comparison(r: np.ndarray, ref: np.ndarray) -> Comparison:
    blocks = [Residual(64, float(x), SE, 0.5, 0.0) for x in r]
    return Comparison(
        8, (20, 30), blocks, [], np.zeros((20, 30), int), 1e-6, 0.0, r, np.full(NB, SE * SE), ref
    )


@pytest.fixture
def rng():
    return np.random.default_rng(27)


def noisy(rng, d: np.ndarray) -> np.ndarray:
    return d + rng.normal(0, SE, NB)


def catalogue_of(**deltas):
    """name -> (the catalogue's Mistake of that name, its block change, the change's variance)."""
    return {
        n.replace("_", "-"): (BY_NAME[n.replace("_", "-")], d, np.full(NB, SE * SE))
        for n, d in deltas.items()
    }


def summed(catalogue):
    """A `combine` that makes a set as the sum of its members' changes (the catalogue's sizes)."""

    def combine(names):
        m = combined([BY_NAME[n] for n in names])
        return None if m is None else (m, sum(catalogue[n][1] for n in names), np.full(NB, SE * SE))

    return combine


def pair_made_at_once(rng, catalogue, pair, made):
    """A `combine` that makes the set `pair` (names, sorted) as the change `made` (with fresh
    noise: one more catalogue render) and any other set as the sum of its members' changes."""

    def combine(names):
        m = combined([BY_NAME[n] for n in names])
        if m is None:
            return None
        delta = noisy(rng, made) if tuple(sorted(names)) == pair else sum(catalogue[n][1] for n in names)
        return m, delta, np.full(NB, SE * SE)

    return combine


def test_changes_that_cancel_are_no_explanation(rng):
    """A huge change (all direct light gone) and a uniform scale of +1 cancel to the student's
    small, shaped change: two big slips do not cancel by chance, so that pair is not named."""
    ref = rng.uniform(0.1, 0.5, NB)
    small = np.where(np.arange(NB) < NB // 2, -0.01, 0.0)  # the student's: half the image 1 % darker
    cat = catalogue_of(shadow_ray_unbounded=noisy(rng, -ref + small))
    d = diagnose(comparison(noisy(rng, small), ref), cat, summed(cat))
    assert "shadow-ray-unbounded" not in {n.name for n in d.named} or not d.fits


def test_a_member_of_a_set_is_fitted_at_its_own_size(rng):
    """A stray factor on direct light is free to take the student's size inside a set made at
    once: the set rendered at the catalogue's size, moved by the member's own change."""
    ref = rng.uniform(0.1, 0.5, NB)
    direct = -0.5 * ref * rng.uniform(0.5, 1.0, NB)  # the catalogue's factor 0.5 on direct light
    shaped = np.where(np.arange(NB) % 3 == 0, -0.2 * ref, 0.0)
    cat = catalogue_of(direct_scaled=noisy(rng, direct), direct_only=noisy(rng, shaped))
    r = noisy(rng, 1.6 * direct + shaped)  # the student's factor is 1 - 1.6 / 2 = 0.2
    d = diagnose(comparison(r, ref), cat, summed(cat))
    assert d.fits and sorted(n.name for n in d.named) == ["direct-only", "direct-scaled"]
    assert next(n.size for n in d.named if n.name == "direct-scaled") == pytest.approx(1.6, abs=0.05)


def test_a_member_that_changes_nothing_in_the_set_is_not_named(rng):
    """Beside `direct-only` no bounce is traced, so a roulette slip changes nothing: made at once,
    the pair is direct-only's image. Its members' changes alone add up to the student's image
    (direct-only's and half the roulette slip's), but the pair is no explanation."""
    ref = rng.uniform(0.1, 0.5, NB)
    i = np.arange(NB)
    shaped = np.where(i % 3 == 0, -0.2 * ref, 0.0)  # direct-only's change
    roulette = np.where(i % 2 == 0, -0.1 * ref, -0.02 * ref)  # roulette-not-divided's, alone
    cat = catalogue_of(direct_only=noisy(rng, shaped), roulette_not_divided=noisy(rng, roulette))
    pair = ("direct-only", "roulette-not-divided")

    def combine(names):  # made at once, the pair is direct-only's image (its random numbers too)
        if tuple(sorted(names)) == pair:
            return combined([BY_NAME[n] for n in names]), cat["direct-only"][1], np.full(NB, SE * SE)
        return summed(cat)(names)

    d = diagnose(comparison(noisy(rng, shaped + 0.5 * roulette), ref), cat, combine)
    assert "roulette-not-divided" not in {n.name for n in d.named}, [n.name for n in d.named]


def test_two_versions_of_one_line_are_never_one_build():
    """f = albedo and f = albedo / (2 pi) are one wrong normalisation: no set holds both."""
    assert combined([BY_NAME["diffuse-without-pi"], BY_NAME["diffuse-over-two-pi"]]) is None
    assert combined([BY_NAME["diffuse-without-pi"], BY_NAME["direct-scaled"]]) is not None


def test_another_set_as_good_is_named_beside_the_set(rng):
    """Two pairs, no member shared, whose changes add to the same image within noise: the image
    cannot tell the sets apart, and the diagnosis says so (`alternative_sets`)."""
    ref = rng.uniform(0.1, 0.5, NB)
    i = np.arange(NB)
    a, b = np.where(i < 300, -0.05, 0.0) * ref, np.where(i >= 300, -0.02, 0.0) * ref
    c, e = np.where(i % 2 == 0, -0.05, -0.02) * ref, np.where(i % 2 == 0, 0.0, 0.0) * ref
    # c + e is a different image; f + g below is a + b split another way
    f, g = np.where(i < 300, -0.03, -0.02) * ref, np.where(i < 300, -0.02, 0.0) * ref
    cat = catalogue_of(
        cosine_twice=noisy(rng, a),
        one_bounce_extra=noisy(rng, b),
        no_cosine_direct=noisy(rng, f),
        bounce_max_t_stale=noisy(rng, g),
        no_light_pdf=noisy(rng, c + e),
    )
    d = diagnose(comparison(noisy(rng, a + b), ref), cat, summed(cat))
    first, other = {"cosine-twice", "one-bounce-extra"}, {"no-cosine-direct", "bounce-max-t-stale"}
    named = {n.name for n in d.named}
    assert d.fits and named in (first, other), named
    assert d.ambiguous and [set(s) for s in d.alternative_sets] == [other if named == first else first]
    assert SCALE_NAME not in named
    # in words: both sets, and no share of the difference claimed for the one named first
    words = describe(d, None)
    assert "%" not in words and all(f"'{n}'" in words for n in first | other), words


def test_a_pixel_that_never_converged_is_divided_by_one_more():
    """The loop counter's slip (Part 5): only pixels whose adaptive test never passed are divided
    by -s + 1; a pixel that stopped, or passed at its last sample, is right."""
    from types import SimpleNamespace

    from gi_pathtracer import RenderSettings
    from gi_pathtracer.check.pixel_loop import full_run_over_n_plus_1
    from gi_pathtracer.driver.result import RenderResult

    counts = np.array([[32, 64, 64]], np.int32)
    done = np.array([[True, True, False]])
    image = np.ones((1, 3, 3), np.float32)
    s = RenderSettings(spp=64, resolution=(3, 1)).validate()
    out = full_run_over_n_plus_1(RenderResult(image, counts, s, film=SimpleNamespace(converged=done)))
    assert out[0, :, 0].tolist() == pytest.approx([1.0, 1.0, 64 / 65])


def test_the_calibration_manifest_speaks_the_catalogues_names():
    """Every mistake the calibration set's manifest gives a build is a catalogue entry, and every
    image it lists (and only those) is in tests/data/calibration/images, with its rate image:
    benchmarks/check_real_builds.py scores against these names."""
    import json

    from support.paths import ROOT

    data = ROOT / "tests" / "data" / "calibration"
    entries = json.loads((data / "manifest.json").read_text())["images"]
    for e in entries:
        assert set(e["mistakes"]) | set(e.get("build_mistakes", [])) <= set(BY_NAME), e["image"]
    listed = {e["image"] for e in entries if (data / e["image"]).exists()}
    kept = {f"images/{p.name}" for p in (data / "images").glob("*.png") if not p.stem.endswith("_rate")}
    assert kept == listed and len(kept) >= 40
    assert all((data / e.replace(".png", "_rate.png")).exists() for e in kept)


def test_the_uniform_scale_takes_no_mistakes_place_among_the_nearest(rng):
    """Two slips that interact (their set, rendered, is not the sum of their changes): the pair is
    found by growing the best single with the `NEAREST` best mistakes. The uniform scale, second
    best on its own, is one of the candidates but not one of those mistakes: it must not push the
    eighth best mistake (here the partner) out of them."""
    ref = rng.uniform(0.1, 0.5, NB)
    shape = rng.choice([-0.02, 0.02], NB)
    shape -= ref * (shape @ ref) / (ref @ ref)  # what no scale of the image explains
    made = 0.3 * ref + shape  # the pair made at once
    decoys = ["normals-not-interpolated", "light-samples-over-n-plus-1", "no-light-pdf"]
    decoys += ["emission-every-bounce", "sensor-not-centred", "no-zero-bounce"]
    deltas = {"cosine-twice": 0.3 * ref, "pixel-samples-at-corner": -0.9 * ref}
    deltas |= {n: (0.25 - 0.01 * k) * ref for k, n in enumerate(decoys)}  # each worse than the last
    cat = {n: (BY_NAME[n], noisy(rng, d), np.full(NB, SE * SE)) for n, d in deltas.items()}
    pair = ("cosine-twice", "pixel-samples-at-corner")

    combine = pair_made_at_once(rng, cat, pair, made)
    d = diagnose(comparison(noisy(rng, made), ref), cat, combine)
    assert d.fits and tuple(sorted(n.name for n in d.named)) == pair


def test_the_best_set_is_grown_by_the_nearest_in_shape_whatever_their_size(rng, monkeypatch):
    """b06's bunny direct render: f = albedo (pi times too bright) with a stray factor 1/2 is
    1.57 times the direct light, less where the PNG clips. Alone, the pi slip (which clips far
    more) fits worse than eight mistakes of about the right size, and its change times the stray
    factor's (`screen`) misses the pair's clipping; but its shape is the nearest at any size, so
    the best set (the stray factor) is grown by it too (`NEAREST_SHAPE`), and the pair is found.
    Without that rule it is not: the test's teeth."""
    from gi_pathtracer.check import joint

    ref = rng.uniform(0.1, 0.5, NB)
    clip = rng.choice([-0.01, 0.01], NB)
    clip -= ref * (clip @ ref) / (ref @ ref)  # what no scale of the direct light explains
    made = 0.57 * ref - clip  # the pair made at once: 1.57 times direct light, less where it clips
    decoys = ["normals-not-interpolated", "light-samples-over-n-plus-1", "no-light-pdf", "cosine-twice"]
    decoys += ["emission-every-bounce", "sensor-not-centred", "no-zero-bounce", "pixel-samples-at-corner"]
    deltas = {"direct-scaled": -0.5 * ref, "diffuse-without-pi": (np.pi - 1) * ref - 5 * clip}
    deltas |= {n: (0.5 - 0.01 * k) * ref for k, n in enumerate(decoys)}  # each worse than the last
    cat = {n: (BY_NAME[n], noisy(rng, d), np.full(NB, SE * SE)) for n, d in deltas.items()}
    pair = ("diffuse-without-pi", "direct-scaled")

    # the pair made at once at the catalogue's stray factor, 1/2: pi / 2, the student's
    combine = pair_made_at_once(rng, cat, pair, made)

    student = comparison(noisy(rng, made), ref)
    d = diagnose(student, cat, combine)
    assert d.fits and tuple(sorted(n.name for n in d.named)) == pair
    monkeypatch.setattr(joint, "NEAREST_SHAPE", 0)
    d = diagnose(student, cat, combine)
    assert tuple(sorted(n.name for n in d.named)) != pair
