"""BSDF sampling tests in the style of Mitsuba's and pbrt's: chi-square of sample against pdf,
white furnace, reciprocity, exact delta lobes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gi_pathtracer import bsdfs
from gi_pathtracer.bsdfs import dielectric
from gi_pathtracer.scene.model import BSDFKind, Material, MaterialTable

from support.chisquare import ChiSquareTest, SphericalDomain, assert_passes
from support.stats import assert_z, z_vs_value


def table(*materials: Material) -> MaterialTable:
    return MaterialTable.from_materials(list(materials))


def direction(theta_deg: float, phi_deg: float = 30.0) -> np.ndarray:
    t, p = math.radians(theta_deg), math.radians(phi_deg)
    return np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)], np.float32)


def bsdf_chi_square(
    mats: MaterialTable, wo: np.ndarray, n: int = 400_000, seed: int = 0, exact: bool = True, axis=(0, 0, 1)
):
    """The chi-square test of `sample_f` against `pdf` for the first material of `mats` seen from
    wo, on cells about `axis` (the lobe's centre gives the finest cells where the samples are)."""

    def sample(k):
        u = np.random.default_rng(seed).uniform(size=(k, 3)).astype(np.float32)
        wi, pdf, _ = bsdfs.sample_f(mats, np.zeros(k, np.int32), np.broadcast_to(wo, (k, 3)).copy(), u, exact)
        return wi, pdf > 0

    def pdf(dirs):
        m = np.zeros(len(dirs), np.int32)
        return bsdfs.pdf(mats, m, np.broadcast_to(wo, dirs.shape).copy(), dirs)

    return ChiSquareTest(SphericalDomain(40, 80, axis=axis), sample, pdf, n_samples=n)


DIFFUSE = Material("d", BSDFKind.DIFFUSE, reflectance=(0.8, 0.8, 0.8))


def microfacet(alpha: float, eta=(0.2, 0.9, 1.1), k=(3.9, 2.4, 2.2)) -> Material:
    return Material("m", BSDFKind.MICROFACET, reflectance=(0, 0, 0), alpha=alpha, eta=eta, k=k)


@pytest.mark.parametrize("theta", [0.0, 30.0, 60.0, 85.0])
def test_chi_square_diffuse(theta):
    assert_passes(bsdf_chi_square(table(DIFFUSE), direction(theta)), f"diffuse, theta {theta}")


@pytest.mark.parametrize("alpha", [0.05, 0.25, 0.6])
@pytest.mark.parametrize("theta", [10.0, 45.0, 75.0])
def test_chi_square_microfacet(alpha, theta):
    wo = direction(theta)
    mirror = wo * np.float32([-1, -1, 1])  # the lobe's centre
    test = bsdf_chi_square(table(microfacet(alpha)), wo, seed=int(alpha * 100 + theta), axis=mirror)
    assert_passes(test, f"microfacet alpha {alpha}, theta {theta}")


def test_chi_square_detects_a_wrong_pdf(monkeypatch):
    """The test has teeth: a pdf off by 10 % in one half of the hemisphere is rejected."""
    from gi_pathtracer.bsdfs import diffuse

    good = diffuse.pdf
    monkeypatch.setattr(
        diffuse,
        "pdf",
        lambda mats, m, wo, wi: good(mats, m, wo, wi) * np.where(wi[:, 0] > 0, 1.1, 0.9).astype(np.float32),
    )
    assert not bsdf_chi_square(table(DIFFUSE), direction(20.0)).run().passed()


def sample_weights(mat: Material, wo: np.ndarray, n: int, exact: bool, seed: int = 1):
    mats = table(mat)
    rng = np.random.default_rng(seed)
    w = np.broadcast_to(wo, (n, 3)).copy()
    wi, pdf, f = bsdfs.sample_f(
        mats, np.zeros(n, np.int32), w, rng.uniform(size=(n, 3)).astype(np.float32), exact
    )
    weight = np.where(pdf[:, None] > 0, f * (np.abs(wi[:, 2]) / np.where(pdf > 0, pdf, 1))[:, None], 0)
    return wi, pdf, weight


@pytest.mark.parametrize("exact", [False, True])
def test_white_furnace_diffuse_and_mirror(exact):
    for theta in (0.0, 40.0, 80.0):
        _, _, w = sample_weights(DIFFUSE, direction(theta), 1000, exact)
        np.testing.assert_allclose(w, 0.8, rtol=1e-5)
        wi, _, w = sample_weights(
            Material("mi", BSDFKind.MIRROR, reflectance=(1, 1, 1)), direction(theta), 10, exact
        )
        np.testing.assert_allclose(w, 1, rtol=1e-5)
        np.testing.assert_allclose(wi, np.broadcast_to(direction(theta) * [-1, -1, 1], wi.shape), atol=1e-6)


@pytest.mark.parametrize("alpha", [0.05, 0.25, 0.6])
def test_white_furnace_microfacet_never_gains_energy(alpha):
    """A perfect conductor (F = 1) reflects at most all the light: E[f cos / pdf] <= 1."""
    perfect = microfacet(alpha, eta=(0.0, 0.0, 0.0), k=(1e4, 1e4, 1e4))
    for theta in (0.0, 45.0, 80.0):
        _, _, w = sample_weights(perfect, direction(theta), 200_000, exact=True)
        m = w[:, 0].mean()
        se = w[:, 0].std(ddof=1) / math.sqrt(len(w))
        assert m <= 1 + 4 * se, f"albedo {m:.4f} +- {se:.4f} > 1 (alpha {alpha}, theta {theta})"
        assert m > 0.5  # and still reflects most of it (single scattering loses some at grazing angles)


@pytest.mark.parametrize("exact", [False, True])
@pytest.mark.parametrize("theta, inside", [(20.0, False), (70.0, False), (20.0, True), (60.0, True)])
def test_glass_lobes_are_exact_and_chosen_with_fresnel_probability(exact, theta, inside):
    ior = 1.5
    glass = Material("g", BSDFKind.GLASS, reflectance=(1, 1, 1), transmittance=(1, 1, 1), ior=ior)
    wo = direction(theta)
    if inside:
        wo = wo * np.float32([1, 1, -1])
    n = 1_500_000  # the lobe frequency detects a 2 % error of a Fresnel factor near 0.04
    wi, pdf, w = sample_weights(glass, wo, n, exact)
    t_wi, eta, tir = dielectric.refract(wo[None], np.array([ior], np.float32))
    reflected = np.all(np.abs(wi - wo * np.float32([-1, -1, 1])) < 1e-6, axis=1)
    refracted = np.all(np.abs(wi - t_wi[0]) < 1e-6, axis=1)
    assert np.all(reflected | refracted)
    F = float(
        dielectric.fresnel_dielectric(wo[None, 2], eta)[0]
        if exact
        else dielectric.schlick(wo[None, 2], np.float32([ior]))[0]
    )
    if tir[0]:
        F = 1.0
    # The reflect/refract choice is a Bernoulli(F): z-test of the observed frequency.
    if 0 < F < 1:
        assert_z(z_vs_value(reflected.astype(float), F), "glass lobe probability")
    if F == 1.0:
        assert reflected.all()
    np.testing.assert_allclose(w[reflected], 1, rtol=1e-5)  # lossless: each lobe carries its full weight
    scale = eta[0] ** 2 if exact else 1 / eta[0] ** 2  # radiance scaling across the interface
    np.testing.assert_allclose(w[refracted], scale, rtol=1e-5)


def test_exact_fresnel_known_values():
    eta = np.float32([1 / 1.5])
    assert dielectric.fresnel_dielectric(np.float32([1.0]), eta)[0] == pytest.approx(0.04, abs=1e-6)
    assert dielectric.fresnel_dielectric(np.float32([0.0]), eta)[0] == pytest.approx(1.0, abs=1e-6)
    # Total internal reflection from inside beyond the critical angle asin(1/1.5) = 41.8 deg
    inside = np.float32([1.5])
    assert dielectric.fresnel_dielectric(np.float32([math.cos(math.radians(45))]), inside)[0] == 1.0
    assert dielectric.fresnel_dielectric(np.float32([math.cos(math.radians(40))]), inside)[0] < 1.0


def test_microfacet_reciprocity_in_physical_mode():
    rng = np.random.default_rng(3)
    n = 5000
    a = rng.normal(size=(n, 3))
    b = rng.normal(size=(n, 3))
    a[:, 2], b[:, 2] = np.abs(a[:, 2]), np.abs(b[:, 2])
    a = (a / np.linalg.norm(a, axis=1, keepdims=True)).astype(np.float32)
    b = (b / np.linalg.norm(b, axis=1, keepdims=True)).astype(np.float32)
    mats = table(microfacet(0.3))
    mat = np.zeros(n, np.int32)
    np.testing.assert_allclose(
        bsdfs.f(mats, mat, a, b, exact=True), bsdfs.f(mats, mat, b, a, exact=True), rtol=2e-4, atol=1e-6
    )
    # CS184's Fresnel at the angle of wi to the macro normal is not reciprocal (a documented quirk).
    assert not np.allclose(
        bsdfs.f(mats, mat, a, b, exact=False), bsdfs.f(mats, mat, b, a, exact=False), rtol=1e-3
    )
    # Diffuse is reciprocal by construction.
    d = table(DIFFUSE)
    np.testing.assert_array_equal(bsdfs.f(d, mat, a, b), bsdfs.f(d, mat, b, a))


def test_a_batch_of_diffuse_surfaces_and_emitters_is_the_split_by_kind(monkeypatch):
    """`bsdfs.sample_f`, `f` and `pdf` on a batch that mixes diffuse surfaces and emitters (physical
    mode's lamps) run both kinds at once (`_lambertian_only`): the same bits as each kind's own
    module on its rows, an emitter's f exactly 0."""
    mats = table(
        Material("red", reflectance=(0.6, 0.1, 0.1)),
        Material("lamp", kind=BSDFKind.EMISSION, reflectance=(0.5, 0.5, 0.5), emission=(4, 4, 4)),
        Material("white", reflectance=(0.7, 0.7, 0.7)),
    )
    rng = np.random.default_rng(2)
    k = 3000
    mat = rng.integers(0, 3, k).astype(np.int32)
    wo = np.broadcast_to(direction(30), (k, 3)).copy()
    u = rng.random((k, bsdfs.SAMPLE_DIMS)).astype(np.float32)
    wi, pdf, f = bsdfs.sample_f(mats, mat, wo, u)
    assert bsdfs._lambertian_only(mats, mat)
    for kind in (BSDFKind.DIFFUSE, BSDFKind.EMISSION):
        rows = np.nonzero(mats.kind[mat] == kind)[0]
        w_k, p_k, f_k = bsdfs.BSDFS[kind].sample_f(mats, mat[rows], wo[rows], u[rows])
        for a, b in ((wi[rows], w_k), (pdf[rows], p_k), (f[rows], f_k)):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(
            bsdfs.f(mats, mat, wo, wi)[rows], bsdfs.BSDFS[kind].f(mats, mat[rows], wo[rows], wi[rows])
        )
        np.testing.assert_array_equal(
            bsdfs.pdf(mats, mat, wo, wi)[rows], bsdfs.BSDFS[kind].pdf(mats, mat[rows], wo[rows], wi[rows])
        )
    assert np.all(f[mats.kind[mat] == BSDFKind.EMISSION] == 0) and np.all(f[mat != 1] > 0)
    # another kind in the batch, or a replaced diffuse function, splits it by kind again
    mixed = table(Material("red", reflectance=(0.6, 0.1, 0.1)), Material("mirror", kind=BSDFKind.MIRROR))
    assert bsdfs._lambertian_only(mixed, np.zeros(5, np.int32))
    assert not bsdfs._lambertian_only(mixed, np.array([0, 1, 0], np.int32))
    from gi_pathtracer.bsdfs import diffuse

    monkeypatch.setattr(diffuse, "f", lambda *a: None)
    assert not bsdfs._lambertian_only(mats, mat)
