"""Materials: COLLADA effects with their CGL BSDF extensions, and material binding (section 2.3)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from ..model import BSDFKind, Material
from .parse import (
    DEFAULT_MATERIAL,
    _cgl_technique,
    _child,
    _children,
    _Context,
    _float,
    _path,
    _rgb,
    _tag,
)

# --------------------------------------------------------------------------------------------
# CGL blocks (section 2.1)


def _effect_material(ctx: _Context, effect: ET.Element, name: str) -> Material:
    try:  # a value `Material` refuses names this file
        return _effect_material_checked(ctx, effect, name)
    except ValueError as e:
        raise ctx.error(str(e)) from None


def _effect_material_checked(ctx: _Context, effect: ET.Element, name: str) -> Material:
    cgl = _cgl_technique(effect)
    chosen: Material | None = None
    if cgl is not None:
        for c in _children(cgl):
            t = _tag(c)
            what = f"CGL <{t}> of effect '{effect.get('id', name)}'"

            def rgb(child: str) -> tuple[float, float, float]:
                return _rgb(ctx, _child(c, child), f"<{child}> in {what}")  # noqa: B023 (called in this loop)

            def num(child: str) -> float:
                return _float(ctx, _child(c, child), f"<{child}> in {what}")  # noqa: B023

            if t == "emission":
                chosen = Material(name, BSDFKind.EMISSION, reflectance=(0, 0, 0), emission=rgb("radiance"))
            elif t == "mirror":
                chosen = Material(name, BSDFKind.MIRROR, reflectance=rgb("reflectance"))
            elif t == "refraction":
                chosen = Material(
                    name,
                    BSDFKind.REFRACTION,
                    reflectance=(0, 0, 0),
                    transmittance=rgb("transmittance"),
                    roughness=num("roughness"),
                    ior=num("ior"),
                )
            elif t == "glass":
                chosen = Material(
                    name,
                    BSDFKind.GLASS,
                    reflectance=rgb("reflectance"),
                    transmittance=rgb("transmittance"),
                    roughness=num("roughness"),
                    ior=num("ior"),
                )
            elif t == "microfacet":
                chosen = Material(
                    name,
                    BSDFKind.MICROFACET,
                    reflectance=(0, 0, 0),
                    alpha=num("alpha"),
                    eta=rgb("eta"),
                    k=rgb("k"),
                )
            else:
                ctx.warn(
                    f"unknown element <{t}> in the CGL technique of effect '{effect.get('id', name)}' ignored"
                )
        if chosen is not None:
            if chosen.kind in (BSDFKind.REFRACTION, BSDFKind.GLASS) and chosen.ior <= 0:
                raise ctx.error(f"material '{name}': ior must be > 0, got {chosen.ior}")
            if chosen.kind == BSDFKind.MICROFACET and chosen.alpha <= 0:
                raise ctx.error(f"material '{name}': microfacet alpha must be > 0, got {chosen.alpha}")
            if min(chosen.emission) < 0:
                raise ctx.error(f"material '{name}': negative emission radiance {chosen.emission}")
            return chosen

    # Common profile: Diffuse(phong/diffuse/color) (su25 also lambert); everything else ignored.
    tech = None
    profile = _child(effect, "profile_COMMON")
    if profile is not None:
        for t in _children(profile, "technique"):
            if t.get("sid") == "common":
                tech = t
                break
    if tech is None:
        tech = _child(effect, "technique_common")
    if tech is not None:
        for shader in ("phong", "lambert"):
            color = _path(tech, shader, "diffuse", "color")
            if color is not None:
                rgb = _rgb(ctx, color, f"<{shader}><diffuse><color> of effect '{effect.get('id', name)}'")
                if min(rgb) < 0:
                    raise ctx.error(f"material '{name}': negative diffuse reflectance {rgb}")
                return Material(name, BSDFKind.DIFFUSE, reflectance=rgb)
    return Material(name, BSDFKind.DIFFUSE, reflectance=(0.5, 0.5, 0.5))


def _material_id(ctx: _Context, inst_geom: ET.Element, node_name: str) -> int:
    inst = _path(inst_geom, "bind_material", "technique_common", "instance_material")
    if inst is None:
        key = DEFAULT_MATERIAL
        if key not in ctx.material_index:
            ctx.material_index[key] = len(ctx.materials)
            ctx.materials.append(Material(key))
        return ctx.material_index[key]
    mat = ctx.resolve(inst.get("target"), "material", f"node '{node_name}'", expect="material")
    key = mat.get("id", "")
    if key in ctx.material_index:
        return ctx.material_index[key]
    ie = _child(mat, "instance_effect")
    if ie is None:
        raise ctx.error(f"material '{key}' has no <instance_effect>")
    effect = ctx.resolve(ie.get("url"), "effect", f"material '{key}'", expect="effect")
    material = _effect_material(ctx, effect, mat.get("name") or key)
    ctx.material_index[key] = len(ctx.materials)
    ctx.materials.append(material)
    return ctx.material_index[key]
