"""The Sobol' sampler against the independent one: MSE per sample and at equal time.

For each scene, both samplers render the same view at spp 4..1024 (several seeds at low spp);
the error is measured against a reference made of two Sobol' renders of `ref_spp` with seeds of
their own, whose own noise (estimated from the two halves' difference) is subtracted from each
MSE: ``E (x - ref)^2 = MSE(x) + Var(ref)`` for independent x and ref. Rows report both MSEs,
their ratio (how much less squared error Sobol' has at equal spp), the seconds per render, and
the equal-time ratio ``MSE_ind t_ind / (MSE_sobol t_sobol)``.

Run: ``python -m benchmarks.samplers [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

from .common import ROOT, SHARED_SCENES

#: (label, scene path, settings): the Cornell box with its area light, the bunny and the
#: mirror/glass box, each in the equal-quality benchmark's physical setting and the seed
#: command's cs184 one.
SCENES = (
    ("CBspheres_lambertian", os.path.join(ROOT, "scenes", "CBspheres_lambertian.dae")),
    ("CBbunny", os.path.join(SHARED_SCENES, "CBbunny.dae")),
    ("cbox_mirror_glass", os.path.join(ROOT, "scenes", "cbox_mirror_glass.dae")),
)
SETTINGS = (
    ("physical --mis -l 1", dict(mode="physical", mis=True, light_samples=1)),
    ("cs184 -l 16", dict(mode="cs184", light_samples=16)),
)


def compare(
    path: str,
    settings: dict,
    width: int = 80,
    height: int = 60,
    max_depth: int = 5,
    spp=(4, 16, 64, 256, 1024),
    ref_spp: int = 4096,
    threads: int = 2,
) -> dict:
    """MSE and time of both samplers at each spp of `spp` on one scene (see the module doc)."""
    import gi_pathtracer as gp

    from .common import camera

    scene = gp.load_scene(path)
    cam = camera(scene, width, height)

    def render(n: int, seed: int, sampler: str):
        r = gp.render(
            scene,
            spp=n,
            max_depth=max_depth,
            resolution=(width, height),
            camera=cam,
            threads=threads,
            adaptive=(n, 0.0),
            seed=seed,
            sampler=sampler,
            **settings,
        )
        return r.image.astype(np.float64), r.stats.seconds

    render(1, 0, "sobol")  # warm-up
    ref_a, ref_seconds = render(ref_spp, 90001, "sobol")
    ref_b, _ = render(ref_spp, 90002, "sobol")
    ref = (ref_a + ref_b) / 2
    ref_var = float(np.mean((ref_a - ref_b) ** 2) / 4)
    rows = []
    for i, n in enumerate(spp):
        repeats = max(1, 4 * 64 // max(n, 64)) if n <= 256 else 1
        row: dict = {"spp": n, "repeats": repeats}
        for sampler in ("independent", "sobol"):
            mse, sec = [], []
            for k in range(repeats):
                img, t = render(n, 1000 * i + k + 1, sampler)
                mse.append(float(np.mean((img - ref) ** 2)) - ref_var)
                sec.append(t)
            row[sampler] = {"mse": float(np.mean(mse)), "seconds": float(np.mean(sec))}
        ind, sob = row["independent"], row["sobol"]
        row["mse_ratio"] = ind["mse"] / sob["mse"] if sob["mse"] > 0 else float("inf")
        row["equal_time_ratio"] = (
            ind["mse"] * ind["seconds"] / (sob["mse"] * sob["seconds"]) if sob["mse"] > 0 else float("inf")
        )
        rows.append(row)
    return {
        "resolution": [width, height],
        "max_depth": max_depth,
        "ref_spp": ref_spp,
        "ref_seconds": ref_seconds,
        "ref_noise_var": ref_var,
        "rows": rows,
    }


def run(quick: bool = False) -> dict:
    out: dict = {}
    for label, path in SCENES:
        if not os.path.exists(path):
            out[label] = {"error": f"{path} not found (the course scenes are in ../shared)"}
            continue
        for name, settings in SETTINGS:
            kw = dict(width=32, height=24, spp=(4, 16), ref_spp=64) if quick else {}
            out[f"{label} / {name}"] = compare(path, settings, **kw)
    return out


def report(res: dict) -> None:
    for key, r in res.items():
        if "error" in r:
            print(f"{key}: {r['error']}")
            continue
        print(
            f"{key}: {r['resolution'][0]}x{r['resolution'][1]} -m {r['max_depth']}, reference 2 x "
            f"{r['ref_spp']} spp (noise variance {r['ref_noise_var']:.2g}, subtracted)"
        )
        print("    spp   MSE indep.   MSE Sobol'  ratio   s indep.  s Sobol'  equal-time gain")
        for row in r["rows"]:
            i, s = row["independent"], row["sobol"]
            print(
                f"  {row['spp']:5d}  {i['mse']:11.4g}  {s['mse']:11.4g}  {row['mse_ratio']:5.2f}"
                f"  {i['seconds']:9.2f} {s['seconds']:9.2f}  {row['equal_time_ratio']:6.2f}"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="tiny sizes (a smoke run, not for figures)")
    ap.add_argument("--json", default="samplers.json", help="where to write the results [samplers.json]")
    a = ap.parse_args()
    res = run(a.quick)
    report(res)
    with open(a.json, "w") as fh:
        json.dump(res, fh, indent=2)
    print(f"written {a.json}")


if __name__ == "__main__":
    main()
