"""Ground truths for the estimator itself: the white furnace (every depth, -o 0, every Russian-
roulette rule, both direct-lighting strategies, MIS), adaptive sampling, the thin lens, and the
recursive integrator on its own.

The furnace is a closed box whose diffuse walls (albedo a) emit Le: the radiance seen from
inside along any ray is exactly ``Le (1 + a + ... + a^m)`` with m bounces, and ``Le a^m`` for
the light of exactly m bounces (``-o 0``), in both modes.
"""

from __future__ import annotations

import math

import numpy as np

from .. import stats
from .power import detectable, half_heavier, with_power
from .registry import check, exact
from .scenes import (
    DARK,
    box_enclosure,
    ceiling_lamp,
    glow,
    horizontal_quad,
    plane_scene,
    rectangle_form_factor,
    samples_along,
    sphere_directions,
)

A, LE = 0.5, 1.0
N = 60_000


def furnace_value(m: int, accumulate: bool = True) -> float:
    return LE * (sum(A**k for k in range(m + 1)) if accumulate else A**m)


def furnace(n: int, seed: int, mode: str, m: int, integrator: str = "wavefront", **settings) -> np.ndarray:
    scene = box_enclosure(A, LE)
    return samples_along(
        scene,
        np.zeros(3),
        sphere_directions(n, seed),
        n,
        seed,
        mode=mode,
        integrator=integrator,
        max_depth=m,
        light_samples=2,
        **settings,
    )


@check("m = 0 (emission only)", "both", "closed form: Le exactly")
def furnace_m0():
    out = []
    for mode in ("cs184", "physical"):
        L = furnace(2000, 1, mode, 0)
        out.append(exact(f"furnace m=0 {mode}", L.mean(axis=0), LE, rtol=1e-6))
        out.append(exact(f"furnace m=0 {mode}: every path", np.ptp(L), 0.0, atol=1e-6))
    return out


@check(
    "m = 1 and m > 1 with light (importance) or hemisphere (-H) sampling, MIS",
    "both",
    "closed form: Le sum a^k",
)
def furnace_depths():
    # CS184 samples only area lights, so its furnace (emitting walls) needs -H. Physical mode
    # samples the walls as a mesh light: plain light sampling of a wall from a point near the
    # edge it shares with another has a heavy-tailed 1/r^2 weight (its SE converges too slowly
    # to be a reliable test), so physical light sampling is tested here through MIS, and on its
    # own by the light checks (lit floors, emissive meshes and spheres).
    cases = [("cs184", True, False), ("physical", True, False), ("physical", False, True)]
    out = []
    for i, (mode, hemi, mis) in enumerate(cases):
        for m in (1, 2, 5):
            L = furnace(N, 10 * i + m, mode, m, hemisphere=hemi, mis=mis)
            what = "-H" if hemi else ("MIS" if mis else "light sampling")
            out.append(stats.against_value(f"furnace {mode} {what} m={m}", L, furnace_value(m)))
    return out


@check("-o 0 (only the m-th bounce)", "both", "closed form: Le a^m (physical: with MIS)")
def furnace_only_bounce_m():
    out = []
    for mode, hemi in (("cs184", True), ("physical", False)):
        for m in (1, 3):
            L = furnace(N, 40 + m, mode, m, hemisphere=hemi, mis=not hemi, accumulate=False)
            out.append(stats.against_value(f"furnace -o 0 {mode} m={m}", L, furnace_value(m, False)))
    return out


@check(
    "every Russian-roulette rule (0.3, 0.7, auto, cs184; forced first bounce on and off), m = 5 and 10",
    "both",
    "closed form: Le sum a^k (cs184 with -H, physical with MIS)",
)
def furnace_rr_rules():
    out = []
    for mode, hemi in (("cs184", True), ("physical", False)):
        for m in (5, 10):
            for j, rr in enumerate((0.3, 0.7, "auto", "cs184")):
                L = furnace(N, 100 + 10 * m + j, mode, m, hemisphere=hemi, mis=not hemi, rr=rr)
                out.append(stats.against_value(f"furnace RR {rr} {mode} m={m}", L, furnace_value(m)))
            L = furnace(
                N,
                190 + m,
                mode,
                m,
                hemisphere=hemi,
                mis=not hemi,
                rr=0.5,
                forced_first_bounce=False,
            )
            out.append(stats.against_value(f"furnace RR 0.5 unforced {mode} m={m}", L, furnace_value(m)))
    return out


@check(
    "adaptive sampling (-a), default sampler",
    "cs184",
    "closed form: the furnace image (SE from the spread of its independent pixels)",
)
def adaptive_sampling():
    import gi_pathtracer as gp
    from gi_pathtracer.camera import Camera

    scene = box_enclosure(A, LE)
    cam = Camera(np.zeros(3), np.eye(3), 90.0, 73.74, 48, 36, 0.0, np.inf)
    r = gp.render(
        scene,
        spp=256,
        max_depth=3,
        hemisphere=True,
        light_samples=2,
        adaptive=(16, 0.02),
        resolution=(48, 36),
        camera=cam,
        seed=3,
        threads=1,
    )
    f = r.film
    # Neither the per-sample variance (Sobol' samples of a pixel are not independent) nor a
    # stopped pixel's replicate SE (stopping picks pixels whose SE estimate happens to be low)
    # holds here. Pixels are independent (scrambled independently) with one expectation, so the
    # spread of the pixel means gives the image mean's SE.
    mean = f.sum_illum / f.count
    stopped = float((f.count < 256).mean())
    res = stats.z_test(
        f"adaptive furnace image mean ({stopped:.0%} of pixels stopped early)",
        mean.mean() - furnace_value(3),
        mean.std(ddof=1) / math.sqrt(mean.size),
        furnace_value(3),
    )
    return [res, exact("adaptive sampling stopped some pixels", float(stopped > 0.2), 1.0)]


@check(
    "thin lens (-b, -d)",
    "both",
    "closed form: uniform disk (chi-square), exact focus",
    max_bias=0.05,  # the chi-square: lens points 5 % denser on one half of the disk (simulated)
)
def thin_lens():
    from scipy import stats as st

    from gi_pathtracer.camera import Camera

    R, focus = 0.2, 3.0
    cam = Camera(np.zeros(3), np.eye(3), 60.0, 45.0, 64, 48, 0.0, np.inf, lens_radius=R, focal_distance=focus)
    n = 200_000
    rng = np.random.default_rng(11)
    lens_u = rng.uniform(size=(n, 2)).astype(np.float32)
    px, py = np.full(n, 40), np.full(n, 10)
    o, d = cam.generate_rays(px, py, np.full((n, 2), 0.5, np.float32), lens_u)
    # uniform on the disk: r^2 / R^2 and the angle are independent uniforms
    r2 = (o[:, 0] ** 2 + o[:, 1] ** 2) / R**2
    ang = (np.arctan2(o[:, 1], o[:, 0]) / (2 * np.pi)) % 1
    hist = np.histogram2d(r2, ang, bins=(10, 20), range=((0, 1), (0, 1)))[0].ravel()
    chi2 = st.chisquare(hist)
    on_lens = exact(
        "lens points lie on the lens plane, inside the disk",
        float(np.all(np.abs(o[:, 2]) < 1e-6) & np.all(r2 <= 1 + 1e-5)),
        1.0,
    )
    # every ray through one pixel meets at the focal plane (z = -focus)
    o, d = o.astype(np.float64), d.astype(np.float64)
    t = -focus / d[:, 2]
    hit = o + t[:, None] * d
    spread = np.max(np.linalg.norm(hit - hit.mean(axis=0), axis=1))

    def lens_p(sample) -> float:  # the same test on simulated (r^2 / R^2, angle) pairs
        h = np.histogram2d(*sample, bins=(10, 20), range=((0, 1), (0, 1)))[0].ravel()
        return float(st.chisquare(h).pvalue)

    # the alternative: lens points denser on one half of the disk (angles in a half turn)
    draw = lambda size, rng: (rng.uniform(size=n), (half_heavier(n, size, rng) + 0.75) % 1)  # noqa: E731
    uniform = stats.from_p_values("lens points uniform on the disk (chi-square, 200 cells)", [chi2.pvalue])
    return [
        with_power(uniform, *detectable(lens_p, draw, 1)),
        on_lens,
        exact("rays of one pixel meet at the focal distance", spread, 0.0, atol=1e-4),
    ]


@check(
    "the recursive integrator on its own",
    "both",
    "closed forms (furnace, lit plane, emissive quad)",
    max_bias=0.1,
)
def recursive_alone():

    n = 1200
    out = []
    for mode, hemi in (("cs184", True), ("physical", False)):
        L = furnace(n, 300, mode, 2, integrator="recursive", hemisphere=hemi)
        out.append(stats.against_value(f"recursive furnace {mode} m=2", L, furnace_value(2)))
    Le, albedo, h = 10.0, 0.5, 1.5
    lamp = ceiling_lamp(Le, h)
    F = 4 * rectangle_form_factor(0.3, 0.4, h)
    origin, d = _view()
    L = samples_along(
        plane_scene(lamp, albedo),
        origin,
        d,
        n,
        301,
        mode="physical",
        integrator="recursive",
        max_depth=1,
        light_samples=4,
    )
    out.append(stats.against_value("recursive lit plane, physical", L, albedo * Le * F))
    scene = plane_scene(DARK, albedo, [(horizontal_quad((0, 1.2, 0), 0.3, 0.4), 1)], [glow(3.0)])
    F = 4 * rectangle_form_factor(0.3, 0.4, 1.2)
    L = samples_along(
        scene,
        origin,
        d,
        n,
        302,
        mode="physical",
        integrator="recursive",
        max_depth=1,
        light_samples=2,
        mis=True,
    )
    out.append(stats.against_value("recursive emissive quad, physical MIS", L, albedo * 3.0 * F))
    return out


def _view() -> tuple[np.ndarray, np.ndarray]:
    """An observer ray hitting the floor at the origin."""
    origin = np.array([0.3, 0.6, 1.0])
    return origin, -origin / np.linalg.norm(origin)
