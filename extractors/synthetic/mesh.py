"""A triangle mesh built piece by piece, each piece with its ASPRS class and object instance."""

from __future__ import annotations

import math

import numpy as np

# The 12 triangles of a box whose 8 corners are listed x-major, then y, then z (corner = 4x + 2y + z).
BOX_TRIANGLES = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                 [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]


class MeshBuilder:
    """Vertices, triangles and per-triangle labels, appended one primitive at a time.

    Examples
    --------
    >>> b = MeshBuilder()
    >>> b.box((0, 0, 0), (1, 1, 1), cls=6, inst=2)
    >>> b.cylinder((0, 0, 0), (0, 0, 5), 0.1, cls=1, inst=3, segments=8)
    >>> vertices, triangles, classes, instances = b.mesh()
    >>> vertices.shape, triangles.shape, np.unique(instances).tolist()
    ((26, 3), (44, 3), [2, 3])
    """

    def __init__(self):
        self.v, self.t, self.c, self.i = [], [], [], []
        self.nv = 0

    def add(self, vertices, triangles, cls, inst):
        """Append a piece: its vertices, its triangles (indices into them), one class and one instance."""
        vertices = np.asarray(vertices, float)
        triangles = np.asarray(triangles, np.int64)
        self.v.append(vertices)
        self.t.append(triangles + self.nv)
        self.c.append(np.full(len(triangles), cls, np.uint8))
        self.i.append(np.full(len(triangles), inst, np.uint32))
        self.nv += len(vertices)

    def box(self, lo, hi, cls, inst, yaw=0.0, centre=None):
        """An axis-aligned box from ``lo`` to ``hi``, turned by ``yaw`` radians about ``centre`` (its middle)."""
        lo = np.asarray(lo, float)
        hi = np.asarray(hi, float)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        if yaw:
            c = np.asarray(centre if centre is not None else (lo + hi) / 2, float)
            corners = rotate_z(corners - c, yaw) + c
        self.add(corners, BOX_TRIANGLES, cls, inst)

    def rotated_box(self, centre, half, rotation, cls, inst):
        """A box of half extents ``half`` about ``centre``, turned by the 3 x 3 matrix ``rotation``."""
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float) * half
        corners = corners @ rotation.T + centre
        self.add(corners, BOX_TRIANGLES, cls, inst)

    def cylinder(self, p0, p1, radius, cls, inst, segments=12):
        """A closed cylinder from ``p0`` to ``p1``, its round side made of ``segments`` faces."""
        p0 = np.asarray(p0, float)
        p1 = np.asarray(p1, float)
        axis = p1 - p0
        axis /= np.linalg.norm(axis)
        a = np.cross(axis, [0, 0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0, 0])
        a /= np.linalg.norm(a)
        b = np.cross(axis, a)
        ang = np.linspace(0, 2 * np.pi, segments, endpoint=False)
        ring = np.cos(ang)[:, None] * a + np.sin(ang)[:, None] * b
        verts = np.vstack([p0 + radius * ring, p1 + radius * ring, p0, p1])
        tris = []
        for k in range(segments):
            k2 = (k + 1) % segments
            tris += [[k, k2, segments + k2], [k, segments + k2, segments + k]]
            tris += [[2 * segments, k2, k], [2 * segments + 1, segments + k, segments + k2]]
        self.add(verts, tris, cls, inst)

    def mesh(self) -> tuple:
        """Vertices (v, 3) float64, triangles (t, 3) int32, classes (t,) uint8 and instances (t,) uint32."""
        return (np.vstack(self.v), np.vstack(self.t).astype(np.int32), np.concatenate(self.c),
                np.concatenate(self.i))


def rotate_z(p, yaw):
    """Points ``p`` (n, 3) turned by ``yaw`` radians about the z axis."""
    c, s = math.cos(yaw), math.sin(yaw)
    return p @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]).T


def random_rotation(rng):
    """A rotation matrix drawn uniformly (from a random unit quaternion)."""
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
