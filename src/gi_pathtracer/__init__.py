"""gi_pathtracer: a readable, statistically tested path tracer for CS184 scenes.

Quick use::

    import gi_pathtracer as gp
    scene = gp.load_scene("scenes/cbox_spheres.dae")
    result = gp.render(scene, spp=16, max_depth=5, resolution=(160, 120))
    gp.save(result, "out.png")

The public names are imported on first use (PEP 562), so that ``gi-render`` starts, installs its
signal handlers and answers ``--help`` before NumPy and Embree load.
"""

__version__ = "0.1.0"

_PUBLIC = {
    "SceneError": "errors",
    "SceneWarning": "errors",
    "BSDFKind": "scene",
    "CameraInfo": "scene",
    "Light": "scene",
    "LightKind": "scene",
    "Material": "scene",
    "Scene": "scene",
    "SceneBuilder": "scene",
    "MaterialTable": "scene",
    "load_collada": "scene",
    "load_mesh": "scene",
    "load_scene": "scene",
    "RenderResult": "driver.result",
    "RenderSettings": "driver.settings",
    "render": "renderer",
    "save": "driver.result",
    "Camera": "camera",
    "Film": "film",
    "merge": "film",
    "load_checkpoint": "film",
    "FigureSet": "figures",
    "denoise": "denoising",
    "default_lights": "scene.default_lights",
}
#: Callable subpackages of the API: ``gp.check(image, scene, ...)`` (gi-check in Python) and
#: ``gp.figures(scenes, out, ...)`` (gi-figures).
_SUBPACKAGES = ("check", "figures")

__all__ = ["__version__", *_PUBLIC, *_SUBPACKAGES]


def __getattr__(name: str):
    import importlib  # imported here, so that it is not a public name of the package

    if name in _PUBLIC:
        value = getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
        globals()[name] = value
        return value
    try:  # submodules: gp.camera, gp.film, ...
        return importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError:
        raise AttributeError(f"module 'gi_pathtracer' has no attribute {name!r}") from None


def __dir__() -> list[str]:
    return sorted(__all__)
