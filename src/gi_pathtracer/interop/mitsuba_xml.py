"""Write the Mitsuba 3 scene of `interop.mitsuba.scene_spec` as an XML file a Mitsuba user can
open (``mi.load_file``, or the ``mitsuba`` command), its meshes and maps beside it.

The writer maps the neutral dictionary one to one onto Mitsuba's XML: an entry with a
``type`` is an object (its tag from its key or its plugin's kind), ``{"type": "rgb"}`` an
``<rgb>``, a `Transform` a ``<transform>`` with its ``<matrix>``, three numbers named
``center``/``position`` a ``<point>`` and other triples a ``<vector>``.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET

import numpy as np

from ..camera import Camera
from ..output import atomic_path
from ..scene.model import Scene
from .mitsuba import Transform, scene_spec

_TAG_KEYS = ("integrator", "sensor", "sampler", "film", "rfilter", "bsdf", "emitter")
_SHAPES = ("ply", "obj", "sphere", "rectangle", "serialized")
_EMITTERS = ("point", "directional", "envmap", "constant", "spot", "area")
_POINTS = ("center", "position")


def write_xml(
    scene: Scene,
    path: str | os.PathLike,
    camera: Camera,
    max_depth: int,
    spp: int,
    seed: int = 0,
    refraction: str = "plugin",
    envmap=None,
) -> list[str]:
    """Write `scene` (its physical-mode interpretation) as a Mitsuba 3 XML scene.

    Parameters
    ----------
    scene : Scene
        As loaded.
    path : str or path-like
        The ``.xml`` file; meshes and maps go into ``<name>_assets/`` beside it, named relative
        to it.
    camera : Camera
        The view (e.g. `driver.tiles.make_camera` of the render's settings).
    max_depth, spp, seed : int
        Bounces m (Mitsuba's ``max_depth`` is m + 1), samples per pixel and the sampler's seed.
    refraction : {"plugin", "dielectric"}
        CS184's pure refraction as the ``gi_refraction`` plugin (exact; register it with
        `interop.mitsuba.register_plugins` before loading) or Mitsuba's dielectric with zero
        reflectance (opens anywhere; loses the Fresnel-reflected light).
    envmap : str or EnvironmentMap, optional
        An environment map to add (what ``-e`` / ``envmap=`` adds to a render).

    Returns
    -------
    list of str
        The files written, the XML first.
    """
    if envmap is not None:
        from ..driver.tiles import with_environment

        scene = with_environment(scene, envmap)
    p = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(p))
    if not os.path.isdir(folder):
        raise ValueError(f"{p}: folder '{folder}' does not exist")
    assets = os.path.splitext(os.path.abspath(p))[0] + "_assets"
    os.makedirs(assets, exist_ok=True)
    spec = scene_spec(scene, camera, max_depth, spp, assets, seed, refraction=refraction, relative_to=folder)
    root = ET.Element("scene", version="3.0.0")
    root.append(
        ET.Comment(
            f" {scene.source} exported by gi_pathtracer (physical mode, m = {max_depth}); "
            + (
                "gi_refraction: call gi_pathtracer.interop.mitsuba.register_plugins() before mi.load_file "
                if "gi_refraction" in repr(spec)
                else ""
            )
        )
    )
    for key, value in spec.items():
        if key != "type":
            _add(root, key, value, top=True)
    ET.indent(root)
    with atomic_path(p) as tmp:
        ET.ElementTree(root).write(tmp, encoding="utf-8", xml_declaration=True)
    return [p] + sorted(os.path.join(assets, f) for f in os.listdir(assets))


def _tag(key: str, plugin: str) -> str:
    if key in _TAG_KEYS:
        return key
    if plugin in _SHAPES:
        return "shape"
    if plugin in _EMITTERS:
        return "emitter"
    return "bsdf"


def _numbers(values) -> str:
    return ", ".join(repr(float(x)) for x in values)


def _add(parent: ET.Element, key: str, value, top: bool = False) -> None:
    if isinstance(value, dict) and value.get("type") == "rgb":
        ET.SubElement(parent, "rgb", name=key, value=_numbers(value["value"]))
    elif isinstance(value, dict):
        attrs = {"type": value["type"]}
        if top:
            attrs["id"] = key
        elif key not in _TAG_KEYS:
            attrs["name"] = key
        el = ET.SubElement(parent, _tag(key, value["type"]), attrs)
        for k, v in value.items():
            if k != "type":
                _add(el, k, v)
    elif isinstance(value, Transform):
        t = ET.SubElement(parent, "transform", name=key)
        ET.SubElement(t, "matrix", value=" ".join(repr(float(x)) for x in np.asarray(value.matrix).ravel()))
    elif isinstance(value, bool):
        ET.SubElement(parent, "boolean", name=key, value="true" if value else "false")
    elif isinstance(value, (int, np.integer)):
        ET.SubElement(parent, "integer", name=key, value=str(int(value)))
    elif isinstance(value, (float, np.floating)):
        ET.SubElement(parent, "float", name=key, value=repr(float(value)))
    elif isinstance(value, str):
        ET.SubElement(parent, "string", name=key, value=value)
    elif isinstance(value, (list, tuple)) and len(value) == 3:
        ET.SubElement(parent, "point" if key in _POINTS else "vector", name=key, value=_numbers(value))
    else:
        raise ValueError(f"cannot write {key!r} = {value!r} as Mitsuba XML")
