"""The defaults of a plain mesh (OBJ, PLY, STL, glTF, OFF, a trimesh object) that brings no light:
the same for ``gi-render model.obj`` and ``gp.load_scene("model.obj")`` + ``gp.render`` (stated
once, here; docs/api.md "Plain meshes are framed and lit").

* **Lights** (`default_lights`), as a studio product shot would have: a soft sky all around (a
  uniform environment of radiance 0.4 in every direction, so the background behind the object is
  a light gray in both modes and there is no horizon) and a key light, a directional "sun" of
  irradiance 1.5 arriving from above, in front (+Z, the camera's side) and to the right. Both are
  independent of the model's size and give the same light in both modes (an area or point key
  would not: CS184's area-light pdf and its point lights without falloff make them scale with the
  distance). An object of albedo 0.5 then shows its shape: lit side about twice the shadowed side,
  nothing clipped at CS184's tone map.
* **Framing** (`FRAMING`): ``camera="fit"``, CS184's placement showing the whole 800 x 600 view at
  any resolution (there is no course image to match, and CS184's crop at a small ``-r`` would show
  a part of the object).

`load_mesh` adds the lights with a `SceneWarning` saying so (``lights=[]`` for none, or your own);
`render` uses the framing unless a ``camera`` is given.
"""

from __future__ import annotations

import numpy as np

from .model import Light, LightKind, Scene

SKY_RADIANCE = 0.4
KEY_IRRADIANCE = 1.5
#: Where the key light comes from (toward the light): up, front, right.
KEY_DIRECTION = np.array([0.5, 1.0, 0.8]) / np.linalg.norm([0.5, 1.0, 0.8])
#: The names `default_lights` gives its lights (how `without_defaults` tells them from the scene's own).
DEFAULT_NAMES = ("default-sky", "default-key")
#: The ``camera`` setting a plain mesh is rendered with unless one is given.
FRAMING = "fit"


def default_lights(scene: Scene | None = None) -> list[Light]:
    """The plain-mesh default lights: the sky and the key light (see the module's text).

    Parameters
    ----------
    scene : Scene, optional
        Unused: the lights are the same for any scene (neither depends on its size).

    Returns
    -------
    list of Light
        ``[sky, key]``: an ENVIRONMENT light without a map (uniform radiance 0.4 all around)
        named ``default-sky`` and a DIRECTIONAL light of irradiance 1.5 named ``default-key``.
    """
    sky_name, key_name = DEFAULT_NAMES
    key = Light(LightKind.DIRECTIONAL, (KEY_IRRADIANCE,) * 3, key_name, direction=KEY_DIRECTION)
    sky = Light(LightKind.ENVIRONMENT, (SKY_RADIANCE,) * 3, sky_name)  # no map: uniform
    return [sky, key]


def without_defaults(scene: Scene) -> Scene:
    """`scene` without the lights `default_lights` gave it (a map given to light a plain mesh
    replaces them, in ``gp.render(..., envmap=...)`` as with ``gi-render -e``); other lights stay."""
    kept = [x for x in scene.lights if x.name not in DEFAULT_NAMES]
    return scene if len(kept) == len(scene.lights) else scene.replace(lights=kept)


def describe() -> str:
    """The sentence that says what was added (gi-render's note, `load_mesh`'s SceneWarning)."""
    return (
        f"added a sky (radiance {SKY_RADIANCE:g} from every direction: the background is light gray) and a "
        f"key light (directional, irradiance {KEY_IRRADIANCE:g}, from above and in front)"
    )
