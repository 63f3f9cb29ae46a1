"""Preprocessing as in the paper: radius filter, PCA normals, and dropping points without a normal.

- :mod:`~extractors.preprocess.radius_filter`: the radius filter;
- :mod:`~extractors.preprocess.normals`: :func:`estimate_normals`, level by level;
- :mod:`~extractors.preprocess.levels`: the grid level each region starts at;
- :mod:`~extractors.preprocess.search`: the neighbourhood search of one level;
- :mod:`~extractors.preprocess.eigen`: the 3x3 eigen-solves;
- :mod:`~extractors.preprocess.stage`: :func:`preprocess`, the pipeline stage.

Both searches run on a :class:`~extractors.grid.MortonGrid` with numba on all cores.
"""

from ..params import PreprocessParams
from .normals import Normals, estimate_normals
from .radius_filter import radius_filter
from .stage import PreprocessResult, preprocess

__all__ = ["Normals", "PreprocessParams", "PreprocessResult", "estimate_normals", "preprocess", "radius_filter"]
