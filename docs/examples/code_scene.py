# A scene built in code: a smooth torus on a flat-shaded slab (the 30-degree crease keeps the
# slab's edges sharp), lit by the plain-mesh default lights.
import numpy as np
import trimesh

import gi_pathtracer as gp

b = gp.SceneBuilder()
b.add_mesh(trimesh.creation.box(extents=(3, 0.2, 2)), gp.Material("slab", reflectance=(0.6, 0.6, 0.6)))
torus = trimesh.creation.torus(0.6, 0.25)  # smooth: its angle-weighted normals, no crease
torus.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))  # lying flat
b.add_mesh(torus.apply_translation((0, 0.35, 0)), gp.Material("red", reflectance=(0.7, 0.15, 0.1)))
for light in gp.default_lights():  # gi-render's sky and key light
    b.add_light(light)
b.set_camera(eye=(0, 3.2, 3.8), target=(0, 0.3, 0), hfov=45)
r = gp.render(b.build(), spp=32, max_depth=3, resolution=(240, 180), camera="file")
gp.save(r, "code_scene.png", rate=False)
