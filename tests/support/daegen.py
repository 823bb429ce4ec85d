"""Tiny COLLADA documents for loader tests (each test states only what it is about)."""

from __future__ import annotations

CAMERA = """<camera id="cam"><optics><technique_common><perspective>
  <xfov>49.13434</xfov><aspect_ratio>1.333333</aspect_ratio><znear>0.1</znear><zfar>100</zfar>
</perspective></technique_common></optics></camera>"""

CAMERA_NODE = (
    '<node id="Camera"><matrix>1 0 0 0 0 1 0 0 0 0 1 3 0 0 0 1</matrix><instance_camera url="#cam"/></node>'
)

QUAD_POSITIONS = "-1 0 -1  1 0 -1  1 0 1  -1 0 1"


def mesh_geometry(
    gid: str = "quad",
    positions: str = QUAD_POSITIONS,
    p: str = "0 1 2 0 2 3",
    vcount: str = "3 3",
    count: int | None = None,
    extra_inputs: str = "",
    stride_p: str | None = None,
    prim: str = "polylist",
    pos_count: int | None = None,
) -> str:
    n = len(positions.split())
    count = len(vcount.split()) if count is None else count
    vc = f"<vcount>{vcount}</vcount>" if prim == "polylist" else ""
    return f"""<geometry id="{gid}"><mesh>
  <source id="{gid}-pos"><float_array id="{gid}-pos-array" count="{n if pos_count is None else pos_count}">{positions}</float_array></source>
  <vertices id="{gid}-verts"><input semantic="POSITION" source="#{gid}-pos"/></vertices>
  <{prim} count="{count}"><input semantic="VERTEX" source="#{gid}-verts" offset="0"/>{extra_inputs}{vc}<p>{stride_p or p}</p></{prim}>
</mesh></geometry>"""


def document(
    geometries: str = "",
    nodes: str = "",
    effects: str = "",
    materials: str = "",
    lights: str = "",
    cameras: str = CAMERA,
    camera_node: str = CAMERA_NODE,
    up_axis: str = "Y_UP",
) -> str:
    up = f"<asset><up_axis>{up_axis}</up_axis></asset>" if up_axis else ""
    return f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
{up}
<library_lights>{lights}</library_lights>
<library_cameras>{cameras}</library_cameras>
<library_effects>{effects}</library_effects>
<library_materials>{materials}</library_materials>
<library_geometries>{geometries}</library_geometries>
<library_visual_scenes><visual_scene id="Scene">{camera_node}{nodes}</visual_scene></library_visual_scenes>
<scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>"""


def geometry_node(
    gid: str = "quad",
    matrix: str = "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1",
    material: str | None = None,
    name: str | None = None,
    transforms: str | None = None,
) -> str:
    bind = ""
    if material:
        bind = (
            f'<bind_material><technique_common><instance_material symbol="m" target="#{material}"/>'
            f"</technique_common></bind_material>"
        )
    xf = transforms if transforms is not None else f"<matrix>{matrix}</matrix>"
    return f'<node id="{name or gid + "-node"}">{xf}<instance_geometry url="#{gid}">{bind}</instance_geometry></node>'


def cgl_effect(eid: str, body: str) -> str:
    return f'<effect id="{eid}"><extra><technique profile="CGL">{body}</technique></extra></effect>'


def phong_effect(eid: str, rgb: str = "0.8 0.8 0.8 1", shader: str = "phong") -> str:
    return (
        f'<effect id="{eid}"><profile_COMMON><technique sid="common"><{shader}><diffuse><color>{rgb}</color>'
        f"</diffuse></{shader}></technique></profile_COMMON></effect>"
    )


def material(mid: str, eid: str) -> str:
    return f'<material id="{mid}"><instance_effect url="#{eid}"/></material>'


def write(tmp_path, text: str, name: str = "scene.dae"):
    p = tmp_path / name
    p.write_text(text)
    return p
