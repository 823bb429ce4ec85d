"""What both integrators share: the render context, shading frames and Russian roulette.

The recursive and the wavefront integrator call the same BSDF, light, sampling and intersection
code; they differ only in how they walk the paths (one at a time, or all at once).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import bsdfs
from ..accel import Accel, Hits
from ..lights import LightSet
from ..modes import Mode
from ..sampling import Frame, Sampler, illum
from ..scene.model import Scene
from ..sobol import SobolSampler
from ..vec import dot, scale, take


@dataclass
class Context:
    """Everything an integrator needs, built once per render (`make_context`)."""

    scene: Scene  # as the mode renders it
    accel: Accel
    lights: LightSet
    mode: Mode
    sampler: Sampler  # or a sobol.SobolSampler: the same interface
    max_ray_depth: int = 1  # -m
    ns_area_light: int = 1  # -l
    direct_hemisphere_sample: bool = False  # -H
    accumulate_bounces: bool = True  # -o
    rr: float | str = 0.7  # continuation probability, "auto" or "cs184"
    mis: bool = False  # multiple importance sampling of light and BSDF samples (physical mode)
    forced_first_bounce: bool = True  # CS184 always traces the camera hit's bounce when m > 1
    znear: float = 0.0
    zfar: float = np.inf


#: The ``--sampler`` choices: both draw numbers by (path id, stream key), through one interface.
SAMPLERS = {"independent": Sampler, "sobol": SobolSampler}


def check_sampler(name: str) -> str:
    """`name` if it is one of `SAMPLERS`; a ValueError naming the choices otherwise."""
    if name not in SAMPLERS:
        raise ValueError(f"sampler must be one of {', '.join(SAMPLERS)}, got {name!r}")
    return name


def make_context(
    scene: Scene, mode: Mode, seed: int = 0, sampler: str = "independent", replicates: int = 0, **settings
) -> Context:
    """Prepare `scene` for `mode` and build the acceleration structure, light set and sampler.

    The sampler defaults to the independent one: callers that treat paths as independent samples
    (the self-test, the notebooks' path samples) rely on it; renders pass their settings' sampler.
    `replicates` > 1 gives the Sobol' sampler independent replicates per pixel (`SobolSampler`).
    """
    prepared = mode.prepare_scene(scene)
    return Context(
        prepared,
        Accel(prepared),
        LightSet(prepared, mode),
        mode,
        SobolSampler(seed, replicates) if check_sampler(sampler) == "sobol" else Sampler(seed),
        **settings,
    )


def shading_frame(hits: Hits, d: np.ndarray, mode: Mode, materials) -> tuple[Frame, np.ndarray, np.ndarray]:
    """Local shading frames at hits of rays with directions `d`.

    Returns (frame, wo_local, ng) where `wo = -d` in the frame. CS184 uses the interpolated
    shading normal as is, even when the ray arrives from behind (spec 1.5); physical mode turns
    the frame to the side the ray came from. `ng` is only used to push new rays off the surface,
    which works with either orientation.
    """
    n, ng = hits.ns, hits.ng
    wo_world = -d
    if mode.flip_normals_to_wo:
        # Turn by the shading normal: triangle winding (hence ng) is arbitrary in the course
        # files -- the CB walls are wound outward and only CS184's normal rule turns them inward.
        # Dielectrics keep their normal: it tells inside from outside.
        back = (dot(n, wo_world) < 0) & ~bsdfs.is_refractive(materials, hits.material)
        n = scale(n, np.where(back, np.float32(-1), np.float32(1)))
    frame = Frame(n)
    return frame, frame.to_local(wo_world), ng


@dataclass
class ShadingPoint:
    """What shading needs at the hits of a batch: the hit, its local frame, ``wo`` in that frame,
    the geometric normal (to push new rays off the surface), and the names of the paths' random
    streams (path id and bounce)."""

    isect: Hits
    frame: Frame
    wo: np.ndarray  # (K, 3) local direction toward the viewer (-d in the frame)
    ng: np.ndarray  # (K, 3) world geometric normal
    path_id: np.ndarray  # (K,) uint64
    bounce: int  # vertices before this one on the path (0: the camera ray's hit)

    def __len__(self) -> int:
        return len(self.isect)

    def take(self, idx: np.ndarray) -> ShadingPoint:
        """The shading points `idx` (an index array or mask)."""
        return ShadingPoint(
            self.isect.take(idx),
            self.frame.take(idx),
            take(self.wo, idx),
            take(self.ng, idx),
            self.path_id[idx],
            self.bounce,
        )


def shading_point(
    hits: Hits, d: np.ndarray, mode: Mode, materials, path_id: np.ndarray, bounce: int
) -> ShadingPoint:
    """The `ShadingPoint` of hits of rays with directions `d` (see `shading_frame`)."""
    frame, wo, ng = shading_frame(hits, d, mode, materials)
    return ShadingPoint(hits, frame, wo, ng, path_id, bounce)


def zero_bounce_radiance(ctx: Context, hits: Hits, d: np.ndarray) -> np.ndarray:
    """Light emitted by the hit surfaces toward the viewer (spec 5.3): ``Le(p, -d)``."""
    return bsdfs.Le(ctx.scene.materials, hits.material, hits.ng, -d)


def continuation_probability(
    rule: float | str, f: np.ndarray, weight: np.ndarray, throughput: np.ndarray
) -> np.ndarray:
    """Russian-roulette continuation probability of each path (any rule is unbiased, since the
    surviving paths are divided by it).

    * a number p: constant p (the handout suggests 0.6-0.7; default 0.7);
    * ``"cs184"``: the course reference's ``clamp(10 illum(f), 0, 1)`` (spec 5.5);
    * ``"auto"``: throughput based, ``min(1, max channel of throughput x f cos / pdf)``: paths
      that carry little keep going rarely, but their survivors are not boosted above ~1.
    """
    n = f.shape[0]
    if rule == "cs184":
        return np.clip(10 * illum(f), 0, 1).astype(np.float32)
    if rule == "auto":
        return np.minimum(1, np.max(throughput * weight, axis=1)).astype(np.float32)
    return np.full(n, float(rule), np.float32)


def power_heuristic(n_f: int, pdf_f: np.ndarray, n_g: int, pdf_g: np.ndarray) -> np.ndarray:
    """Veach's power heuristic (beta = 2) weight of strategy f against g, with sample counts."""
    a = (n_f * pdf_f.astype(np.float64)) ** 2
    b = (n_g * pdf_g.astype(np.float64)) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(a + b > 0, a / (a + b), 0).astype(np.float32)


def check_rr(rule: float | str) -> float | str:
    """Validate an RR rule (see `continuation_probability`)."""
    if rule in ("auto", "cs184"):
        return rule
    try:
        p = float(rule)
    except (TypeError, ValueError):
        raise ValueError(f"--rr must be a probability in (0, 1], 'auto' or 'cs184', got {rule!r}") from None
    if not 0 < p <= 1:
        raise ValueError(f"--rr must be a probability in (0, 1], 'auto' or 'cs184', got {rule!r}")
    return p


def shadow_ray(ctx: Context, p: np.ndarray, ng: np.ndarray, wi: np.ndarray, dist: np.ndarray):
    """Shadow rays from surface points toward light samples at distance `dist` along `wi`.

    The origin is pushed off the surface (`Accel.spawn`). Toward a finite light sample x the ray
    is ``o + t (x - o)``, unnormalised, so x is at t = 1 and the ray stops `epsilon` short of it
    at ``t_max = 1 - epsilon / dist``; toward lights at infinity it is unbounded along wi.
    """
    o = ctx.accel.spawn(p, ng, wi)
    finite = np.isfinite(dist)
    eps = ctx.accel.epsilon
    if np.all(finite):  # every sample is a point (area, point, mesh lights): no masks
        t_max = (1 - eps / dist).astype(np.float32, copy=False)
        return (
            o,
            (p + scale(wi, dist.astype(np.float32, copy=False)) - o).astype(np.float32, copy=False),
            t_max,
        )
    with np.errstate(divide="ignore", invalid="ignore"):
        t_max = np.where(finite, 1 - eps / dist, np.inf).astype(np.float32)
    if not np.any(finite):
        return o, wi, t_max
    d = p + scale(wi, np.where(finite, dist, 0).astype(np.float32)) - o
    d[~finite] = wi[~finite]
    return o, d.astype(np.float32, copy=False), t_max
