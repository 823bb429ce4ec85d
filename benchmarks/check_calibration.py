"""How trustworthy `gi-check` is: its false-alarm rate, its power and its time.

``python -m benchmarks.check_calibration [--quick] [--json FILE]`` measures, on the course's
Cornell box (``scenes/CBspheres_lambertian.dae``, CS184's own ``-r`` framing):

1. **false alarms**: correct images (our estimator with other seeds, roulette constants 0.5, 0.7,
   1 = none, the course rule and the throughput rule, 16 and 64 spp, adaptive sampling on and
   off), each checked as CS184's PNG and as a linear EXR: the share reported "differs";
2. **power**: the same correct images times (1 + e), for a uniform error e, and with only the
   floor (surfaces facing up) 10 % too bright: the share detected, at 64 spp, at 240 x 180 and
   at 480 x 360 with the seed command's settings (-l 16 -m 5);
3. **time**: a whole check at the seed settings (reference and catalogue rendered) and a
   repeated check of the same scene and settings (reference from the cache).

Its cache is a temporary folder, never the user's. Nothing here is a test.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import numpy as np

from .common import SCENE

RULES = ("cs184", 0.5, 0.7, 1.0, "auto")
ERRORS = (0.0025, 0.005, 0.01, 0.02)


def _student(gp, scene, seed, rr, spp, size, light_samples, adaptive, normals=False, camera="cs184"):
    r = gp.render(
        scene,
        camera=camera,
        spp=spp,
        light_samples=light_samples,
        max_depth=5,
        resolution=size,
        adaptive=adaptive,
        seed=seed,
        rr=rr,
        threads=2,
        sampler="independent",  # a student's image: the course renderer's independent samples
        aovs=("normal",) if normals else (),
    )
    return r.image, (r.aovs.get("normal") if normals else None)


def false_alarms(gp, scene, size, light_samples, spps, seeds) -> dict:
    from gi_pathtracer.check import check
    from gi_pathtracer.output import cs184_tonemap

    rows = []
    for spp in spps:
        for adaptive in ((32, 0.05), (1, 0.0)):
            for rr in RULES:
                for seed in seeds:
                    img, _ = _student(gp, scene, seed, rr, spp, size, light_samples, adaptive)
                    for kind, data in (("png", cs184_tonemap(img)), ("exr", img)):
                        res = check(
                            data,
                            scene,
                            spp=spp,
                            light_samples=light_samples,
                            max_depth=5,
                            resolution=size,
                            adaptive=adaptive,
                        )
                        c = res.comparison
                        rows.append(
                            dict(
                                spp=spp,
                                adaptive=adaptive[1] > 0,
                                rr=rr,
                                seed=seed,
                                input=kind,
                                verdict=res.verdict,
                                z_max=round(c.z_max, 3),
                                family_p=c.family_p,
                            )
                        )
    n = len(rows)
    alarms = sum(r["verdict"] != "match" for r in rows)
    return {
        "size": list(size),
        "light_samples": light_samples,
        "checks": n,
        "images": n // 2,
        "false_alarms": alarms,
        "rate": alarms / n,
        "rate_upper_95": _upper95(alarms, n),
        "family_p_median": float(np.median([r["family_p"] for r in rows])),
        "rows": rows,
    }


def _upper95(k: int, n: int) -> float:
    """One-sided 95 % upper bound of a rate with k events in n (Clopper-Pearson)."""
    from scipy import stats

    return 1.0 if k >= n else float(stats.beta.ppf(0.95, k + 1, n - k))


def power(gp, scene, size, light_samples, seeds, errors=ERRORS, whole_box=False) -> dict:
    """Detection rates of uniform errors and of a floor 10 % too bright. `whole_box`: the
    course's 480 x 360 framing at `size` (CS184's own ``-r 240 180`` is a crop without the floor)."""
    from gi_pathtracer.check import check
    from gi_pathtracer.output import cs184_tonemap

    from .common import camera

    cam = camera(scene, *size) if whole_box else "cs184"
    detected = {e: 0 for e in errors}
    floor_hits, n, floor_share = 0, 0, 0.0
    for seed in seeds:
        img, normal = _student(
            gp, scene, seed, 0.7, 64, size, light_samples, (32, 0.05), normals=True, camera=cam
        )
        kw = dict(spp=64, light_samples=light_samples, max_depth=5, resolution=size, camera=cam)
        for e in errors:
            res = check(cs184_tonemap(img * np.float32(1 + e)), scene, **kw)
            detected[e] += res.verdict == "differs"
        floor = normal[..., 1] > 0.99  # surfaces facing up: the floor (and the spheres' tops)
        floor_share = float(floor.mean())
        local = img.copy()
        local[floor] *= np.float32(1.1)
        floor_hits += check(cs184_tonemap(local), scene, **kw).verdict == "differs"
        n += 1
    rates = {f"{e:.2%}": detected[e] / n for e in errors}
    smallest = next((e for e in errors if detected[e] / n >= 0.9), None)
    return {
        "size": list(size),
        "view": "whole box (course 480 x 360 framing)" if whole_box else "CS184 -r framing",
        "light_samples": light_samples,
        "images": n,
        "detected_uniform": rates,
        "smallest_uniform_detected_90pct": smallest,
        "floor_share_of_image": round(floor_share, 4),
        "floor_10pct_detected": floor_hits / n if floor_share >= 0.01 else None,
    }


def timing(gp, scene, size, light_samples) -> dict:
    """With an empty cache: the check of a correct image (the reference is rendered), then of
    an image that differs (the catalogue is added), then the latter again (all from the cache);
    and a whole check of a differing image with nothing cached."""
    from gi_pathtracer.check import check
    from gi_pathtracer.check.mistakes import BY_NAME, render_mistake
    from gi_pathtracer.output import cs184_tonemap

    kw = dict(spp=64, light_samples=light_samples, max_depth=5, resolution=size)
    good = cs184_tonemap(gp.render(scene, seed=8, threads=2, sampler="independent", **kw).image)
    bad = cs184_tonemap(render_mistake(scene, BY_NAME["no-bsdf-pdf"], seed=9, threads=2, **kw))
    out = {"size": list(size), "light_samples": light_samples}
    os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="gi-check-bench-")
    for key, img in (("correct_first", good), ("differs_after_correct", bad), ("differs_cached", bad)):
        t = time.perf_counter()
        res = check(img, scene, **kw)
        out[key + "_seconds"] = round(time.perf_counter() - t, 2)
        out[key + "_verdict"] = res.verdict
    out["named"] = res.mistake.mistake.name if res.mistake else None
    os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="gi-check-bench-")
    t = time.perf_counter()
    check(bad, scene, **kw)
    out["differs_first_seconds"] = round(time.perf_counter() - t, 1)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="a smoke run at tiny sizes (not for figures)")
    ap.add_argument("--json", default="check_calibration.json")
    ap.add_argument(
        "--parts", default="false_alarms,power_crop,power_small,power_seed,timing", help="comma list of parts"
    )
    a = ap.parse_args()
    parts = set(a.parts.split(","))
    os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="gi-check-bench-")
    import gi_pathtracer as gp

    scene = gp.load_scene(SCENE)
    t0 = time.perf_counter()
    if a.quick:
        res = {
            "false_alarms": false_alarms(gp, scene, (48, 36), 1, (4,), (1,)),
            "power_small": power(gp, scene, (48, 36), 1, (1,)),
            "timing": timing(gp, scene, (48, 36), 1),
        }
    else:
        todo = {
            "false_alarms": lambda: false_alarms(gp, scene, (240, 180), 4, (16, 64), (11, 12, 13)),
            "power_crop": lambda: power(gp, scene, (240, 180), 16, range(21, 31)),
            "power_small": lambda: power(gp, scene, (240, 180), 16, range(41, 51), whole_box=True),
            "power_seed": lambda: power(gp, scene, (480, 360), 16, range(31, 36)),
            "timing": lambda: timing(gp, scene, (480, 360), 16),
        }
        res = {k: f() for k, f in todo.items() if k in parts}
    res["total_seconds"] = round(time.perf_counter() - t0, 1)
    if "false_alarms" in res:
        fa = res["false_alarms"]
        print(
            f"false alarms: {fa['false_alarms']} of {fa['checks']} checks "
            f"({fa['images']} images as PNG and EXR): "
            f"rate {fa['rate']:.2%}, 95% upper bound {fa['rate_upper_95']:.2%}"
        )
    for key in ("power_crop", "power_small", "power_seed"):
        if key in res:
            p = res[key]
            floor = p["floor_10pct_detected"]
            print(
                f"power {p['size'][0]}x{p['size'][1]} ({p['view']}) -l {p['light_samples']} "
                f"({p['images']} images): uniform "
                + ", ".join(f"{k}: {v:.0%}" for k, v in p["detected_uniform"].items())
                + f"; floor +10%: {'not in view' if floor is None else f'{floor:.0%}'}"
            )
    if "timing" in res:
        t = res["timing"]
        print(
            f"time at {t['size'][0]}x{t['size'][1]} -s 64 -l {t['light_samples']} -m 5: "
            f"correct image {t['correct_first_seconds']} s, then a differing one "
            f"{t['differs_after_correct_seconds']} s (named {t['named']}), cached "
            f"{t['differs_cached_seconds']} s; a differing image with nothing cached "
            f"{t['differs_first_seconds']} s"
        )
    with open(a.json, "w") as fh:
        json.dump(res, fh, indent=2)
    print(f"written {a.json}")


if __name__ == "__main__":
    main()
