"""Extraction benchmark: speed and memory on a 10M-point scan, an Open3D-based equivalent, and accuracy.

1. Speed: the whole extraction (read, filter, normals, space, area,
   segments) of a 10M-point synthetic scan, in a child process, with its
   peak memory (targets: 15 s, 4 GB).
2. Against Open3D on the same 10M-point cloud: a radius filter on Open3D's
   KD-tree, estimate_normals, and cluster_dbscan (min_points 1, i.e. seed
   growth) on 5 cm cells, against SSS's extraction, which does more (space
   cells, area classes). Open3D's own remove_radius_outlier and a DBSCAN on
   the points themselves do not fit in memory on a cloud this size
   (open3d_load prints the size of their neighbour lists).
3. Accuracy against ground truth: per-class precision, recall and IoU on the
   synthetic scan, the 2D grid next to the 3D grid, ground growth next to the
   paper's single plane, building instances, five other synthetic scenes,
   sample_c.las (building against ground) and ISPRS sample 11 (type I,
   type II and total error), next to SMRF (pysmrf) and CSF
   (cloth-simulation-filter) on the same points (the `bench` extra), and SSS
   against SMRF over 9 grid starts.
4. Sparse terrestrial scans (200k to 2M points, seeds 0 and 3): the paper's
   0.3 m radii against ``--profile auto``'s, which reach as far as 99 % of
   the points have 5 neighbours; dropped points count wrong.

    python bench/extract.py [--points 10000000] [--skip speed open3d accuracy seeds real sparse]
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from extractors.area import classify_area
from extractors.evaluation import best_iou, class_scores, ground_errors, reference_mask
from extractors.extract import ExtractParams, extract
from extractors.io import read_cloud, write_las
from extractors.preprocess import radius_filter
from extractors.synthetic import synthetic_scan

from timing import markdown_table  # bench/timing.py: the script's own folder is on the path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"

CHILD = """
import json, resource, sys, time
t = time.perf_counter()
from extractors.io import read_cloud
from extractors.extract import extract
c = read_cloud(sys.argv[1])
t_read = time.perf_counter() - t
e = extract(c)
print(json.dumps({"points": len(c), "read": t_read, "total": time.perf_counter() - t,
                  "stages": e.model.stats["seconds"], "objects": len(e.model.objects),
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024}))
"""

WARM = "from extractors.extract import extract; from extractors.synthetic import synthetic_scan; " \
       "extract(synthetic_scan(100000, seed=1).cloud)"


def table(rows, header):
    """Print a Markdown table, its columns padded to their widest cell."""
    print(markdown_table(header, rows))


def class_rows(s, names=("ground", "building", "vegetation", "other")):
    return [[n, f"{s[n]['precision']:.3f}", f"{s[n]['recall']:.3f}", f"{s[n]['iou']:.3f}", s[n]["support"]]
            for n in names]


def speed(points: int, tmp: Path) -> tuple[Path, dict]:
    scan = synthetic_scan(points, seed=0, scanners=3)
    path = write_las(scan.cloud, tmp / "scan.las")
    del scan
    subprocess.run([sys.executable, "-c", WARM], cwd=ROOT, check=True, capture_output=True)   # numba cache
    out = subprocess.run([sys.executable, "-c", CHILD, str(path)], cwd=ROOT, check=True, capture_output=True,
                         text=True).stdout
    r = json.loads(out.strip().splitlines()[-1])
    print(f"\n## 1. Speed: extraction of a {r['points']:,}-point synthetic scan (3 scanners), one process")
    print(f"total {r['total']:.1f} s (target 15 s): read {r['read']:.1f} s, " +
          ", ".join(f"{k} {v:.1f} s" for k, v in r["stages"].items()) +
          f"; {r['objects']} objects; peak RSS {r['peak_mb']} MB (target 4096 MB)")
    return path, r


def against_open3d(xyz: np.ndarray, sss: dict, voxel: float = 0.05) -> None:
    """The same cloud through Open3D: radius filter, normals, DBSCAN for the segments.

    Open3D's own ``remove_radius_outlier`` lists every neighbour within the
    radius (thousands per point on this scan; bench/preprocess.py times it on
    a 5M-point one), and ``cluster_dbscan`` stores every neighbour list (their
    size is what :func:`open3d_load` prints), so the equivalent uses Open3D as
    one would on a cloud this size: the filter asks its KD-tree for ``min_neighbours + 1`` points
    within the radius per point (hybrid search: the same points are kept, which
    is checked), and DBSCAN (eps = F, min_points 1: seed growth) runs on the
    centres of ``voxel`` cells of the kept points.
    """
    import open3d as o3d

    p = ExtractParams()
    t = time.perf_counter()
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz))
    search = o3d.geometry.KDTreeFlann(pc).search_hybrid_vector_3d
    k = p.preprocess.min_neighbours + 1
    r = p.preprocess.filter_radius
    keep = np.fromiter((search(q, r, k)[0] >= k for q in xyz), dtype=bool, count=len(xyz))
    t1 = time.perf_counter()
    kept = pc.select_by_index(np.flatnonzero(keep))
    kept.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=p.preprocess.normal_radius,
                                                               max_nn=p.preprocess.normal_neighbours))
    t2 = time.perf_counter()
    cells = kept.voxel_down_sample(voxel)
    labels = np.asarray(cells.cluster_dbscan(eps=p.segment.distance, min_points=1))
    t3 = time.perf_counter()
    same = np.array_equal(keep, radius_filter(xyz, radius=r, min_neighbours=p.preprocess.min_neighbours))
    t_sss = sss["total"] - sss["read"]
    print(f"\n## 2. Against an Open3D pipeline on the same {len(xyz):,}-point scan (reading excluded)")
    table([["SSS extract (filter, normals, space, area, segments)", f"{t_sss:.1f}", f"{sss['objects']} objects"],
           [f"Open3D KD-tree radius filter + estimate_normals + cluster_dbscan on {voxel * 100:g} cm cells",
            f"{t3 - t:.1f}", f"{labels.max() + 1} clusters of {len(cells.points):,} cells (filter {t1 - t:.1f} s, "
            f"normals {t2 - t1:.1f} s, dbscan {t3 - t2:.1f} s)"]],
          ["pipeline", "seconds", "result"])
    print(f"ratio {(t3 - t) / t_sss:.1f}x; the filter keeps the same {keep.sum():,} points as SSS's: {same}")


def open3d_load(xyz: np.ndarray, sample: int = 20_000) -> None:
    """Why Open3D's own radius filter and DBSCAN do not run on the big scan: its neighbour lists."""
    from scipy.spatial import cKDTree

    tree = cKDTree(xyz)
    q = xyz[np.random.default_rng(0).integers(0, len(xyz), sample)]
    dbscan = tree.query_ball_point(q, 0.2, return_length=True)
    radius = tree.query_ball_point(q, 0.3, return_length=True)
    print(f"({sample:,} sampled points: {dbscan.mean():,.0f} neighbours within DBSCAN's 0.2 m on average "
          f"(median {np.median(dbscan):,.0f}), so cluster_dbscan's neighbour lists on the points would take "
          f"about {dbscan.mean() * len(xyz) * 4 / 1e9:,.0f} GB; {radius.mean():,.0f} within the filter's 0.3 m)")


def accuracy(points: int) -> None:
    scan = synthetic_scan(points, seed=0, scanners=3)
    ex = extract(scan.cloud)
    truth = scan.cloud.classification[ex.keep]
    s = class_scores(truth, ex.codes)
    print(f"\n## 3. Accuracy on the synthetic scan ({len(truth):,} points after preprocessing)")
    print(f"overall accuracy {s['overall_accuracy']:.4f} (3D grid, ground growth, segment checks)")
    table(class_rows(s), ["class", "precision", "recall", "IoU", "points"])
    variants = []
    for name, params in (("3D grid, ground growth (default)", ex.params.area),
                         ("2D grid, ground growth", replace(ex.params.area, grid="2d", major_fraction=None)),
                         ("3D grid, the paper's single ground plane", replace(ex.params.area, ground_method="plane"))):
        codes = classify_area(ex.xyz, ex.normals, params, curvature=ex.prep.curvature,
                              planarity=ex.prep.planarity).codes
        v = class_scores(truth, codes)
        variants.append([name, f"{v['overall_accuracy']:.4f}"] + [f"{v[c]['recall']:.3f}" for c in
                                                                   ("ground", "building", "vegetation", "other")])
    print("\narea classification alone (before the segment shape checks), recall per class:")
    table(variants, ["variant", "OA", "ground", "building", "vegetation", "other"])
    inst = scan.cloud.instance[ex.keep]
    kinds = {"standing building": [o.instance for o in scan.scene.objects
                                   if o.kind == "building" and o.damage != "collapsed"],
             "collapsed building": [o.instance for o in scan.scene.objects if o.damage == "collapsed"],
             "tree": [o.instance for o in scan.scene.objects if o.kind == "tree"],
             "bush": [o.instance for o in scan.scene.objects if o.kind == "bush"]}
    print("\nmedian planarity (what tells rubble from foliage): " + ", ".join(
        f"{k} {np.median(ex.prep.planarity[np.isin(inst, v)]):.2f}" for k, v in kinds.items()))
    buildings = [o.instance for o in scan.scene.objects if o.kind == "building"]
    iou = best_iou(inst, ex.segment_ids, buildings)
    seen = {b: int((inst == b).sum()) for b in iou}
    print(f"\nbuildings matched to one segment with IoU >= 0.8: {sum(v >= 0.8 for v in iou.values())} of {len(iou)} "
          f"(target 90 %); per building (points, IoU): " +
          ", ".join(f"{seen[b]}:{iou[b]:.2f}" for b in sorted(iou, key=lambda b: -seen[b])))
    # the paper's ground extension, with no height limit, beside the default
    rows = []
    for name, e in (("default (0.3 m)", ex),
                    ("the paper's (none)", extract(scan.cloud, ExtractParams().with_overrides(
                        {"area.extension_height": None})))):
        v = class_scores(scan.cloud.classification[e.keep], e.codes)
        m = best_iou(scan.cloud.instance[e.keep], e.segment_ids, buildings)
        rows.append([name, f"{e.area.stats['extended_ground_points']:,}", f"{v['overall_accuracy']:.4f}",
                     f"{v['other']['recall']:.3f}", f"{sum(x >= 0.8 for x in m.values())} of {len(m)}"])
    print("\nthe ground extension's height limit:")
    table(rows, ["extension height", "points it makes ground", "OA", "other recall", "buildings matched"])


def other_scenes(points: int) -> None:
    rows = []
    for seed in (1, 2, 3, 4, 5):
        scan = synthetic_scan(points, seed=seed, scanners=3)
        ex = extract(scan.cloud)
        s = class_scores(scan.cloud.classification[ex.keep], ex.codes)
        b = [o.instance for o in scan.scene.objects if o.kind == "building"]
        iou = best_iou(scan.cloud.instance[ex.keep], ex.segment_ids, b)
        rows.append([seed, f"{s['overall_accuracy']:.4f}"] + [f"{s[c]['recall']:.3f}" for c in
                                                              ("ground", "building", "vegetation", "other")]
                    + [f"{sum(v >= 0.8 for v in iou.values())} of {len(iou)}"])
    print(f"\n## 3b. Other scenes (seeds 1 to 5, {points:,}-point scans from 3 scanners), recall per class")
    table(rows, ["seed", "OA", "ground", "building", "vegetation", "other", "buildings matched"])


def sparse_terrestrial(seeds=(0, 3), sizes=((200_000, 2), (300_000, 3), (1_000_000, 3), (2_000_000, 3))) -> None:
    from extractors.extract import params_for

    rows = []
    for seed in seeds:
        for points, scanners in sizes:
            scan = synthetic_scan(points, seed=seed, scanners=scanners)
            auto, choice = params_for(scan.cloud)
            cells = [seed, f"{points:,} from {scanners}", f"{choice['measures']['filter_reach_m']:.2f}",
                     f"{auto.preprocess.filter_radius:g}"]
            for params in (ExtractParams(), auto):
                ex = extract(scan.cloud, params)
                pred = np.zeros(len(scan.cloud), np.uint8)
                pred[ex.keep] = ex.codes
                s = class_scores(scan.cloud.classification, pred)
                b = [o.instance for o in scan.scene.objects if o.kind == "building"]
                iou = best_iou(scan.cloud.instance[ex.keep], ex.segment_ids, b)
                cells += [f"{s['overall_accuracy']:.3f}", f"{ex.keep.mean():.3f}",
                          f"{sum(v >= 0.8 for v in iou.values())} of {len(b)}"]
            rows.append(cells)
    for points in (5_000_000, 10_000_000):   # the scans of the accuracy tables: measured only
        _, choice = params_for(synthetic_scan(points, seed=0, scanners=3).cloud)
        rows.append([0, f"{points:,} from 3", f"{choice['measures']['filter_reach_m']:.2f}",
                     "the paper's" if not choice["overrides"] else str(choice["overrides"])] + [""] * 6)
    print("\n## 4. Sparse terrestrial scans: the paper's 0.3 m radii against --profile auto's")
    table(rows, ["seed", "points", "5-neighbour reach of 99 % (m)", "auto radii (m)", "OA, 0.3 m", "kept, 0.3 m",
                 "buildings matched, 0.3 m", "OA, auto", "kept, auto", "buildings matched, auto"])


def real_scans() -> None:
    air = ExtractParams.profile("airborne")
    c = read_cloud(DATA / "sample_c.las")
    ex = extract(c, air)
    t = c.classification[ex.keep]
    m = np.isin(t, [2, 6])
    s = class_scores(t[m], ex.codes[m], {"ground": 2, "building": 6})
    print(f"\n## 4. sample_c.las, building against ground (airborne profile, {m.sum():,} points)")
    print(f"overall accuracy {s['overall_accuracy']:.4f} (labelling all 'building' scores "
          f"{(t[m] == 6).mean():.3f})")
    table(class_rows(s, ("ground", "building")), ["class", "precision", "recall", "IoU", "points"])

    c = read_cloud(DATA / "isprs_samp11.pcd")
    ref = read_cloud(DATA / "isprs_samp11_ground.pcd")
    truth = reference_mask(c.xyz + c.offset, ref.xyz + ref.offset)
    rows = []
    for name, params in (("SSS, airborne profile (lowest surface, 3 x 3 grid phases)", air),
                         ("SSS, lowest surface on one grid", air.with_overrides({"area.surface_phases": 1})),
                         ("SSS, ground growth", air.with_overrides({"area.ground_method": "growth",
                                                                     "area.ground_voxel": 1.0,
                                                                     "area.ground_link": 2.0,
                                                                     "area.ground_step": 0.5})),
                         ("SSS, the paper's single plane", air.with_overrides({"area.ground_method": "plane"}))):
        rows.append(error_row(name, sss_ground_errors(c, truth, params)))
    baseline_rows, smrf_best = ground_baselines(c.xyz + c.offset, truth)
    rows += baseline_rows
    print(f"\n## 5. ISPRS sample 11 against its reference ground ({len(c):,} points, {truth.sum():,} ground)")
    table(rows, ["method", "type I %", "type II %", "total %"])
    grid_starts(c, truth, air, smrf_best)


def sss_ground_errors(cloud, truth: np.ndarray, params: ExtractParams) -> dict:
    """Type I, type II and total error of SSS's ground on ``cloud`` (dropped points count as not ground)."""
    ex = extract(cloud, params)
    pred = np.zeros(len(cloud), bool)
    pred[np.flatnonzero(ex.keep)[ex.codes == 2]] = True
    return ground_errors(truth, pred)


def error_row(name: str, e: dict) -> list[str]:
    return [name, f"{100 * e['type_i']:.2f}", f"{100 * e['type_ii']:.2f}", f"{100 * e['total']:.2f}"]


def grid_starts(c, truth, air, smrf_best, steps=(0.0, 1 / 3, 2 / 3)) -> None:
    """Total error when every grid starts elsewhere: the sample cropped by 0, 1/3 or 2/3 m at its west
    and south edges (which moves SSS's grids, anchored at the lowest coordinates), and SMRF's input
    shifted by as much (its grid is anchored at multiples of the cell in world coordinates)."""
    world = c.xyz + c.offset
    lo = world.min(axis=0)
    rows, totals = [], []
    for dx in steps:
        for dy in steps:
            m = (world[:, 0] >= lo[0] + dx) & (world[:, 1] >= lo[1] + dy)
            sub = c.subset(np.flatnonzero(m))
            row = [sss_ground_errors(sub, truth[m], air.with_overrides({"area.surface_phases": phases}))["total"]
                   for phases in (3, 1)]
            if smrf_best is not None:
                row.append(smrf_best(world[m] + [dx, dy, 0.0], truth[m])["total"])
            totals.append(row)
            rows.append([f"{dx:.2f}, {dy:.2f}"] + [f"{100 * v:.2f}" for v in row])
    t = 100 * np.array(totals)
    for name, f in (("mean", t.mean(axis=0)), ("lowest", t.min(axis=0)), ("highest", t.max(axis=0))):
        rows.append([name] + [f"{v:.2f}" for v in f])
    if smrf_best is not None:
        rows.append(["starts where SSS (3 x 3 phases) beats SMRF", f"{int((t[:, 0] < t[:, 2]).sum())} of {len(t)}",
                     "", ""])
    print(f"\n### Where the grids start: total error % over {len(totals)} crops of sample 11")
    table(rows, ["crop west, south (m)", "SSS, 3 x 3 phases", "SSS, one grid"]
          + (["SMRF, its best setting above"] if smrf_best is not None else []))


# The baselines' grids: SMRF's cell and four parameters (96 settings around its best on this sample),
# CSF's cloth resolution and rigidness (9 settings). Each baseline gets its best setting on the sample
# itself.
SMRF_GRID = {"cellsize": (1.0, 1.5), "window_m": (15, 18, 24), "slope_threshold": (0.1, 0.15, 0.18, 0.2),
             "elevation_threshold": (0.4, 0.5), "elevation_scaler": (1.0, 1.25)}
CSF_GRID = {"cloth_resolution": (0.5, 1.0, 2.0), "rigidness": (1, 2, 3)}


@contextlib.contextmanager
def _quiet_stdout():
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def ground_baselines(xyz: np.ndarray, truth: np.ndarray):
    """Rows for SMRF (pysmrf) and CSF (cloth-simulation-filter), run at their defaults and at the
    best of a grid, on the same points and reference; and SMRF at its best setting, as a function of
    (points, reference) (None without pysmrf)."""
    def settings(g):
        return ", ".join(f"{k} {v}" for k, v in g.items())

    rows = []
    smrf_best = None
    try:
        import pysmrf
    except ImportError:
        rows.append(["SMRF: pysmrf is not installed (pip install -e '.[bench]')", "", "", ""])
    else:
        def smrf(points=xyz, reference=truth, cellsize=1.0, window_m=5.0, **kw):
            x, y, z = points.T
            r = pysmrf.classify(x, y, z, cellsize=cellsize, windows=max(1, int(round(window_m / cellsize))),
                                workers=1, **kw)
            return ground_errors(reference, np.asarray(r.is_ground, bool))

        rows.append(error_row("SMRF (pysmrf), its defaults", smrf()))
        grid = [dict(zip(SMRF_GRID, v, strict=True)) for v in itertools.product(*SMRF_GRID.values())]
        best = min(((smrf(**g), g) for g in grid), key=lambda eg: eg[0]["total"])
        rows.append(error_row(f"SMRF (pysmrf), best of {len(grid)} settings ({settings(best[1])})", best[0]))

        def smrf_best(points, reference, g=best[1]):
            return smrf(points, reference, **g)
    try:
        import CSF
    except ImportError:
        rows.append(["CSF: cloth-simulation-filter is not installed (pip install -e '.[bench]')", "", "", ""])
    else:
        def csf(**params):
            f = CSF.CSF()   # defaults: cloth 1 m, rigidness 3, threshold 0.5 m, slope smoothing on
            for k, v in params.items():
                setattr(f.params, k, v)
            f.setPointCloud(np.ascontiguousarray(xyz - xyz.min(axis=0)))
            ground, rest = CSF.VecInt(), CSF.VecInt()
            with _quiet_stdout():   # CSF prints its progress from C++
                f.do_filtering(ground, rest, exportCloth=False)
            pred = np.zeros(len(xyz), bool)
            pred[np.asarray(list(ground), dtype=np.int64)] = True
            return ground_errors(truth, pred)

        rows.append(error_row("CSF (cloth-simulation-filter), its defaults", csf()))
        grid = [dict(zip(CSF_GRID, v, strict=True)) for v in itertools.product(*CSF_GRID.values())]
        best = min(((csf(**g), g) for g in grid), key=lambda eg: eg[0]["total"])
        rows.append(error_row(f"CSF, best of {len(grid)} settings ({settings(best[1])})", best[0]))
    return rows, smrf_best


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=10_000_000)
    ap.add_argument("--skip", nargs="*", default=[],
                    choices=["speed", "open3d", "accuracy", "seeds", "real", "sparse"])
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        if "speed" not in args.skip or "open3d" not in args.skip:
            path, sss = speed(args.points, Path(tmp))
        if "open3d" not in args.skip:
            xyz = read_cloud(path).xyz   # as SSS's child read it
            against_open3d(xyz, sss)
            open3d_load(xyz)
    if "accuracy" not in args.skip:
        accuracy(args.points)
    if "seeds" not in args.skip:
        other_scenes(args.points // 2)
    if "real" not in args.skip:
        real_scans()
    if "sparse" not in args.skip:
        sparse_terrestrial()


if __name__ == "__main__":
    main()
