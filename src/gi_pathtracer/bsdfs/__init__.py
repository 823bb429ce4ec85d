"""BSDFs over batches with a material-id dispatch.

Every function takes a `MaterialTable`, an (N,) array of material ids and local-frame directions
(normal = +z, `wo` toward the viewer, `wi` toward the light), and works kind by kind on the subsets
of the batch that use each kind. One module per kind holds the math.
"""

from __future__ import annotations

import numpy as np

from ..scene.model import BSDFKind, MaterialTable
from . import diffuse, emission

#: Kinds the renderer can shade today. The loader keeps all CGL kinds in the material table.
SUPPORTED = (BSDFKind.DIFFUSE, BSDFKind.EMISSION)


def unsupported_kinds(materials: MaterialTable, used: np.ndarray) -> list[tuple[str, str]]:
    """(material name, kind name) of materials in `used` whose BSDF cannot be shaded yet."""
    out = []
    for m in np.unique(used):
        kind = BSDFKind(int(materials.kind[m]))
        if kind not in SUPPORTED:
            out.append((materials.names[m], kind.name.lower()))
    return out


#: Kinds whose f does not depend on the directions (so callers may skip local frames).
DIRECTION_INDEPENDENT = (BSDFKind.DIFFUSE, BSDFKind.EMISSION)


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


def direction_independent(materials: MaterialTable, mat: np.ndarray) -> bool:
    """True if every material of the batch has an f that ignores wo and wi (diffuse, emission):
    `f` may then be called with ``wo = wi = None``."""
    kinds = np.unique(materials.kind)
    return bool(np.all(np.isin(kinds, DIRECTION_INDEPENDENT))) or bool(
        np.all(np.isin(materials.kind[mat], DIRECTION_INDEPENDENT)))


def f(materials: MaterialTable, mat: np.ndarray, wo: np.ndarray | None, wi: np.ndarray | None) -> np.ndarray:
    """(N, 3) BSDF values f(wo, wi); wo, wi may be None if `direction_independent`."""
    out = np.zeros((mat.shape[0], 3), np.float32)
    for kind, idx in _groups(materials, mat):
        if kind == BSDFKind.DIFFUSE:
            out[idx] = diffuse.f(materials.reflectance[mat[idx]], None, None)
        elif kind == BSDFKind.EMISSION:
            out[idx] = 0
        else:
            raise NotImplementedError(f"BSDF kind {kind.name.lower()} is not supported yet")
    return out


def sample_f(materials: MaterialTable, mat: np.ndarray, wo: np.ndarray, u: np.ndarray):
    """Sample `wi` for each (material, wo) with uniforms u (N, 2); returns (wi, pdf, f)."""
    n = mat.shape[0]
    wi = np.zeros((n, 3), np.float32)
    pdf = np.zeros(n, np.float32)
    val = np.zeros((n, 3), np.float32)
    for kind, idx in _groups(materials, mat):
        if kind == BSDFKind.DIFFUSE:
            wi[idx], pdf[idx], val[idx] = diffuse.sample_f(materials.reflectance[mat[idx]], wo[idx], u[idx])
        elif kind == BSDFKind.EMISSION:
            wi[idx], pdf[idx], val[idx] = emission.sample_f(wo[idx], u[idx])
        else:
            raise NotImplementedError(f"BSDF kind {kind.name.lower()} is not supported yet")
    return wi, pdf, val


def is_delta(materials: MaterialTable, mat: np.ndarray) -> np.ndarray:
    """(N,) bool: Dirac-delta BSDFs (mirror, refraction, glass): no direct lighting there."""
    return materials.is_delta()[mat]


def Le(materials: MaterialTable, mat: np.ndarray, ng: np.ndarray, wo_world: np.ndarray) -> np.ndarray:
    """(N, 3) emitted radiance of the surfaces toward `wo_world` (zero for non-emitters)."""
    return emission.Le(materials.emission[mat], materials.two_sided_emission[mat], ng, wo_world)
