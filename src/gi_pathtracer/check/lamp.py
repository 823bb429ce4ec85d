"""Shadow rays that end exactly on a light sample, in double precision.

A student's shadow ray from p to an area light's sample x that stops exactly at x (``max_t =
dist``, or the origin pushed ``EPS_F`` along wi *and* ``max_t = dist - EPS_F``) is blocked by
the lamp's own emissive quad wherever that quad lies before x. The course boxes place the quad
in the light's plane (the lamp described twice: spec section 4.3), but in CS184's double
precision it is not quite there: its node transform tilts it by ~5e-8 across its width, and
its positions were read as C floats while the light's frame was read as doubles. So the quad
lies a hair before x on part of the lamp, where it blocks, and a hair beyond on the rest, where
it does not. Which part is set by the scene's numbers alone, so the slip's size is no free
constant: this module reproduces it from `Scene.course_doubles`, the geometry as the course
holds it (float32 numbers cannot: they round the tilt away).
"""

from __future__ import annotations

import numpy as np

from ..scene.model import CourseDoubles, LightKind, Scene

#: The segment's end in t, with room for float64 rounding (1e-16) but not for the course quad's
#: tilt, which puts its crossing 1e-8 or more from the end everywhere but on one line
END = 1 + 1e-12


def _course_doubles(scene: Scene, light_index: int):
    """(vertices, frame) in double precision for light `light_index` of `scene`: the course's
    where the scene has them and they still describe it, else the float32 ones promoted."""
    light = scene.lights[light_index]
    frame32 = (light.position, light.dim_x, light.dim_y)
    cd = scene.course_doubles
    if (
        cd is not None
        and cd.vertices.shape == scene.vertices.shape
        and len(cd.light_frames) == len(scene.lights)
    ):
        frame = cd.light_frames[light_index]
        size = 1 + float(np.abs(scene.vertices).max(initial=0))
        close = frame is not None and all(
            np.allclose(a, b, rtol=0, atol=1e-6 * size) for a, b in zip(frame, frame32, strict=True)
        )
        if close and np.allclose(cd.vertices, scene.vertices, rtol=0, atol=1e-6 * size):
            return cd.vertices, frame
    return scene.vertices.astype(np.float64), tuple(np.asarray(a, np.float64) for a in frame32)


def _lamp_faces(scene: Scene, vertices: np.ndarray, frame, epsilon: float):
    """(the emissive faces whose three vertices lie within `epsilon` of the plane of the light
    whose `frame` is given, the plane's unit normal)."""
    position, dim_x, dim_y = frame
    normal = np.cross(dim_x, dim_y)
    normal /= np.linalg.norm(normal)
    faces = scene.faces[scene.materials.is_emissive()[scene.face_material]]
    in_plane = np.all(np.abs((vertices[faces] - position) @ normal) <= epsilon, axis=1)
    return faces[in_plane], normal


def lamp_quad(scene: Scene, light_index: int, epsilon: float):
    """The emissive triangles lying in area light `light_index`'s plane (within `epsilon`):
    ``(triangles (T, 3, 3) float64, frame (position, dim_x, dim_y) float64)``; T may be 0."""
    vertices, frame = _course_doubles(scene, light_index)
    return vertices[_lamp_faces(scene, vertices, frame, epsilon)[0]], frame


#: The course boxes' lamp tilt: their quad's node transform carries Blender's rotation rounding,
#: a 1.62921e-7 entry that lifts one edge of the 0.6 m quad ~5e-8 above the light's plane and
#: drops the other as far (its line through the plane lies 0.06 m off the quad's centre once its
#: C-float positions are counted)
COURSE_TILT = 1.62921e-7


def as_course_file(scene: Scene) -> Scene:
    """`scene` with its area lights' lamp quads tilted as the course's own files hold theirs in
    double precision: by `COURSE_TILT` along the light's `dim_y`, through the light's centre.
    The project's scenes put the quad 1e-8 above the plane (positions read as C floats), where
    rays that end on a light sample never reach it, so this slip changes nothing there; the
    course's files tilt it, and there it shows (`combine.showing` renders it so)."""
    vertices = (scene.course_doubles.vertices if scene.course_doubles else scene.vertices).astype(np.float64)
    frames = []
    for i, light in enumerate(scene.lights):
        if light.kind != LightKind.AREA:
            frames.append(None)
            continue
        frame = _course_doubles(scene, i)[1]
        frames.append(frame)
        position, _, dim_y = frame
        faces, normal = _lamp_faces(scene, vertices, frame, 1e-6)
        near = np.unique(faces)  # the quad's vertices
        r = vertices[near] - position
        height = (r @ dim_y) / np.linalg.norm(dim_y) * COURSE_TILT
        vertices[near] = position + r + (height - r @ normal)[:, None] * normal
    return scene.replace(course_doubles=CourseDoubles(vertices, tuple(frames)))


def sample_points(frame, u: np.ndarray) -> np.ndarray:
    """(M, 3) float64 light samples ``position + (u0 - 1/2) dim_x + (u1 - 1/2) dim_y``, the
    course's `AreaLight::sample_L` in double precision, for the uniforms `u` (M, >= 2)."""
    position, dim_x, dim_y = frame
    u64 = u[:, :2].astype(np.float64) - 0.5
    return position + u64[:, :1] * dim_x + u64[:, 1:2] * dim_y


def crosses_before_end(p: np.ndarray, x: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(M,) bool: the segment from p to x (M, 3) float64 crosses one of `triangles` (T, 3, 3)
    at ``0 < t <= 1`` (x itself counts: a ray whose ``max_t`` is its end keeps a hit there, so a
    quad exactly in the plane, as in float32 geometry, blocks every sample on it; `END` allows
    for float64's rounding). Moller-Trumbore in float64, one triangle at a time (a lamp has two)."""
    d = x - p
    blocked = np.zeros(len(p), bool)
    for v0, v1, v2 in triangles:
        e1, e2 = v1 - v0, v2 - v0
        h = np.cross(d, e2)
        det = h @ e1
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1 / det
            s = p - v0
            u = inv * np.einsum("ij,ij->i", s, h)
            q = np.cross(s, e1)
            v = inv * np.einsum("ij,ij->i", d, q)
            t = inv * (q @ e2)
        blocked |= (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t <= END)
    return blocked
