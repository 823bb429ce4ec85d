"""gi_pathtracer: a readable, statistically tested path tracer for CS184 scenes.

Quick use::

    import gi_pathtracer as gp
    scene = gp.load_scene("scenes/cbox_spheres.dae")
    result = gp.render(scene, spp=16, max_depth=5, resolution=(160, 120))
    gp.save(result, "out.png")
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import SceneError, SceneWarning
from .scene import BSDFKind, CameraInfo, Light, LightKind, Material, Scene, load_collada, load_mesh, load_scene
from .render import RenderResult, RenderSettings, render, save

__all__ = [
    "__version__", "BSDFKind", "CameraInfo", "Light", "LightKind", "Material", "RenderResult",
    "RenderSettings", "Scene", "SceneError", "SceneWarning", "load_collada", "load_mesh",
    "load_scene", "render", "save",
]
