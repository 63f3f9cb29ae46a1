"""The scene's ground: a gentle undulation plus one Gaussian hill, as a height function and as a mesh."""

from __future__ import annotations

import numpy as np

from ..pointcloud import ASPRS_GROUND
from .mesh import MeshBuilder


def terrain_height(x, y, hill: dict, seed: int):
    """Ground height (m) at ``x``, ``y``: the undulation of ``seed`` plus ``hill`` (x, y, height, sigma)."""
    rng = np.random.default_rng(seed + 7)
    ph = rng.uniform(0, 2 * np.pi, 4)
    z = 0.25 * np.sin(x / 17.0 + ph[0]) * np.cos(y / 23.0 + ph[1]) + 0.15 * np.sin((x + y) / 11.0 + ph[2])
    if hill:
        r2 = (x - hill["x"]) ** 2 + (y - hill["y"]) ** 2
        z = z + hill["height"] * np.exp(-r2 / (2 * hill["sigma"] ** 2))
    return z


def hill_slope_deg(distance, hill: dict):
    """Slope of the hill alone, in degrees, at a horizontal distance from its top.

    Parameters
    ----------
    distance : float or array
        Horizontal distance from the top of the hill, m.
    hill : dict
        The hill: ``height`` and ``sigma`` (m) of its Gaussian (``Scene.hill``).

    Returns
    -------
    slope : float or array
        Degrees; 0 at the top, steepest at ``sigma`` from it.

    Examples
    --------
    >>> hill = {"x": 0.0, "y": 0.0, "height": 18.0, "sigma": 13.0}
    >>> np.round(hill_slope_deg(np.array([0.0, 13.0, 60.0]), hill), 1).tolist()
    [0.0, 40.0, 0.0]
    """
    h, s = hill["height"], hill["sigma"]
    return np.degrees(np.arctan(h * distance / s ** 2 * np.exp(-distance ** 2 / (2 * s ** 2))))


def ground_mesh(builder: MeshBuilder, size: float, hill: dict, seed: int, step: float = 1.0) -> None:
    """Add the ground over ``size`` x ``size`` m as a grid of triangles ``step`` m apart (instance 1)."""
    n = int(round(size / step)) + 1
    xs = np.linspace(0, size, n)
    gx, gy = np.meshgrid(xs, xs, indexing="ij")
    gz = terrain_height(gx, gy, hill, seed)
    verts = np.c_[gx.ravel(), gy.ravel(), gz.ravel()]
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tris = np.r_[np.c_[a, b, c], np.c_[a, c, d]]
    builder.add(verts, tris, ASPRS_GROUND, 1)
