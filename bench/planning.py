"""Path planning benchmark: the paper's diffusion method and Dijkstra on a 1000 x 1000 traversability map,
beside scikit-image's ``graph.route_through_array`` on the same map, in the same run.

The map is free ground with rectangular obstacles (as ``tests/test_planning.py`` draws them) and the
ends near two opposite corners. For each planner: its time (best and median of interleaved rounds)
and its path's length in cells; the diffusion path's length against Dijkstra's on the same moves
(target: at most 1.1), and against scikit-image's. scikit-image's route may cut the corner of a
blocked cell diagonally, which SSS's moves never do, so its length is a lower bound, not the same
problem. A second table times the two halves of the diffusion method (the multigrid solve and the
descent) by map size, the solve with pyamg's classical (Ruge-Stueben) multigrid, SSS's choice, and
with its smoothed aggregation as the baseline, and the solve's peak memory.

    python bench/planning.py [--size N] [--rounds R] [--seed S]
"""

from __future__ import annotations

import argparse

import numpy as np

from sss_kb.planning.planners import diffusion_path, harmonic_potential, path_length, shortest_path

from timing import best_of, interleaved, markdown_table  # bench/timing.py: the script's own folder is on the path


def boxes_map(n: int, seed: int, density: float = 1 / 4000):
    """Random boxes over an n x n map, with the ends near two opposite corners free."""
    rng = np.random.default_rng(seed)
    free = np.ones((n, n), bool)
    for _ in range(int(n * n * density)):
        i, j = rng.integers(0, n, 2)
        h, w = rng.integers(5, max(6, n // 15), 2)
        free[i:i + h, j:j + w] = False
    start, goal = (n // 20, n // 20), (n - 1 - n // 20, n - 1 - n // 20)
    free[start] = free[goal] = True
    return free, start, goal


def skimage_route(free, start, goal):
    from skimage.graph import route_through_array

    costs = np.where(free, 1.0, np.inf)   # infinite costs are impassable
    route, _ = route_through_array(costs, start, goal, fully_connected=True, geometric=True)
    return np.array(route)


def traced_peak_mb(fn) -> float:
    """The most memory numpy and Python held at once while ``fn`` ran, MB (tracemalloc sees numpy's arrays)."""
    import tracemalloc

    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1] / 2 ** 20
    finally:
        tracemalloc.stop()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    free, start, goal = boxes_map(args.size, args.seed)
    print(f"{args.size} x {args.size} map, {1 - free.mean():.1%} blocked, from {start} to {goal}; "
          f"{args.rounds} interleaved rounds")
    planners = {"diffusion (SSS, pyamg)": lambda: diffusion_path(free, start, goal),
                "Dijkstra (SSS, scipy csgraph)": lambda: shortest_path(free, start, goal),
                "scikit-image route_through_array": lambda: skimage_route(free, start, goal)}
    runs = interleaved(list(planners.values()), args.rounds)
    lengths = {name: path_length(out) for name, (_, _, out) in zip(planners, runs, strict=True)}
    best = lengths["Dijkstra (SSS, scipy csgraph)"]
    sk_best, sk_median, _ = runs[2]
    rows = []
    for (name, (t_best, t_median, path)), length in zip(zip(planners, runs, strict=True), lengths.values(),
                                                        strict=True):
        assert free[path[:, 0], path[:, 1]].all(), f"{name} crossed a blocked cell"
        rows.append([name, f"{t_best:.2f}", f"{t_median:.2f}", f"{t_median / sk_median:.2f}", f"{length:.1f}",
                     f"{length / best:.3f}", f"{length / lengths['scikit-image route_through_array']:.3f}"])
    print(markdown_table(["planner", "best s", "median s", "time / scikit-image", "length (cells)",
                          "length / Dijkstra", "length / scikit-image"], rows))
    ratio = lengths["diffusion (SSS, pyamg)"] / best
    print(f"diffusion path / shortest on the same moves: {ratio:.3f} (target <= 1.1: "
          f"{'holds' if ratio <= 1.1 else 'MISSED'})")

    print("\nthe diffusion method's two halves, by map size")
    rows = []
    for n in sorted({250, 500, args.size}):
        f, s, g = boxes_map(n, args.seed)
        t_solve, phi = best_of(lambda f=f, s=s, g=g: harmonic_potential(f, g, s), 1)
        t_sa, _ = best_of(lambda f=f, s=s, g=g: harmonic_potential(f, g, s, amg="smoothed_aggregation"), 1)
        t_descent, path = best_of(lambda f=f, s=s, g=g, phi=phi: diffusion_path(f, s, g, potential=phi), 1)
        t_dijkstra, short = best_of(lambda f=f, s=s, g=g: shortest_path(f, s, g), 1)
        peak = traced_peak_mb(lambda f=f, s=s, g=g: harmonic_potential(f, g, s))
        rows.append([f"{n} x {n}", f"{int(f.sum()):,}", f"{t_solve:.2f}", f"{t_sa:.2f}", f"{t_sa / t_solve:.2f}",
                     f"{peak:.0f}", f"{t_descent:.2f}", f"{t_dijkstra:.2f}",
                     f"{path_length(path) / path_length(short):.3f}"])
    print(markdown_table(["map", "free cells", "potential s (classical AMG)", "smoothed aggregation s",
                          "aggregation / classical", "potential peak MB", "descent s", "Dijkstra s",
                          "length / Dijkstra"], rows))


if __name__ == "__main__":
    main()
