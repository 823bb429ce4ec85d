"""Default lights for a plain mesh that brings none (`gi-render model.glb` should not be black).

Two lights, as a studio preview would have: a uniform sky (CS184's ambient light, radiance 0.4
over the +Y hemisphere) and a key light, a directional "sun" of irradiance 1.5 arriving from
above, in front (+Z, the camera's side) and to the right. Both are independent of the model's
size and give the same light in both modes (an area or point key would not: CS184's area-light
pdf and its point lights without falloff make them scale with the distance). An object of albedo
0.5 then shows its shape: lit side about 3x the shadowed side, nothing clipped at CS184's tone map.
"""

from __future__ import annotations

import numpy as np

from .model import Light, LightKind, Scene

SKY_RADIANCE = 0.4
KEY_IRRADIANCE = 1.5
#: Where the key light comes from (toward the light): up, front, right.
KEY_DIRECTION = np.array([0.5, 1.0, 0.8]) / np.linalg.norm([0.5, 1.0, 0.8])


def default_lights(scene: Scene) -> list[Light]:
    """The sky and the key light (the same for any `scene`: neither depends on its size)."""
    key = Light(LightKind.DIRECTIONAL, (KEY_IRRADIANCE,) * 3, "default-key", direction=KEY_DIRECTION)
    sky = Light(LightKind.AMBIENT, (SKY_RADIANCE,) * 3, "default-sky")
    return [sky, key]


def describe() -> str:
    """The line gi-render prints when it adds them."""
    return (
        f"added a sky (ambient light, radiance {SKY_RADIANCE:g}) and a key light (directional, "
        f"irradiance {KEY_IRRADIANCE:g}, from above and in front); give lights in a .dae or -e for others"
    )
