"""A synthetic disaster scene, scanned the way a terrestrial laser scanner scans it.

The scene (150 x 150 m by default, like the paper's) holds uneven ground with a
hill whose slopes span 5 to 40 degrees, intact and damaged buildings (walls
with openings, roofs), collapsed buildings as rubble piles, trees (trunk and
crown) and bushes, vehicles, poles, and a cable hung between two buildings.
Every triangle knows its ASPRS area class and object instance.

Scanning casts rays from each scanner position with Open3D's
``RaycastingScene``, like a Z+F Imager 5010: 360 x 320 degree field of view
(all but a 40 degree cone under the tripod), a configurable angular step, a
maximum range of 187 m, a few mm of Gaussian range noise, and occlusion.
Everything is deterministic for a given seed.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .pointcloud import ASPRS_BUILDING, ASPRS_GROUND, ASPRS_OTHER, ASPRS_VEGETATION, PointCloud

USES = ("residential", "residential", "residential", "school", "office", "church", "hospital", "commercial")
DAMAGE = ("none", "light", "medium", "heavy", "collapsed")
STOREY = 3.0


@dataclass(frozen=True)
class ScannerModel:
    """A terrestrial laser scanner like the Z+F Imager 5010."""

    angular_step_deg: float = 0.2
    max_range: float = 187.0
    min_range: float = 0.3
    range_noise: float = 0.002        # metres, 1 sigma
    lowest_elevation_deg: float = -70.0   # 320 deg vertical field: a 40 deg blind cone under the tripod
    height: float = 1.5               # above ground


@dataclass
class SceneObject:
    instance: int
    kind: str                         # building, tree, bush, vehicle, pole, cable, ground
    area_class: int                   # ASPRS code
    bbox_min: list
    bbox_max: list
    use: str | None = None
    damage: str | None = None
    levels: int | None = None


@dataclass
class Scene:
    vertices: np.ndarray              # (v, 3) float64
    triangles: np.ndarray             # (t, 3) int32
    tri_class: np.ndarray             # (t,) uint8
    tri_instance: np.ndarray          # (t,) uint32
    objects: list[SceneObject]
    size: float
    seed: int
    hill: dict = field(default_factory=dict)

    def ground_height(self, x, y):
        return _terrain(np.asarray(x, float), np.asarray(y, float), self.hill, self.seed)


# ---------------------------------------------------------------------------
# mesh primitives
# ---------------------------------------------------------------------------

class _MeshBuilder:
    def __init__(self):
        self.v, self.t, self.c, self.i = [], [], [], []
        self.nv = 0

    def add(self, vertices, triangles, cls, inst):
        vertices = np.asarray(vertices, float)
        triangles = np.asarray(triangles, np.int64)
        self.v.append(vertices)
        self.t.append(triangles + self.nv)
        self.c.append(np.full(len(triangles), cls, np.uint8))
        self.i.append(np.full(len(triangles), inst, np.uint32))
        self.nv += len(vertices)

    def box(self, lo, hi, cls, inst, yaw=0.0, centre=None):
        lo = np.asarray(lo, float)
        hi = np.asarray(hi, float)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        if yaw:
            c = np.asarray(centre if centre is not None else (lo + hi) / 2, float)
            corners = _rotate_z(corners - c, yaw) + c
        tris = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
        self.add(corners, tris, cls, inst)

    def rotated_box(self, centre, half, rotation, cls, inst):
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float) * half
        corners = corners @ rotation.T + centre
        tris = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
        self.add(corners, tris, cls, inst)

    def cylinder(self, p0, p1, radius, cls, inst, segments=12):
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
        return (np.vstack(self.v), np.vstack(self.t).astype(np.int32), np.concatenate(self.c),
                np.concatenate(self.i))


def _rotate_z(p, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return p @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]).T


def _random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


# ---------------------------------------------------------------------------
# terrain
# ---------------------------------------------------------------------------

def _terrain(x, y, hill, seed):
    """Ground height: gentle undulation plus a Gaussian hill (max slope about 40 degrees)."""
    rng = np.random.default_rng(seed + 7)
    ph = rng.uniform(0, 2 * np.pi, 4)
    z = 0.25 * np.sin(x / 17.0 + ph[0]) * np.cos(y / 23.0 + ph[1]) + 0.15 * np.sin((x + y) / 11.0 + ph[2])
    if hill:
        r2 = (x - hill["x"]) ** 2 + (y - hill["y"]) ** 2
        z = z + hill["height"] * np.exp(-r2 / (2 * hill["sigma"] ** 2))
    return z


def hill_slope_deg(distance, hill):
    """Slope in degrees of the hill alone at a horizontal distance from its top."""
    h, s = hill["height"], hill["sigma"]
    return np.degrees(np.arctan(h * distance / s ** 2 * np.exp(-distance ** 2 / (2 * s ** 2))))


def _ground(builder, size, hill, seed, step=1.0):
    n = int(round(size / step)) + 1
    xs = np.linspace(0, size, n)
    gx, gy = np.meshgrid(xs, xs, indexing="ij")
    gz = _terrain(gx, gy, hill, seed)
    verts = np.c_[gx.ravel(), gy.ravel(), gz.ravel()]
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tris = np.r_[np.c_[a, b, c], np.c_[a, c, d]]
    builder.add(verts, tris, ASPRS_GROUND, 1)


# ---------------------------------------------------------------------------
# buildings
# ---------------------------------------------------------------------------

def _wall(builder, p0, p1, z0, height, thickness, openings, inst, rng, holes=0.0):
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
            corners = np.array(corners)
            tris = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                    [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
            builder.add(corners, tris, ASPRS_BUILDING, inst)


def _openings(length, levels, rng, door=True):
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


def _building(builder, obj: SceneObject, base_z, rng):
    (x0, y0, _), (x1, y1, _) = obj.bbox_min, obj.bbox_max
    levels = obj.levels
    height = levels * STOREY
    t = 0.3
    inst = obj.instance
    if obj.damage == "collapsed":
        _rubble(builder, (x0, y0), (x1, y1), base_z, max(2.0, 0.35 * height), inst, rng)
        obj.bbox_max[2] = base_z + max(2.0, 0.35 * height) + 0.8
        return
    holes = {"none": 0.0, "light": 0.03, "medium": 0.12, "heavy": 0.3}[obj.damage]
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    for k in range(4):
        p, q = corners[k], corners[(k + 1) % 4]
        length = math.dist(p, q)
        _wall(builder, p, q, base_z, height, t, _openings(length, levels, rng, door=(k == 0)), inst, rng, holes)
    # ground floor slab and roof
    builder.box((x0, y0, base_z - 0.2), (x1, y1, base_z), ASPRS_BUILDING, inst)
    roof_z = base_z + height
    if obj.damage in ("none", "light"):
        builder.box((x0 - 0.3, y0 - 0.3, roof_z), (x1 + 0.3, y1 + 0.3, roof_z + 0.3), ASPRS_BUILDING, inst)
        if obj.use == "church":
            builder.box(((x0 + x1) / 2 - 1.5, y0 - 0.3, roof_z), ((x0 + x1) / 2 + 1.5, y0 + 2.7, roof_z + 8),
                        ASPRS_BUILDING, inst)
            obj.bbox_max[2] = roof_z + 8
        else:
            obj.bbox_max[2] = roof_z + 0.3
    else:
        # a broken roof: tiles of slab, some missing, some sagging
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
        # debris at the foot of damaged walls
        if obj.damage == "heavy":
            _rubble(builder, (x1 - 3, y0 - 2), (x1 + 2, y0 + 3), base_z, 1.5, inst, rng, blocks=40)
            obj.bbox_min[0], obj.bbox_min[1] = min(x0, x1 - 3), min(y0, y0 - 2)
            obj.bbox_max[0], obj.bbox_max[1] = max(x1, x1 + 2), max(y1, y0 + 3)


def _rubble(builder, lo, hi, base_z, height, inst, rng, blocks=None):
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
        builder.rotated_box(np.array([x, y, z]), half, _random_rotation(rng), ASPRS_BUILDING, inst)


# ---------------------------------------------------------------------------
# vegetation and other objects
# ---------------------------------------------------------------------------

def _leaves(builder, centre, radii, count, inst, rng, leaf=0.18):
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


def _tree(builder, x, y, z, rng, inst):
    h = rng.uniform(6, 12)
    trunk_r = rng.uniform(0.12, 0.3)
    crown_h = h * rng.uniform(0.45, 0.6)
    builder.cylinder((x, y, z - 0.2), (x, y, z + h - crown_h * 0.6), trunk_r, ASPRS_VEGETATION, inst)
    radii = (rng.uniform(2, 3.5), rng.uniform(2, 3.5), crown_h / 2)
    _leaves(builder, (x, y, z + h - crown_h / 2), radii, int(1800 * radii[0] * radii[1] / 6), inst, rng)
    return (x - radii[0], y - radii[1], z - 0.2), (x + radii[0], y + radii[1], z + h)


def _bush(builder, x, y, z, rng, inst):
    radii = (rng.uniform(0.6, 1.4), rng.uniform(0.6, 1.4), rng.uniform(0.5, 0.9))
    _leaves(builder, (x, y, z + radii[2]), radii, int(500 * radii[0] * radii[1]), inst, rng, leaf=0.12)
    return (x - radii[0], y - radii[1], z), (x + radii[0], y + radii[1], z + 2 * radii[2])


def _vehicle(builder, x, y, z, yaw, rng, inst):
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


def _pole(builder, x, y, z, rng, inst):
    h = rng.uniform(6, 9)
    builder.cylinder((x, y, z - 0.2), (x, y, z + h), 0.12, ASPRS_OTHER, inst)
    return (x - 0.12, y - 0.12, z - 0.2), (x + 0.12, y + 0.12, z + h)


# ---------------------------------------------------------------------------
# the scene
# ---------------------------------------------------------------------------

def build_scene(seed: int = 0, size: float = 150.0) -> Scene:
    """The disaster scene for ``seed``: deterministic geometry with per-triangle ground truth."""
    if size < 60:
        raise ValueError(f"the scene needs at least 60 m a side, got {size}")
    rng = np.random.default_rng(seed)
    s = size / 150.0
    hill = {"x": size * 0.78, "y": size * 0.76, "height": 18.0 * s, "sigma": 13.0 * s}  # steepest: 40 deg
    b = _MeshBuilder()
    _ground(b, size, hill, seed)
    objects = [SceneObject(1, "ground", ASPRS_GROUND, [0, 0, -1], [size, size, hill["height"] + 1])]
    inst = 2
    occupied = []   # (x0, y0, x1, y1) footprints to keep apart

    def free(x0, y0, x1, y1, margin=2.0):
        if x0 < 3 or y0 < 3 or x1 > size - 3 or y1 > size - 3:
            return False
        if math.hypot((x0 + x1) / 2 - hill["x"], (y0 + y1) / 2 - hill["y"]) < 2.6 * hill["sigma"]:
            return False
        return all(x1 + margin < a or x0 - margin > c or y1 + margin < bb or y0 - margin > d
                   for a, bb, c, d in occupied)

    # buildings on a jittered block grid; damage levels cycle so every level appears
    damages = list(DAMAGE) + [str(d) for d in rng.choice(DAMAGE, 8)]
    rng.shuffle(damages)
    placed = 0
    for gx in np.arange(12, size - 20, 34 * s):
        for gy in np.arange(12, size - 20, 30 * s):
            w, d = rng.uniform(10, 22) * s, rng.uniform(9, 18) * s
            x0, y0 = gx + rng.uniform(0, 6), gy + rng.uniform(0, 6)
            if not free(x0, y0, x0 + w, y0 + d, margin=5.0):
                continue
            use = USES[int(rng.integers(len(USES)))]
            damage = damages[placed % len(damages)]
            levels = int(rng.integers(1, 5)) if use != "church" else 1
            base = float(_terrain(np.array([x0, x0 + w]), np.array([y0, y0 + d]), hill, seed).min())
            obj = SceneObject(inst, "building", ASPRS_BUILDING, [x0, y0, base - 0.2], [x0 + w, y0 + d, base],
                              use=use, damage=damage, levels=levels)
            _building(b, obj, base, rng)
            objects.append(obj)
            occupied.append((obj.bbox_min[0], obj.bbox_min[1], obj.bbox_max[0], obj.bbox_max[1]))
            inst += 1
            placed += 1

    # the cable: between the two closest standing buildings
    standing = [o for o in objects if o.kind == "building" and o.damage != "collapsed"]
    best = None
    for i, p in enumerate(standing):
        for q in standing[i + 1:]:
            gap = _footprint_gap(p, q)
            if gap is not None and (best is None or gap[0] < best[0]):
                best = (gap[0], p, q, gap[1], gap[2])
    if best is not None:
        _, p, q, a, c = best
        zc = min(p.levels, q.levels) * STOREY * 0.75 + min(p.bbox_min[2], q.bbox_min[2])
        b.cylinder((a[0], a[1], zc), (c[0], c[1], zc - 0.3), 0.015, ASPRS_OTHER, inst, segments=8)
        objects.append(SceneObject(inst, "cable", ASPRS_OTHER, [min(a[0], c[0]), min(a[1], c[1]), zc - 0.32],
                                   [max(a[0], c[0]), max(a[1], c[1]), zc + 0.015]))
        inst += 1

    def scatter(kind, count, make, margin):
        nonlocal inst
        tries = 0
        while count and tries < 2000:
            tries += 1
            x, y = rng.uniform(5, size - 5, 2)
            if not free(x - margin, y - margin, x + margin, y + margin, margin=1.0):
                continue
            z = float(_terrain(np.array([x]), np.array([y]), hill, seed)[0])
            lo, hi = make(x, y, z)
            objects.append(SceneObject(inst, kind, _KIND_CLASS[kind], list(lo), list(hi)))
            occupied.append((lo[0], lo[1], hi[0], hi[1]))
            inst += 1
            count -= 1

    scatter("tree", int(22 * s * s), lambda x, y, z: _tree(b, x, y, z, rng, inst), 3.5)
    scatter("bush", int(25 * s * s), lambda x, y, z: _bush(b, x, y, z, rng, inst), 1.5)
    scatter("vehicle", int(10 * s * s), lambda x, y, z: _vehicle(b, x, y, z, rng.uniform(0, np.pi), rng, inst), 3.0)
    scatter("pole", int(8 * s * s), lambda x, y, z: _pole(b, x, y, z, rng, inst), 0.5)
    v, t, c, i = b.mesh()
    return Scene(v, t, c, i, objects, size, seed, hill)


_KIND_CLASS = {"tree": ASPRS_VEGETATION, "bush": ASPRS_VEGETATION, "vehicle": ASPRS_OTHER, "pole": ASPRS_OTHER}


def _footprint_gap(p, q):
    """Closest facing points of two footprints that face each other across a gap of 4..25 m."""
    (px0, py0), (px1, py1) = p.bbox_min[:2], p.bbox_max[:2]
    (qx0, qy0), (qx1, qy1) = q.bbox_min[:2], q.bbox_max[:2]
    ylo, yhi = max(py0, qy0), min(py1, qy1)
    if yhi - ylo > 2:
        ym = (ylo + yhi) / 2
        if qx0 > px1 and 4 < qx0 - px1 < 25:
            return qx0 - px1, (px1 + 0.15, ym), (qx0 - 0.15, ym)
        if px0 > qx1 and 4 < px0 - qx1 < 25:
            return px0 - qx1, (qx1 + 0.15, ym), (px0 - 0.15, ym)
    xlo, xhi = max(px0, qx0), min(px1, qx1)
    if xhi - xlo > 2:
        xm = (xlo + xhi) / 2
        if qy0 > py1 and 4 < qy0 - py1 < 25:
            return qy0 - py1, (xm, py1 + 0.15), (xm, qy0 - 0.15)
        if py0 > qy1 and 4 < py0 - qy1 < 25:
            return py0 - qy1, (xm, qy1 + 0.15), (xm, py0 - 0.15)
    return None


# ---------------------------------------------------------------------------
# scanning
# ---------------------------------------------------------------------------

def scanner_positions(scene: Scene, count: int, model: ScannerModel = ScannerModel()) -> np.ndarray:
    """``count`` scanner positions on open ground, spread over the scene (deterministic)."""
    rng = np.random.default_rng(scene.seed + 101)
    boxes = [o for o in scene.objects if o.kind != "ground"]
    chosen = []
    anchors = [(0.45, 0.45), (0.6, 0.62), (0.25, 0.7), (0.72, 0.28), (0.3, 0.25), (0.5, 0.85), (0.12, 0.5), (0.88, 0.5)]
    for k in range(count):
        ax, ay = anchors[k % len(anchors)]
        for _ in range(500):
            x = (ax + rng.normal(0, 0.05)) * scene.size
            y = (ay + rng.normal(0, 0.05)) * scene.size
            if all(not (o.bbox_min[0] - 1.5 < x < o.bbox_max[0] + 1.5 and o.bbox_min[1] - 1.5 < y < o.bbox_max[1] + 1.5)
                   for o in boxes) and all(math.dist((x, y), c[:2]) > 10 for c in chosen):
                break
        z = float(scene.ground_height(np.array([x]), np.array([y]))[0]) + model.height
        chosen.append((x, y, z))
    return np.array(chosen, dtype=np.float64)


def _directions(step_deg, lowest_deg):
    az = np.radians(np.arange(0.0, 360.0, step_deg))
    el = np.radians(np.arange(lowest_deg, 90.0, step_deg))
    a, e = np.meshgrid(az, el, indexing="ij")
    ce = np.cos(e)
    return np.c_[(ce * np.cos(a)).ravel(), (ce * np.sin(a)).ravel(), np.sin(e).ravel()].astype(np.float32)


def _raycasting_scene(scene: Scene):
    import open3d as o3d

    rs = o3d.t.geometry.RaycastingScene()
    rs.add_triangles(o3d.core.Tensor(scene.vertices.astype(np.float32)),
                     o3d.core.Tensor(scene.triangles.astype(np.uint32)))
    return rs


def cast(scene: Scene, origins: np.ndarray, model: ScannerModel = ScannerModel(), *, seed: int = 0,
         chunk: int = 4_000_000, raycaster=None):
    """Scan the scene from each origin. Returns xyz, class, instance, scanner index, intensity."""
    import open3d as o3d

    rs = raycaster or _raycasting_scene(scene)
    dirs = _directions(model.angular_step_deg, model.lowest_elevation_deg)
    rng = np.random.default_rng(seed + 202)
    out = {"xyz": [], "cls": [], "inst": [], "scanner": [], "intensity": []}
    for k, o in enumerate(np.asarray(origins, dtype=np.float64)):
        for start in range(0, len(dirs), chunk):
            d = dirs[start:start + chunk]
            rays = np.empty((len(d), 6), dtype=np.float32)
            rays[:, :3] = o
            rays[:, 3:] = d
            hit = rs.cast_rays(o3d.core.Tensor(rays))
            t = hit["t_hit"].numpy()
            ok = np.isfinite(t) & (t <= model.max_range) & (t >= model.min_range)
            if not ok.any():
                continue
            prim = hit["primitive_ids"].numpy()[ok]
            nrm = hit["primitive_normals"].numpy()[ok]
            dd = d[ok].astype(np.float64)
            tt = t[ok].astype(np.float64) + rng.normal(0.0, model.range_noise, ok.sum())
            out["xyz"].append(o + dd * tt[:, None])
            out["cls"].append(scene.tri_class[prim])
            out["inst"].append(scene.tri_instance[prim])
            out["scanner"].append(np.full(len(tt), k, np.uint16))
            cos_inc = np.abs(np.einsum("ij,ij->i", nrm.astype(np.float64), dd))
            out["intensity"].append(np.clip(60000 * cos_inc * np.exp(-tt / 120.0), 0, 65535).astype(np.uint16))
    if not out["xyz"]:
        raise RuntimeError("no ray hit the scene")
    return (np.vstack(out["xyz"]), np.concatenate(out["cls"]), np.concatenate(out["inst"]),
            np.concatenate(out["scanner"]), np.concatenate(out["intensity"]))


@dataclass
class SyntheticScan:
    cloud: PointCloud
    scene: Scene
    model: ScannerModel
    params: dict

    def ground_truth(self) -> dict:
        """The sidecar: each object's class and box, each building's use, damage and levels."""
        return {
            "generator": "sss synthetic disaster scene",
            "params": self.params,
            "scanner": asdict(self.model),
            "scanner_origins": self.cloud.scanner_origins.tolist(),
            "offset": self.cloud.offset.tolist(),
            "hill": self.scene.hill,
            "objects": [asdict(o) for o in self.scene.objects],
        }


WORLD_OFFSET = (500000.0, 5400000.0, 100.0)   # UTM-like, to keep readers and writers honest


def synthetic_scan(points: int = 1_000_000, seed: int = 0, size: float = 150.0, scanners: int = 2,
                   model: ScannerModel | None = None) -> SyntheticScan:
    """Scan the seed's scene from ``scanners`` positions with about ``points`` points.

    The angular step is chosen from a coarse pilot scan so the full scan
    returns at least ``points`` hits; a seeded subsample then keeps exactly
    ``points``.
    """
    if points < 1000:
        raise ValueError(f"ask for at least 1000 points, got {points}")
    if scanners < 1:
        raise ValueError("at least one scanner is needed")
    scene = build_scene(seed, size)
    base = model or ScannerModel()
    origins = scanner_positions(scene, scanners, base)
    rs = _raycasting_scene(scene)
    pilot_step = 1.0
    pilot = cast(scene, origins, ScannerModel(**{**asdict(base), "angular_step_deg": pilot_step}), seed=seed,
                 raycaster=rs)[0]
    step = pilot_step * math.sqrt(len(pilot) / (points * 1.08))
    for _ in range(4):
        m = ScannerModel(**{**asdict(base), "angular_step_deg": step})
        xyz, cls, inst, scn, inten = cast(scene, origins, m, seed=seed, raycaster=rs)
        if len(xyz) >= points:
            break
        step *= 0.95 * math.sqrt(len(xyz) / points)
    rng = np.random.default_rng(seed + 303)
    keep = np.sort(rng.choice(len(xyz), points, replace=False)) if len(xyz) > points else np.arange(len(xyz))
    cloud = PointCloud(xyz[keep], offset=np.array(WORLD_OFFSET), intensity=inten[keep], classification=cls[keep],
                       instance=inst[keep], scanner_index=scn[keep], scanner_origins=origins,
                       source=f"synthetic:seed={seed}")
    params = {"points": points, "seed": seed, "size": size, "scanners": scanners,
              "angular_step_deg": round(m.angular_step_deg, 5)}
    return SyntheticScan(cloud, scene, m, params)


def surface_sample(scene: Scene, points: int, seed: int = 0) -> PointCloud:
    """``points`` points drawn uniformly by area from the scene's surfaces, with their labels.

    Unlike a scan there is no occlusion and no fall-off of density with range:
    every surface is sampled at the same density, the hardest case for a
    fixed-radius search.
    """
    if points < 1:
        raise ValueError(f"ask for at least 1 point, got {points}")
    v = scene.vertices[scene.triangles]
    area = 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
    rng = np.random.default_rng(seed)
    tri = rng.choice(len(area), points, p=area / area.sum())
    u, w = rng.random((2, points))
    flip = u + w > 1
    u[flip], w[flip] = 1 - u[flip], 1 - w[flip]
    t = v[tri]
    xyz = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + w[:, None] * (t[:, 2] - t[:, 0])
    return PointCloud(xyz, offset=np.array(WORLD_OFFSET), classification=scene.tri_class[tri],
                      instance=scene.tri_instance[tri], source=f"synthetic-surface:seed={scene.seed}")


def write_ground_truth(scan: SyntheticScan, path) -> None:
    with open(path, "w", encoding="utf-8") as f:
        json.dump(scan.ground_truth(), f, indent=1)
