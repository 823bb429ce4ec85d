"""Materials of plain meshes, as trimesh reads them: glTF PBR, OBJ/MTL colours, PLY face and
vertex colours (`materials_of`), and the triangle meshes of a loaded trimesh object."""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import SceneWarning
from .material import Material

#: The plain-mesh default: diffuse 0.5 gray (CS184's default material too).
DEFAULT_MATERIAL = Material("default-diffuse-0.5")
MAX_COLOUR_MATERIALS = 64  # distinct face colours kept as materials; more are averaged


def geometries(loaded) -> list:
    """The triangle meshes of a loaded object, scene-graph transforms applied."""
    import trimesh

    if isinstance(loaded, trimesh.Scene):
        out = []  # (not `dump`: its copies lose the normals a file gave, see `file_normals`)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for node in loaded.graph.nodes_geometry:
                transform, name = loaded.graph[node]
                g = loaded.geometry.get(name)
                if isinstance(g, trimesh.Trimesh):
                    g = g.copy(include_cache=True)
                    g.apply_transform(transform)
                    g.metadata.setdefault("name", name)
                    out.append(g)
        return out
    return [loaded] if isinstance(loaded, trimesh.Trimesh) else []


def mesh_uv(mesh) -> np.ndarray | None:
    """A trimesh mesh's per-vertex texture coordinates, or None."""
    uv = getattr(getattr(mesh, "visual", None), "uv", None)
    if uv is None:
        return None
    uv = np.asarray(uv, np.float64)
    return uv if uv.shape == (len(mesh.vertices), 2) and np.all(np.isfinite(uv)) else None


def file_normals(mesh) -> np.ndarray | None:
    """The vertex normals a trimesh mesh was loaded with (OBJ ``vn``, glTF/PLY normals), or None
    when it has none (trimesh would compute corner averages on first access: not the file's)."""
    if "vertex_normals" not in mesh._cache:
        return None
    n = np.asarray(mesh.vertex_normals, np.float64)
    usable = n.shape == np.shape(mesh.vertices) and np.all(np.isfinite(n))
    return n if usable and np.all(np.linalg.norm(n, axis=1) > 0) else None  # else computed


def materials_of(mesh, name: str) -> tuple[list[Material], np.ndarray]:
    """The materials a trimesh mesh describes, and each face's index into them.

    * glTF PBR (`PBRMaterial`): base colour -> diffuse reflectance, its texture (with UVs) -> the
      material's albedo map (without UVs: the factor times the texture's mean, decoded from
      sRGB); metallic >= 0.5 -> the microfacet conductor with Beckmann alpha = roughness^2 and,
      per channel, the real index of refraction whose normal-incidence Fresnel equals the base
      colour (k = 0); emissive factor -> emission.
    * OBJ/MTL (`SimpleMaterial`): the diffuse colour ``Kd`` -> diffuse reflectance; a ``map_Kd``
      image (with UVs) -> the albedo map, alone.
    * Face or vertex colours (PLY, OFF): decoded from sRGB; each distinct face colour becomes a
      diffuse material (up to 64; more are averaged into one, with a warning).
    * Nothing: diffuse 0.5 gray.
    """
    n_faces = len(mesh.faces)
    visual = getattr(mesh, "visual", None)
    kind = getattr(visual, "kind", None)
    zeros = np.zeros(n_faces, np.int32)
    if kind == "texture" or type(visual).__name__ == "TextureVisuals":
        mat = getattr(visual, "material", None)
        textured = mesh_uv(mesh) is not None
        return (
            [_from_trimesh_material(mat, name, textured)] if mat is not None else [DEFAULT_MATERIAL]
        ), zeros
    if kind in ("face", "vertex"):
        rgb = np.asarray(visual.face_colors, np.float64)[:, :3] / 255.0
        colours, inverse = np.unique(np.round(rgb, 4), axis=0, return_inverse=True)
        if len(colours) > MAX_COLOUR_MATERIALS:
            warnings.warn(
                f"{name}: {len(colours)} distinct face colours averaged into one material",
                SceneWarning,
                stacklevel=3,
            )
            colours, inverse = rgb.mean(axis=0, keepdims=True), zeros
        mats = [Material(f"{name}:colour{i}", reflectance=_srgb_to_linear(c)) for i, c in enumerate(colours)]
        return mats, np.asarray(inverse, np.int32).reshape(-1)
    return [DEFAULT_MATERIAL], zeros


def _from_trimesh_material(mat, name: str, textured: bool = False) -> Material:
    from trimesh.visual.material import PBRMaterial

    texture = None
    if isinstance(mat, PBRMaterial):
        base = np.ones(3) if mat.baseColorFactor is None else np.asarray(mat.baseColorFactor, float)[:3] / 255
        if mat.baseColorTexture is not None and textured:  # the map, times the factor
            texture = mat.baseColorTexture
        elif mat.baseColorTexture is not None:  # no UVs: the map's mean colour tints the factor
            tex = np.asarray(mat.baseColorTexture.convert("RGB"), np.float64) / 255.0
            base = base * _srgb_to_linear(tex.reshape(-1, 3)).mean(axis=0)
        emission = np.zeros(3) if mat.emissiveFactor is None else np.asarray(mat.emissiveFactor, float)[:3]
        metallic = 1.0 if mat.metallicFactor is None else float(mat.metallicFactor)
        roughness = 1.0 if mat.roughnessFactor is None else float(mat.roughnessFactor)
        label = f"{name}:{mat.name or 'pbr'}"
        if metallic >= 0.5:
            f0 = np.clip(base, 0.0, 0.99)
            eta = (1 + np.sqrt(f0)) / (1 - np.sqrt(f0))  # ((eta - 1) / (eta + 1))^2 = f0
            return Material(
                label,
                "microfacet",
                alpha=max(roughness**2, 1e-3),
                eta=tuple(eta),
                k=(0, 0, 0),
                emission=emission,
            )
        return Material(
            label, "diffuse", reflectance=tuple(np.clip(base, 0, 1)), emission=emission, texture=texture
        )
    label = f"{name}:{getattr(mat, 'name', None) or 'mtl'}"
    image = getattr(mat, "image", None)
    if image is not None and textured:  # OBJ/MTL map_Kd: the map alone is the albedo
        return Material(label, reflectance=(1.0, 1.0, 1.0), texture=image)
    diffuse = getattr(mat, "diffuse", None)
    if diffuse is not None:
        return Material(label, reflectance=np.asarray(diffuse)[:3] / 255)
    return DEFAULT_MATERIAL


def _srgb_to_linear(c: np.ndarray) -> np.ndarray:
    import colour

    return np.asarray(colour.cctf_decoding(np.clip(c, 0, 1), function="sRGB"), np.float64)
