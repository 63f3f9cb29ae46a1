"""Accuracy on every labelled real scan in ../shared/data, with one set of defaults for all of them.

1. Per scan: overall accuracy and per-class recall and precision of the
   area classes (ground, building, vegetation; ground against object where
   the labels say no more), points the pipeline drops counted wrong
   (``extractors.evaluation.real_scans``).
2. The cues a real scanner records, with and without each, on the scans
   that record it: the returns (a pulse through foliage returns several
   times; on by default) and the intensity (the dimmest quarter of a scan's
   points counted rough, as a crown splits a pulse's energy; off by default).
3. The ground against SMRF (pysmrf, the ``bench`` extra) on ISPRS samples
   11, 12 and 54: type I, type II and total error, SMRF at its own defaults
   and at its best setting on sample 11 (a grid of 96 settings), SSS with
   its defaults on all three.

    python bench/real_scans.py [--profile airborne] [--set area.cell=3.0 ...] [--skip cues ground]
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

import numpy as np
from extract import SMRF_GRID  # bench/extract.py: the script's own folder is on the path

from extractors.evaluation.accuracy import ground_errors
from extractors.evaluation.real_scans import LABELLED_SCANS, SCANS, read_scan, score_scan
from extractors.extract import PROFILE_CHOICES, extract, params_for

from timing import markdown_table

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
ISPRS = ("isprs_samp11.txt", "isprs_samp12.txt", "isprs_samp54.txt")


def _cell(s: dict, name: str) -> str:
    if name not in s:
        return ""
    return f"{s[name]['recall']:.3f} / {s[name]['precision']:.3f} ({s[name]['support']:,})"


def _chosen(choice: dict) -> str:
    derived = ", ".join(f"{k.split('.')[1]} {v:g}" for k, v in choice.get("overrides", {}).items()
                        if k != "area.cell_height")
    return choice["profile"] + (f" ({derived})" if derived else "")


def accuracy(setup) -> list[list]:
    """One row per labelled scan: the profile, overall accuracy and recall / precision per class."""
    rows = []
    for scan in LABELLED_SCANS:
        cloud = read_scan(scan, DATA)
        params, choice = setup(cloud)
        ex = extract(cloud, params)
        s = score_scan(scan, cloud, ex.keep, ex.codes)
        rows.append([scan.file, scan.about, _chosen(choice), f"{s['points']:,}", f"{s['overall_accuracy']:.3f}",
                     _cell(s, "ground"), _cell(s, "building"), _cell(s, "vegetation"), _cell(s, "object"),
                     f"{s['dropped']:,}"])
        print(f"  {scan.file}: OA {s['overall_accuracy']:.3f}", file=sys.stderr, flush=True)
    return rows


INTENSITY_CUE = 0.25   # the dimmest quarter of a scan's points


def cues(setup) -> list[list]:
    """Overall accuracy with each cue and without it, on the scans that record it."""
    rows = []
    for scan in LABELLED_SCANS:
        cloud = read_scan(scan, DATA)
        params = setup(cloud)[0]
        later = cloud.later_returns()
        tried = []
        if later is not None and later.any():
            tried.append(("returns", params.with_overrides({"area.rough_returns": True}),
                          params.with_overrides({"area.rough_returns": False})))
        if cloud.intensity is not None and np.ptp(cloud.intensity) > 0:
            tried.append(("intensity", params.with_overrides({"area.rough_intensity": INTENSITY_CUE}),
                          params.with_overrides({"area.rough_intensity": None})))
        for cue, with_it, without_it in tried:
            got = {}
            for name, p in (("with", with_it), ("without", without_it)):
                ex = extract(cloud, p)
                got[name] = score_scan(scan, cloud, ex.keep, ex.codes)
            w, wo = got["with"], got["without"]
            rows.append([scan.file, cue, f"{wo['overall_accuracy']:.3f}", f"{w['overall_accuracy']:.3f}",
                         f"{w['overall_accuracy'] - wo['overall_accuracy']:+.3f}"]
                        + [f"{wo[c]['recall']:.3f} -> {w[c]['recall']:.3f}" if c in w else ""
                           for c in ("building", "vegetation")])
            print(f"  {scan.file} {cue}: {w['overall_accuracy'] - wo['overall_accuracy']:+.3f}", file=sys.stderr,
                  flush=True)
    return rows


def _smrf(cloud, truth, **setting):
    import pysmrf

    cellsize = setting.pop("cellsize", 1.0)
    window_m = setting.pop("window_m", 5.0)
    x, y, z = cloud.world.T
    r = pysmrf.classify(x, y, z, cellsize=cellsize, windows=max(1, int(round(window_m / cellsize))), workers=1,
                        **setting)
    return ground_errors(truth, np.asarray(r.is_ground, bool))


def ground(setup) -> list[list]:
    """Total error of the ground on ISPRS 11, 12 and 54: SSS's defaults, SMRF's, SMRF at its best on 11."""
    clouds = {f: read_scan(SCANS[f], DATA) for f in ISPRS}
    truth = {f: SCANS[f].reference(c) == 0 for f, c in clouds.items()}
    rows = []
    sss = {}
    for f, c in clouds.items():
        ex = extract(c, setup(c)[0])
        sss[f] = score_scan(SCANS[f], c, ex.keep, ex.codes)["ground_error"]
    rows.append(["SSS, its defaults"] + [_errors(sss[f]) for f in ISPRS])
    try:
        import pysmrf  # noqa: F401
    except ImportError:
        rows.append(["SMRF: pysmrf is not installed (pip install -e '.[bench]')", "", "", ""])
        return rows
    rows.append(["SMRF (pysmrf), its defaults"] + [_errors(_smrf(clouds[f], truth[f])) for f in ISPRS])
    grid = [dict(zip(SMRF_GRID, v, strict=True)) for v in itertools.product(*SMRF_GRID.values())]
    f11 = ISPRS[0]
    best = min(grid, key=lambda g: _smrf(clouds[f11], truth[f11], **g)["total"])
    rows.append([f"SMRF at its best of {len(grid)} settings on sample 11 ("
                 + ", ".join(f"{k} {v}" for k, v in best.items()) + ")"]
                + [_errors(_smrf(clouds[f], truth[f], **best)) for f in ISPRS])
    return rows


def _errors(e: dict) -> str:
    return f"{100 * e['type_i']:.2f} / {100 * e['type_ii']:.2f} / **{100 * e['total']:.2f}**"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="auto", choices=PROFILE_CHOICES,
                    help="the profile every scan runs with (default auto, chosen per scan as `sss extract` does)")
    ap.add_argument("--set", nargs="*", default=[], metavar="GROUP.NAME=VALUE",
                    help="parameter overrides on top of the profile, the same for every scan (JSON values)")
    ap.add_argument("--skip", nargs="*", default=[], choices=("accuracy", "cues", "ground"))
    args = ap.parse_args(argv)
    overrides = {}
    for item in args.set:
        key, _, value = item.partition("=")
        try:
            overrides[key] = json.loads(value)
        except json.JSONDecodeError:
            overrides[key] = value
    def setup(cloud):
        return params_for(cloud, args.profile, overrides=overrides)

    print(f"# Real scans: profile {args.profile}" + (f", overrides {overrides}" if overrides else ""))
    if "accuracy" not in args.skip:
        print("\n## 1. Area classes on every labelled real scan (recall / precision (points))\n")
        print(markdown_table(["scan", "what", "profile", "points scored", "overall", "ground", "building",
                              "vegetation", "object (not ground)", "dropped"], accuracy(setup)))
    if "cues" not in args.skip:
        print("\n## 2. The cues a scanner records: overall accuracy without and with each, and recall\n")
        print(markdown_table(["scan", "cue", "without", "with", "gain", "building recall", "vegetation recall"],
                             cues(setup)))
    if "ground" not in args.skip:
        print("\n## 3. Ground on the ISPRS filter test: type I / type II / total error %\n")
        print(markdown_table(["method", "sample 11", "sample 12", "sample 54"], ground(setup)))


if __name__ == "__main__":
    main()
