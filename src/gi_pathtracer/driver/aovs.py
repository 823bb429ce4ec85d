"""First-hit AOVs (arbitrary output variables): what the camera rays see first.

Per sample: the hit material's diffuse reflectance (``albedo``), the shading normal (``normal``)
and the ray distance (``depth``); rays that miss everything give zeros. The film averages them
over a pixel's samples like the radiance.
"""

from __future__ import annotations

import numpy as np

from ..integrators import Context


def first_hit_aovs(ctx: Context, o: np.ndarray, d: np.ndarray, names: list[str]) -> dict[str, np.ndarray]:
    """Albedo (diffuse reflectance), shading normal and distance of the camera rays' first hits."""
    hits = ctx.accel.intersect(o, d, ctx.znear, ctx.zfar)
    out = {}
    if "albedo" in names:
        a = np.zeros((len(o), 3), np.float32)
        a[hits.hit] = ctx.scene.materials.reflectance[hits.material[hits.hit]]
        out["albedo"] = a
    if "normal" in names:
        out["normal"] = np.where(hits.hit[:, None], hits.ns, 0).astype(np.float32)
    if "depth" in names:
        out["depth"] = np.where(hits.hit, hits.t, 0).astype(np.float32)[:, None]
    return out
