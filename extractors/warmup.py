"""Compile the numba kernels once, at install time, into numba's cache beside the modules.

A kernel compiles on its first call, which takes a couple of minutes on two cores for the whole
pipeline; ``make install`` runs this so that the first ``sss extract`` (or ``sss demo``) in the field
does not. ``python -m extractors.warmup`` runs it by hand.

Besides each profile's pipeline it runs the documented examples of the modules that hold kernels:
they call the kernels directly, with the types a caller passes them, and each new type of argument
is another compilation.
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


def compile_large_cloud_paths() -> float:
    """Build the Morton grid the ways a large cloud does: paged in during the sort, and as a float32 frame.

    A small scan takes neither path, so a user's first large scan would compile them.

    Returns
    -------
    seconds : float
    """
    import numpy as np

    from .grid import MortonGrid
    from .grid import sort as sort_module
    from .preprocess import estimate_normals

    started = time.perf_counter()
    xyz = np.random.default_rng(0).uniform(0, 300, (20_000, 3))
    paging = sort_module.PAGE_IN_POINTS
    try:
        for page_in in (paging, 1):
            sort_module.PAGE_IN_POINTS = page_in
            MortonGrid(xyz, 1.0, depth=6)
            MortonGrid(xyz, 1.0, depth=6, local=True)
            MortonGrid(xyz, 1.0, depth=6, local=True,
                       warm=[np.empty(30_000, np.float32), np.empty((20_000, 3), np.float32)])
            estimate_normals(xyz[:5000] * 0.01)
    finally:
        sort_module.PAGE_IN_POINTS = paging
    return time.perf_counter() - started


KERNEL_PACKAGES = ("extractors.grid", "extractors.preprocess", "extractors.area", "extractors.segment",
                   "extractors.ground", "extractors.space", "sss_kb.qstrr")


def compile_examples(packages: tuple[str, ...] = KERNEL_PACKAGES) -> float:
    """Run the docstring examples of the packages' modules once (quietly), for the kernels they call.

    Returns
    -------
    seconds : float
    """
    import doctest
    import importlib
    import pkgutil

    started = time.perf_counter()
    for name in packages:
        package = importlib.import_module(name)
        modules = [package] + [importlib.import_module(f"{name}.{m.name}")
                               for m in pkgutil.iter_modules(getattr(package, "__path__", []))]
        for module in modules:
            doctest.testmod(module, report=False, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    return time.perf_counter() - started


if __name__ == "__main__":
    for profile, took in compile_kernels().items():
        print(f"numba kernels for the {profile} profile: {took:.1f} s")
    print(f"numba kernels for large clouds: {compile_large_cloud_paths():.1f} s")
    print(f"numba kernels of the documented examples: {compile_examples():.1f} s")
