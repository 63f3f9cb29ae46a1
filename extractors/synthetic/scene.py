"""The synthetic disaster scene: terrain, buildings, rubble, vegetation, vehicles, poles and a cable.

The scene (150 x 150 m by default, like the paper's) holds uneven ground with a
hill whose slopes span 5 to 40 degrees, intact and damaged buildings (walls
with openings, roofs), collapsed buildings as rubble piles, trees (trunk and
crown) and bushes, vehicles, poles, and a cable hung between two buildings.
Every triangle knows its ASPRS area class and object instance. Everything is
deterministic for a given seed: one random generator is drawn from in a fixed
order (buildings, then trees, bushes, vehicles and poles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..pointcloud import ASPRS_BUILDING, ASPRS_GROUND, ASPRS_OTHER, ASPRS_VEGETATION
from .buildings import DAMAGE, STOREY, USES, building
from .mesh import MeshBuilder
from .objects import bush, pole, tree, vehicle
from .terrain import ground_mesh, terrain_height

WORLD_OFFSET = (500000.0, 5400000.0, 100.0)   # UTM-like, to keep readers and writers honest
KIND_CLASS = {"tree": ASPRS_VEGETATION, "bush": ASPRS_VEGETATION, "vehicle": ASPRS_OTHER, "pole": ASPRS_OTHER}


@dataclass
class SceneObject:
    """One object of the ground truth, with the box it occupies (local metres)."""

    instance: int
    kind: str                         # building, tree, bush, vehicle, pole, cable, ground
    area_class: int                   # ASPRS code
    bbox_min: list
    bbox_max: list
    use: str | None = None            # buildings: one of USES
    damage: str | None = None         # buildings: one of DAMAGE
    levels: int | None = None         # buildings: storeys


@dataclass
class Scene:
    """The scene's triangle mesh, each triangle labelled, and its objects."""

    vertices: np.ndarray              # (v, 3) float64
    triangles: np.ndarray             # (t, 3) int32
    tri_class: np.ndarray             # (t,) uint8
    tri_instance: np.ndarray          # (t,) uint32
    objects: list[SceneObject]
    size: float
    seed: int
    hill: dict = field(default_factory=dict)

    def ground_height(self, x, y):
        """Height (m) of the terrain at ``x``, ``y``, without the objects standing on it."""
        return terrain_height(np.asarray(x, float), np.asarray(y, float), self.hill, self.seed)


def build_scene(seed: int = 0, size: float = 150.0, *, collapsed: tuple[int, ...] = ()) -> Scene:
    """The disaster scene for ``seed``: deterministic geometry with per-triangle ground truth.

    Parameters
    ----------
    seed : int, optional
        Chooses the layout, the damage, the objects and the undulation.
    size : float, optional
        Edge of the square scene, m (at least 60); the hill, the buildings
        and the number of objects scale with it.
    collapsed : tuple of int, optional
        Instances of buildings that have collapsed since: the same scene, with
        those buildings rubble and everything else as it was (an aftershock
        between two scans).

    Returns
    -------
    scene : Scene
        The mesh with each triangle's ASPRS class and instance, and the
        objects (instance 1 is the ground).

    Examples
    --------
    >>> scene = build_scene(seed=0, size=60)
    >>> scene.objects[0].kind, sorted({o.kind for o in scene.objects})
    ('ground', ['building', 'bush', 'cable', 'ground', 'pole', 'tree', 'vehicle'])
    >>> sorted(np.unique(scene.tri_class).tolist())
    [1, 2, 5, 6]
    >>> standing = next(o for o in scene.objects if o.kind == "building" and o.damage != "collapsed")
    >>> after = build_scene(seed=0, size=60, collapsed=(standing.instance,))
    >>> [o.damage for o in after.objects if o.instance == standing.instance]
    ['collapsed']
    >>> trees = [o.bbox_min for o in scene.objects if o.kind == "tree"]
    >>> [o.bbox_min for o in after.objects if o.kind == "tree"] == trees
    True
    """
    if size < 60:
        raise ValueError(f"the scene needs at least 60 m a side, got {size}")
    s = size / 150.0
    hill = {"x": size * 0.78, "y": size * 0.76, "height": 18.0 * s, "sigma": 13.0 * s}  # steepest: 40 deg
    layout = _Layout(np.random.default_rng(seed), size, hill, seed, collapsed=tuple(collapsed))
    ground_mesh(layout.builder, size, hill, seed)
    layout.objects.append(SceneObject(1, "ground", ASPRS_GROUND, [0, 0, -1], [size, size, hill["height"] + 1]))
    layout.place_buildings()
    unknown = set(collapsed) - {o.instance for o in layout.objects if o.kind == "building"}
    if unknown:
        raise ValueError(f"no building with instance {sorted(unknown)} in the scene of seed {seed}")
    layout.hang_cable()
    for kind, count, make, margin in (("tree", 22, tree, 3.5), ("bush", 25, bush, 1.5),
                                      ("vehicle", 10, vehicle, 3.0), ("pole", 8, pole, 0.5)):
        layout.scatter(kind, int(count * s * s), make, margin)
    v, t, c, i = layout.builder.mesh()
    return Scene(v, t, c, i, layout.objects, size, seed, hill)


class _Layout:
    """The scene while it is built: the mesh so far, the objects, and the footprints to keep apart."""

    def __init__(self, rng, size: float, hill: dict, seed: int, collapsed: tuple[int, ...] = ()):
        self.rng, self.size, self.hill, self.seed = rng, size, hill, seed
        self.collapsed = collapsed
        self.standing_before: set[int] = set()   # the buildings standing before any chosen collapse
        self.builder = MeshBuilder()
        self.objects: list[SceneObject] = []
        self.occupied: list[tuple] = []   # (x0, y0, x1, y1) footprints
        self.inst = 2                     # the next instance id (1 is the ground)

    def free(self, x0, y0, x1, y1, margin=2.0) -> bool:
        """Inside the scene, off the hill, and ``margin`` away from every footprint so far."""
        size, hill = self.size, self.hill
        if x0 < 3 or y0 < 3 or x1 > size - 3 or y1 > size - 3:
            return False
        if math.hypot((x0 + x1) / 2 - hill["x"], (y0 + y1) / 2 - hill["y"]) < 2.6 * hill["sigma"]:
            return False
        return all(x1 + margin < a or x0 - margin > c or y1 + margin < bb or y0 - margin > d
                   for a, bb, c, d in self.occupied)

    def place_buildings(self) -> None:
        """Buildings on a jittered block grid; the damage levels cycle so that every level appears."""
        rng, size, s = self.rng, self.size, self.size / 150.0
        damages = list(DAMAGE) + [str(d) for d in rng.choice(DAMAGE, 8)]
        rng.shuffle(damages)
        placed = 0
        for gx in np.arange(12, size - 20, 34 * s):
            for gy in np.arange(12, size - 20, 30 * s):
                w, d = rng.uniform(10, 22) * s, rng.uniform(9, 18) * s
                x0, y0 = gx + rng.uniform(0, 6), gy + rng.uniform(0, 6)
                if not self.free(x0, y0, x0 + w, y0 + d, margin=5.0):
                    continue
                use = USES[int(rng.integers(len(USES)))]
                damage = damages[placed % len(damages)]
                levels = int(rng.integers(1, 5)) if use != "church" else 1
                base = float(terrain_height(np.array([x0, x0 + w]), np.array([y0, y0 + d]), self.hill,
                                            self.seed).min())
                obj = SceneObject(self.inst, "building", ASPRS_BUILDING, [x0, y0, base - 0.2], [x0 + w, y0 + d, base],
                                  use=use, damage=damage, levels=levels)
                if damage != "collapsed":
                    self.standing_before.add(obj.instance)
                if obj.instance in self.collapsed and damage != "collapsed":
                    # the building as it stood, into a mesh that is thrown away: the generator draws the same
                    # numbers, so everything else is placed as in the scene without the collapse
                    before = replace(obj, bbox_min=list(obj.bbox_min), bbox_max=list(obj.bbox_max))
                    building(MeshBuilder(), before, base, rng)
                    obj.damage = "collapsed"
                    building(self.builder, obj, base, np.random.default_rng((self.seed, obj.instance)))
                    footprint = before
                else:
                    building(self.builder, obj, base, rng)
                    footprint = obj
                self.objects.append(obj)
                self.occupied.append((footprint.bbox_min[0], footprint.bbox_min[1], footprint.bbox_max[0],
                                      footprint.bbox_max[1]))
                self.inst += 1
                placed += 1

    def hang_cable(self) -> None:
        """A 3 cm cable between the two closest standing buildings that face each other, sagging 30 cm."""
        standing = [o for o in self.objects if o.kind == "building" and o.instance in self.standing_before]
        best = None
        for i, p in enumerate(standing):
            for q in standing[i + 1:]:
                gap = _footprint_gap(p, q)
                if gap is not None and (best is None or gap[0] < best[0]):
                    best = (gap[0], p, q, gap[1], gap[2])
        if best is None:
            return
        _, p, q, a, c = best
        zc = min(p.levels, q.levels) * STOREY * 0.75 + min(p.bbox_min[2], q.bbox_min[2])
        self.builder.cylinder((a[0], a[1], zc), (c[0], c[1], zc - 0.3), 0.015, ASPRS_OTHER, self.inst, segments=8)
        self.objects.append(SceneObject(self.inst, "cable", ASPRS_OTHER,
                                        [min(a[0], c[0]), min(a[1], c[1]), zc - 0.32],
                                        [max(a[0], c[0]), max(a[1], c[1]), zc + 0.015]))
        self.inst += 1

    def scatter(self, kind: str, count: int, make, margin: float) -> None:
        """Up to ``count`` objects made by ``make(builder, x, y, z, rng, inst)`` at free random places."""
        rng, size = self.rng, self.size
        tries = 0
        while count and tries < 2000:
            tries += 1
            x, y = rng.uniform(5, size - 5, 2)
            if not self.free(x - margin, y - margin, x + margin, y + margin, margin=1.0):
                continue
            z = float(terrain_height(np.array([x]), np.array([y]), self.hill, self.seed)[0])
            lo, hi = make(self.builder, x, y, z, rng, self.inst)
            self.objects.append(SceneObject(self.inst, kind, KIND_CLASS[kind], list(lo), list(hi)))
            self.occupied.append((lo[0], lo[1], hi[0], hi[1]))
            self.inst += 1
            count -= 1


def _footprint_gap(p: SceneObject, q: SceneObject):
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
