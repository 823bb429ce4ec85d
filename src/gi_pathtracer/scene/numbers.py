"""The numeric policy of scenes: every number the renderer uses must be finite in float32 after
the file's transforms, within the range where the estimator's products stay finite, and the
offending element is named (docs/cli.md, "Robustness").

The renderer works in float32. A coordinate of 1e39 is infinite there, and one of 1e30 squares to
infinity inside an intersection test; either way the image comes out black, or NaN samples are
discarded. So the limits are:

* positions, lengths and radii: ``|x| <= LENGTH_LIMIT`` (1e18: a squared distance of three such
  coordinates is still finite in float32);
* radiance and intensity (emission, light colours): ``<= RADIANCE_LIMIT`` (1e30, leaving eight
  orders of magnitude for the estimator's 1/pdf and geometry factors);
* reflectance and transmittance: in [0, 1] per channel (a surface cannot return more light than
  it receives; 1e30 would overflow after two bounces);
* every other number (index of refraction, roughness, attenuation, clip planes): finite in
  float32;
* the camera: a non-singular, finite camera-to-world rotation part.

`check_scene` is called by every loader (COLLADA, meshes, `SceneBuilder.build`).
"""

from __future__ import annotations

import numpy as np

from ..errors import SceneError

FLOAT32_MAX = float(np.finfo(np.float32).max)
LENGTH_LIMIT = 1e18
RADIANCE_LIMIT = 1e30


def _bad(a, limit: float) -> np.ndarray:
    """Mask of the entries of `a` (last axis reduced) that are NaN, infinite or beyond `limit`."""
    x = np.asarray(a, np.float64)
    out = ~np.isfinite(x) | (np.abs(x) > limit)
    return out.reshape(x.shape[0], -1).any(axis=1) if x.ndim > 1 else out


def finite32(value, what: str, limit: float = FLOAT32_MAX) -> None:
    """`SceneError` naming `what` unless every number of `value` is finite with |x| <= `limit`."""
    x = np.asarray(value, np.float64).reshape(-1)
    if x.size and _bad(x, limit).any():
        shown = float(x[_bad(x, limit)][0])
        raise SceneError(f"{what} is {shown:g}: {_range(limit, np.isfinite(shown))}")


def _range(limit: float, finite: bool = True) -> str:
    if not finite:
        return "not a finite float32 number (NaN, or beyond 3.4e38 after the transforms)"
    if limit >= FLOAT32_MAX:
        return "not a finite float32 number"
    return f"outside the renderer's range (|x| <= {limit:g} in float32)"


def check_scene(scene) -> None:
    """Raise `SceneError` ``"<source>: <element>: <problem>"`` for the first number of `scene`
    that breaks the policy (module docstring); return None if there is none."""
    try:
        _check(scene)
    except SceneError as e:
        raise SceneError(f"{scene.source}: {e}") from None


def _check(scene) -> None:
    _check_meshes(scene)
    for i, name in enumerate(scene.sphere_names or [f"sphere{i}" for i in range(scene.n_spheres)]):
        finite32(scene.sphere_center[i], f"sphere '{name}': centre", LENGTH_LIMIT)
        finite32(scene.sphere_radius[i], f"sphere '{name}': radius", LENGTH_LIMIT)
    m = scene.materials
    for i, name in enumerate(m.names):
        what = f"material '{name}'"
        finite32(m.emission[i], f"{what}: emission", RADIANCE_LIMIT)
        for field in ("reflectance", "transmittance"):
            v = np.asarray(getattr(m, field)[i], np.float64)
            finite32(v, f"{what}: {field}")
            if np.any(v > 1):
                raise SceneError(
                    f"{what}: {field} ({', '.join(f'{x:g}' for x in v)}) is above 1 (a surface cannot return "
                    "more light than it receives)"
                )
        for field in ("ior", "roughness", "alpha", "eta", "k"):
            finite32(getattr(m, field)[i], f"{what}: {field}")
    for light in scene.lights:
        what = f"light '{light.name}'"
        finite32(light.color, f"{what}: colour", RADIANCE_LIMIT)
        for field in ("position", "dim_x", "dim_y"):
            finite32(getattr(light, field), f"{what}: {field}", LENGTH_LIMIT)
        finite32(light.attenuation, f"{what}: attenuation")
        finite32([light.falloff_angle, light.falloff_exponent], f"{what}: falloff")
    cam = scene.camera
    if cam is not None:
        what = f"camera '{cam.name}'"
        finite32(np.asarray(cam.matrix)[:3, 3], f"{what}: position", LENGTH_LIMIT)
        finite32(cam.matrix, f"{what}: matrix")
        finite32([cam.znear, cam.zfar], f"{what}: clip planes")
        det = float(np.linalg.det(np.asarray(cam.matrix, np.float64)[:3, :3]))
        if not (np.isfinite(det) and abs(det) > 1e-12):
            raise SceneError(
                f"{what}: the camera matrix is singular (determinant {det:g}): no view direction"
            )


def _check_meshes(scene) -> None:
    v = scene.vertices
    bad = _bad(v, LENGTH_LIMIT) if len(v) else np.zeros(0, bool)
    if bad.any():
        k = int(np.argmax(bad))
        raise SceneError(
            f"{_mesh_of_vertex(scene, k)}: vertex {k} is ({', '.join(f'{float(x):g}' for x in v[k])}): "
            f"{_range(LENGTH_LIMIT, bool(np.isfinite(v[k]).all()))}"
        )
    if len(scene.normals) and not np.all(np.isfinite(scene.normals)):
        k = int(np.argmax(~np.isfinite(scene.normals).all(axis=1)))
        raise SceneError(f"{_mesh_of_vertex(scene, k)}: the shading normal of vertex {k} is not finite")


def _mesh_of_vertex(scene, k: int) -> str:
    """The mesh that uses vertex `k` (by `Scene.mesh_ranges`), for messages."""
    uses = np.flatnonzero((scene.faces == k).any(axis=1))
    for name, first, count in scene.mesh_ranges:
        if uses.size and first <= uses[0] < first + count:
            return f"mesh '{name}'"
    return "a mesh"
