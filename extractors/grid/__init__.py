"""A Morton-ordered grid over a point cloud, and the array helpers its searches use.

- :mod:`~extractors.grid.morton`: Morton keys of cells (bit interleaving, bit deposit);
- :mod:`~extractors.grid.sort`: sorting keys, and points by their cells' keys;
- :mod:`~extractors.grid.runs`: the runs of equal keys, which are the cells of a level;
- :mod:`~extractors.grid.bricks`: finding a cell and its 26 neighbours from a key;
- :mod:`~extractors.grid.morton_grid`: :class:`MortonGrid`, the sorted points and their levels;
- :mod:`~extractors.grid.memory`: fresh arrays mapped ahead of the loops that write them;
- :mod:`~extractors.grid.arrays`: bounds and row gathers on every core, the highest point per cell.
"""

from .arrays import bounds, gather_rows, highest_per_cell
from .bricks import BRICK_BITS, block_cells, brick_child, brick_of, neighbour_cells
from .memory import MADV_POPULATE_WRITE, empty, map_now, zeros
from .morton import FAST_PDEP, MAX_BITS, demorton, morton, pack_cells
from .morton_grid import Level, MortonGrid
from .runs import sorted_runs
from .sort import MAX_RUN_BITS, PAGE_IN_POINTS, sort_keys

__all__ = [
    "BRICK_BITS", "FAST_PDEP", "MADV_POPULATE_WRITE", "MAX_BITS", "MAX_RUN_BITS", "PAGE_IN_POINTS",
    "Level", "MortonGrid", "block_cells", "bounds", "brick_child", "brick_of", "demorton", "empty",
    "gather_rows", "highest_per_cell", "map_now", "morton", "neighbour_cells", "pack_cells", "sort_keys",
    "sorted_runs", "zeros",
]
