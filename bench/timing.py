"""Timing and tables shared by the benchmarks."""

import time


def best_of(fn, repeat: int = 1):
    """Best wall time of ``repeat`` runs of ``fn`` and its last result (the best run is the least disturbed)."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def interleaved(fns, repeat: int):
    """Run each of ``fns`` in turn, ``repeat`` rounds, so that a slow spell of the machine (other
    processes, memory compaction) falls on every side alike. Per function: the best and the
    median wall time, and its last result."""
    times = [[] for _ in fns]
    outs = [None] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            t = time.perf_counter()
            outs[k] = fn()
            times[k].append(time.perf_counter() - t)
    return [(min(ts), sorted(ts)[len(ts) // 2], out) for ts, out in zip(times, outs, strict=True)]


def markdown_table(header, rows) -> str:
    """A Markdown table, its columns padded to their widest cell."""
    w = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]

    def line(r):
        return "| " + " | ".join(str(c).ljust(w[i]) for i, c in enumerate(r)) + " |"

    return "\n".join([line(header), "|" + "|".join("-" * (x + 2) for x in w) + "|"] + [line(r) for r in rows])
