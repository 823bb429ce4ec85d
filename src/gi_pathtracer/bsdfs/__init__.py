"""BSDFs over batches with a material-id dispatch.

Every function takes a `MaterialTable`, an (N,) array of material ids and local-frame directions
(normal = +z, `wo` toward the viewer, `wi` toward the light), and works kind by kind on the subsets
of the batch that use each kind; one module per kind holds the math. `exact` selects the
--physical formulas where the course code approximates (Fresnel, Smith's Lambda, radiance
scaling across refractive interfaces).

Delta BSDFs (mirror, refraction, glass) return ``f / pdf`` pairs whose ratio is the sampled
weight; their `f` and `pdf` for given direction pairs are 0 (a delta is never hit by chance).
"""

from __future__ import annotations

import numpy as np

from ..scene.model import BSDFKind, MaterialTable
from ..vec import take
from . import dielectric, diffuse, emission, microfacet, mirror

#: Kinds whose f does not depend on the directions (so callers may skip local frames).
DIRECTION_INDEPENDENT = (BSDFKind.DIFFUSE, BSDFKind.EMISSION)

#: Uniform numbers `sample_f` uses per sample (direction, plus glass's reflect/refract choice).
SAMPLE_DIMS = 3


def _groups(materials: MaterialTable, mat: np.ndarray):
    """(kind, index) pairs covering the batch; a single-kind batch is one slice (no gathers)."""
    kinds = materials.kind[mat]
    if kinds.size == 0:
        return
    lo, hi = kinds.min(), kinds.max()
    if lo == hi:
        yield BSDFKind(int(lo)), slice(None)
        return
    for kind in np.unique(kinds):
        yield BSDFKind(int(kind)), np.nonzero(kinds == kind)[0]


def _single_kind(materials: MaterialTable, mat: np.ndarray) -> BSDFKind | None:
    """The kind of a batch whose materials are all of one kind (its results need no scatter into
    a blank batch), else None."""
    kinds = materials.kind[mat]
    if kinds.size == 0 or kinds.min() != kinds.max():
        return None
    return BSDFKind(int(kinds[0]))


def direction_independent(materials: MaterialTable, mat: np.ndarray) -> bool:
    """True if every material of the batch has an f that ignores wo and wi (diffuse, emission):
    `f` may then be called with ``wo = wi = None``."""
    kinds = np.unique(materials.kind)
    return bool(np.all(np.isin(kinds, DIRECTION_INDEPENDENT))) or bool(
        np.all(np.isin(materials.kind[mat], DIRECTION_INDEPENDENT)))


def f(materials: MaterialTable, mat: np.ndarray, wo: np.ndarray | None, wi: np.ndarray | None,
      exact: bool = False) -> np.ndarray:
    """(N, 3) BSDF values f(wo, wi); wo, wi may be None if `direction_independent`."""
    if _single_kind(materials, mat) == BSDFKind.DIFFUSE:
        return diffuse.f(take(materials.reflectance, mat), None, None)
    out = np.zeros((mat.shape[0], 3), np.float32)
    for kind, idx in _groups(materials, mat):
        m = mat[idx]
        if kind == BSDFKind.DIFFUSE:
            out[idx] = diffuse.f(take(materials.reflectance, m), None, None)
        elif kind == BSDFKind.MICROFACET:
            out[idx] = microfacet.f(materials.alpha[m], materials.eta[m],
                                    materials.k[m], wo[idx], wi[idx], exact)
        # emission and the deltas: 0
    return out


def pdf(materials: MaterialTable, mat: np.ndarray, wo: np.ndarray, wi: np.ndarray) -> np.ndarray:
    """(N,) solid-angle pdf with which `sample_f` would produce wi (0 for deltas)."""
    if _single_kind(materials, mat) in (BSDFKind.DIFFUSE, BSDFKind.EMISSION):
        return diffuse.pdf(wo, wi)
    out = np.zeros(mat.shape[0], np.float32)
    for kind, idx in _groups(materials, mat):
        if kind in (BSDFKind.DIFFUSE, BSDFKind.EMISSION):
            out[idx] = diffuse.pdf(wo[idx], wi[idx])
        elif kind == BSDFKind.MICROFACET:
            out[idx] = microfacet.pdf(materials.alpha[mat[idx]], wo[idx], wi[idx])
    return out


def sample_f(materials: MaterialTable, mat: np.ndarray, wo: np.ndarray, u: np.ndarray, exact: bool = False):
    """Sample `wi` for each (material, wo) with uniforms u (N, SAMPLE_DIMS); returns (wi, pdf, f).

    For delta BSDFs pdf is the discrete probability of the chosen lobe (1 for a mirror) and f
    carries the matching ``1 / |cos(wi)|`` so that ``f |cos| / pdf`` is the sample's weight.
    """
    n = mat.shape[0]
    if _single_kind(materials, mat) == BSDFKind.DIFFUSE:  # the common case
        return diffuse.sample_f(take(materials.reflectance, mat), wo, u[:, :2])
    wi = np.zeros((n, 3), np.float32)
    p = np.zeros(n, np.float32)
    val = np.zeros((n, 3), np.float32)
    for kind, idx in _groups(materials, mat):
        m = mat[idx]
        if kind == BSDFKind.DIFFUSE:
            wi[idx], p[idx], val[idx] = diffuse.sample_f(take(materials.reflectance, m), wo[idx], u[idx, :2])
        elif kind == BSDFKind.EMISSION:
            wi[idx], p[idx], val[idx] = emission.sample_f(wo[idx], u[idx, :2])
        elif kind == BSDFKind.MIRROR:
            wi[idx], p[idx], val[idx] = mirror.sample_f(materials.reflectance[m], wo[idx])
        elif kind == BSDFKind.REFRACTION:
            wi[idx], p[idx], val[idx] = dielectric.sample_refraction(materials.transmittance[m], materials.ior[m],
                                                                     wo[idx], exact)
        elif kind == BSDFKind.GLASS:
            wi[idx], p[idx], val[idx] = dielectric.sample_glass(materials.reflectance[m], materials.transmittance[m],
                                                                materials.ior[m], wo[idx], u[idx, 2], exact)
        elif kind == BSDFKind.MICROFACET:
            wi[idx], p[idx], val[idx] = microfacet.sample_f(materials.alpha[m], materials.eta[m], materials.k[m],
                                                            wo[idx], u[idx, :2], exact)
    return wi, p, val


def is_delta(materials: MaterialTable, mat: np.ndarray) -> np.ndarray:
    """(N,) bool: Dirac-delta BSDFs (mirror, refraction, glass): no direct lighting there."""
    return materials.is_delta()[mat]


def Le(materials: MaterialTable, mat: np.ndarray, ng: np.ndarray, wo_world: np.ndarray) -> np.ndarray:
    """(N, 3) emitted radiance of the surfaces toward `wo_world` (zero for non-emitters)."""
    return emission.Le(take(materials.emission, mat), materials.two_sided_emission[mat], ng, wo_world)
