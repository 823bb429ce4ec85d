"""gi-check: the code-space reader, the block statistics, correct renders pass, every catalogued
mistake is detected and named, bad input exits 2.

Student images are renders of our own estimator (or of a mistake's variant) with seeds and
roulette rules other than the reference's: the check must not care about the student's noise,
only about its expectation. The views are 120 x 90 renders of the whole Cornell box (the
course's 480 x 360 framing, so that the lamp is in view), one size for every test so that the
session's references and catalogues are rendered once and shared (the false-alarm rate and power
at 240 x 180 and 480 x 360 are measured by benchmarks/check_calibration.py).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy import stats as sps

import gi_pathtracer as gp
from gi_pathtracer.check import CATALOGUE, check
from gi_pathtracer.check.combine import showing
from gi_pathtracer.check.compare import CLIP, Residual, code_radiance, to_code_space
from gi_pathtracer.check.mistakes import BY_NAME, applicable, integrator_of, render_mistake
from gi_pathtracer.output import cs184_tonemap, write_image
from gi_pathtracer.teaching import course_view

from support.paths import SCENES, check_cache

SCENE = SCENES / "CBspheres_lambertian.dae"
SIZE = (120, 90)
# The student's settings: 64 spp; -l 2 so that the light sample count matters; -m 3 so that every
# depth mistake applies (the mistake tests render each part's mistakes at that part's depth).
STUDENT = dict(spp=64, light_samples=2, max_depth=3, resolution=SIZE)


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    """A cache folder of the session's own (`support.paths.check_cache`), never the user's."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(check_cache(tmp_path_factory)))


@pytest.fixture(scope="module")
def view(cbox):
    return course_view(cbox, *SIZE)


def student(scene, cam, seed, integrator="wavefront", png=True, mistake=None, **settings):
    """A student's image: our render (or one making `mistake`) with the student's seed and
    roulette constant 0.7, from independent samples as the course renderer draws them."""
    kw = {
        **STUDENT,
        "rr": 0.7,
        "camera": cam,
        "seed": seed,
        "threads": 2,
        "sampler": "independent",
        **settings,
    }
    if mistake is not None:
        img = render_mistake(scene, mistake, **kw)
    else:
        img = gp.render(scene, integrator=integrator, **kw).image
    return cs184_tonemap(img) if png else img


# -- the reader and the statistics -----------------------------------------------------------------
def test_code_radiance_is_the_tone_maps_inverse():
    codes = np.arange(256)
    assert np.array_equal(cs184_tonemap(code_radiance(codes)), codes)
    L = np.random.default_rng(0).uniform(0, 1.2, 10000)
    q = to_code_space(L)
    lo = (cs184_tonemap(L) / 255.0) ** 2.2 / np.sqrt(2)
    hi = ((cs184_tonemap(L) + 1) / 255.0) ** 2.2 / np.sqrt(2)
    inside = L < CLIP
    assert np.all((q[inside] >= lo[inside]) & (q[inside] <= hi[inside]))
    assert np.all(q[~inside] == CLIP)


def test_block_test_is_students_t():
    d = np.random.default_rng(1).normal(0.3, 1.0, 40)
    t = Residual.of(d)
    ref = sps.ttest_1samp(d, 0.0)
    assert t.p == pytest.approx(ref.pvalue, rel=1e-9)
    assert np.sign(t.z) == np.sign(ref.statistic)
    assert Residual.of(np.zeros(10)).p == 1.0  # identical pixels (a black background): no evidence
    assert Residual.of(np.full(10, -0.5)).p == 0.0  # identical but different (a lamp gone black)


def test_catalogue_has_descriptions_and_distinct_names():
    names = [m.name for m in CATALOGUE]
    assert len(names) == len(set(names)) >= 10
    assert all(len(m.description) > 20 for m in CATALOGUE)
    s = gp.RenderSettings(**STUDENT).validate()
    assert {m.name for m in applicable(s, 1)} >= {
        "no-cosine-direct",
        "light-samples-not-averaged",
        "roulette-not-divided",
        "one-bounce-short",
    }
    assert "hemisphere-pdf" not in {m.name for m in applicable(s, 1)}


# -- correct images pass ---------------------------------------------------------------------------
CORRECT = [
    dict(seed=201),
    dict(seed=202, rr=0.5),
    dict(seed=203, rr=1.0),  # no Russian roulette at all
    dict(seed=204, rr="auto"),
    dict(seed=205, adaptive=(1, 0.0), png=False),  # adaptive sampling off (-a 1 0), an EXR
    dict(seed=206, integrator="recursive", spp=4, resolution=(40, 30)),
]


FLAGS = ("spp", "resolution", "adaptive")  # what the student tells gi-check; the rest is their noise


@pytest.mark.parametrize("case", CORRECT, ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()))
def test_correct_images_pass(cbox, case):
    settings = {**STUDENT, **case}
    cam = course_view(cbox, *settings["resolution"])
    img = student(cbox, cam, **settings)
    res = check(img, cbox, camera=cam, **{**STUDENT, **{k: v for k, v in case.items() if k in FLAGS}})
    assert res.verdict == "match", res.summary()
    assert res.mistake is None and res.ranking == []


def test_a_uniform_two_percent_error_is_detected(cbox, view):
    img = student(cbox, view, 301, png=False) * np.float32(0.98)
    res = check(cs184_tonemap(img), cbox, camera=view, **STUDENT)
    assert res.verdict == "differs"
    assert any(r.relative < -0.01 and r.test.p < res.comparison.threshold_p for r in res.comparison.regions)


# -- every catalogued mistake is detected and named first --------------------------------------------
def _mistake_case(name, cbox):
    return showing(name, cbox, STUDENT)


#: The whole-assignment entries (Parts 1-2, and those of 3-5 added with them): tested small, below.
WHOLE_ASSIGNMENT = {
    "fov-without-tangent",
    "fov-axes-swapped",
    "sensor-not-centred",
    "pixel-samples-at-corner",
    "sphere-far-root",
    "normals-not-interpolated",
    "diffuse-without-pi",
    "diffuse-over-two-pi",
    "cosine-in-world-frame",
    "depth-unbounded",
    "bounce-ray-no-offset",
    "average-over-n-plus-1",
    "average-over-n-minus-1",
    "fov-half-tangent",
    "sphere-roots-behind-origin",
    "shadow-ray-unbounded",
    "direct-scaled",
    "roulette-divides-forced-bounce",
    "roulette-weight-multiplied",
    "indirect-weight-is-pdf",
    "full-run-over-n-plus-1",
    "ray-min-t-ignored",
    "camera-ray-traced-twice",
}


SMALL = SIZE  # the catalogue renders small here: CI stays short
#: Entries a 120 x 90 view cannot name (open gaps, measured by benchmarks/check_catalogue.py):
#: two swapped barycentric weights change a few pixels of a smooth sphere; light samples over
#: l + 1 at -l 2 look like a stray factor of 2/3 on direct light (`direct-scaled`).
NOT_NAMED_SMALL = {"barycentrics-swapped", "light-samples-over-n-plus-1"}


@pytest.fixture(scope="module")
def small_view(cbox):
    return course_view(cbox, *SMALL)


@pytest.mark.parametrize("name", sorted(m.name for m in CATALOGUE if m.name not in NOT_NAMED_SMALL))
def test_each_mistake_is_named_small(cbox, load, small_view, name):
    """Every catalogued mistake is detected and named by the joint fit at the settings of its part
    (alone, or beside the candidates the image cannot tell it from): three students (120 x 90,
    64 spp) for the whole-assignment entries, one for the rest. The normal-interpolation slips
    show only on a smooth mesh: the box with the mesh. The rate over ten students at 240 x 180 is
    a benchmark (benchmarks/check_catalogue.py), not a test."""
    if name in ("normals-not-interpolated", "barycentrics-swapped"):
        cbox = load("cbox_mesh.dae")
        small_view = course_view(cbox, *SMALL)
    scene, settings = _mistake_case(name, cbox)
    settings = {**settings, "resolution": SMALL}
    for seed in (121, 122, 123) if name in WHOLE_ASSIGNMENT else (121,):
        img = student(scene, small_view, seed, mistake=BY_NAME[name], **settings)
        res = check(img, scene, camera=small_view, **settings)
        # named, or named as one of candidates the image cannot tell apart ("X or equally well Y":
        # a stray factor 0.5 on direct light and a BSDF over 2 pi make the same -m 1 image)
        slots = [{n.name, *n.alternatives} for n in res.mistakes]
        assert res.verdict == "differs" and any(name in slot for slot in slots), (seed, res.summary())


@pytest.mark.slow
def test_two_mistakes_at_once_are_named_as_both(cbox, small_view):
    """A build with two slips (no cosine in direct lighting, and no recursion) is named as both:
    their variant classes made at once, not their changes added."""
    from gi_pathtracer.check import variants as V
    from gi_pathtracer.integrators import on_walk

    both = type("NoCosineDirectOnly", (V.NoCosineDirect, V.DirectOnly), {})
    settings = {**STUDENT, "resolution": SMALL}
    img = gp.render(
        cbox, integrator=on_walk(both), camera=small_view, seed=131, rr=0.7, sampler="independent", **settings
    ).image
    res = check(cs184_tonemap(img), cbox, camera=small_view, **settings)
    assert sorted(n.name for n in res.mistakes) == ["direct-only", "no-cosine-direct"], res.summary()
    assert "and" in res.summary().splitlines()[1]


def test_a_uniform_scale_is_its_own_model(cbox, small_view):
    """A render 0.9 times the reference's codes everywhere is a uniform scale of 0.9^2.2 in
    radiance, reported with its factor, not named as a mistake of fixed size."""
    settings = {**STUDENT, "resolution": SMALL}
    img = student(cbox, small_view, 141, **settings)
    img = np.clip(img.astype(np.float64) * 0.9, 0, 255).astype(np.uint8)
    res = check(img, cbox, camera=small_view, **settings)
    assert [n.name for n in res.mistakes] == ["uniform-scale"], res.summary()
    assert res.mistakes[0].size == pytest.approx(0.9**2.2, abs=0.02)


def test_a_uniform_scale_names_the_mistakes_that_are_one():
    """A uniform scale's alternatives are the catalogued changes that are a uniform scale of the
    image at a size they may take (at -m 1 a stray factor on direct light, a pixel average over
    n + 1): the image cannot tell them apart. Synthetic block changes, no render."""
    from gi_pathtracer.check.joint import Term, scales_alike

    rng = np.random.default_rng(3)
    ref = rng.uniform(0.1, 1.0, 600)
    var_r, var = np.full(600, 1e-6), np.full(600, 1e-6)
    noisy = lambda d: d + rng.normal(0, 1e-3, 600)  # noqa: E731
    free = Term("direct-scaled", BY_NAME["direct-scaled"], noisy(-0.5 * ref), var, (-8.0, 1.8))
    fixed = Term("average-over-n-plus-1", BY_NAME["average-over-n-plus-1"], noisy(-ref / 65), var, None)
    assert scales_alike(free, ref, -0.5, var_r) and scales_alike(free, ref, 0.3, var_r)
    assert scales_alike(fixed, ref, -1 / 65, var_r) and not scales_alike(fixed, ref, -0.1, var_r)
    shaped = Term("cosine-twice", BY_NAME["cosine-twice"], noisy(-0.3 * ref * ref), var, None)
    assert not scales_alike(shaped, ref, -0.2, var_r)  # not a uniform scale: never one


# -- the command line ---------------------------------------------------------------------------------
def gi_check(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "gi_pathtracer.check", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
    )


def cli_student(scene, seed: int, **settings):
    """A student's whole-frame render for the CLI tests: CS184's own -r 160 120 framing (a crop),
    -s 16 -m 3, adaptive on by default, the course renderer's independent samples."""
    kw = dict(resolution=(160, 120), spp=16, max_depth=3, seed=seed, sampler="independent")
    return gp.render(scene, **kw, **settings)


def test_cli_match_then_cached_with_report_and_json(tmp_path, cbox):
    img = cli_student(cbox, 7, light_samples=2, rr=0.6)
    gp.save(img, str(tmp_path / "student.png"))
    flags = ["-t", 8, "-s", 16, "-l", 2, "-m", 3, "-r", 160, 120, "-f", "student.png"]
    r = gi_check(
        tmp_path / "student.png", *flags, "--json", tmp_path / "c.json", "--report", tmp_path / "r.png", SCENE
    )
    assert r.returncode == 0, r.stderr + r.stdout
    assert r.stdout.startswith("gi-check: match")
    data = json.loads((tmp_path / "c.json").read_text())
    assert data["verdict"] == "match" and data["mistake"] is None and data["input"] == "cs184-png"
    assert data["mistakes"] == [] and data["ambiguous"] is False
    assert {"z_max", "regions"} <= set(data)
    assert (tmp_path / "r.png").stat().st_size > 10000
    assert longest_blank_band(tmp_path / "r.png") <= 40  # the headline sits on the panels
    again = gi_check(tmp_path / "student.png", *flags, SCENE)
    assert again.returncode == 0 and "reference cached" in again.stdout


def test_the_docs_count_the_catalogue_as_it_is():
    """The README states the catalogue's size; the site's pages take it from the catalogue
    (a substitution of docs/conf.py), never as a number of their own."""
    import re

    from support.paths import ROOT

    assert f"which of {len(CATALOGUE)} common mistakes" in (ROOT / "README.md").read_text()
    for page in (ROOT / "docs").glob("*.md"):
        assert not re.search(r"\b\d+ (catalogued|common) mistakes", page.read_text()), page.name


def longest_blank_band(png) -> int:
    """The tallest run of all-white pixel rows between the report's first and last drawn rows."""
    import OpenImageIO as oiio

    white = (oiio.ImageBuf(str(png)).get_pixels(oiio.FLOAT)[..., :3] > 0.98).all(axis=(1, 2))
    inside = white[np.argmin(white) : len(white) - np.argmin(white[::-1])]
    runs = np.diff(np.flatnonzero(np.concatenate([[True], ~inside, [True]]))) - 1
    return int(runs.max())


def test_the_cache_key_follows_the_code_that_fills_it(cbox, monkeypatch):
    """A cached catalogue change is never reused by edited variants: the key hashes their source."""
    from gi_pathtracer.check import reference

    s = gp.RenderSettings(**STUDENT).validate()
    key = reference.cache_key(cbox, s)
    assert reference.cache_key(cbox, s) == key
    monkeypatch.setattr(reference, "code_fingerprint", lambda: "edited")
    assert reference.cache_key(cbox, s) != key


def test_report_titles_name_every_setting_that_changes_the_image():
    """Two reports of different settings never carry the same title (``-a`` included)."""
    from gi_pathtracer.check.report import settings_flags

    base = gp.RenderSettings(spp=64, light_samples=16, max_depth=5, resolution=(480, 360))
    titles = {
        settings_flags(base.__class__(**{**base.__dict__, **change}))
        for change in (
            {},
            {"adaptive": (64, 0.05)},
            {"adaptive": (32, 0.0)},
            {"hemisphere": True},
            {"accumulate": False},
            {"resolution": (240, 180)},
        )
    }
    assert len(titles) == 6 and "-a 32 0.05" in settings_flags(base)


def test_cli_differs_and_names_the_mistake(tmp_path, cbox, view):
    img = cli_student(cbox, 8, integrator=integrator_of(BY_NAME["direct-only"]))
    gp.save(img, str(tmp_path / "s.exr"))
    out = tmp_path / "c.json"
    r = gi_check(tmp_path / "s.exr", "-s", 16, "-m", 3, "-r", 160, 120, "--json", out, SCENE)
    assert r.returncode == 1, r.stderr + r.stdout
    assert r.stdout.startswith("gi-check: differs: too dark")
    assert "direct-only" in r.stdout
    data = json.loads(out.read_text())
    assert data["verdict"] == "differs" and data["mistake"]["name"] == "direct-only"
    assert data["input"] == "linear" and 0.8 <= data["mistake"]["fit"] <= 1.2


@pytest.mark.parametrize(
    "args, message",
    [
        (["missing.png", SCENE], "no such image"),
        (["{bad}", SCENE], "cannot read the image"),
        (["{png}", "-r", 100, 80, SCENE], "the image is 160x120, but the render is 100x80"),
        (["{png}", "-r", 160, 120, "-s", "x", SCENE], "-s must be an integer"),
        (["{png}", "-r", 160, 120, "-a", "4", "y", SCENE], "-a needs an integer batch"),
        (["{png}", "-r", 160, 120, "--report", "/no/such/dir/r.png", SCENE], "does not exist"),
        (["{png}", "-r", 160, 120, "{bad}"], "error"),
        (["{png}"], "the following arguments are required"),
    ],
)
def test_cli_bad_input_exits_2(tmp_path, args, message):
    png, bad = tmp_path / "s.png", tmp_path / "bad.png"
    write_image(str(png), np.zeros((120, 160, 3), np.float32))
    bad.write_bytes(b"not a png at all")
    args = [str(a).format(png=png, bad=bad) for a in args]
    r = gi_check(*args)
    assert r.returncode == 2, r.stdout + r.stderr
    assert r.stderr.startswith("gi-check: error:") and len(r.stderr.strip().splitlines()) == 1
    assert message in r.stderr
    assert "Traceback" not in r.stderr


def test_python_api_is_gp_check(cbox, view):
    img = student(cbox, view, 401, spp=8, png=False)
    res = gp.check(img, cbox, camera=view, **{**STUDENT, "spp": 8})
    assert res.matches and res.zmap.shape == res.comparison.shape
    assert res.as_dict()["verdict"] == "match"


def test_a_cell_rendered_with_p_is_checked_as_that_cell(cbox):
    region = (40, 30, 48, 36)  # -p X Y DX DY, Y from the bottom
    kw = dict(spp=16, light_samples=2, max_depth=2, resolution=(160, 120), region=region)
    cell = gp.render(cbox, seed=31, rr=0.6, sampler="independent", **kw).region_image
    assert cell.shape == (36, 48, 3)
    assert check(cs184_tonemap(cell), cbox, **kw).verdict == "match"
    wrong = render_mistake(cbox, BY_NAME["direct-only"], seed=32, **kw)
    assert check(cs184_tonemap(wrong), cbox, **kw).verdict == "differs"


def test_a_black_image_is_its_own_plain_answer(cbox, small_view):
    settings = {**STUDENT, "resolution": SMALL}
    res = check(np.zeros((SMALL[1], SMALL[0], 3), np.uint8), cbox, camera=small_view, **settings)
    assert res.verdict == "differs" and [n.name for n in res.mistakes] == ["black-image"]
    assert "no light reaches the camera" in res.summary()


def test_the_report_leaves_the_matplotlib_backend_alone(tmp_path, cbox):
    import matplotlib

    from gi_pathtracer.check.report import write_report

    img = cli_student(cbox, 7, light_samples=2, rr=0.6)
    result = check(img.image, cbox, spp=16, light_samples=2, max_depth=3, resolution=(160, 120))
    before = matplotlib.get_backend()
    matplotlib.use("svg")
    try:
        write_report(result, str(tmp_path / "r.png"))
        assert matplotlib.get_backend() == "svg" and (tmp_path / "r.png").stat().st_size > 10000
    finally:
        matplotlib.use(before)


def test_changes_of_one_shape_are_the_same_mistake_to_this_view():
    """`joint.same_shape`: b's block changes are a's times a size either may take, within noise."""
    from gi_pathtracer.check.joint import Term, same_shape

    rng = np.random.default_rng(5)
    shape, var = rng.uniform(0.1, 1.0, 400), np.full(400, 1e-4)
    noisy = lambda d: d + rng.normal(0, 1e-2, d.size)  # noqa: E731
    fixed_a, fixed_b = BY_NAME["one-bounce-short"], BY_NAME["depth-unbounded"]
    sized = BY_NAME["roulette-weight-multiplied"]  # sizes 0.25-4
    a = Term("a", fixed_a, noisy(shape), var, None)
    assert same_shape(a, Term("b", sized, noisy(0.6 * shape), var, sized.sizes))  # a size it can take
    assert not same_shape(a, Term("b", fixed_b, noisy(0.6 * shape), var, None))  # both fixed: 1 only
    assert not same_shape(a, Term("b", sized, noisy(0.1 * shape), var, sized.sizes))  # outside its range
    other = rng.uniform(0.1, 1.0, 400)
    assert not same_shape(a, Term("b", sized, noisy(other), var, sized.sizes))
