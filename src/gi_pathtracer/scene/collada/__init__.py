"""CS184 COLLADA (.dae) loader, following ``scene-format.md`` sections 1 and 2.

The file is parsed with defusedxml (no entity expansion, no external entities), the whole
document's ids go into one table (a later duplicate replaces an earlier one), and the visual scene
is walked in post-order. Every mesh becomes rows of the scene's shared triangle table, every CGL
sphere a row of the sphere arrays, every material a row of the material table.

Errors are `SceneError`s with one-line messages ``"<file>: <problem>"``; elements that are
understood but ignored (unknown CGL BSDFs, unsupported primitive lists, ...) give a `SceneWarning`
naming the element and file.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET

import defusedxml.ElementTree as SafeET
import numpy as np
from defusedxml import DefusedXmlException

from ...errors import SceneError
from ...paths import read_input, shown
from ..model import CourseDoubles, Material, MaterialTable, Scene
from ..numbers import check_scene
from .geometry import _mesh, _sphere
from .lights import _camera, _light
from .materials import _material_id
from .parse import DEFAULT_MATERIAL, UP_AXIS_MATRIX, _child, _children, _Context, _local_matrix, _path, _tag

__all__ = ["load_collada", "loads_collada"]


# --------------------------------------------------------------------------------------------
# node walk


KNOWN_NODE_CHILDREN = {
    "matrix",
    "translate",
    "rotate",
    "scale",
    "lookat",
    "skew",
    "node",
    "extra",
    "asset",
    "instance_camera",
    "instance_light",
    "instance_geometry",
}


def _visit(ctx: _Context, node: ET.Element, parent: np.ndarray, depth: int = 0) -> None:
    if depth > 256:
        raise ctx.error("node hierarchy is nested more than 256 levels deep")
    name = node.get("id") or node.get("name") or "<unnamed>"
    world = parent @ _local_matrix(ctx, node, name)
    # Children first: CS184 records nodes in post-order (section 1.3).
    for child in _children(node, "node"):
        _visit(ctx, child, world, depth + 1)
    for c in _children(node):
        if _tag(c) not in KNOWN_NODE_CHILDREN:
            ctx.warn(f"unsupported element <{_tag(c)}> in node '{name}' ignored")

    # At most one instance per node, checked in CS184's order (section 1.3).
    for inst_name, tag in (
        ("instance_camera", "camera"),
        ("instance_light", "light"),
        ("instance_geometry", "geometry"),
    ):
        inst = _child(node, inst_name)
        if inst is None:
            continue
        target = ctx.resolve(inst.get("url"), tag, f"node '{name}'", expect=tag)
        if tag == "camera":
            _camera(ctx, target, world, name)
        elif tag == "light":
            _light(ctx, target, world, name)
        else:
            mat_id = _material_id(ctx, inst, name)
            gid = target.get("id", name)
            mesh = _child(target, "mesh")
            if mesh is not None:
                _mesh(ctx, mesh, gid, world, mat_id, name)
            else:
                _sphere(ctx, target, gid, world, mat_id, name)
        return


def load_collada(path: str | os.PathLike) -> Scene:
    """Load a CS184 COLLADA scene.

    Parameters
    ----------
    path : str or path-like
        A ``.dae`` file in the CS184 format (``scene-format.md``).

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        The file is missing, unreadable, not (well-formed, safe) XML, or breaks a rule of the
        format; the message names the file and the problem.
    """
    source = os.fsdecode(path)
    data = read_input(source, "scene file", "scene", missing="file")  # a regular file, with a byte limit
    return loads_collada(data, shown(source))


def loads_collada(data: bytes, source: str = "<bytes>") -> Scene:
    """Load a CS184 COLLADA scene from bytes; `source` names it in messages (see `load_collada`)."""
    # a number too large for float32 becomes inf, which the scene's number checks then refuse by
    # name in one line (scene/numbers.py): no RuntimeWarning from the cast on the way
    with np.errstate(over="ignore", invalid="ignore"):
        return _loads(data, source)


def _loads(data: bytes, source: str) -> Scene:
    try:
        root = SafeET.fromstring(data, forbid_dtd=False, forbid_entities=True, forbid_external=True)
    except DefusedXmlException as e:
        raise SceneError(f"{source}: unsafe XML refused ({type(e).__name__})") from None
    except ET.ParseError as e:
        raise SceneError(f"{source}: malformed XML ({e})") from None
    except (ValueError, UnicodeError, LookupError) as e:  # LookupError: an unknown encoding="..."
        raise SceneError(f"{source}: not a readable XML document ({e})") from None
    if _tag(root) != "COLLADA":
        raise SceneError(f"{source}: root element is <{_tag(root)}>, not <COLLADA>")

    ids: dict[str, ET.Element] = {}
    for el in root.iter():
        i = el.get("id") if isinstance(el.tag, str) else None
        if i is not None:
            ids[i] = el  # a later duplicate replaces an earlier one (section 1.1)
    ctx = _Context(source=source, ids=ids)

    up = _path(root, "asset", "up_axis")
    if up is None or (up.text or "").strip() not in UP_AXIS_MATRIX:
        got = "missing" if up is None else f"'{(up.text or '').strip()}'"
        raise ctx.error(f"asset/up_axis is {got}; expected Y_UP, Z_UP or X_UP")
    entry = UP_AXIS_MATRIX[(up.text or "").strip()]

    ivs = _path(root, "scene", "instance_visual_scene")
    if ivs is None:
        raise ctx.error("no scene/instance_visual_scene")
    vs = ctx.resolve(ivs.get("url"), "visual scene", "scene/instance_visual_scene", expect="visual_scene")
    for node in _children(vs, "node"):
        _visit(ctx, node, entry)

    if ctx.camera is None:
        raise ctx.error("the scene has no camera (no node with an <instance_camera>)")
    return _assemble(ctx)


def _assemble(ctx: _Context) -> Scene:
    if not ctx.materials:
        ctx.materials.append(Material(DEFAULT_MATERIAL))
    vertices = np.concatenate(ctx.vertices) if ctx.vertices else np.zeros((0, 3), np.float32)
    normals = np.concatenate(ctx.normals) if ctx.normals else np.zeros((0, 3), np.float32)
    faces = np.concatenate(ctx.faces) if ctx.faces else np.zeros((0, 3), np.int32)
    face_material = np.concatenate(ctx.face_material) if ctx.face_material else np.zeros(0, np.int32)
    if ctx.spheres:
        sphere_center = np.array([s[0] for s in ctx.spheres], np.float32)
        sphere_radius = np.array([s[1] for s in ctx.spheres], np.float32)
        sphere_material = np.array([s[2] for s in ctx.spheres], np.int32)
    else:
        sphere_center = np.zeros((0, 3), np.float32)
        sphere_radius = np.zeros(0, np.float32)
        sphere_material = np.zeros(0, np.int32)
    scene = Scene(
        vertices=vertices,
        faces=faces,
        normals=normals,
        face_material=face_material,
        sphere_center=sphere_center,
        sphere_radius=sphere_radius,
        sphere_material=sphere_material,
        materials=MaterialTable.from_materials(ctx.materials),
        lights=ctx.lights,
        camera=ctx.camera,
        source=ctx.source,
        mesh_ranges=ctx.mesh_ranges,
        sphere_names=[s[3] for s in ctx.spheres],
        cs184_rules=True,
        course_doubles=CourseDoubles(
            np.concatenate(ctx.vertices_f64) if ctx.vertices_f64 else np.zeros((0, 3)),
            tuple(ctx.light_frames),
        ),
    )
    check_scene(scene)  # every number finite in float32 and in range, the element named
    return scene
