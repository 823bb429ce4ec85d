"""A reusable chi-square goodness-of-fit test of a direction sampler against its pdf.

Modelled on Mitsuba 3's ``ChiSquareTest`` and its domain adapters: a *domain* cuts the sphere of
directions into cells and integrates a pdf over them; the *test* draws many samples, histograms
them, compares the histogram with the integrated pdf and reports a p-value from the chi-square
distribution (``scipy.stats.chi2``). It serves every BSDF with a non-delta lobe, the light
samplers (area, emissive mesh, ambient sky) and the environment map.

Samples the sampler rejects (pdf 0, or a direction outside the domain's cap) form one more cell,
which expects ``N (1 - integral of the pdf over the cap)``: a sampler that loses mass, or a pdf
that does not integrate to what is sampled, fails too. Cells expecting fewer than 5 samples are
pooled (the chi-square approximation needs it).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: Significance of one chi-square test. About 25 run in the suite, so the family-wise false-alarm
#: rate is at most 1 - (1 - 1e-5)^25 = 2.5e-4 (Sidak); the fixed seeds make each test repeatable.
SIGNIFICANCE = 1e-5


def _frame(axis) -> np.ndarray:
    """(3, 3) rows x, y, z: an orthonormal frame whose z is `axis`."""
    z = np.asarray(axis, np.float64)
    z = z / np.linalg.norm(z)
    helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z])


class SphericalDomain:
    """Directions in a cap of half-angle `theta_max` around `axis` (the whole sphere by default),
    cut into `n_theta` x `n_phi` cells equal in (theta, phi) about that axis (fine at the pole,
    where lobes and small lights concentrate)."""

    def __init__(
        self, n_theta: int = 40, n_phi: int = 80, axis=(0, 0, 1), theta_max: float = math.pi
    ) -> None:
        self.n_theta, self.n_phi, self.theta_max = n_theta, n_phi, theta_max
        self.frame = _frame(axis)

    @property
    def n_cells(self) -> int:
        return self.n_theta * self.n_phi

    def cell(self, w: np.ndarray) -> np.ndarray:
        """Cell index of each direction, or -1 outside the cap."""
        local = np.asarray(w, np.float64) @ self.frame.T
        th = np.arccos(np.clip(local[:, 2], -1, 1))
        ph = np.mod(np.arctan2(local[:, 1], local[:, 0]), 2 * math.pi)
        i = np.minimum((th / self.theta_max * self.n_theta).astype(np.int64), self.n_theta - 1)
        j = np.minimum((ph / (2 * math.pi) * self.n_phi).astype(np.int64), self.n_phi - 1)
        return np.where(th <= self.theta_max, i * self.n_phi + j, -1)

    def quadrature(self, sub: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Midpoint rule with `sub` x `sub` points per cell: world directions, their solid-angle
        weights ``sin(theta) dtheta dphi``, and their cells."""
        dth = self.theta_max / (self.n_theta * sub)
        dph = 2 * math.pi / (self.n_phi * sub)
        ths = (np.arange(self.n_theta * sub) + 0.5) * dth
        phs = (np.arange(self.n_phi * sub) + 0.5) * dph
        TH, PH = np.meshgrid(ths, phs, indexing="ij")
        local = np.stack([np.sin(TH) * np.cos(PH), np.sin(TH) * np.sin(PH), np.cos(TH)], axis=-1).reshape(
            -1, 3
        )
        weight = (np.sin(TH) * dth * dph).ravel()
        cells = (np.arange(self.n_theta * sub) // sub)[:, None] * self.n_phi + (
            np.arange(self.n_phi * sub) // sub
        )[None, :]
        return local @ self.frame, weight, cells.ravel()


@dataclass
class ChiSquareResult:
    statistic: float
    dof: int
    p_value: float
    cells: int  # cells after pooling

    def passed(self, significance: float = SIGNIFICANCE) -> bool:
        return self.p_value >= significance

    def __str__(self) -> str:
        return f"chi2 = {self.statistic:.1f}, dof = {self.dof}, p = {self.p_value:.3g} ({self.cells} cells)"


class ChiSquareTest:
    """Chi-square test of `sample` (n -> (directions (n, 3), accepted (n,) bool)) against `pdf`
    (directions (m, 3) -> solid-angle densities (m,)) on `domain`.

    Parameters
    ----------
    domain : SphericalDomain
    sample : callable(n)
    pdf : callable(directions)
    n_samples : int
    sub : int
        Quadrature points per cell side for the expected counts (16 resolves a Beckmann lobe of
        alpha 0.05 at grazing angles; 8 does not).
    """

    def __init__(
        self,
        domain: SphericalDomain,
        sample: Callable[[int], tuple[np.ndarray, np.ndarray]],
        pdf: Callable[[np.ndarray], np.ndarray],
        n_samples: int = 400_000,
        sub: int = 16,
    ) -> None:
        self.domain, self.sample, self.pdf, self.n, self.sub = domain, sample, pdf, n_samples, sub

    def histogram(self) -> tuple[np.ndarray, np.ndarray]:
        """Observed and expected counts: the domain's cells, then the rejected/outside cell."""
        w, ok = self.sample(self.n)
        cell = np.where(ok, self.domain.cell(w), -1)
        inside = cell >= 0
        observed = np.bincount(cell[inside], minlength=self.domain.n_cells).astype(np.float64)
        dirs, weight, qcell = self.domain.quadrature(self.sub)
        p = np.asarray(self.pdf(dirs.astype(np.float32)), np.float64)
        expected = np.bincount(qcell, p * weight, minlength=self.domain.n_cells) * self.n
        observed = np.append(observed, (~inside).sum())
        expected = np.append(expected, max(self.n - expected.sum(), 0.0))
        return observed, expected

    def run(self) -> ChiSquareResult:
        o, e = self.histogram()
        small = e < 5  # pool every cell expecting fewer than 5 samples into one
        o = np.append(o[~small], o[small].sum())
        e = np.append(e[~small], e[small].sum())
        if e[-1] < 5:  # still too small: fold it into the smallest regular cell
            k = int(np.argmin(e[:-1]))
            o[k] += o[-1]
            e[k] += e[-1]
            o, e = o[:-1], e[:-1]
        if np.any((e == 0) & (o > 0)):
            return ChiSquareResult(math.inf, len(e) - 1, 0.0, len(e))  # samples where the pdf is 0
        assert len(e) > 20, f"too few usable cells ({len(e)}): the test would have no power"
        chi2 = float(((o - e) ** 2 / e).sum())
        dof = len(e) - 1
        return ChiSquareResult(chi2, dof, float(stats.chi2.sf(chi2, dof)), len(e))


def assert_passes(test: ChiSquareTest, what: str, significance: float = SIGNIFICANCE) -> ChiSquareResult:
    result = test.run()
    print(f"chi-square {what}: {result}")  # shown by pytest -rP; the suite's record of each test's p
    assert result.passed(significance), f"{what}: {result} < {significance}"
    return result
