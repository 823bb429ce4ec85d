"""gi-check on real students' builds: how often it names the build's real mistake, how often a wrong one.

``python -m benchmarks.check_real_builds [--json FILE] [--only ID ...]`` reads the calibration set
(``tests/data/calibration/manifest.json``: images the course renderer wrote, built from public
student repositories, with each build's mistakes as diagnosed from its code *before* any check),
runs `gi_pathtracer.check` on every image with its command's settings, and counts, over the
images that differ from the reference:

* **right**: the named set contains at least one of the build's real mistakes that show in that
  image (a real mistake outside the catalogue never counts as right);
* **wrong**: the named set contains a mistake the build does not have;
* **none**: nothing named ("no catalogued mistake fits");

slot by slot: a slot "X or equally well Y" is right when either is the build's, wrong when
neither is, and another whole set named as equally good makes the answer "this set or that":
wrong only when both are. The strict figures count the named mistakes alone (no alternatives,
no other sets), and ``ambiguous`` the images answered with equal candidates;

and over the builds believed correct, how many images are judged consistent. The course scenes
are read from ``../shared/scenes/cs184`` (never copied). Its cache is a temporary folder.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

from .common import own_cache

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "calibration"
SHARED = ROOT.parent / "shared" / "scenes" / "cs184"


def evaluate(entries: list[dict]) -> dict:
    """Check every image of `entries` (the manifest's) and score the named sets."""
    import warnings

    import gi_pathtracer as gp
    from gi_pathtracer.check import check

    rows = []
    scenes = {}
    for e in entries:
        name = e["scene"]
        if name not in scenes:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                scenes[name] = gp.load_scene(SHARED / name)
        if not (DATA / e["image"]).exists():
            print(f"{e['image']}: not rendered, left out")
            continue
        start = time.monotonic()
        res = check(str(DATA / e["image"]), scenes[name], **e["settings"])
        named = [n.name for n in res.mistakes]
        alternatives = [a for n in res.mistakes for a in n.alternatives]
        real = set(e["mistakes"])  # catalogued mistakes of the build that show in this image
        has = set(e.get("build_mistakes", e["mistakes"])) | real  # every catalogued mistake of the build
        # a slot of the named set is one mistake or, where the image cannot tell, "X or Y": it is
        # wrong when none of its candidates is the build's (descriptions -- a uniform scale, a
        # black image -- claim no mistake)
        slots = [{n.name, *n.alternatives} - {"uniform-scale", "black-image"} for n in res.mistakes]
        # another whole set as good: the answer is "this set or that one", wrong only when both are
        sets = [slots] + [
            [{n} - {"uniform-scale", "black-image"} for n in other]
            for other in (res.diagnosis.alternative_sets if res.mistakes else [])
        ]
        d = res.diagnosis
        rows.append(
            {
                "image": e["image"],
                "explained": None if d is None else round(d.explained, 3),
                "chi2_per_block": None if d is None else round(d.chi2 / max(d.blocks, 1), 2),
                "build": e["build"],
                "verdict": res.verdict,
                "named": named,
                "alternatives": alternatives,
                "real": sorted(real),
                "outside": e.get("outside", []),
                "correct": bool(e.get("correct")),
                "right": any(slot & real for one in sets for slot in one),
                "wrong": all(any(slot and not slot & has for slot in one) for one in sets),
                "alternative_sets": d.alternative_sets if d is not None and res.mistakes else [],
                # strictly: the named mistakes alone, without their alternatives or other sets
                "right_strict": bool(set(named) & real),
                "wrong_strict": bool(set(named) - has - {"uniform-scale", "black-image"}),
                "seconds": round(time.monotonic() - start, 1),
            }
        )
        print(
            f"{e['image']:40s} {res.verdict:8s} chi2/block {rows[-1]['chi2_per_block']} named {named or '-'} "
            f"{'(or ' + ', '.join(alternatives) + ')' if alternatives else ''}"
            f"{''.join(' or set ' + '+'.join(o) for o in rows[-1]['alternative_sets'])}"
            f" real {sorted(real) or '-'}"
        )
    differing = [r for r in rows if r["verdict"] == "differs" and (r["real"] or r["outside"])]
    correct = [r for r in rows if r["correct"]]
    out = {
        "images": len(rows),
        "differing": len(differing),
        "right": sum(r["right"] for r in differing),
        "wrong": sum(r["wrong"] for r in differing),
        "none": sum(not r["named"] for r in differing),
        "right_strict": sum(r["right_strict"] for r in differing),
        "wrong_strict": sum(r["wrong_strict"] for r in differing),
        "ambiguous": sum(bool(r["alternatives"] or r["alternative_sets"]) for r in differing),
        "correct_images": len(correct),
        "correct_consistent": sum(r["verdict"] == "match" for r in correct),
        "rows": rows,
    }
    if differing:
        out["right_share"] = out["right"] / len(differing)
        out["wrong_share"] = out["wrong"] / len(differing)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", help="write the figures here")
    ap.add_argument("--only", nargs="*", help="only these builds (ids)")
    ap.add_argument("--images", help="the folder holding images/ (default: the manifest's)")
    ap.add_argument("--cache", help="keep the references in this folder (default: a temporary one)")
    args = ap.parse_args()
    global DATA
    manifest = json.loads((DATA / "manifest.json").read_text())
    if args.images:
        DATA = pathlib.Path(args.images)
    entries = [e for e in manifest["images"] if not args.only or e["build"] in args.only]
    with own_cache(args.cache):
        out = evaluate(entries)
    print(
        f"\n{out['differing']} differing images: named right {out['right']}, a mistake the build lacks "
        f"{out['wrong']}, nothing named {out['none']} ({out['ambiguous']} with equal candidates; the named "
        f"mistakes alone: right {out['right_strict']}, wrong {out['wrong_strict']}); correct builds: "
        f"{out['correct_consistent']} of {out['correct_images']} images consistent"
    )
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
