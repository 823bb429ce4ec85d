"""Everything that differs between the ``cs184`` and ``--physical`` modes, in one place.

``cs184`` (default) reproduces the course renderer's images in expectation, quirks included.
``physical`` fixes each physics quirk so that the file describes one consistent physical scene,
the one Mitsuba 3 renders from the same arrays. Each quirk is one method or one rule below, named
after the spec section that describes it; the integrators ask the mode and never test its name.

===========================  ======================================  =====================================
quirk (scene-format.md)      cs184                                   physical
===========================  ======================================  =====================================
area-light pdf (4.1)         ``dist / (area |cos|)`` (a factor dist  ``dist^2 / (area |cos|)``
                             too small: lit surfaces ~1.5x brighter)
point-light falloff (4.2)    none: ``L = color``                     ``L = color / dist^2``
one lamp described twice     area light sampled, invisible;          the area light becomes one-sided
(4.3)                        emissive quad visible, never sampled    emitting geometry, sampled and hit;
                                                                     an emissive mesh lying in its
                                                                     rectangle is dropped as its duplicate
emissive meshes (4.3)        hit only (seen by camera, -H, delta)    hit and sampled by next-event
                                                                     estimation
directional direction (4.2)  ``normalize(M [0,0,-1,1])`` (w = 1)     the node's -Z axis (w = 0)
ambient light (4.2)          sampled only; misses see black          also seen by rays that escape
                                                                     (camera, after delta bounces, -H)
spot light (2.4)             emits nothing                           ``I cos^e / dist^2`` inside the cone
shading side (1.5)           CS184 files: normals never flipped,     the geometric normal decides the
                             back faces shade as if lit from the     side (pbrt, Mitsuba): no light
                             front side; other scenes: as physical   crosses a surface (`geometric_sides`)
-H sample count (4.4)        lights x l (0 lights: no direct light)  max(1, lights) x l
environment map (4.2, 5.5)   seen by camera rays only; surfaces      also seen after delta bounces and by
                             reach it through light sampling         -H samples (escaping rays)
glass Fresnel (2.3)          Schlick at ``|cos wo|``, either side    exact dielectric Fresnel
refraction radiance (2.3)    scaled by ``1 / eta^2``                 ``eta^2`` (radiance invariance)
microfacet Lambda (2.3)      ``e^(-a^2) / (a pi)``                   ``e^(-a^2) / (a sqrt(pi))`` (Beckmann)
microfacet Fresnel (2.3)     conductor approximation at wi vs the    exact conductor Fresnel at wi . h
                             macro normal
===========================  ======================================  =====================================

The four BSDF rows are one switch, `Mode.exact_bsdfs`, passed to the BSDFs as their ``exact``
argument (`gi_pathtracer.bsdfs.dielectric`, `gi_pathtracer.bsdfs.microfacet`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .scene.model import BSDFKind, Light, LightKind, Material, MaterialTable, Scene


@dataclass(frozen=True)
class Mode:
    """A rendering mode; use `CS184` or `PHYSICAL` (or `get_mode`)."""

    name: str
    physical: bool
    #: The geometric normal (the winding) decides which side of a surface the viewer is on; the
    #: shading normal is turned to that side, and light arriving from the other side (a light
    #: sample, a BSDF or hemisphere sample leaving below the geometric surface) counts nothing at
    #: a surface that does not transmit. So smooth normals and inconsistent windings never let
    #: light through a closed surface. Physical mode always; cs184 mode for every scene but the
    #: course's COLLADA files (`for_scene`), which keep CS184's rule (spec 1.5).
    geometric_sides: bool = False

    # -- lights ------------------------------------------------------------------------------
    def area_light_pdf(self, dist: np.ndarray, cos_light: np.ndarray, area: float) -> np.ndarray:
        """Solid-angle pdf of a uniform area-light sample.

        Quirk (spec 4.1): CS184 takes the cosine with the *unnormalised* offset, ``c = d . D =
        dist cos``, and divides ``dist^2`` by it, so its pdf is ``dist / (area |cos|)``.
        """
        c = np.abs(cos_light)
        with np.errstate(divide="ignore", invalid="ignore"):
            if self.physical:
                return (dist * dist / (area * c)).astype(np.float32, copy=False)
            return (dist / (area * c)).astype(np.float32, copy=False)

    def point_light_radiance(self, color: np.ndarray, dist: np.ndarray) -> np.ndarray:
        """Quirk (spec 4.2): CS184 point lights have no 1/dist^2 falloff."""
        if self.physical:
            return (color[None, :] / (dist * dist)[:, None]).astype(np.float32)
        return np.broadcast_to(color, (dist.shape[0], 3)).astype(np.float32)

    def directional_direction(self, light: Light) -> np.ndarray:
        """Quirk (spec 4.2): CS184 uses ``M [0,0,-1,1]`` (w = 1), which mixes in the translation."""
        if self.physical or light.direction_cs184 is None:
            return light.direction
        return light.direction_cs184

    @property
    def spot_emits(self) -> bool:
        """Quirk (spec 2.4): CS184 parses spot lights but they emit nothing."""
        return self.physical

    @property
    def ambient_visible(self) -> bool:
        """Physical mode: the ambient sky is radiance arriving from the +Y hemisphere, so rays
        that escape see it (CS184 only reaches it through light sampling)."""
        return self.physical

    def for_scene(self, scene: Scene) -> Mode:
        """The mode as it renders `scene`: cs184 mode keeps CS184's shading-side rule only for
        the course's files (`Scene.cs184_rules`); meshes and scenes built in code, which the
        course renderer cannot load, get `geometric_sides`."""
        if self.geometric_sides or scene.cs184_rules:
            return self
        return dataclasses.replace(self, geometric_sides=True)

    @property
    def environment_camera_only(self) -> bool:
        """Quirk (spec 4.2, 5.5): CS184 shows an environment map to camera rays only; bounce
        rays that escape pick up nothing. Physical mode sees it from every escaping ray."""
        return not self.physical

    def hemisphere_sample_count(self, n_lights: int, light_samples: int) -> int:
        """Spec 4.4: CS184 draws lights x l uniform-hemisphere samples."""
        if self.physical:
            return max(1, n_lights) * light_samples
        return n_lights * light_samples

    # -- BSDFs -------------------------------------------------------------------------------
    @property
    def exact_bsdfs(self) -> bool:
        """Quirks (spec 2.3): CS184's glass and microfacet formulas approximate (Schlick's Fresnel,
        ``1 / eta^2`` radiance scaling, Smith's Lambda with ``pi``, conductor Fresnel at the macro
        normal); physical mode evaluates them exactly. The BSDFs' ``exact`` argument."""
        return self.physical

    # -- scene -------------------------------------------------------------------------------
    def prepare_scene(self, scene: Scene) -> Scene:
        """The scene this mode renders: unchanged for cs184; for physical, area lights become
        geometry, duplicate lamp quads are dropped and emissive surfaces become sampled lights."""
        if not self.physical:
            return scene
        return _physical_scene(scene)


CS184 = Mode("cs184", physical=False)
PHYSICAL = Mode("physical", physical=True, geometric_sides=True)


def get_mode(name: str | Mode) -> Mode:
    """`Mode` by name: ``"cs184"`` or ``"physical"``."""
    if isinstance(name, Mode):
        return name
    modes = {"cs184": CS184, "physical": PHYSICAL}
    if name not in modes:
        raise ValueError(f"unknown mode {name!r}; expected 'cs184' or 'physical'")
    return modes[name]


# --------------------------------------------------------------------------------------------
# physical scene construction


def area_light_corners(light: Light) -> np.ndarray:
    """(4, 3) corners of an area light, counter-clockwise seen from the side D points to."""
    p, dx, dy = (np.asarray(a, np.float64) for a in (light.position, light.dim_x, light.dim_y))
    corners = np.array([p - dx / 2 - dy / 2, p + dx / 2 - dy / 2, p + dx / 2 + dy / 2, p - dx / 2 + dy / 2])
    n = np.cross(corners[1] - corners[0], corners[2] - corners[0])
    if np.dot(n, light.direction) < 0:
        corners = corners[::-1].copy()
    return corners


def duplicates_area_light(vertices: np.ndarray, light: Light, tol: float = 0.01) -> bool:
    """Does a mesh with these vertices lie in the rectangle of `light` (its visible stand-in)?

    The mesh must be planar within ``tol`` x the light's diagonal of the light's plane, and its
    centroid must fall inside the light's rectangle. The CB files' 0.8 x 0.6 'light' quad (1 cm
    below the ceiling, 4 mm off centre) duplicates the 0.6 x 0.8 area light this way.
    """
    p = np.asarray(light.position, np.float64)
    dx, dy = np.asarray(light.dim_x, np.float64), np.asarray(light.dim_y, np.float64)
    d = np.asarray(light.direction, np.float64)
    diag = float(np.linalg.norm(dx + dy))
    rel = vertices.astype(np.float64) - p
    if np.max(np.abs(rel @ d)) > tol * diag:
        return False
    c = rel.mean(axis=0)
    s = np.dot(c, dx) / np.dot(dx, dx)
    t = np.dot(c, dy) / np.dot(dy, dy)
    return abs(s) <= 0.5 and abs(t) <= 0.5


def _physical_scene(scene: Scene) -> Scene:
    materials = [scene.materials.material(i) for i in range(len(scene.materials))]
    emissive = scene.materials.is_emissive()
    area_lights = [lt for lt in scene.lights if lt.kind == LightKind.AREA]

    # 1. Drop emissive meshes that merely stand in for an area light (one lamp, described twice).
    keep_face = np.ones(scene.n_triangles, bool)
    mesh_ranges = []
    for name, first, count in scene.mesh_ranges:
        faces = scene.faces[first : first + count]
        mats = scene.face_material[first : first + count]
        if count and emissive[mats].all():
            verts = scene.vertices[np.unique(faces)]
            if any(duplicates_area_light(verts, lt) for lt in area_lights):
                keep_face[first : first + count] = False
                continue
        mesh_ranges.append((name, int(keep_face[:first].sum()), count))
    faces = scene.faces[keep_face]
    face_material = scene.face_material[keep_face]
    vertices, normals = scene.vertices, scene.normals

    # 2. Area lights also become geometry: two triangles, one-sided emission of radiance `color`.
    new_v, new_n, new_f, new_m = [vertices], [normals], [faces], [face_material]
    nv = vertices.shape[0]
    area_geometry = {}
    for lt in area_lights:
        area_geometry[id(lt)] = np.arange(2, dtype=np.int32) + sum(len(x) for x in new_f)
        corners = area_light_corners(lt).astype(np.float32)
        mat_id = len(materials)
        materials.append(
            Material(
                f"area-light:{lt.name}",
                BSDFKind.EMISSION,
                reflectance=(0, 0, 0),
                emission=tuple(map(float, lt.color)),
                two_sided_emission=False,
            )
        )
        new_v.append(corners)
        new_n.append(np.repeat(np.asarray(lt.direction, np.float32)[None], 4, axis=0))
        new_f.append(np.array([[0, 1, 2], [0, 2, 3]], np.int32) + nv)
        new_m.append(np.full(2, mat_id, np.int32))
        mesh_ranges.append((f"area-light:{lt.name}", sum(len(x) for x in new_f[:-1]), 2))
        nv += 4
    vertices = np.concatenate(new_v).astype(np.float32)
    normals = np.concatenate(new_n).astype(np.float32)
    faces = np.concatenate(new_f).astype(np.int32)
    face_material = np.concatenate(new_m).astype(np.int32)
    table = MaterialTable.from_materials(materials)

    # 3. Other emissive surfaces (meshes, spheres) are sampled too, as one MESH light. Area
    #    lights stay parallelogram-sampled lights; their new geometry only makes them visible.
    lights = [
        lt.copy_with(triangles=area_geometry[id(lt)]) if lt.kind == LightKind.AREA else lt
        for lt in scene.lights
    ]
    emissive = table.is_emissive()
    emissive[len(scene.materials) :] = False  # the area-light materials appended above
    tri = np.nonzero(emissive[face_material])[0].astype(np.int32)
    sph = (
        np.nonzero(emissive[scene.sphere_material])[0].astype(np.int32)
        if scene.n_spheres
        else np.zeros(0, np.int32)
    )
    if tri.size or sph.size:
        lights.append(Light(LightKind.MESH, np.zeros(3, np.float32), "emitters", triangles=tri, spheres=sph))
    return scene.replace(
        vertices=vertices,
        normals=normals,
        faces=faces,
        face_material=face_material,
        materials=table,
        lights=lights,
        mesh_ranges=mesh_ranges,
    )
