"""The shape check: building segments that are not buildings by their shape.

The grid classes see planes, and a car, a pole or a cable is made of planes
too. Each building segment is checked by its oriented box: narrow and round
in section it is a pillar (a trunk under a crown, else a pole), low, small
and thicker than a wall it is a block (a car, a container), thin and low for
its length it is a line (a cable).
"""

from __future__ import annotations

import numpy as np

from ..pointcloud import AREA_CODES
from .walls import WALL_MIN_ASPECT

# A pole or a trunk seen from one side shows half its section: depth / width about 0.5.
PILLAR_ROUNDNESS = 0.25


def _blocks(cls, bmin, bmax, obb_h, p):
    """Building segments that are cars, containers or loose blocks: low, small and thicker than a wall."""
    height = bmax[:, 2] - bmin[:, 2]
    width, thickness = 2 * obb_h[:, 0], 2 * obb_h[:, 1]
    return (cls == AREA_CODES["building"]) & (height < p.building_min_height) & \
        (width * thickness < p.building_min_footprint) & (thickness >= p.slab_max_thickness)


def _lines(cls, obb_h, p):
    """Building segments that are cables or wires: thin across and low for their length."""
    return ((cls == AREA_CODES["building"]) & (2 * obb_h[:, 1] < p.slab_max_thickness)
            & (2 * obb_h[:, 0] >= 2.0) & (obb_h[:, 2] < WALL_MIN_ASPECT * obb_h[:, 0]))


def _pillars(cls, bmin, bmax, obb_h, p):
    """New classes for building segments narrower than ``pillar_max_width``: trunks under a crown, else poles."""
    out = cls.copy()
    # round in section: a wall piece seen through a gap is as narrow, but flat
    pillar = ((cls == AREA_CODES["building"]) & (2 * obb_h[:, 0] < p.pillar_max_width)
              & (obb_h[:, 1] >= PILLAR_ROUNDNESS * obb_h[:, 0]))
    out[pillar] = AREA_CODES["other"]
    veg = np.flatnonzero(cls == AREA_CODES["vegetation"])
    pil = np.flatnonzero(pillar)
    if len(veg) and len(pil):
        g = p.merge_gap or 0.0
        touch = ((bmin[pil][:, None] <= bmax[veg][None] + g) & (bmin[veg][None] <= bmax[pil][:, None] + g)).all(axis=2)
        out[pil[touch.any(axis=1)]] = AREA_CODES["vegetation"]
    return out


def _check_shapes(cls, bmin, bmax, obb_h, p):
    """New classes of the segments after the shape check (``obb_h``: oriented half extents).

    A pillar's class comes first; blocks and lines become "other".
    """
    out = _pillars(cls, bmin, bmax, obb_h, p)
    out[(_blocks(cls, bmin, bmax, obb_h, p) | _lines(cls, obb_h, p)) & (out == cls)] = AREA_CODES["other"]
    return out
