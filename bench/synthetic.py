"""Synthetic scan benchmark: time and peak memory of ray-casting the disaster scene at a large size.

There is no external baseline for this one; it shows that the generator
scales to benchmark-sized clouds.

    python bench/synthetic.py [--points 20000000] [--scanners 4]
"""

import argparse
import resource
import time

from extractors.synthetic import synthetic_scan


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=20_000_000)
    ap.add_argument("--scanners", type=int, default=4)
    args = ap.parse_args(argv)
    t = time.perf_counter()
    scan = synthetic_scan(args.points, seed=2, scanners=args.scanners)
    secs = time.perf_counter() - t
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024
    print(f"synthetic scan: {len(scan.cloud)} points, {args.scanners} scanners, step "
          f"{scan.model.angular_step_deg:.4f} deg, {secs:.1f} s, peak RSS {peak} MB")


if __name__ == "__main__":
    main()
