"""RCC8 reasoner benchmark: algebraic closure and consistency on random A(n, d=9.5, l=4) networks.

Prints, for n = 50, 100, 200 and 500, the mean time per network of
- algebraic closure (the queue-based kernel), and
- consistency (backtracking over H8 pieces, closure at every step),
next to a baseline measured in the same run: the same search splitting labels
into base relations instead of H8 pieces (the textbook method, which needs no
tractable subclass).

A second table runs the search where it has to work: labels drawn only from
the 108 relations outside H8, at degrees around the phase transition, where
some networks are algebraically closed and still inconsistent.

A third part times `sss consistency`'s RCC8 check on a knowledge base of
600 boxed objects with their computed relations, DC implied between them,
before and after one contradicting fact is added by hand.

Last, the closure and consistency times are set beside GQR's
(:data:`GQR_CLOSURE_500_S`, :data:`GQR_CONSISTENCY_200_S`).

    python bench/rcc8.py [--networks K] [--seed S]
"""

from __future__ import annotations

import argparse

import numpy as np

from sss_kb.qstrr import calculus as cal
from sss_kb.qstrr.closure import algebraic_closure
from sss_kb.qstrr.network import random_network
from sss_kb.qstrr.search import solve

from timing import best_of  # bench/timing.py: the script's own folder is on the path

# GQR's times on the same kind of networks, closure at n = 500 and consistency at n = 200, taken with GQR's
# own build: GQR is not on PyPI, so this script cannot run it beside SSS.
GQR_CLOSURE_500_S = 0.016
GQR_CONSISTENCY_200_S = 0.5
DEGREE, LABEL = 9.5, 4.0
BASE_SPLIT_UP_TO = 200      # the base-relation search is run on networks up to this size


def knowledge_base_check(objects: int = 600, seed: int = 0) -> None:
    from sss_kb.consistency import check_rcc8
    from sss_kb.spatial_relations import Region, region_relations, relation_triples
    from sss_kb.store import KnowledgeBase
    from sss_kb.vocab import DATA, SSS

    rng = np.random.default_rng(seed)
    lo = rng.uniform(0, 150, (objects, 3))
    lo[:, 2] = 0
    hi = lo + rng.uniform(1, 12, (objects, 3))
    regions = [Region(f"{DATA}o{k}", "object", tuple(lo[k]), tuple(hi[k])) for k in range(objects)]
    relations = region_relations(regions)
    body = [f"<{s}> <{p}> <{o}> ." for s, p, o in relation_triples(relations)]
    body += [f"<{DATA}o{k}> <{SSS}hasBoundingBox> <{DATA}o{k}-box> ." for k in range(objects)]
    kb = KnowledgeBase()
    kb.update("INSERT DATA { " + " ".join(body) + " }")
    t_ok, ok = best_of(lambda: check_rcc8(kb, implied_dc=True), 3)
    # a hand-added fact about a pair the boxes say is DC
    a, b = next((x, y) for x in range(objects) for y in range(x + 1, objects)
                if not any({s, o} == {f"{DATA}o{x}", f"{DATA}o{y}"} for s, _, o in relations))
    kb.update(f"INSERT DATA {{ <{DATA}o{a}> <{SSS}NTPP> <{DATA}o{b}> . }}")
    t_bad, bad = best_of(lambda: check_rcc8(kb, implied_dc=True), 3)
    print(f"\nsss consistency's RCC8 check, {objects} boxed objects, {len(relations)} relations, DC implied: "
          f"{1e3 * t_ok:.0f} ms ({'consistent' if ok.consistent else 'INCONSISTENT'}); with one contradicting "
          f"fact: {1e3 * t_bad:.0f} ms, {len(bad.conflicts)} conflict(s) named, the first of "
          f"{len(bad.conflicts[0].facts)} facts")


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
            t, ok = best_of(lambda m=m: algebraic_closure(m))
            tc.append(t)
            closed += ok
            if ok:
                tcc.append(t)
            t, (cons, _, _) = best_of(lambda net=net: solve(net.matrix))
            ts.append(t)
            consistent += cons
            if n <= BASE_SPLIT_UP_TO:
                t, (cons_b, _, _) = best_of(lambda net=net: solve(net.matrix, split="base"))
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
            net = random_network(n, d, None, rng, labels=cal.OUTSIDE_H8)
            ok = algebraic_closure(net.matrix.copy())
            t, (cons, _, visited) = best_of(lambda net=net: solve(net.matrix))
            closed += ok
            consistent += cons
            trap += ok and not cons
            ts.append(t)
            nodes.append(visited)
        print(f"{n:4d} {d:5.1f} {closed:7d} {consistent:10d} {trap:21d} {1e3 * np.mean(ts):8.1f} {1e3 * max(ts):8.1f} "
              f"{max(nodes):19d}")

    knowledge_base_check()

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
