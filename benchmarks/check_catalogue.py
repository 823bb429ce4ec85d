"""How often `gi-check` names each catalogued mistake: our own renders of every mistake, many students.

``python -m benchmarks.check_catalogue [--students N] [--size W H] [--only NAME ...] [--json FILE]
[--quick]``
renders, for every catalogue entry, N students' images making that mistake (our estimator with
the variant's override, each student its own seed, roulette constant 0.7 and the course
renderer's independent samples; 64 spp, ``-l 2``; at the settings of the mistake's part, as
`check.combine.showing` chooses them: ``scenes/cbox_mesh.dae`` for the normal-interpolation slips,
``scenes/cbox_spheres.dae`` otherwise) and checks each as CS184's PNG. Per entry it prints:

* **named**: the named set holds the mistake (alone, or as an alternative the image cannot
  tell from it), with its 95 % Clopper-Pearson interval;
* **other**: a set named without it; **none**: "differs", nothing named; **missed**: "match".

The test suite names each entry for one to three students at 120 x 90 (`tests/test_check.py`);
this is the rate, at 240 x 180 by default (about 20 minutes for 10 students). Its cache is a
temporary folder. Nothing here is a test.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

from .common import own_cache

ROOT = pathlib.Path(__file__).resolve().parents[1]
STUDENT = dict(spp=64, light_samples=2, max_depth=3)
SMOOTH = ("normals-not-interpolated", "barycentrics-swapped")  # shown only by a smooth mesh


def rates(students: int, size: tuple[int, int], only: list[str] | None = None) -> list[dict]:
    """One row per catalogue entry: how its `students` images were judged."""
    import warnings

    from scipy import stats

    import gi_pathtracer as gp
    from gi_pathtracer.check import CATALOGUE, check
    from gi_pathtracer.check.combine import showing
    from gi_pathtracer.check.mistakes import render_mistake
    from gi_pathtracer.output import cs184_tonemap
    from gi_pathtracer.teaching import course_view

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        boxes = {f: gp.load_scene(ROOT / "scenes" / f) for f in ("cbox_spheres.dae", "cbox_mesh.dae")}
    rows = []
    for m in CATALOGUE:
        if only and m.name not in only:
            continue
        box = boxes["cbox_mesh.dae" if m.name in SMOOTH else "cbox_spheres.dae"]
        scene, settings = showing(m.name, box, {**STUDENT, "resolution": size})
        cam = course_view(box, *size)
        counts = {"named": 0, "other": 0, "none": 0, "missed": 0}
        others: list[str] = []  # what was named instead
        start = time.monotonic()
        for seed in range(101, 101 + students):
            kw = dict(settings, rr=0.7, camera=cam, seed=seed, threads=2, sampler="independent")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                img = cs184_tonemap(render_mistake(scene, m, **kw))
                res = check(img, scene, camera=cam, **settings)
            slots = [{n.name, *n.alternatives} for n in res.mistakes]
            if res.verdict == "match":
                counts["missed"] += 1
            elif any(m.name in s for s in slots):
                counts["named"] += 1
            elif slots:
                counts["other"] += 1
                others.append(" + ".join(n.name for n in res.mistakes))
            else:
                counts["none"] += 1
        ci = stats.binomtest(counts["named"], students).proportion_ci(0.95)
        rows.append(
            {
                "mistake": m.name,
                "part": m.part,
                "max_depth": settings["max_depth"],
                **counts,
                "named_low": round(ci.low, 3),
                "named_high": round(ci.high, 3),
                "seconds": round(time.monotonic() - start, 1),
                "named_instead": sorted(set(others)),
            }
        )
        r = rows[-1]
        print(
            f"{m.name:32s} part {m.part} -m {r['max_depth']}  named {r['named']:3d}/{students} "
            f"[{r['named_low']:.2f}, {r['named_high']:.2f}]  other {r['other']:3d}  none {r['none']:3d}  "
            f"missed {r['missed']:3d}  {r['seconds']:6.1f} s"
            + (f"  (instead: {', '.join(r['named_instead'])})" if r["named_instead"] else ""),
            flush=True,
        )
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--students", type=int, default=10, help="students (seeds) per mistake [10]")
    ap.add_argument("--size", type=int, nargs=2, default=(240, 180), metavar=("W", "H"), help="[240 180]")
    ap.add_argument("--only", nargs="*", help="only these catalogue entries")
    ap.add_argument("--json", help="write the rows here")
    ap.add_argument("--quick", action="store_true", help="a smoke run: two entries, one student, 80 x 60")
    a = ap.parse_args()
    if a.quick:
        a.students, a.size, a.only = 1, (80, 60), a.only or ["no-cosine-direct", "fov-without-tangent"]
    with own_cache():
        rows = rates(a.students, tuple(a.size), a.only)
    total = sum(r["named"] for r in rows)
    n = a.students * len(rows)
    print(
        f"\n{len(rows)} mistakes x {a.students} students at {a.size[0]} x {a.size[1]}: named {total}/{n}, "
        f"named without it {sum(r['other'] for r in rows)}, nothing named {sum(r['none'] for r in rows)}, "
        f"missed {sum(r['missed'] for r in rows)}"
    )
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
