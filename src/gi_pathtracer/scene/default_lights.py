"""Default lights for a plain mesh that brings none (`gi-render model.glb` should not be black).

Two lights, as a studio preview would have: a uniform sky (CS184's ambient light, radiance 0.4
over the +Y hemisphere) and a key area light, a square of side half the bounding-box diagonal,
radiance 6, at one diagonal from the object's centre, above it and toward the camera side (+Z)
and to the right, facing the centre. An object of albedo 0.5 then shows its shape: lit side
about 3x the shadowed side, nothing clipped at CS184's tone map.
"""

from __future__ import annotations

import numpy as np

from .model import Light, LightKind, Scene

SKY_RADIANCE = 0.4
KEY_RADIANCE = 6.0
#: Where the key light sits, as a direction from the object's centre (up, front, right).
KEY_DIRECTION = np.array([0.5, 1.0, 0.8]) / np.linalg.norm([0.5, 1.0, 0.8])


def default_lights(scene: Scene) -> list[Light]:
    """The sky and the key light for `scene` (sized and placed from its bounding box)."""
    lo, hi = scene.bounds()
    centre = (lo + hi) / 2
    diag = float(np.linalg.norm(hi - lo)) or 1.0
    position = centre + diag * KEY_DIRECTION
    facing = -KEY_DIRECTION  # toward the centre
    side = np.cross(facing, [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    other = np.cross(side, facing)
    size = diag / 2
    key = Light(
        LightKind.AREA,
        (KEY_RADIANCE,) * 3,
        "default-key",
        position=position,
        direction=facing,
        dim_x=side * size,
        dim_y=other * size,
    )
    sky = Light(LightKind.AMBIENT, (SKY_RADIANCE,) * 3, "default-sky")
    return [sky, key]


def describe() -> str:
    """The line gi-render prints when it adds them."""
    return (
        f"added a sky (ambient light, radiance {SKY_RADIANCE:g}) and a key area light "
        f"(radiance {KEY_RADIANCE:g}, above and in front); give lights in a .dae or -e for others"
    )
