"""World coordinates split into small local ones and a round offset."""

from __future__ import annotations

import numpy as np


def split_offset(world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Local float64 coordinates and a round offset near the cloud's minimum.

    Keeping UTM-sized numbers in the offset keeps the local ones small, so
    that float32 work on them (normals, figures) stays precise.

    Parameters
    ----------
    world : (n, 3) float array
        World coordinates; rows that are not finite do not move the offset.

    Returns
    -------
    local : (n, 3) float64 array
        ``world - offset``.
    offset : (3,) float64 array
        The floor of the finite minimum on each axis (zeros without one).

    Examples
    --------
    >>> local, offset = split_offset(np.array([[512000.7, 5403000.2, 101.5], [512003.0, 5403001.0, 99.9]]))
    >>> offset.tolist(), np.round(local, 3).tolist()
    ([512000.0, 5403000.0, 99.0], [[0.7, 0.2, 2.5], [3.0, 1.0, 0.9]])
    """
    finite = world[np.isfinite(world).all(axis=1)]
    offset = np.floor(finite.min(axis=0)) if len(finite) else np.zeros(3)
    return world - offset, offset
