"""A semantic model of a large site, made without a scan: buildings of every damage state on a street
grid and a full space grid over them, for load tests of what reads a knowledge base (the command post's
page, the server).

Arrays in, dataclasses out; nothing here is a point cloud.
"""

from __future__ import annotations

import math

import numpy as np

from ..model import DAMAGE_STATES, SPACE_STATUSES, SemanticModel, SemanticObject, SpaceCell


def grid_site_model(buildings: int = 1000, cells: int = 10_000, *, seed: int = 0, cell: float = 10.0,
                    levels: int = 4) -> SemanticModel:
    """``buildings`` buildings in blocks 25 m apart, and at least ``cells`` space cells over them.

    Parameters
    ----------
    buildings : int, optional
        How many buildings; their damage states take turns, their sizes are seeded.
    cells : int, optional
        Fewest space cells: a square grid of ``levels`` levels that holds at least this many.
    seed : int, optional
    cell : float, optional
        Least edge of a space cell, m; the cubes grow to span the site.
    levels : int, optional
        Levels of space cells.

    Returns
    -------
    SemanticModel
        One ground object, the buildings, the cells (statuses seeded); no terrain, no pipeline.

    Examples
    --------
    >>> m = grid_site_model(buildings=12, cells=100)
    >>> m.counts()["objects"]["building"], len(m.space_cells) >= 100
    (12, True)
    """
    rng = np.random.default_rng(seed)
    side = math.ceil(math.sqrt(buildings))
    size = side * 25.0
    objects = [SemanticObject(id=0, area_class="ground", bbox_min=[0, 0, -0.5], bbox_max=[size, size, 0.5],
                              points=buildings * 100, centroid=[size / 2, size / 2, 0])]
    for k in range(buildings):
        x, y = 25.0 * (k % side) + 3, 25.0 * (k // side) + 3
        w, d, h = rng.uniform(8, 18), rng.uniform(8, 18), rng.uniform(4, 25)
        state = DAMAGE_STATES[k % len(DAMAGE_STATES)]
        objects.append(SemanticObject(
            id=k + 1, area_class="building", bbox_min=[x, y, 0], bbox_max=[x + w, y + d, h], points=2000,
            centroid=[x + w / 2, y + d / 2, h / 2], damage={"state": state, "wall_share": 0.5, "roofline": 0.1}))
    n = math.ceil(math.sqrt(cells / levels))
    step = max(cell, size / n)
    statuses = rng.integers(0, len(SPACE_STATUSES), (n, n, levels))
    space = [SpaceCell(index=[i, j, k], bbox_min=[i * step, j * step, k * step],
                       bbox_max=[(i + 1) * step, (j + 1) * step, (k + 1) * step],
                       status=SPACE_STATUSES[statuses[i, j, k]], points=10, fill=0.1)
             for i in range(n) for j in range(n) for k in range(levels)]
    return SemanticModel(source=f"a site of {buildings} buildings", objects=objects, space_cells=space)


__all__ = ["grid_site_model"]
