"""Compile the numba kernels once, at install time, into numba's cache beside the modules.

A kernel compiles on its first call, which takes a couple of minutes on two cores for the whole
pipeline; ``make install`` runs this so that the first ``sss extract`` (or ``sss demo``) in the field
does not. ``python -m extractors.warmup`` runs it by hand.
"""

from __future__ import annotations

import time


def compile_kernels(profiles: tuple[str, ...] | None = None) -> dict[str, float]:
    """Run every profile's pipeline on a small synthetic scan, so that each kernel is compiled and cached.

    Parameters
    ----------
    profiles : tuple of str, optional
        The profiles to run (their stages call different kernels); all of :data:`~extractors.params.PROFILES`
        when None.

    Returns
    -------
    seconds : dict
        The time each profile took (long on a cold cache, short on a warm one).

    Examples
    --------
    >>> seconds = compile_kernels(("terrestrial",))
    >>> list(seconds)
    ['terrestrial']
    """
    from .extract import extract
    from .params import PROFILES, ExtractParams
    from .synthetic.scanner import synthetic_scan

    cloud = synthetic_scan(points=20_000, seed=0, size=60, scanners=1).cloud
    seconds = {}
    for name in profiles or tuple(PROFILES):
        started = time.perf_counter()
        extract(cloud, ExtractParams.profile(name))
        seconds[name] = time.perf_counter() - started
    return seconds


if __name__ == "__main__":
    for profile, took in compile_kernels().items():
        print(f"numba kernels for the {profile} profile: {took:.1f} s")
