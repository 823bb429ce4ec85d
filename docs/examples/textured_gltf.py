# A textured glTF, written here with trimesh, loaded and rendered with the plain-mesh defaults.
import numpy as np
import trimesh
from PIL import Image

import gi_pathtracer as gp

# a 64 x 64 checkerboard (8 x 8 squares) as the base-colour map of a unit cube
i = np.arange(64) // 8
checker = np.where((i[:, None] + i[None, :]) % 2 == 0, 230, 40).astype(np.uint8)
image = Image.fromarray(np.stack([checker, checker // 2 + 60, 255 - checker], axis=2))
box = trimesh.creation.box()
box.unmerge_vertices()  # one UV per face corner
# each face shows the whole map: UVs from the two coordinates the face spans (the cube is +-0.5)
axis = np.abs(box.face_normals).argmax(axis=1)  # the axis each face is normal to
uv = np.zeros((len(box.vertices), 2))
for face, a in zip(box.faces, axis, strict=True):
    uv[face] = box.vertices[face][:, [c for c in range(3) if c != a]] + 0.5
material = trimesh.visual.material.PBRMaterial(baseColorTexture=image, metallicFactor=0.0)
box.visual = trimesh.visual.TextureVisuals(uv=uv, material=material)
box.apply_transform(trimesh.transformations.rotation_matrix(0.6, [0, 1, 0]))
box.export("checker_box.glb")

scene = gp.load_scene("checker_box.glb")  # SceneWarning: it has no light, so the defaults are added
r = gp.render(scene, spp=32, max_depth=3, resolution=(240, 180), aovs=("albedo",))
gp.save(r, "textured_gltf.png", aovs=False, rate=False)
gp.save(gp.render(scene, spp=8, max_depth=1, resolution=(240, 180), aovs=("albedo",)), "albedo.exr")
