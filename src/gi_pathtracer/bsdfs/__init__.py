"""BSDFs over batches, one module per kind, dispatched through one table (`BSDFS`).

Every BSDF module has the same interface, over a `MaterialTable`, an (N,) array `m` of material
ids of that kind and local-frame directions (normal = +z, `wo` toward the viewer, `wi` toward
the light):

* ``f(materials, m, wo, wi, exact) -> (N, 3)`` -- the BSDF value;
* ``pdf(materials, m, wo, wi) -> (N,)`` -- the solid-angle density of `sample_f` producing wi;
* ``sample_f(materials, m, wo, u, exact) -> (wi, pdf, f)`` -- a sampled direction, from
  uniforms ``u`` (N, `SAMPLE_DIMS`);
* flags ``IS_DELTA`` (a Dirac-delta lobe: no direct lighting there), ``DIRECTION_INDEPENDENT``
  (f ignores wo and wi, so callers may pass None) and ``REFRACTIVE`` (the normal tells inside
  from outside, so the shading frame keeps it).

`exact` selects the --physical formulas where the course code approximates (Fresnel, Smith's
Lambda, radiance scaling across refractive interfaces). Delta BSDFs (mirror, refraction, glass)
return ``f / pdf`` pairs whose ratio is the sampled weight; their `f` and `pdf` for given
direction pairs are 0 (a delta is never hit by chance). The functions below split a batch by
kind and call each kind's module on its part; a batch of one kind (the common case) is passed
through whole, without gathers or scatters, and so is a batch of diffuse surfaces and emitters
(`_lambertian_only`: both draw CS184's cosine-weighted direction; physical mode's lamps are
emitter geometry, so most of its batches are such a mix).
"""

from __future__ import annotations

import numpy as np

from .. import kernels
from ..scene.model import BSDFKind, MaterialTable
from ..vec import take
from . import diffuse, emission, glass, microfacet, mirror, refraction

#: The BSDF module of each material kind.
BSDFS = {
    BSDFKind.DIFFUSE: diffuse,
    BSDFKind.EMISSION: emission,
    BSDFKind.MIRROR: mirror,
    BSDFKind.REFRACTION: refraction,
    BSDFKind.GLASS: glass,
    BSDFKind.MICROFACET: microfacet,
}

#: Uniform numbers `sample_f` uses per sample (direction, plus glass's reflect/refract choice).
SAMPLE_DIMS = 3


def _flag(name: str) -> np.ndarray:
    """A bool lookup table indexed by BSDFKind value."""
    table = np.zeros(max(BSDFS) + 1, bool)
    for kind, module in BSDFS.items():
        table[kind] = getattr(module, name)
    return table


_IS_DELTA = _flag("IS_DELTA")
_DIRECTION_INDEPENDENT = _flag("DIRECTION_INDEPENDENT")
_REFRACTIVE = _flag("REFRACTIVE")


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


#: The functions `_lambertian_only`'s batches stand for, as written (`kernels.unchanged`: a test
#: that replaces one to see the self-test catch it gets the split by kind).
_LAMBERTIAN = kernels.originals(
    *((module, name) for module in (diffuse, emission) for name in ("f", "pdf", "sample_f")),
    (diffuse, "cosine_hemisphere"),
    (emission, "cosine_hemisphere"),
)
_IS_LAMBERTIAN = np.zeros(max(BSDFS) + 1, bool)
_IS_LAMBERTIAN[[BSDFKind.DIFFUSE, BSDFKind.EMISSION]] = True


def _lambertian_only(materials: MaterialTable, mat: np.ndarray) -> bool:
    """Whether a batch of several kinds holds only diffuse surfaces and emitters. Their `sample_f`
    and `pdf` are the same cosine-weighted warp and density, and their `f` is diffuse's with an
    emitter's reflectance taken as 0 (`_lambertian_f`): each row gets the same bits as split by
    kind, without the split's gathers and scatters."""
    lambertian = _IS_LAMBERTIAN[materials.kind]
    if not lambertian.all():  # the scene's other kinds may be elsewhere: look at the batch's
        present = np.bincount(materials.kind[mat], minlength=_IS_LAMBERTIAN.size) > 0
        if np.any(present & ~_IS_LAMBERTIAN):
            return False
    return kernels.unchanged(_LAMBERTIAN)


def _lambertian_f(materials: MaterialTable, mat: np.ndarray, wo, wi, exact: bool) -> np.ndarray:
    """`f` of a `_lambertian_only` batch: diffuse's, zero on the emitters (emission's f)."""
    out = diffuse.f(materials, mat, wo, wi, exact)
    out[materials.kind[mat] == BSDFKind.EMISSION] = 0
    return out


def _part(a: np.ndarray | None, idx) -> np.ndarray | None:
    return None if a is None else a[idx]


def f(
    materials: MaterialTable,
    mat: np.ndarray,
    wo: np.ndarray | None,
    wi: np.ndarray | None,
    exact: bool = False,
) -> np.ndarray:
    """(N, 3) BSDF values f(wo, wi); wo, wi may be None if `direction_independent`."""
    kind = _single_kind(materials, mat)
    if kind is not None:
        return BSDFS[kind].f(materials, mat, wo, wi, exact)
    if _lambertian_only(materials, mat):
        return _lambertian_f(materials, mat, wo, wi, exact)
    out = np.zeros((mat.shape[0], 3), np.float32)
    for kind, idx in _groups(materials, mat):
        out[idx] = BSDFS[kind].f(materials, mat[idx], _part(wo, idx), _part(wi, idx), exact)
    return out


def pdf(materials: MaterialTable, mat: np.ndarray, wo: np.ndarray, wi: np.ndarray) -> np.ndarray:
    """(N,) solid-angle pdf with which `sample_f` would produce wi (0 for deltas)."""
    kind = _single_kind(materials, mat)
    if kind is not None:
        return BSDFS[kind].pdf(materials, mat, wo, wi)
    if _lambertian_only(materials, mat):
        return diffuse.pdf(materials, mat, wo, wi)  # emission's is the same density
    out = np.zeros(mat.shape[0], np.float32)
    for kind, idx in _groups(materials, mat):
        out[idx] = BSDFS[kind].pdf(materials, mat[idx], wo[idx], wi[idx])
    return out


def sample_f(materials: MaterialTable, mat: np.ndarray, wo: np.ndarray, u: np.ndarray, exact: bool = False):
    """Sample `wi` for each (material, wo) with uniforms u (N, SAMPLE_DIMS); returns (wi, pdf, f).

    For delta BSDFs pdf is the discrete probability of the chosen lobe (1 for a mirror) and f
    carries the matching ``1 / |cos(wi)|`` so that ``f |cos| / pdf`` is the sample's weight.
    """
    kind = _single_kind(materials, mat)
    if kind is not None:
        return BSDFS[kind].sample_f(materials, mat, wo, u, exact)
    if _lambertian_only(materials, mat):
        wi, p, _ = diffuse.sample_f(materials, mat, wo, u, exact)  # emission's is the same warp
        return wi, p, _lambertian_f(materials, mat, wo, wi, exact)
    n = mat.shape[0]
    wi = np.zeros((n, 3), np.float32)
    p = np.zeros(n, np.float32)
    val = np.zeros((n, 3), np.float32)
    for kind, idx in _groups(materials, mat):
        wi[idx], p[idx], val[idx] = BSDFS[kind].sample_f(materials, mat[idx], wo[idx], u[idx], exact)
    return wi, p, val


def is_delta(materials: MaterialTable, mat: np.ndarray) -> np.ndarray:
    """(N,) bool: Dirac-delta BSDFs (mirror, refraction, glass): no direct lighting there."""
    return _IS_DELTA[materials.kind[mat]]


def is_refractive(materials: MaterialTable, mat: np.ndarray) -> np.ndarray:
    """(N,) bool: dielectrics (refraction, glass), whose normal tells inside from outside."""
    return _REFRACTIVE[materials.kind[mat]]


def direction_independent(materials: MaterialTable, mat: np.ndarray) -> bool:
    """True if every material of the batch has an f that ignores wo and wi (diffuse, emission):
    `f` may then be called with ``wo = wi = None``."""
    return bool(np.all(_DIRECTION_INDEPENDENT[materials.kind])) or bool(
        np.all(_DIRECTION_INDEPENDENT[materials.kind[mat]])
    )


def Le(materials: MaterialTable, mat: np.ndarray, ng: np.ndarray, wo_world: np.ndarray) -> np.ndarray:
    """(N, 3) emitted radiance of the surfaces toward `wo_world` (zero for non-emitters)."""
    return emission.Le(take(materials.emission, mat), materials.two_sided_emission[mat], ng, wo_world)
