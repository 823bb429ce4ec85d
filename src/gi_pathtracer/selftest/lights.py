"""Ground truths for every light kind, in both modes: a diffuse floor (albedo a) seen along one
ray, lit by one light, one bounce. Its radiance toward the viewer is ``a / pi x E`` with the
irradiance E in closed form -- and CS184's quirks give their own closed forms (spec 4).
"""

from __future__ import annotations

import math

import numpy as np

from .. import stats
from ..scene.model import Light, LightKind
from .registry import check, exact
from .scenes import (
    DARK,
    ceiling_lamp,
    glow,
    horizontal_quad,
    plane_scene,
    rectangle_form_factor,
    samples_along,
)

ALBEDO = 0.5
N = 60_000
ORIGIN = np.array([0.3, 0.6, 1.0])
VIEW = -ORIGIN / np.linalg.norm(ORIGIN)  # hits the floor at the origin


N_H = 10 * N  # uniform hemisphere samples rarely find a small light: ten times as many paths


def along(scene, mode: str, seed: int, n: int | None = None, origin=ORIGIN, d=VIEW, **settings) -> np.ndarray:
    if n is None:
        n = N_H if settings.get("hemisphere") else N
    settings.setdefault("max_depth", 1)
    settings.setdefault("light_samples", 4)
    return samples_along(scene, origin, d, n, seed, mode=mode, **settings)


STRATEGIES = {"light sampling": {}, "-H": {"hemisphere": True}, "MIS": {"mis": True}}


def strategies(mode: str) -> dict[str, dict]:
    return STRATEGIES if mode == "physical" else {k: v for k, v in STRATEGIES.items() if k != "MIS"}


def physical_strategies(label: str, scene, seed: int, expected) -> list[stats.Result]:
    """Light sampling, -H and MIS of physical mode against one expectation (seeds seed, seed + 1, ...)."""
    return [
        stats.against_value(f"{label}, physical, {w}", along(scene, "physical", seed + i, **s), expected)
        for i, (w, s) in enumerate(strategies("physical").items())
    ]


def area_light_truths(Le: float, h: float, wx: float, wz: float, albedo: float) -> tuple[float, float]:
    """Outgoing radiance of a diffuse floor point straight below the centre of a wx x wz lamp of
    radiance Le at height h: physically (four corner rectangles' form factors) and as CS184
    estimates it (its pdf is dist / (A cos'), spec 4.1: Le int cos cos' / r dA, by quadrature)."""
    physical = albedo * Le * 4 * rectangle_form_factor(wx / 2, wz / 2, h)
    k = 2000
    x = (np.arange(k) + 0.5) / k * wx - wx / 2
    z = (np.arange(k) + 0.5) / k * wz - wz / 2
    X, Z = np.meshgrid(x, z)
    r = np.sqrt(X**2 + Z**2 + h * h)
    cs184 = albedo / math.pi * Le * np.sum((h / r) * (h / r) / r) * (wx / k) * (wz / k)
    return physical, float(cs184)


@check(
    "area light", "both", "closed form: form factor (physical); quadrature of CS184's dist-weighted integral"
)
def area_light():
    Le, h, wx, wz = 10.0, 1.5, 0.6, 0.8
    lamp = ceiling_lamp(Le, h, wx, wz)
    scene = plane_scene(lamp, ALBEDO)
    physical, cs184 = area_light_truths(Le, h, wx, wz, ALBEDO)
    out = physical_strategies("area light", scene, 10, physical)
    out.append(stats.against_value("area light, cs184, light sampling", along(scene, "cs184", 13), cs184))
    # in cs184 mode an area light is not geometry: -H samples never find it
    out.append(
        exact(
            "area light, cs184, -H sees no lamp",
            along(scene, "cs184", 14, hemisphere=True).max(),
            0.0,
        )
    )
    return out


@check("point light", "both", "closed form: I cos / d^2 (physical), I cos (CS184: no falloff)")
def point_light():
    intensity = 2.0
    pos = np.array([0.2, 1.5, -0.1])
    scene = plane_scene(
        Light(LightKind.POINT, np.full(3, intensity, np.float32), "pt", position=pos.astype(np.float32))
    )
    dist = np.linalg.norm(pos)
    cos = pos[1] / dist
    return [
        exact(
            "point light, physical",
            along(scene, "physical", 1, n=16).mean(axis=0),
            ALBEDO / math.pi * intensity * cos / dist**2,
        ),
        exact(
            "point light, cs184",
            along(scene, "cs184", 2, n=16).mean(axis=0),
            ALBEDO / math.pi * intensity * cos,
        ),
    ]


@check(
    "spot light", "both", "closed form: I cos^e(axis) / d^2 inside the cone, 0 outside (physical); 0 (CS184)"
)
def spot_light():
    intensity, e, full_angle = 3.0, 2.0, 70.0
    pos = np.array([0.2, 1.5, -0.1])
    axis = np.array([0.0, -1.0, 0.0])
    spot = Light(
        LightKind.SPOT,
        np.full(3, intensity, np.float32),
        "spot",
        position=pos.astype(np.float32),
        direction=axis.astype(np.float32),
        falloff_angle=full_angle,
        falloff_exponent=e,
    )
    scene = plane_scene(spot)
    dist = np.linalg.norm(pos)
    cos_axis = (-pos / dist) @ axis
    assert cos_axis > math.cos(math.radians(full_angle / 2))  # the floor point is inside the cone
    inside = ALBEDO / math.pi * intensity * cos_axis**e / dist**2 * (pos[1] / dist)
    far = np.array([3.0, 0.0, 0.0])  # outside the cone
    d_far = (far - ORIGIN) / np.linalg.norm(far - ORIGIN)
    return [
        exact("spot light inside the cone, physical", along(scene, "physical", 1, n=16).mean(axis=0), inside),
        exact("spot light outside the cone, physical", along(scene, "physical", 2, n=16, d=d_far).max(), 0.0),
        exact("spot light, cs184 (emits nothing)", along(scene, "cs184", 3, n=16).max(), 0.0),
    ]


@check("directional light", "both", "closed form: E cos; CS184 along its w = 1 direction (spec 4.2)")
def directional_light():
    color = 1.5
    true_dir = np.array([0.3, 1.0, 0.2]) / np.linalg.norm([0.3, 1.0, 0.2])
    quirk_dir = np.array([-0.5, 1.0, 0.1]) / np.linalg.norm([-0.5, 1.0, 0.1])
    sun = Light(
        LightKind.DIRECTIONAL,
        np.full(3, color, np.float32),
        "sun",
        direction=true_dir.astype(np.float32),
        direction_cs184=quirk_dir.astype(np.float32),
    )
    scene = plane_scene(sun)
    return [
        exact(
            "directional light, physical",
            along(scene, "physical", 1, n=16).mean(axis=0),
            ALBEDO / math.pi * color * true_dir[1],
        ),
        exact(
            "directional light, cs184",
            along(scene, "cs184", 2, n=16).mean(axis=0),
            ALBEDO / math.pi * color * quirk_dir[1],
        ),
    ]


@check("ambient light", "both", "closed form: a L_sky (its samples); CS184's escaped rays see black")
def ambient_light():
    L = 0.8
    scene = plane_scene(Light(LightKind.AMBIENT, np.full(3, L, np.float32), "sky"))
    out = physical_strategies("ambient", scene, 20, ALBEDO * L)
    out.append(stats.against_value("ambient, cs184, light sampling", along(scene, "cs184", 25), ALBEDO * L))
    out.append(
        exact(
            "ambient, cs184, -H (escaped samples see black)",
            along(scene, "cs184", 26, hemisphere=True).max(),
            0.0,
        )
    )
    return out


@check(
    "emissive sphere",
    "both",
    "closed form: a L (r/d)^2 cos (a sphere above the horizon); CS184 never samples it",
)
def emissive_sphere():
    Le, c, r = 4.0, np.array([0.3, 1.2, 0.1]), 0.3
    scene = plane_scene(DARK, ALBEDO, extra_materials=[glow(Le)], spheres=[(tuple(c), r, 1)])
    d = np.linalg.norm(c)
    expected = ALBEDO * Le * (r / d) ** 2 * (c[1] / d)
    out = physical_strategies("emissive sphere", scene, 30, expected)
    out.append(
        stats.against_value(
            "emissive sphere, cs184, -H", along(scene, "cs184", 34, hemisphere=True), expected
        )
    )
    out.append(
        exact(
            "emissive sphere, cs184, light sampling (emitters are hit only)",
            along(scene, "cs184", 35).max(),
            0.0,
        )
    )
    return out


@check("emissive mesh", "both", "closed form: a Le F (a rectangle's form factor); CS184 never samples it")
def emissive_mesh():
    Le, h = 3.0, 1.2
    scene = plane_scene(DARK, ALBEDO, [(horizontal_quad((0, h, 0), 0.3, 0.4), 1)], [glow(Le)])
    expected = ALBEDO * Le * 4 * rectangle_form_factor(0.3, 0.4, h)
    out = physical_strategies("emissive mesh", scene, 40, expected)
    out.append(
        stats.against_value("emissive mesh, cs184, -H", along(scene, "cs184", 44, hemisphere=True), expected)
    )
    out.append(exact("emissive mesh, cs184, light sampling", along(scene, "cs184", 45).max(), 0.0))
    return out


def _with_env(scene, image: np.ndarray):
    from ..driver.tiles import with_environment
    from ..lights.environment import EnvironmentMap

    return with_environment(scene, EnvironmentMap(image.astype(np.float32), "selftest-sky"))


@check(
    "environment map",
    "both",
    "closed forms: constant and half-bright skies (quadrature of the bilinear "
    "horizon); pinned directions of CS184's lat-long convention",
)
def environment_map():
    from scipy import integrate

    E = 0.7
    const = _with_env(plane_scene(DARK, ALBEDO), np.full((16, 32, 3), E))
    out = physical_strategies("constant sky", const, 50, ALBEDO * E)
    out.append(
        stats.against_value("constant sky, cs184, light sampling", along(const, "cs184", 54), ALBEDO * E)
    )
    out.append(
        exact(
            "constant sky, cs184, -H (escaped samples see black)",
            along(const, "cs184", 55, hemisphere=True).max(),
            0.0,
        )
    )
    # the upper half of the map bright: the floor sees L except in the half texel of bilinear
    # blending above the horizon (rows are 180 / h degrees apart)
    h, L = 128, 1.5
    img = np.zeros((h, 2 * h, 3))
    img[: h // 2] = L
    theta_a, dtheta = (h // 2 - 0.5) * math.pi / h, math.pi / h

    def radiance(t: float) -> float:
        return L if t <= theta_a else L * (1 - (t - theta_a) / dtheta)

    irr = (
        2
        * math.pi
        * integrate.quad(
            lambda t: radiance(t) * math.cos(t) * math.sin(t), 0, math.pi / 2, points=[theta_a], epsabs=1e-12
        )[0]
    )
    half = _with_env(plane_scene(DARK, ALBEDO), img)
    for i, (w, s) in enumerate({"light sampling": {}, "MIS": {"mis": True}}.items()):
        out.append(
            stats.against_value(
                f"half sky, physical, {w}", along(half, "physical", 56 + i, **s), ALBEDO / math.pi * irr
            )
        )
    out.append(stats.against_value("half sky, cs184", along(half, "cs184", 58), ALBEDO / math.pi * irr))
    out += pinned_directions()
    return out


def pinned_directions() -> list[stats.Result]:
    """Spec 4.2: theta = acos(y) (row 0 is +Y), phi = atan2(-z, x) + pi; so +X is the middle
    column, -Z three quarters across, +Z one quarter, and the camera sees them there."""
    from ..lights import LightSet
    from ..modes import get_mode

    h, w = 8, 16
    img = np.zeros((h, w, 3), np.float32)
    img[..., 0] = np.arange(w)[None, :]  # red = column, green = row
    img[..., 1] = np.arange(h)[:, None]
    scene = _with_env(plane_scene(None), img)
    lights = LightSet(scene, get_mode("cs184"))
    dirs = np.array([[1, 0, 0], [0, 0, -1], [0, 0, 1], [0, 1, 0]], np.float32)
    seen = lights.camera_background(dirs)
    # at a texel boundary bilinear look-ups average the two neighbours: column w/2 - 1/2 etc.
    expected_col = [w / 2 - 0.5, 3 * w / 4 - 0.5, w / 4 - 0.5]
    out = [
        exact(f"+X, -Z, +Z land in columns {expected_col}", seen[:3, 0], expected_col, atol=1e-4),
        exact("the horizon is the middle row", seen[:3, 1], h / 2 - 0.5, atol=1e-4),
        exact("+Y is row 0", seen[3, 1], 0.0, atol=1e-4),
    ]
    return out
