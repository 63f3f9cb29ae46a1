"""The scene's smaller objects: trees and bushes (leafy crowns), vehicles and poles.

Each adds its triangles to the mesh and returns its box (lo, hi), so that the
scene can keep the next object away from it.
"""

from __future__ import annotations

import math

import numpy as np

from ..pointcloud import ASPRS_OTHER, ASPRS_VEGETATION
from .mesh import MeshBuilder


def leaves(builder: MeshBuilder, centre, radii, count, inst, rng, leaf=0.18) -> None:
    """A crown: small triangles of random orientation filling an ellipsoid (scattered normals)."""
    u = rng.normal(size=(count, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    r = rng.random(count) ** (1 / 3)
    pos = np.asarray(centre) + u * r[:, None] * np.asarray(radii)
    a = rng.normal(size=(count, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(a, rng.normal(size=(count, 3)))
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    v0 = pos
    v1 = pos + a * leaf
    v2 = pos + b * leaf
    verts = np.stack([v0, v1, v2], axis=1).reshape(-1, 3)
    tris = np.arange(3 * count).reshape(count, 3)
    builder.add(verts, tris, ASPRS_VEGETATION, inst)


def tree(builder: MeshBuilder, x, y, z, rng, inst):
    """A 6 to 12 m tree on the ground at (x, y, z): a trunk and an ellipsoid crown of leaves."""
    h = rng.uniform(6, 12)
    trunk_r = rng.uniform(0.12, 0.3)
    crown_h = h * rng.uniform(0.45, 0.6)
    builder.cylinder((x, y, z - 0.2), (x, y, z + h - crown_h * 0.6), trunk_r, ASPRS_VEGETATION, inst)
    radii = (rng.uniform(2, 3.5), rng.uniform(2, 3.5), crown_h / 2)
    leaves(builder, (x, y, z + h - crown_h / 2), radii, int(1800 * radii[0] * radii[1] / 6), inst, rng)
    return (x - radii[0], y - radii[1], z - 0.2), (x + radii[0], y + radii[1], z + h)


def bush(builder: MeshBuilder, x, y, z, rng, inst):
    """A bush of 0.6 to 1.4 m radius: leaves only, in an ellipsoid sitting on the ground."""
    radii = (rng.uniform(0.6, 1.4), rng.uniform(0.6, 1.4), rng.uniform(0.5, 0.9))
    leaves(builder, (x, y, z + radii[2]), radii, int(500 * radii[0] * radii[1]), inst, rng, leaf=0.12)
    return (x - radii[0], y - radii[1], z), (x + radii[0], y + radii[1], z + 2 * radii[2])


def vehicle(builder: MeshBuilder, x, y, z, rng, inst):
    """A car at a random heading: body and cabin, or a crushed, lower body alone (three in ten)."""
    yaw = rng.uniform(0, np.pi)
    length, width = rng.uniform(3.8, 5.0), rng.uniform(1.7, 2.0)
    crushed = rng.random() < 0.3
    body_h = 0.9 if not crushed else 0.6
    builder.box((x - length / 2, y - width / 2, z + 0.3), (x + length / 2, y + width / 2, z + 0.3 + body_h),
                ASPRS_OTHER, inst, yaw=yaw, centre=(x, y, z))
    if not crushed:
        builder.box((x - length / 4, y - width / 2 + 0.1, z + 1.2), (x + length / 4, y + width / 2 - 0.1, z + 1.7),
                    ASPRS_OTHER, inst, yaw=yaw, centre=(x, y, z))
    r = math.hypot(length, width) / 2
    return (x - r, y - r, z), (x + r, y + r, z + (1.7 if not crushed else 0.9))


def pole(builder: MeshBuilder, x, y, z, rng, inst):
    """A 6 to 9 m pole, 12 cm in radius."""
    h = rng.uniform(6, 9)
    builder.cylinder((x, y, z - 0.2), (x, y, z + h), 0.12, ASPRS_OTHER, inst)
    return (x - 0.12, y - 0.12, z - 0.2), (x + 0.12, y + 0.12, z + h)
