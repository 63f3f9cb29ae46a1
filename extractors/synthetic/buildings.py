"""Buildings of the scene: walls with windows and doors, roofs, and the damage that breaks them into rubble."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..pointcloud import ASPRS_BUILDING
from .mesh import BOX_TRIANGLES, MeshBuilder, random_rotation

if TYPE_CHECKING:
    from .scene import SceneObject

USES = ("residential", "residential", "residential", "school", "office", "church", "hospital", "commercial")
DAMAGE = ("none", "light", "medium", "heavy", "collapsed")
STOREY = 3.0                  # storey height, m
# Share of wall pieces and roof tiles missing at each damage level (a collapsed building is a pile instead).
HOLES = {"none": 0.0, "light": 0.03, "medium": 0.12, "heavy": 0.3}


def wall(builder: MeshBuilder, p0, p1, z0, height, thickness, openings, inst, rng, holes=0.0) -> None:
    """A wall from p0 to p1 (x, y) with rectangular openings (u0, u1, v0, v1) cut out.

    The wall face is split by every opening edge into rectangles; those not in an
    opening become boxes. ``holes`` removes that share of the rest (damage).
    """
    p0 = np.asarray(p0, float)
    p1 = np.asarray(p1, float)
    length = float(np.linalg.norm(p1 - p0))
    u = (p1 - p0) / length
    nrm = np.array([-u[1], u[0]])
    us = sorted({0.0, length, *[o[0] for o in openings], *[o[1] for o in openings]})
    vs = sorted({0.0, height, *[o[2] for o in openings], *[o[3] for o in openings]})
    for a, b in zip(us[:-1], us[1:], strict=True):
        for c, d in zip(vs[:-1], vs[1:], strict=True):
            mu, mv = (a + b) / 2, (c + d) / 2
            if any(o[0] <= mu <= o[1] and o[2] <= mv <= o[3] for o in openings):
                continue
            if holes and rng.random() < holes:
                continue
            corners = []
            for uu in (a, b):
                for tt in (-thickness / 2, thickness / 2):
                    xy = p0 + u * uu + nrm * tt
                    for zz in (z0 + c, z0 + d):
                        corners.append([xy[0], xy[1], zz])
            builder.add(np.array(corners), BOX_TRIANGLES, ASPRS_BUILDING, inst)


def openings(length, levels, rng, door=True) -> list[tuple]:
    """Windows on every storey of a wall (most of the places 4 m apart), and a door on the ground floor."""
    out = []
    n = max(1, int(length // 4))
    for lv in range(levels):
        for k in range(n):
            cu = (k + 0.5) * length / n
            if rng.random() < 0.8:
                out.append((cu - 0.6, cu + 0.6, lv * STOREY + 1.0, lv * STOREY + 2.2))
    if door:
        cu = length * rng.uniform(0.3, 0.7)
        out = [o for o in out if not (o[0] < cu + 1.2 and o[1] > cu - 1.2 and o[2] < 2.3)]
        out.append((cu - 0.6, cu + 0.6, 0.0, 2.2))
    return out


def building(builder: MeshBuilder, obj: SceneObject, base_z, rng) -> None:
    """Add the building ``obj`` standing at ``base_z`` as its damage leaves it; ``obj``'s box grows to fit."""
    (x0, y0, _), (x1, y1, _) = obj.bbox_min, obj.bbox_max
    height = obj.levels * STOREY
    inst = obj.instance
    if obj.damage == "collapsed":
        rubble(builder, (x0, y0), (x1, y1), base_z, max(2.0, 0.35 * height), inst, rng)
        obj.bbox_max[2] = base_z + max(2.0, 0.35 * height) + 0.8
        return
    holes = HOLES[obj.damage]
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    for k in range(4):
        p, q = corners[k], corners[(k + 1) % 4]
        length = math.dist(p, q)
        wall(builder, p, q, base_z, height, 0.3, openings(length, obj.levels, rng, door=(k == 0)), inst, rng, holes)
    # ground floor slab and roof
    builder.box((x0, y0, base_z - 0.2), (x1, y1, base_z), ASPRS_BUILDING, inst)
    roof_z = base_z + height
    if obj.damage in ("none", "light"):
        _roof(builder, obj, roof_z)
    else:
        _broken_roof(builder, obj, base_z, roof_z, holes, rng)


def _roof(builder: MeshBuilder, obj: SceneObject, roof_z) -> None:
    """A whole flat roof overhanging the walls, and a tower on a church."""
    (x0, y0, _), (x1, y1, _) = obj.bbox_min, obj.bbox_max
    inst = obj.instance
    builder.box((x0 - 0.3, y0 - 0.3, roof_z), (x1 + 0.3, y1 + 0.3, roof_z + 0.3), ASPRS_BUILDING, inst)
    if obj.use == "church":
        builder.box(((x0 + x1) / 2 - 1.5, y0 - 0.3, roof_z), ((x0 + x1) / 2 + 1.5, y0 + 2.7, roof_z + 8),
                    ASPRS_BUILDING, inst)
        obj.bbox_max[2] = roof_z + 8
    else:
        obj.bbox_max[2] = roof_z + 0.3


def _broken_roof(builder: MeshBuilder, obj: SceneObject, base_z, roof_z, holes, rng) -> None:
    """Tiles of slab, some missing, some sagging; a heavily damaged building has debris at one corner."""
    (x0, y0, _), (x1, y1, _) = obj.bbox_min, obj.bbox_max
    inst = obj.instance
    nx, ny = max(2, int((x1 - x0) // 4)), max(2, int((y1 - y0) // 4))
    for i in range(nx):
        for j in range(ny):
            if rng.random() < holes:
                continue
            a0, a1 = x0 + (x1 - x0) * i / nx, x0 + (x1 - x0) * (i + 1) / nx
            b0, b1 = y0 + (y1 - y0) * j / ny, y0 + (y1 - y0) * (j + 1) / ny
            sag = rng.uniform(0, 1.5) if obj.damage == "heavy" else rng.uniform(0, 0.4)
            builder.box((a0, b0, roof_z - sag), (a1, b1, roof_z - sag + 0.3), ASPRS_BUILDING, inst)
    obj.bbox_max[2] = roof_z + 0.3
    if obj.damage == "heavy":
        rubble(builder, (x1 - 3, y0 - 2), (x1 + 2, y0 + 3), base_z, 1.5, inst, rng, blocks=40)
        obj.bbox_min[0], obj.bbox_min[1] = min(x0, x1 - 3), min(y0, y0 - 2)
        obj.bbox_max[0], obj.bbox_max[1] = max(x1, x1 + 2), max(y1, y0 + 3)


def rubble(builder: MeshBuilder, lo, hi, base_z, height, inst, rng, blocks=None) -> None:
    """A pile of randomly rotated concrete blocks and slabs, shaped like a mound."""
    (x0, y0), (x1, y1) = lo, hi
    area = (x1 - x0) * (y1 - y0)
    blocks = blocks or int(min(1500, max(60, area * 2.5)))
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    for _ in range(blocks):
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        # mound profile: higher in the middle
        rel = max(abs(x - cx) / ((x1 - x0) / 2), abs(y - cy) / ((y1 - y0) / 2))
        z = base_z + rng.uniform(0, 1) * height * (1 - rel ** 2)
        half = rng.uniform(0.15, 0.9, 3) * np.array([1, 1, 0.4 if rng.random() < 0.5 else 1])
        builder.rotated_box(np.array([x, y, z]), half, random_rotation(rng), ASPRS_BUILDING, inst)
