"""Object kinds on synthetic scenes that were not used to choose the sizes: per-kind precision and recall.

The kinds stage (``extractors/kinds.py``) names each segment tree, bush,
vehicle, pole, cable, debris heap, building, ground or other from its boxes
and its damage. The sizes are those of the things themselves; seeds 0 to 2
were looked at while writing the rules, so the figures come from seeds 3 to 5.
The baseline is the area class alone, which names every vegetation object
"tree" and every "other" one "vehicle" (the most common kind of each).

    python bench/kinds.py [--points 1000000] [--seeds 3 4 5]
"""

from __future__ import annotations

import argparse

from extractors.evaluation.accuracy import kind_scores
from extractors.extract import extract
from extractors.synthetic import synthetic_scan

from timing import markdown_table  # bench/timing.py: the script's own folder is on the path

BASELINE = {"vegetation": "tree", "other": "vehicle", "building": "building", "ground": "ground"}


def truth_kinds(scene) -> dict:
    return {o.instance: ("debris heap" if o.kind == "building" and o.damage == "collapsed" else o.kind)
            for o in scene.objects}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--seeds", type=int, nargs="*", default=[3, 4, 5])
    args = ap.parse_args(argv)
    totals: dict = {}
    for seed in args.seeds:
        scan = synthetic_scan(args.points, seed=seed, scanners=3)
        ex = extract(scan.cloud)
        inst = scan.cloud.instance[ex.keep]
        truth = truth_kinds(scan.scene)
        ours = kind_scores(inst, truth, ex.segment_ids, [o.kind for o in ex.model.objects])
        base = kind_scores(inst, truth, ex.segment_ids, [BASELINE[o.area_class] for o in ex.model.objects])
        for k in set(ours) | set(base):
            t = totals.setdefault(k, {"objects": 0, "found": 0, "named": 0, "right": 0, "base_found": 0,
                                      "base_named": 0, "base_right": 0})
            for prefix, s in (("", ours.get(k)), ("base_", base.get(k))):
                if s is None:
                    continue
                if not prefix:
                    t["objects"] += s["objects"]
                t[prefix + "found"] += round(s["recall"] * s["objects"])
                t[prefix + "named"] += s["named"]
                t[prefix + "right"] += round(s["precision"] * s["named"])
    rows = []
    for k in ("tree", "bush", "vehicle", "pole", "cable", "debris heap", "building"):
        t = totals.get(k)
        if t is None:
            continue

        def pr(found, right, named, objects=t["objects"]):
            p = f"{right / named:.2f}" if named else "-"
            r = f"{found / objects:.2f}" if objects else "-"
            return f"{p} / {r}"

        rows.append([k, t["objects"], t["named"], pr(t["found"], t["right"], t["named"]),
                     pr(t["base_found"], t["base_right"], t["base_named"])])
    print(f"# Object kinds on synthetic seeds {', '.join(map(str, args.seeds))} ({args.points:,} points, "
          "3 scanners)\n")
    print("precision / recall; a true object counts when at least 50 of its points are kept\n")
    print(markdown_table(["kind", "true objects", "segments named so", "SSS", "area class alone (baseline)"],
                         rows))


if __name__ == "__main__":
    main()
