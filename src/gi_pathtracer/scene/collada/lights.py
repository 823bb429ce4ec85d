"""Lights (section 2.4, with their CGL light types) and the camera (section 1.8)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

from ...errors import SceneError
from ..model import CameraInfo, Light, LightKind
from .parse import (
    LIGHT_TYPES,
    _cgl_technique,
    _child,
    _children,
    _Context,
    _float,
    _path,
    _rgb,
    _tag,
    _transform_points,
)

# --------------------------------------------------------------------------------------------
# lights (sections 1.9, 2.4) and cameras (1.8)


def _light(ctx: _Context, light_el: ET.Element, world: np.ndarray, node_name: str) -> None:
    lid = light_el.get("id", node_name)
    tech = _cgl_technique(light_el)
    if tech is None:
        tech = _child(light_el, "technique_common")
    if tech is None or not _children(tech):
        raise ctx.error(f"light '{lid}' has neither a CGL technique nor a <technique_common>")
    typ_el = _children(tech)[0]
    typ = _tag(typ_el)
    if typ not in LIGHT_TYPES:
        raise ctx.error(f"light '{lid}' has unknown type <{typ}>")
    color = np.array(_rgb(ctx, _child(typ_el, "color"), f"<color> of light '{lid}'"), np.float32)
    if np.any(color < 0):
        raise ctx.error(f"light '{lid}' has negative color {tuple(color.tolist())}")

    def attenuation() -> tuple[float, float, float]:
        names = ("constant_attenuation", "linear_attenuation", "quadratic_attenuation")
        return tuple(_float(ctx, _child(typ_el, n), f"<{n}> of light '{lid}'") for n in names)  # type: ignore[return-value]

    m3 = world[:3, :3]
    position64 = _transform_points(world, np.zeros((1, 3)))[0]
    position = position64.astype(np.float32)
    frame = None
    axis = m3 @ np.array([0.0, 0.0, -1.0])
    axis_n = np.linalg.norm(axis)
    axis = axis / axis_n if axis_n > 0 else np.array([0.0, 0.0, -1.0])

    try:  # a value `Light` refuses (e.g. a non-finite transform) names this file
        if typ == "area":
            frame = (position64, m3 @ np.array([-1.0, 0.0, 0.0]), m3 @ np.array([0.0, 1.0, 0.0]))
            dim_x = frame[1].astype(np.float32)  # local up x dir = (0,1,0)x(0,0,-1)
            dim_y = frame[2].astype(np.float32)
            if not float(np.linalg.norm(dim_x) * np.linalg.norm(dim_y)) > 0:
                raise ctx.error(f"area light '{lid}' has zero area (degenerate node transform)")
            light = Light(
                LightKind.AREA,
                color,
                lid,
                position=position,
                direction=axis.astype(np.float32),
                dim_x=dim_x,
                dim_y=dim_y,
            )
        elif typ == "point":
            light = Light(LightKind.POINT, color, lid, position=position, attenuation=attenuation())
        elif typ == "directional":
            # CS184 quirk: w = 1 mixes in the node translation (section 4.2). Keep both directions;
            # the mode picks one. Both point from the shading point toward the light.
            cs = (world @ np.array([0.0, 0.0, -1.0, 1.0]))[:3]
            cs_n = np.linalg.norm(cs)
            cs = cs / cs_n if cs_n > 0 else -axis
            light = Light(
                LightKind.DIRECTIONAL,
                color,
                lid,
                direction=(-axis).astype(np.float32),
                direction_cs184=cs.astype(np.float32),
            )
        elif typ == "ambient":
            light = Light(LightKind.AMBIENT, color, lid)
        else:  # spot
            light = Light(
                LightKind.SPOT,
                color,
                lid,
                position=position,
                direction=axis.astype(np.float32),
                attenuation=attenuation(),
                falloff_angle=_float(
                    ctx, _child(typ_el, "falloff_angle"), f"<falloff_angle> of light '{lid}'"
                ),
                falloff_exponent=_float(
                    ctx, _child(typ_el, "falloff_exponent"), f"<falloff_exponent> of light '{lid}'"
                ),
            )
    except SceneError:  # already "<file>: ...": named once
        raise
    except ValueError as e:
        raise ctx.error(str(e)) from None
    ctx.lights.append(light)
    ctx.light_frames.append(frame)


def _camera(ctx: _Context, cam_el: ET.Element, world: np.ndarray, node_name: str) -> None:
    cid = cam_el.get("id", node_name)
    persp = _path(cam_el, "optics", "technique_common", "perspective")
    if persp is None:
        raise ctx.error(
            f"camera '{cid}' has no optics/technique_common/perspective "
            "(only perspective cameras are supported)"
        )

    def opt(name: str) -> float | None:
        el = _child(persp, name)
        return None if el is None else _float(ctx, el, f"<{name}> of camera '{cid}'")

    xfov = opt("xfov")
    yfov = opt("yfov")
    aspect = opt("aspect_ratio")
    hfov = 50.0 if xfov is None else xfov
    if yfov is None:
        if aspect is None:
            raise ctx.error(f"camera '{cid}' has neither <yfov> nor <aspect_ratio>")
        if not aspect > 0:
            raise ctx.error(f"camera '{cid}' has aspect_ratio {aspect}; it must be > 0")
        yfov = math.degrees(2 * math.atan(math.tan(math.radians(hfov) / 2) / aspect))
    for name, fov in (("xfov", hfov), ("yfov", yfov)):
        if not 0 < fov < 180:
            raise ctx.error(f"camera '{cid}' has {name} {fov}; it must be in (0, 180) degrees")
    znear = opt("znear")
    zfar = opt("zfar")
    znear = 0.001 if znear is None else znear
    zfar = 1000.0 if zfar is None else zfar
    if not 0 <= znear < zfar:
        raise ctx.error(f"camera '{cid}' has znear {znear} and zfar {zfar}; need 0 <= znear < zfar")
    # With several cameras the last one in node order wins (section 3.1).
    ctx.camera = CameraInfo(hfov=hfov, vfov=yfov, znear=znear, zfar=zfar, matrix=world.copy(), name=cid)
