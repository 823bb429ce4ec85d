"""gi_pathtracer's benchmark suite: ``python -m benchmarks [--scale S] [--quick] [--json FILE]``.

In one run on one machine it prints a table and writes JSON with:

1. ``limit``: raw embreex throughput (INTERSECT and OCCLUDED, 1 and 2 threads) on the scene's
   incoherent rays (`benchmarks.limit`);
2. ``ours_l16`` / ``ours_l1``: gi_pathtracer on the seed command (``-t 2 -s 64 -l 16 -m 5 -r 480
   360`` on CBspheres_lambertian, spp times ``--scale``) and with ``-l 1``; ``split``: the time
   split (intersection / shading / sampling / bookkeeping) of the ``-l 16`` setting
   (`benchmarks.ours`);
3. ``mitsuba_scalar_rgb`` / ``mitsuba_llvm_ad_rgb``: Mitsuba 3 on the same scene converted from
   our Scene, same resolution, spp and depth (max_depth = m + 1) (`benchmarks.peers`);
4. ``quality`` / ``quality_480``: RMSE against a high-spp reference vs time for both renderers
   in --physical mode at 240 x 180 and 480 x 360 (ours with each sampler, with and without the
   compiled kernels; Mitsuba with each sampler in each variant), printed as one table per view,
   and the ratio of their times to equal RMSE (`benchmarks.quality`);
5. ``scaling``: time and peak memory vs resolution, spp, triangle count and threads
   (`benchmarks.scaling`);

6. ``side_by_side`` (with ``--base SRC``, another checkout's ``src``): time per sample of the
   seed command and the 240 x 180 equal-quality render against that checkout, side by side in
   one run (`benchmarks.side_by_side`);

and ``targets``: the issues' targets, each with its measured value and whether it is met.
Nothing here is a test: tests check behaviour, this measures speed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time


def _fmt(v) -> str:
    return f"{v:14.3f}" if isinstance(v, float) else f"{v!s:>14}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--scale",
        type=float,
        default=1.0,
        help="fraction of the seed command's 64 spp for parts 2 and 3 [1 = the full command]",
    )
    ap.add_argument(
        "--quick", action="store_true", help="small sizes everywhere (a smoke run, not for figures)"
    )
    ap.add_argument("--json", default="benchmark.json", help="where to write the results [benchmark.json]")
    ap.add_argument(
        "--skip", default="", help="comma-separated parts to skip: limit,ours,split,mitsuba,quality,scaling"
    )
    ap.add_argument(
        "--base",
        help="another checkout's src directory: time per sample against it (benchmarks.side_by_side)",
    )
    a = ap.parse_args()
    skip = set(filter(None, a.skip.split(",")))

    import gi_pathtracer as gp

    from .common import SCENE
    from .limit import embree_limit
    from .ours import seed_command, time_split
    from .peers import mitsuba
    from .quality import equal_quality
    from .scaling import scaling

    scale = 1 / 32 if a.quick else a.scale
    spp = max(1, round(64 * scale))
    scene = gp.load_scene(SCENE)
    res: dict = {
        "machine": {
            "cores": os.cpu_count(),
            "cpu": platform.processor() or platform.machine(),
            "python": platform.python_version(),
        },
        "spp": spp,
        "scale": scale,
        "quick": a.quick,
    }
    t0 = time.perf_counter()
    if "limit" not in skip:
        res["limit"] = embree_limit(scene, n=200_000 if a.quick else 1_000_000)
    if "ours" not in skip:
        res["ours_l16"] = seed_command(scene, spp, 16)
        res["ours_l1"] = seed_command(scene, spp, 1)
    if "split" not in skip:
        res["split"] = time_split(scene, max(1, spp // 8), 16, every=16 if a.quick else 4)
    if "mitsuba" not in skip:
        for variant in ("scalar_rgb", "llvm_ad_rgb"):
            r = mitsuba(variant, SCENE, [spp], 480, 360, 5, seed=1)
            res[f"mitsuba_{variant}"] = r if "error" in r else r["runs"][0]
    if "quality" not in skip:
        if a.quick:
            samplers = ("independent", "ldsampler")
            res["quality"] = equal_quality(
                48, 36, spp=(4, 16), ref_spp=64, target_spp=16, mitsuba_samplers=samplers
            )
        else:
            res["quality"] = equal_quality(240, 180)
            res["quality_480"] = equal_quality(480, 360, ref_spp=2048)
    if "scaling" not in skip:
        res["scaling"] = scaling((96, 72), 1, (2_000, 20_000), quick=True) if a.quick else scaling()
    if a.base:
        from .side_by_side import compare

        res["side_by_side"] = compare(a.base, 1 if a.quick else 3, spp)
    res["targets"] = targets(res)
    res["total_seconds"] = time.perf_counter() - t0
    report(res)
    with open(a.json, "w") as fh:
        json.dump(res, fh, indent=2)
    print(f"written {a.json}")


def targets(res: dict) -> list[dict]:
    """The issue's targets with the measured values (None where a part was skipped or failed)."""

    def get(*keys):
        d = res
        for k in keys:
            if not isinstance(d, dict) or k not in d:
                return None
            d = d[k]
        return d

    seed_s = get("ours_l16", "seconds")
    full = res.get("scale") == 1.0
    out = [
        {
            "target": "seed command <= 30 s" + ("" if full else " (scaled: not the full command)"),
            "value": seed_s,
            "met": (seed_s <= 30 * res["scale"]) if seed_s is not None else None,
        },
        {
            "target": ">= 60 % of thread time inside embreex (seed command)",
            "value": get("ours_l16", "embree_share"),
            "met": (get("ours_l16", "embree_share") or 0) >= 0.6 if get("ours_l16") else None,
        },
        {
            "target": "1 -> 2 thread speedup >= 1.8",
            "value": get("scaling", "speedup_1_to_2_threads"),
            "met": (get("scaling", "speedup_1_to_2_threads") or 0) >= 1.8
            if get("scaling", "speedup_1_to_2_threads")
            else None,
        },
        {
            "target": "-t 8 takes at most 1.05x the time of -t cores",
            "value": get("scaling", "t8_over_tcores"),
            "met": get("scaling", "t8_over_tcores") <= 1.05 if get("scaling", "t8_over_tcores") else None,
        },
    ]
    for key in ("quality", "quality_480"):
        q = res.get(key)
        if not q:
            continue
        view = "x".join(map(str, q["resolution"]))
        for variant, bound in (("scalar_rgb", 1.0), ("llvm_ad_rgb", 2.0)):  # issue 31
            best = q.get(f"best_{variant}")
            out.append(
                {
                    "target": f"time to equal RMSE <= {bound}x Mitsuba {variant} ({view}, against its best "
                    f"sampler{': ' + best['sampler'] if best else ''})",
                    "value": best["ratio"] if best else None,
                    "met": best["ratio"] <= bound if best else None,
                }
            )
    for name, r in (get("side_by_side", "settings") or {}).items():
        base, ours = r["best"].get("base", {}), r["best"].get("kernels", {})
        ratio = base["seconds"] / ours["seconds"] if "seconds" in base and "seconds" in ours else None
        out.append(
            {
                "target": f"time per sample >= 1.5x lower than --base ({name}, fastest of "
                f"{res['side_by_side']['runs']})",
                "value": ratio,
                "met": ratio >= 1.5 if ratio is not None else None,
            }
        )
    for part in ("resolution", "spp"):
        m = get("scaling", f"{part}_marginal_us_per_path") or []
        ratio = m[-1] / m[0] if len(m) >= 2 and m[0] > 0 else None
        # "linear" as an upper bound: bigger passes make a path cheaper, never dearer
        out.append(
            {
                "target": f"time at most linear in pixels x spp ({part}: marginal cost per path, "
                f"last / first "
                "step <= 1.25)",
                "value": ratio,
                "met": ratio <= 1.25 if ratio is not None else None,
            }
        )
    tri_ratio, log_ratio = get("scaling", "triangle_time_ratio"), get("scaling", "log_triangle_ratio")
    out.append(
        {
            "target": "time at most logarithmic in triangles (t(1M)/t(10k) <= log(1M)/log(10k))",
            "value": tri_ratio,
            "met": tri_ratio <= log_ratio if tri_ratio is not None else None,
        }
    )
    return out


def report(res: dict) -> None:
    from .quality import table

    rows = [("machine", f"{res['machine']['cores']} cores")]
    tables = []
    for k, v in res.get("limit", {}).items():
        rows.append((f"embreex {k}", v))
    for k, label in (("ours_l16", "-l 16"), ("ours_l1", "-l 1")):
        if k in res:
            r = res[k]
            rows += [
                (f"ours {label} -s {res['spp']} -m 5 -t 2: seconds", r["seconds"]),
                (f"ours {label}: k samples/s", r["samples_per_s"] / 1e3),
                (f"ours {label}: Mrays/s", r["Mrays_s"]),
                (f"ours {label}: share in ray queries", r["ray_query_share"]),
                (f"ours {label}: share in embreex", r["embree_share"]),
            ]
    if "split" in res:
        for k in ("intersection", "sampling", "shading", "bookkeeping", "embree"):
            rows.append((f"split (1 thread, -l 16): {k} share", res["split"][f"{k}_share"]))
    for variant in ("scalar_rgb", "llvm_ad_rgb"):
        r = res.get(f"mitsuba_{variant}")
        if r is not None:
            rows.append((f"mitsuba {variant} -s {res['spp']}: seconds", r.get("seconds", r.get("error"))))
    for key in ("quality", "quality_480"):
        q = res.get(key)
        if not q:
            continue
        view = "x".join(map(str, q["resolution"]))
        if "error" in q:
            rows.append((f"quality {view}", q["error"]))
            continue
        rows.append((f"quality {view}: equal quality (table below)", ""))
        tables.append((view, q))
    sc = res.get("scaling")
    if sc:
        for part in ("resolution", "spp", "threads", "triangles"):
            for p in sc.get(part, []):
                if "error" in p:
                    rows.append((f"scaling {part}", p["error"]))
                    continue
                what = {
                    "resolution": "x".join(map(str, p["resolution"])),
                    "spp": f"{p['spp']} spp",
                    "threads": f"{p['threads']} threads",
                    "triangles": f"{p['triangles']} tris",
                }[part]
                rows.append(
                    (
                        f"scaling {what}: s / ns per path / MiB",
                        f"{p['seconds']:.2f} / {p['ns_per_path']:.0f} / {p['peak_MiB']:.0f}",
                    )
                )
    for t in res["targets"]:
        v = t["value"]
        rows.append(
            (
                f"TARGET {t['target']}",
                f"{v:.3f} {'met' if t['met'] else 'NOT met'}" if v is not None else "n/a",
            )
        )
    width = max(len(r[0]) for r in rows)
    for name, v in rows:
        print(f"{name:{width}s} {_fmt(v) if not isinstance(v, str) else v:>14}")
    for view, q in tables:
        print(
            f"\nequal quality at {view} (physical --mis -l 1 -m 5, 2 threads; fastest of 3, mean RMSE of 3):"
        )
        print("\n".join(table(q)))


if __name__ == "__main__":
    main()
