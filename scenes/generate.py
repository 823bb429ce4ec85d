"""Write the project's own CS184-format scenes (run: ``python scenes/generate.py``).

The scenes are authored here, not copied from the course: a 2 x 1.5 x 2 Cornell box (x, z in
[-1, 1], y in [0, 1.5]) in a Y_UP file. Walls are wound with their winding normal pointing *out*
of the box, as in the course files, so that CS184's half-edge normal rule (spec 1.5) turns their
shading normals inward. The camera sits on the +z axis at y = 0 so that CS184's view-direction
quirk (w = 1, spec 3.1) yields exactly +z.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET

import numpy as np

from gi_pathtracer.scene.shapes import icosphere

HERE = os.path.dirname(os.path.abspath(__file__))
NS = "http://www.collada.org/2005/11/COLLADASchema"


class Doc:
    def __init__(self) -> None:
        self.root = ET.Element("COLLADA", xmlns=NS, version="1.4.1")
        asset = ET.SubElement(self.root, "asset")
        ET.SubElement(asset, "up_axis").text = "Y_UP"
        self.lights = ET.SubElement(self.root, "library_lights")
        self.cameras = ET.SubElement(self.root, "library_cameras")
        self.effects = ET.SubElement(self.root, "library_effects")
        self.materials = ET.SubElement(self.root, "library_materials")
        self.geometries = ET.SubElement(self.root, "library_geometries")
        vss = ET.SubElement(self.root, "library_visual_scenes")
        self.scene = ET.SubElement(vss, "visual_scene", id="Scene", name="Scene")
        ET.SubElement(ET.SubElement(self.root, "scene"), "instance_visual_scene", url="#Scene")

    # -- materials ---------------------------------------------------------------------------
    def diffuse(self, name: str, rgb) -> str:
        eff = ET.SubElement(self.effects, "effect", id=f"{name}-effect")
        tech = ET.SubElement(ET.SubElement(eff, "profile_COMMON"), "technique", sid="common")
        color = ET.SubElement(ET.SubElement(ET.SubElement(tech, "phong"), "diffuse"), "color", sid="diffuse")
        color.text = f"{rgb[0]} {rgb[1]} {rgb[2]} 1"
        return self._material(name)

    def emission(self, name: str, radiance) -> str:
        eff = ET.SubElement(self.effects, "effect", id=f"{name}-effect")
        cgl = ET.SubElement(ET.SubElement(eff, "extra"), "technique", profile="CGL")
        ET.SubElement(ET.SubElement(cgl, "emission"), "radiance").text = " ".join(map(str, radiance))
        return self._material(name)

    def cgl(self, name: str, body: str) -> str:
        """A CGL BSDF material from its XML body, e.g.
        ``<mirror><reflectance>1 1 1</reflectance></mirror>``."""
        eff = ET.SubElement(self.effects, "effect", id=f"{name}-effect")
        cgl = ET.SubElement(ET.SubElement(eff, "extra"), "technique", profile="CGL")
        cgl.append(ET.fromstring(body))
        return self._material(name)

    def _material(self, name: str) -> str:
        mat = ET.SubElement(self.materials, "material", id=f"{name}-material", name=name)
        ET.SubElement(mat, "instance_effect", url=f"#{name}-effect")
        return f"{name}-material"

    # -- nodes -------------------------------------------------------------------------------
    def _node(self, name: str, matrix: np.ndarray) -> ET.Element:
        node = ET.SubElement(self.scene, "node", id=name, name=name, type="NODE")
        ET.SubElement(node, "matrix", sid="transform").text = " ".join(
            f"{v:.9g}" for v in np.asarray(matrix).ravel()
        )
        return node

    def _bind(self, inst: ET.Element, material: str) -> None:
        tc = ET.SubElement(ET.SubElement(inst, "bind_material"), "technique_common")
        ET.SubElement(tc, "instance_material", symbol=material, target=f"#{material}")

    def mesh(self, name: str, vertices: np.ndarray, faces: np.ndarray, material: str, matrix=None) -> None:
        matrix = np.eye(4) if matrix is None else matrix
        geom = ET.SubElement(self.geometries, "geometry", id=f"{name}-mesh", name=name)
        mesh = ET.SubElement(geom, "mesh")
        src = ET.SubElement(mesh, "source", id=f"{name}-positions")
        fa = ET.SubElement(src, "float_array", id=f"{name}-positions-array", count=str(vertices.size))
        fa.text = " ".join(f"{v:.9g}" for v in vertices.ravel())
        acc = ET.SubElement(
            ET.SubElement(src, "technique_common"),
            "accessor",
            source=f"#{name}-positions-array",
            count=str(len(vertices)),
            stride="3",
        )
        for axis in "XYZ":
            ET.SubElement(acc, "param", name=axis, type="float")
        verts = ET.SubElement(mesh, "vertices", id=f"{name}-vertices")
        ET.SubElement(verts, "input", semantic="POSITION", source=f"#{name}-positions")
        pl = ET.SubElement(mesh, "polylist", material=material, count=str(len(faces)))
        ET.SubElement(pl, "input", semantic="VERTEX", source=f"#{name}-vertices", offset="0")
        ET.SubElement(pl, "vcount").text = " ".join("3" for _ in faces)
        ET.SubElement(pl, "p").text = " ".join(str(int(i)) for i in np.asarray(faces).ravel())
        node = self._node(name, matrix)
        self._bind(ET.SubElement(node, "instance_geometry", url=f"#{name}-mesh"), material)

    def sphere(self, name: str, center, radius: float, material: str) -> None:
        geom = ET.SubElement(self.geometries, "geometry", id=f"{name}-data", name=name)
        cgl = ET.SubElement(ET.SubElement(geom, "extra"), "technique", profile="CGL")
        ET.SubElement(ET.SubElement(cgl, "sphere"), "radius").text = str(radius)
        m = np.eye(4)
        m[:3, 3] = center
        node = self._node(name, m)
        self._bind(ET.SubElement(node, "instance_geometry", url=f"#{name}-data"), material)

    def area_light(self, name: str, center, size_x: float, size_z: float, color) -> None:
        """A CGL area light facing down (-Y), size_x along x and size_z along z.

        CS184's light frame: emitting direction = M3 (0,0,-1), dim_x = M3 (-1,0,0), dim_y = M3 (0,1,0).
        """
        light = ET.SubElement(self.lights, "light", id=f"{name}-light", name=name)
        cgl = ET.SubElement(ET.SubElement(light, "extra"), "technique", profile="CGL")
        ET.SubElement(ET.SubElement(cgl, "area"), "color").text = " ".join(map(str, color))
        m = np.zeros((4, 4))
        m[:3, 0] = (-size_x, 0, 0)
        m[:3, 1] = (0, 0, size_z)
        m[:3, 2] = (0, 1, 0)
        m[:3, 3] = center
        m[3, 3] = 1
        ET.SubElement(self._node(name, m), "instance_light", url=f"#{name}-light")

    def point_light(self, name: str, position, color) -> None:
        light = ET.SubElement(self.lights, "light", id=f"{name}-light", name=name)
        pt = ET.SubElement(ET.SubElement(light, "technique_common"), "point")
        ET.SubElement(pt, "color", sid="color").text = " ".join(map(str, color))
        for att, v in (("constant_attenuation", 1), ("linear_attenuation", 0), ("quadratic_attenuation", 0)):
            ET.SubElement(pt, att).text = str(v)
        m = np.eye(4)
        m[:3, 3] = position
        ET.SubElement(self._node(name, m), "instance_light", url=f"#{name}-light")

    def camera(self, name: str, position, xfov: float = 49.13434, aspect: float = 4 / 3) -> None:
        cam = ET.SubElement(self.cameras, "camera", id=f"{name}-camera", name=name)
        persp = ET.SubElement(ET.SubElement(ET.SubElement(cam, "optics"), "technique_common"), "perspective")
        ET.SubElement(persp, "xfov", sid="xfov").text = str(xfov)
        ET.SubElement(persp, "aspect_ratio").text = f"{aspect:.6f}"
        ET.SubElement(persp, "znear", sid="znear").text = "0.1"
        ET.SubElement(persp, "zfar", sid="zfar").text = "100"
        m = np.eye(4)
        m[:3, 3] = position
        ET.SubElement(self._node(name, m), "instance_camera", url=f"#{name}-camera")

    def write(self, filename: str, comment: str) -> None:
        ET.indent(self.root)
        body = ET.tostring(self.root, encoding="unicode")
        with open(os.path.join(HERE, filename), "w") as fh:
            fh.write('<?xml version="1.0" encoding="utf-8"?>\n')
            fh.write(f"<!-- {comment} Generated by scenes/generate.py. -->\n")
            fh.write(body + "\n")


def quad(corners, outward) -> tuple[np.ndarray, np.ndarray]:
    """A quad as 4 vertices and 2 triangles wound so the winding normal points `outward`."""
    v = np.asarray(corners, np.float64)
    if np.dot(np.cross(v[1] - v[0], v[2] - v[0]), outward) < 0:
        v = v[::-1].copy()
    return v, np.array([[0, 1, 2], [0, 2, 3]])


def cornell_box(doc: Doc, light_quad: bool = True) -> None:
    white = doc.diffuse("white", (0.6, 0.6, 0.6))
    red = doc.diffuse("red", (0.6, 0.2, 0.2))
    blue = doc.diffuse("blue", (0.2, 0.2, 0.6))
    walls = {
        "floor": ([(-1, 0, -1), (1, 0, -1), (1, 0, 1), (-1, 0, 1)], (0, -1, 0), white),
        "ceiling": ([(-1, 1.5, -1), (1, 1.5, -1), (1, 1.5, 1), (-1, 1.5, 1)], (0, 1, 0), white),
        "backWall": ([(-1, 0, -1), (1, 0, -1), (1, 1.5, -1), (-1, 1.5, -1)], (0, 0, -1), white),
        "leftWall": ([(-1, 0, -1), (-1, 0, 1), (-1, 1.5, 1), (-1, 1.5, -1)], (-1, 0, 0), red),
        "rightWall": ([(1, 0, -1), (1, 0, 1), (1, 1.5, 1), (1, 1.5, -1)], (1, 0, 0), blue),
    }
    for name, (corners, outward, mat) in walls.items():
        doc.mesh(name, *quad(corners, outward), mat)
    if light_quad:
        # The visible lamp: an emissive quad covering exactly the area light's rectangle.
        lamp = doc.emission("lamp", (10, 10, 10))
        doc.mesh(
            "lightQuad",
            *quad([(-0.3, 1.49, -0.4), (0.3, 1.49, -0.4), (0.3, 1.49, 0.4), (-0.3, 1.49, 0.4)], (0, -1, 0)),
            lamp,
        )
        doc.area_light("Area", (0, 1.49, 0), 0.6, 0.8, (10, 10, 10))
    doc.camera("Camera", (0, 0, 4.8))


def main() -> None:
    doc = Doc()
    cornell_box(doc)
    ball = doc.diffuse("ball", (0.8, 0.8, 0.8))
    doc.sphere("Sphere1", (0.4, 0.3, 0.3), 0.3, ball)
    doc.sphere("Sphere2", (-0.4, 0.3, -0.3), 0.3, ball)
    doc.write("cbox_spheres.dae", "Cornell box, two diffuse spheres, area light + its visible lamp quad.")
    # The same scene under the course's file name, so course commands work with scenes/ verbatim.
    doc.write(
        "CBspheres_lambertian.dae",
        "gi_pathtracer's own CBspheres_lambertian layout (same as cbox_spheres.dae).",
    )

    doc = Doc()
    cornell_box(doc, light_quad=False)
    doc.point_light("Point", (0, 1.49, 0), (2, 2, 2))
    doc.write("cbox_point.dae", "Empty Cornell box lit by a point light only.")

    doc = Doc()
    cornell_box(doc)
    v, f = icosphere(2)
    m = np.eye(4)
    m[:3, :3] *= 0.35
    m[:3, 3] = (0.0, 0.35, -0.1)
    doc.mesh("ico", v, f, doc.diffuse("yellow", (0.7, 0.6, 0.2)), m)
    doc.write("cbox_mesh.dae", "Cornell box with a 320-triangle icosphere mesh.")


def dense_mesh_scene(filename: str, triangles: int) -> int:
    """Write a Cornell box holding a wavy sphere of about `triangles` triangles (for the
    benchmarks' triangle-count scaling; not stored in scenes/). Returns the mesh's triangle count."""
    import trimesh

    n = max(
        4, int(round(np.sqrt(triangles / 4)))
    )  # trimesh's uv-sphere with count [n, n] has ~4 n^2 triangles
    blob = trimesh.creation.uv_sphere(radius=1.0, count=[n, n])
    v = np.asarray(blob.vertices, np.float64)
    theta = np.arccos(np.clip(v[:, 2], -1, 1))
    phi = np.arctan2(v[:, 1], v[:, 0])
    v *= (1 + 0.08 * np.sin(8 * theta) * np.sin(8 * phi))[:, None]  # bumps: every triangle is distinct
    doc = Doc()
    cornell_box(doc)
    m = np.eye(4)
    m[:3, :3] *= 0.4
    m[:3, 3] = (0.0, 0.45, -0.1)
    doc.mesh("blob", v, np.asarray(blob.faces), doc.diffuse("yellow", (0.7, 0.6, 0.2)), m)
    doc.write(filename, f"Cornell box with a {len(blob.faces)}-triangle wavy sphere (benchmark scene).")
    return len(blob.faces)


def more_scenes() -> None:
    doc = Doc()
    cornell_box(doc)
    glass = doc.cgl(
        "glass",
        "<glass><reflectance>1 1 1</reflectance><transmittance>1 1 1</transmittance>"
        "<roughness>0</roughness><ior>1.45</ior></glass>",
    )
    mirror = doc.cgl("mirror", "<mirror><reflectance>1 1 1</reflectance></mirror>")
    doc.sphere("GlassSphere", (0.4, 0.3, 0.3), 0.3, glass)
    doc.sphere("MirrorSphere", (-0.4, 0.3, -0.3), 0.3, mirror)
    doc.write(
        "cbox_mirror_glass.dae", "Cornell box, glass sphere (ior 1.45) and mirror sphere, as in CBspheres."
    )

    doc = Doc()
    cornell_box(doc)
    alu = doc.cgl(
        "aluminium",
        "<microfacet><alpha>0.05</alpha><eta>1.3352 1.0109 0.68955</eta>"
        "<k>7.3398 6.6157 5.6471</k></microfacet>",
    )
    silver = doc.cgl(
        "silver",
        "<microfacet><alpha>0.25</alpha><eta>0.059193 0.059881 0.047366</eta>"
        "<k>4.1283 3.5892 2.8132</k></microfacet>",
    )
    copper = doc.cgl(
        "copper",
        "<microfacet><alpha>0.15</alpha><eta>0.33228 1.0162 1.2474</eta>"
        "<k>3.1646 2.5785 2.4603</k></microfacet>",
    )
    doc.sphere("Aluminium", (-0.55, 0.25, -0.35), 0.25, alu)
    doc.sphere("Silver", (0.55, 0.25, -0.3), 0.25, silver)
    v, f = icosphere(2)
    m = np.eye(4)
    m[:3, :3] = np.diag([0.3, 0.42, 0.3])
    m[:3, 3] = (0.0, 0.42, 0.25)
    doc.mesh("copperMesh", v, f, copper, m)
    doc.write(
        "cbox_microfacet.dae",
        "Cornell box, aluminium and silver microfacet spheres, a copper ellipsoid mesh.",
    )


if __name__ == "__main__":
    main()
    more_scenes()
