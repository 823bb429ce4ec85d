"""What both integrators share: the render context, shading points and frames, the MIS weight.

The recursive and the wavefront integrator call the same BSDF, light, sampling and intersection
code; they differ only in how they walk the paths (one at a time, or all at once).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from .. import bsdfs, kernels, sampling
from ..accel import Accel, Hits
from ..lights import LightSet
from ..modes import Mode
from ..sampling import Frame, Sampler
from ..scene.model import Scene
from ..sobol import SobolSampler
from ..textures import with_texels
from ..vec import dot, rows3, scale, take
from .roulette import roulette_rule


@dataclass
class Context:
    """Everything an integrator needs, built once per render (`make_context`).

    The estimator's settings carry their `RenderSettings` names (``max_depth`` is ``-m``,
    ``light_samples`` is ``-l``, ...; `driver.settings.ESTIMATOR_FIELDS` lists them)."""

    scene: Scene  # as the mode renders it
    accel: Accel
    lights: LightSet
    mode: Mode
    sampler: Sampler  # or a sobol.SobolSampler: the same interface
    max_depth: int = 1  # -m: bounces
    light_samples: int = 1  # -l (CS184's ns_area_light)
    hemisphere: bool = False  # -H (CS184's direct_hemisphere_sample)
    accumulate: bool = True  # -o
    rr: float | str = 0.7  # --rr: continuation probability, "auto" or "cs184"
    mis: bool = False  # --mis: multiple importance sampling of light and BSDF samples (physical mode)
    forced_first_bounce: bool = True  # CS184 always traces the camera hit's bounce when m > 1
    znear: float = 0.0
    zfar: float = np.inf

    def __post_init__(self) -> None:
        self.continuation = roulette_rule(self.rr)  # resolved once, not at every vertex

    def keeps(self, bounces: int) -> bool:
        """Whether light that has made `bounces` bounces counts toward the image (`keeps`)."""
        return keeps(self.accumulate, self.max_depth, bounces)


def keeps(accumulate: bool, max_depth: int, bounces: int) -> bool:
    """What ``-o`` keeps, the one rule: light that has made `bounces` bounces counts toward the
    image when accumulating (``-o 1``: all of it), else only if it made exactly ``max_depth``
    bounces (``-o 0``). Zero-bounce emission is ``keeps(..., 0)``; the direct light sampled at a
    path's vertex ``b`` (0: the camera ray's hit) is ``keeps(..., b + 1)``."""
    return accumulate or bounces == max_depth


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
    prepared, texels = with_texels(mode.prepare_scene(scene))  # a material per texel, if textured
    mode = mode.for_scene(scene)
    return Context(
        prepared,
        Accel(prepared, texels),
        LightSet(prepared, mode),
        mode,
        SobolSampler(seed, replicates) if check_sampler(sampler) == "sobol" else Sampler(seed),
        **settings,
    )


def shading_frame(hits: Hits, d: np.ndarray, mode: Mode, materials) -> tuple[Frame, np.ndarray, np.ndarray]:
    """Local shading frames at hits of rays with directions `d`.

    Returns (frame, wo_local, ng) where `wo = -d` in the frame. CS184 uses the interpolated
    shading normal as is, even when the ray arrives from behind (spec 1.5). With
    `Mode.geometric_sides` (physical mode, and cs184 mode outside the course's files) the
    geometric normal decides the side: `ng` is returned turned toward the viewer, and the
    shading normal is turned to that side too (dielectrics keep theirs: it tells inside from
    outside). `ng` pushes new rays off the surface (`Accel.spawn`, either orientation works) and
    tells which samples stay on the viewer's side (`on_viewer_side`).

    The compiled kernel `kernels.shading_frames` computes the same bits in one pass when it runs.
    """
    if _fuses_shading_frame(hits):
        return _shading_frame_kernel(hits, d, mode, materials)
    n, ng = hits.ns, hits.ng
    wo_world = -d
    if mode.geometric_sides:
        ng = scale(ng, np.where(dot(ng, wo_world) < 0, np.float32(-1), np.float32(1)))
        back = (dot(n, ng) < 0) & ~bsdfs.is_refractive(materials, hits.material)
        n = scale(n, np.where(back, np.float32(-1), np.float32(1)))
    frame = Frame(n)
    return frame, frame.to_local(wo_world), ng


def _fuses_shading_frame(hits: Hits) -> bool:
    """Whether `kernels.shading_frames` may run on these hits (float32 rows, the fused NumPy as
    written)."""
    return (
        hits.ns.ndim == hits.ng.ndim == 2
        and rows3(hits.ns, hits.ng)
        and kernels.unchanged(_SHADING_FRAME_FUSES)
    )


def _shading_frame_kernel(
    hits: Hits, d: np.ndarray, mode: Mode, materials
) -> tuple[Frame, np.ndarray, np.ndarray]:
    """`shading_frame` by `kernels.shading_frames`."""
    k = len(hits)
    frame = Frame.__new__(Frame)
    frame.x, frame.y, frame.z, wo = (np.empty((k, 3), np.float32) for _ in range(4))
    sides = bool(mode.geometric_sides)
    ng = np.empty((k, 3), np.float32) if sides else hits.ng
    refractive = bsdfs.is_refractive(materials, hits.material) if sides else np.zeros(1, bool)
    d = np.ascontiguousarray(d, np.float32)
    kernels.shading_frames(hits.ns, hits.ng, d, sides, refractive, frame.x, frame.y, frame.z, wo, ng)
    return frame, wo, ng


def on_viewer_side(
    ctx: Context,
    ng: np.ndarray,
    wi: np.ndarray,
    material: np.ndarray | None = None,
    frame: Frame | None = None,
) -> np.ndarray:
    """(K,) bool: may light arrive along directions `wi` (world, or local to `frame`) at points
    whose viewer-side geometric normals are `ng` (from `shading_frame`)? Not from below the
    geometric surface of a surface that does not transmit (`material`: the points' materials;
    None for light and hemisphere samples, which only non-delta, hence non-refractive, points
    draw). This is what keeps light out of closed surfaces whatever their shading normals.
    Always True when the mode lets the shading normal decide (the course's files in cs184 mode)."""
    if not ctx.mode.geometric_sides:
        return np.ones(len(wi), bool)
    side = dot(ng, wi if frame is None else frame.to_world(wi)) > 0
    if material is not None:
        side |= bsdfs.is_refractive(ctx.scene.materials, material)
    return side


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


def power_heuristic(n_f: int, pdf_f: np.ndarray, n_g: int, pdf_g: np.ndarray) -> np.ndarray:
    """Veach's power heuristic (beta = 2) weight of strategy f against g, with sample counts."""
    a = (n_f * pdf_f.astype(np.float64)) ** 2
    b = (n_g * pdf_g.astype(np.float64)) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(a + b > 0, a / (a + b), 0).astype(np.float32)


#: What `kernels.shading_frames` computes, as written here (`kernels.unchanged`).
_SHADING_FRAME_FUSES = kernels.originals(
    (sys.modules[__name__], "shading_frame"),
    (sys.modules[__name__], "dot"),
    (sys.modules[__name__], "scale"),
    (Frame, "__init__"),
    (Frame, "to_local"),
    (sampling, "normalize"),
)
