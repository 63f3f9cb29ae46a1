"""Preprocessing benchmark: SSS's radius filter and normals against Open3D's, on a synthetic scan.

In one run, on the same cloud (a ray-cast scan of the synthetic disaster
scene, and the same scene's surfaces sampled uniformly), with the same radius
and neighbour count:
  - radius filter vs Open3D ``remove_radius_outlier`` (must keep exactly the same points);
  - PCA normals vs Open3D ``estimate_normals(KDTreeSearchParamHybrid)``
    (median angle between the two, sign ignored);
  - peak memory of ``preprocess`` on a 10M-point scan, in a child process.
SSS's filter times are the best of 3 runs, Open3D's filter runs once (minutes); the normals
of both run in interleaved rounds (5 on the scan, 3 on the surface sample: Open3D takes about
a minute there), so that a slow spell of the machine hits both, and print the best and the
median of each.

    python bench/preprocess.py [--points 5000000] [--memory-points 10000000]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from extractors.preprocess import PreprocessParams, estimate_normals, radius_filter
from extractors.synthetic import surface_sample, synthetic_scan

from timing import best_of as timed  # bench/timing.py: the script's own folder is on the path
from timing import interleaved

ROOT = Path(__file__).resolve().parents[1]

MEMORY_CHILD = """
import resource, sys, time
from extractors.io import read_cloud
from extractors.preprocess import preprocess
c = read_cloud(sys.argv[1])
t = time.perf_counter()
r = preprocess(c.xyz, origins=c.scanner_origins, scanner_index=c.scanner_index)
print(len(c), r.stats["kept_points"], round(time.perf_counter() - t, 2),
      resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024)
"""


def compare(xyz, p: PreprocessParams, o3d, open3d_filter: bool, normal_rounds: int) -> None:
    """Print SSS against Open3D on one cloud: radius filter, then normals (``normal_rounds``
    rounds of SSS then Open3D, interleaved)."""
    t_ours_f, keep = timed(lambda: radius_filter(xyz, radius=p.filter_radius, min_neighbours=p.min_neighbours),
                           repeat=3)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz))
    if not open3d_filter:
        print(f"radius filter:  SSS {t_ours_f:7.2f} s   Open3D skipped")
    else:
        t_o3d_f, (_, ind) = timed(lambda: pc.remove_radius_outlier(nb_points=p.min_neighbours,
                                                                    radius=p.filter_radius))
        expected = np.zeros(len(xyz), bool)
        expected[np.asarray(ind)] = True
        print(f"radius filter:  SSS {t_ours_f:7.2f} s   Open3D {t_o3d_f:7.2f} s   ratio {t_o3d_f / t_ours_f:6.1f}x   "
              f"same points kept: {np.array_equal(keep, expected)} ({keep.sum()} kept)")

    (t_ours_n, med_ours, nrm), (t_o3d_n, med_o3d, _) = interleaved([
        lambda: estimate_normals(xyz, radius=p.normal_radius, max_neighbours=p.normal_neighbours),
        lambda: pc.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=p.normal_radius,
                                                                         max_nn=p.normal_neighbours))],
        normal_rounds)
    on = np.asarray(pc.normals)
    v = nrm.valid
    cos = np.abs(np.einsum("ij,ij->i", on[v], nrm.normals[v].astype(np.float64)))
    ang = np.degrees(np.arccos(np.clip(cos, 0, 1)))
    print(f"normals:        SSS {t_ours_n:7.2f} s   Open3D {t_o3d_n:7.2f} s   ratio {t_o3d_n / t_ours_n:6.1f}x   "
          f"median angle {np.median(ang):.3f} deg (90th pct {np.percentile(ang, 90):.2f})")
    print(f"                best of {normal_rounds} interleaved rounds; medians SSS {med_ours:.2f} s, "
          f"Open3D {med_o3d:.2f} s, ratio {med_o3d / med_ours:.1f}x")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=5_000_000)
    ap.add_argument("--memory-points", type=int, default=10_000_000)
    ap.add_argument("--surface-points", type=int, default=5_000_000,
                    help="also compare on this many points sampled uniformly from the scene's surfaces (0: skip)")
    ap.add_argument("--skip-open3d-filter", action="store_true",
                    help="Open3D's radius search is very slow on dense scans; skip it")
    args = ap.parse_args(argv)
    import open3d as o3d

    p = PreprocessParams()
    t_scan, scan = timed(lambda: synthetic_scan(args.points, seed=0, scanners=3))
    print(f"parameters: radius {p.filter_radius} m, min neighbours {p.min_neighbours}; normals radius "
          f"{p.normal_radius} m, {p.normal_neighbours} neighbours")
    # compile outside the timing
    radius_filter(scan.cloud.xyz[:2000], radius=p.filter_radius, min_neighbours=p.min_neighbours)
    estimate_normals(scan.cloud.xyz[:2000])
    print(f"\n1. synthetic scan: {len(scan.cloud)} points from 3 scanners "
          f"(step {scan.model.angular_step_deg:.3f} deg) in {t_scan:.1f} s")
    compare(scan.cloud.xyz, p, o3d, open3d_filter=not args.skip_open3d_filter, normal_rounds=5)
    if args.surface_points:
        surf = surface_sample(scan.scene, args.surface_points, seed=0)
        print(f"\n2. surface sample: {len(surf)} points drawn uniformly by area from the same scene "
              f"(no occlusion, even density)")
        compare(surf.xyz, p, o3d, open3d_filter=True, normal_rounds=3)
        del surf
    del scan

    if args.memory_points:
        from extractors.io import write_las

        with tempfile.TemporaryDirectory() as tmp:
            big = synthetic_scan(args.memory_points, seed=1, scanners=3)
            path = write_las(big.cloud, Path(tmp) / "big.laz")
            del big
            out = subprocess.run([sys.executable, "-c", MEMORY_CHILD, str(path)], capture_output=True, text=True,
                                 cwd=ROOT, check=True).stdout.split()
            n, kept, secs, mb = int(out[0]), int(out[1]), float(out[2]), int(out[3])
            print(f"memory:         preprocess of {n} points (read + filter + normals) peak RSS {mb} MB "
                  f"({secs:.1f} s, {kept} kept)")


if __name__ == "__main__":
    main()
