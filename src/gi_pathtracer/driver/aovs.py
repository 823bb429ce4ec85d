"""First-hit AOVs (arbitrary output variables): what the camera rays see first.

Per camera sample, at the first surface the ray hits:

* ``albedo`` (RGB, unitless): the BSDF's colour, `bsdf_albedo` below; 0 where the ray misses.
  Averaged over **all** of a pixel's samples, like the radiance (so it is premultiplied by
  coverage, the input Open Image Denoise expects).
* ``normal`` (XYZ, world space): the shading normal, facing the side the ray came from as
  stored (not flipped toward the camera). Averaged over the samples that **hit**, so an edge
  pixel's normal is the mean of unit vectors (shorter than 1 where they disagree); NaN where no
  sample hit.
* ``depth`` (scene units): the distance along the camera ray from its origin (the lens point)
  to the hit -- ray distance, not z-depth. Averaged over the samples that hit; +inf where none.
* ``coverage`` (0..1): the fraction of samples that hit geometry (alpha; EXR channel ``A``).
* ``spp``: samples taken per pixel (from the film, not traced).
* ``stderr`` (RGB, radiance units): the standard error of each pixel's mean radiance, from the
  spread of its 8 independent replicates (`gi_pathtracer.replicates`; right for both samplers;
  NaN below 8 samples). Asking for it renders the Sobol' sampler's replicate design, so the
  image differs from a run without it (equally unbiased, a little noisier).

The film keeps a coverage sum whenever ``normal`` or ``depth`` is asked for, to average them
over hits.
"""

from __future__ import annotations

import numpy as np

from ..checkpoint import AOV_CHANNELS, PER_HIT
from ..integrators import Context
from ..scene.model import BSDFKind, MaterialTable

__all__ = ["AOV_CHANNELS", "PER_HIT", "bsdf_albedo", "first_hit_aovs", "traced_aovs"]


def traced_aovs(requested) -> list[str]:
    """The per-sample sums a render keeps for the requested AOVs (coverage when a per-hit AOV
    needs it; ``spp`` comes from the film's counts)."""
    names = [a for a in requested if a not in ("spp", "stderr")]  # stderr: `replicates`
    if any(a in PER_HIT for a in names) and "coverage" not in names:
        names.append("coverage")
    return names


def bsdf_albedo(materials: MaterialTable) -> np.ndarray:
    """(M, 3) float32: each material's albedo AOV, the colour its BSDF tints light with.

    Diffuse and mirror: the reflectance. Microfacet conductor: its Fresnel reflectance at normal
    incidence, ``((eta - 1)^2 + k^2) / ((eta + 1)^2 + k^2)`` per channel. Refraction: the
    transmittance. Glass: the reflectance and transmittance weighted by the dielectric's Fresnel
    term at normal incidence, ``F0 = ((ior - 1) / (ior + 1))^2``. Emission: 0 (it reflects nothing).
    """
    m = materials
    kind = m.kind.astype(np.int64)[:, None]
    eta, k = m.eta.astype(np.float64), m.k.astype(np.float64)
    conductor = ((eta - 1) ** 2 + k**2) / np.maximum((eta + 1) ** 2 + k**2, 1e-12)
    f0 = (((m.ior - 1) / np.maximum(m.ior + 1, 1e-12)) ** 2)[:, None]
    glass = f0 * m.reflectance + (1 - f0) * m.transmittance
    out = np.where(kind == BSDFKind.MICROFACET, conductor, m.reflectance)
    out = np.where(kind == BSDFKind.REFRACTION, m.transmittance, out)
    out = np.where(kind == BSDFKind.GLASS, glass, out)
    out = np.where(kind == BSDFKind.EMISSION, 0.0, out)
    return out.astype(np.float32)


def first_hit_aovs(
    ctx: Context, o: np.ndarray, d: np.ndarray, names: list[str], hits=None
) -> dict[str, np.ndarray]:
    """Per-sample AOV values of the camera rays (o, d): misses give 0, which the film's
    averages turn into the documented background values. `hits` are the rays' intersections
    when the integrator already traced them (the wavefront's camera pass); otherwise they are
    traced here."""
    if hits is None:
        hits = ctx.accel.intersect(o, d, ctx.znear, ctx.zfar)
    out = {}
    if "albedo" in names:
        a = np.zeros((len(o), 3), np.float32)
        a[hits.hit] = bsdf_albedo(ctx.scene.materials)[hits.material[hits.hit]]
        out["albedo"] = a
    if "normal" in names:
        out["normal"] = np.where(hits.hit[:, None], hits.ns, 0).astype(np.float32)
    if "depth" in names:
        out["depth"] = np.where(hits.hit, hits.t, 0).astype(np.float32)[:, None]
    if "coverage" in names:
        out["coverage"] = hits.hit.astype(np.float32)[:, None]
    return out
