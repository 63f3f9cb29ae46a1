"""RCC8 reasoner benchmark: algebraic closure and consistency on random A(n, d=9.5, l=4) networks.

Prints, for n = 50, 100, 200 and 500, the mean time per network of
- algebraic closure (the queue-based kernel), and
- consistency (backtracking over H8 pieces, closure at every step),
next to GQR's figures on this machine (closure of a 500-node network about
16 ms, consistency of a 200-node network about 0.5 s; recorded, since GQR is
not on PyPI and cannot be built here), and next to a baseline measured in the
same run: the same search splitting labels into base relations instead of H8
pieces (the textbook method, which needs no tractable subclass).

A second table runs the search where it has to work: labels drawn only from
the 108 relations outside H8, at degrees around the phase transition, where
some networks are algebraically closed and still inconsistent.

    python bench/rcc8.py [--networks K] [--seed S]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from sss_kb.qstrr.closure import algebraic_closure  # noqa: E402
from sss_kb.qstrr.consistency import solve  # noqa: E402
from sss_kb.qstrr import calculus as cal  # noqa: E402
from sss_kb.qstrr.network import Network, random_network  # noqa: E402

GQR_CLOSURE_500_S = 0.016
GQR_CONSISTENCY_200_S = 0.5
DEGREE, LABEL = 9.5, 4.0
BASE_SPLIT_UP_TO = 200      # the base-relation search is run on networks up to this size


def _time(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def hard_network(n: int, degree: float, rng) -> Network:
    """Each pair constrained with probability d / (n - 1) by a relation drawn from those outside H8."""
    outside = np.array([r for r in range(1, 256) if not cal.IN_H8[r]], dtype=np.uint8)
    net = Network.universal(n)
    ii, jj = np.triu_indices(n, 1)
    chosen = rng.random(len(ii)) < degree / (n - 1)
    labels = rng.choice(outside, int(chosen.sum()))
    net.matrix[ii[chosen], jj[chosen]] = labels
    net.matrix[jj[chosen], ii[chosen]] = cal.CONVERSE[labels]
    return net


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--networks", type=int, default=20, help="random networks per size (default 20)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    warm = random_network(20, DEGREE, LABEL, np.random.default_rng(99))  # numba: load or compile outside the timing
    algebraic_closure(warm.matrix.copy())
    solve(warm.matrix, scenario=True)
    solve(warm.matrix, split="base")

    print(f"random A(n, d={DEGREE}, l={LABEL}) networks, {args.networks} per size, mean time per network")
    print(f"{'n':>4} {'closed':>7} {'consistent':>10} {'closure ms':>11} {'closed ms':>11} {'consistency ms':>15} "
          f"{'max ms':>8} {'base-split ms':>14} {'H8 vs base':>10}")
    rows = {}
    for n in (50, 100, 200, 500):
        rng = np.random.default_rng([args.seed, n])
        tc, tcc, ts, tb, closed, consistent = [], [], [], [], 0, 0
        for _ in range(args.networks):
            net = random_network(n, DEGREE, LABEL, rng)
            m = net.matrix.copy()
            t, ok = _time(lambda: algebraic_closure(m))
            tc.append(t)
            closed += ok
            if ok:
                tcc.append(t)
            t, (cons, _, _) = _time(lambda: solve(net.matrix))
            ts.append(t)
            consistent += cons
            if n <= BASE_SPLIT_UP_TO:
                t, (cons_b, _, _) = _time(lambda: solve(net.matrix, split="base"))
                if cons_b != cons:
                    raise SystemExit(f"H8 and base-relation search disagree on a {n}-node network")
                tb.append(t)
        rows[n] = (np.mean(tcc) if tcc else np.mean(tc), np.mean(ts))
        base = f"{1e3 * np.mean(tb):14.2f} {np.mean(tb) / np.mean(ts):9.1f}x" if tb else f"{'-':>14} {'-':>10}"
        closed_ms = f"{1e3 * np.mean(tcc):11.2f}" if tcc else f"{'-':>11}"
        print(f"{n:4d} {closed:7d} {consistent:10d} {1e3 * np.mean(tc):11.2f} {closed_ms} {1e3 * np.mean(ts):15.2f} "
              f"{1e3 * max(ts):8.1f} {base}")
    print("closure ms: over all networks (closure stops early on an inconsistent one); "
          "closed ms: over those that closed")

    print()
    print("labels outside H8 only (the hard region), 10 networks each")
    print(f"{'n':>4} {'d':>5} {'closed':>7} {'consistent':>10} {'closed, inconsistent':>21} {'mean ms':>8} "
          f"{'max ms':>8} {'search nodes (max)':>19}")
    for n, d in ((50, 14), (100, 12), (200, 12)):
        rng = np.random.default_rng([args.seed, n, int(d)])
        closed = consistent = trap = 0
        ts, nodes = [], []
        for _ in range(10):
            net = hard_network(n, d, rng)
            ok = algebraic_closure(net.matrix.copy())
            t, (cons, _, visited) = _time(lambda: solve(net.matrix))
            closed += ok
            consistent += cons
            trap += ok and not cons
            ts.append(t)
            nodes.append(visited)
        print(f"{n:4d} {d:5.1f} {closed:7d} {consistent:10d} {trap:21d} {1e3 * np.mean(ts):8.1f} {1e3 * max(ts):8.1f} "
              f"{max(nodes):19d}")

    c500, s200 = rows[500][0], rows[200][1]
    print()
    print(f"closure, n = 500 (networks that closed): SSS {1e3 * c500:.2f} ms, "
          f"GQR {1e3 * GQR_CLOSURE_500_S:.0f} ms (recorded): "
          f"SSS takes {c500 / GQR_CLOSURE_500_S:.2f}x GQR's time (target: at most 5x)")
    print(f"consistency, n = 200 (all networks):     SSS {1e3 * s200:.1f} ms, "
          f"GQR {1e3 * GQR_CONSISTENCY_200_S:.0f} ms (recorded): "
          f"SSS takes {s200 / GQR_CONSISTENCY_200_S:.2f}x GQR's time (target: at most 5x)")
    return 0


if __name__ == "__main__":
    main()
