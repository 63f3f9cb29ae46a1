"""Damage benchmark: each building's damage state from its geometry, against the synthetic scenes' truth.

For the six benchmark scenes (seeds 0 to 5) and six held out (seeds 6 to 11, never used to choose
the defaults), a 2M-point scan from 3 stations: the extraction with its damage stage, and each
extracted building paired one to one with a true one by footprint IoU (at least 0.5). Prints the
confusion matrix of the true levels against the estimated states, the share of matched buildings
whose state is right (target: 80 %), beside the baseline of a map without scans (every building
intact) on the same buildings, and the damage stage's time beside the whole extraction's.

    python bench/damage.py [--points 2000000]
"""

from __future__ import annotations

import argparse

from extractors.damage import DAMAGE_STATES
from extractors.evaluation import STATE_OF_LEVEL, damage_confusion
from extractors.extract import extract
from extractors.synthetic import synthetic_scan

from timing import markdown_table  # bench/timing.py: the script's own folder is on the path

LEVELS = ("none", "light", "medium", "heavy", "collapsed")
SETS = (("benchmark seeds 0 to 5", range(6)), ("held-out seeds 6 to 11", range(6, 12)))


def scene(seed: int, points: int) -> tuple[dict, float, float]:
    """One scene's confusion counts, the damage stage's seconds and the extraction's."""
    scan = synthetic_scan(points, seed=seed, scanners=3)
    ex = extract(scan.cloud)
    off = scan.cloud.offset
    truth = [(list(o.bbox_min + off), list(o.bbox_max + off), o.damage) for o in scan.scene.objects
             if o.kind == "building"]
    seconds = ex.model.stats["seconds"]
    return damage_confusion(truth, ex.model.objects), seconds["damage"], sum(seconds.values())


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=2_000_000)
    args = ap.parse_args(argv)
    columns = [*DAMAGE_STATES, "none"]
    summary = []
    for name, seeds in SETS:
        counts: dict = {}
        matched = right = total = 0
        stage = whole = 0.0
        for seed in seeds:
            c, s, w = scene(seed, args.points)
            for key, n in c["counts"].items():
                counts[key] = counts.get(key, 0) + n
            matched, right, total = matched + c["matched"], right + c["right"], total + c["truth"]
            stage, whole = stage + s, whole + w
        intact = sum(n for (level, _), n in counts.items() if STATE_OF_LEVEL[level] == "intact")
        print(f"\n## Damage, {name} ({args.points:,}-point scans from 3 stations): {matched} of {total} true "
              "buildings matched; rows the true level, columns the estimated state")
        print(markdown_table(["true level", *columns],
                             [[level, *(counts.get((level, e), 0) for e in columns)] for level in LEVELS]))
        summary.append([name, f"{matched}", f"{right / matched:.1%}", f"{intact / matched:.1%}",
                        f"{right / max(intact, 1):.2f}", f"{stage:.2f} s of {whole:.1f} s"])
    print("\n## Damage state right (intact: none or light; damaged: medium or heavy), target 80 %")
    print(markdown_table(["scenes", "matched buildings", "SSS", "every building intact (baseline)", "ratio",
                          "damage stage time"], summary))


if __name__ == "__main__":
    main()
