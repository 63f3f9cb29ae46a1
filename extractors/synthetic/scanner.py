"""The scene scanned like a terrestrial laser scanner: positions, ray directions, ray casting, the scan.

Scanning casts rays from each scanner position with Open3D's
``RaycastingScene``, like a Z+F Imager 5010: 360 x 320 degree field of view
(all but a 40 degree cone under the tripod), a configurable angular step, a
maximum range of 187 m, a few mm of Gaussian range noise, and occlusion.
Everything is deterministic for a given seed.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass

import numpy as np

from ..pointcloud import PointCloud
from .scene import WORLD_OFFSET, Scene, build_scene


@dataclass(frozen=True)
class ScannerModel:
    """A terrestrial laser scanner like the Z+F Imager 5010."""

    angular_step_deg: float = 0.2
    max_range: float = 187.0
    min_range: float = 0.3
    range_noise: float = 0.002        # metres, 1 sigma
    lowest_elevation_deg: float = -70.0   # 320 deg vertical field: a 40 deg blind cone under the tripod
    height: float = 1.5               # above ground


# Where the scanners stand, as fractions of the scene's edge: open places between the building blocks.
ANCHORS = [(0.45, 0.45), (0.6, 0.62), (0.25, 0.7), (0.72, 0.28), (0.3, 0.25), (0.5, 0.85), (0.12, 0.5), (0.88, 0.5)]


def scanner_positions(scene: Scene, count: int, model: ScannerModel = ScannerModel(), *,
                      moved: int = 0) -> np.ndarray:
    """``count`` scanner positions on open ground, spread over the scene (deterministic).

    Parameters
    ----------
    scene : Scene
        The scene; a position keeps 1.5 m from every object's box and 10 m from the other positions.
    count : int
        Positions wanted; past the eight anchors they start over near the first.
    model : ScannerModel, optional
        Its ``height`` above the ground gives the positions' z.
    moved : int, optional
        Another value puts each position elsewhere near the same anchor (up to 10 m or so away): the
        robot scanning the same scene again from where it stands now.

    Returns
    -------
    origins : (count, 3) float64 array
        Local coordinates, m.

    Examples
    --------
    >>> from extractors.synthetic.scene import build_scene
    >>> scene = build_scene(seed=0, size=60)
    >>> origins = scanner_positions(scene, 2)
    >>> origins.shape, bool(np.allclose(origins[:, 2] - scene.ground_height(origins[:, 0], origins[:, 1]), 1.5))
    ((2, 3), True)
    """
    rng = np.random.default_rng(scene.seed + 101 + 7919 * moved)
    boxes = [o for o in scene.objects if o.kind != "ground"]
    chosen = []
    for k in range(count):
        ax, ay = ANCHORS[k % len(ANCHORS)]
        for _ in range(500):
            x = (ax + rng.normal(0, 0.05)) * scene.size
            y = (ay + rng.normal(0, 0.05)) * scene.size
            if all(not (o.bbox_min[0] - 1.5 < x < o.bbox_max[0] + 1.5 and o.bbox_min[1] - 1.5 < y < o.bbox_max[1] + 1.5)
                   for o in boxes) and all(math.dist((x, y), c[:2]) > 10 for c in chosen):
                break
        z = float(scene.ground_height(np.array([x]), np.array([y]))[0]) + model.height
        chosen.append((x, y, z))
    return np.array(chosen, dtype=np.float64)


def directions(step_deg: float, lowest_deg: float) -> np.ndarray:
    """Unit ray directions (float32) every ``step_deg`` in azimuth and in elevation from ``lowest_deg`` up."""
    az = np.radians(np.arange(0.0, 360.0, step_deg))
    el = np.radians(np.arange(lowest_deg, 90.0, step_deg))
    a, e = np.meshgrid(az, el, indexing="ij")
    ce = np.cos(e)
    return np.c_[(ce * np.cos(a)).ravel(), (ce * np.sin(a)).ravel(), np.sin(e).ravel()].astype(np.float32)


def raycasting_scene(scene: Scene):
    """The scene's mesh in an Open3D ``RaycastingScene``, to cast many scans on one build."""
    import open3d as o3d

    rs = o3d.t.geometry.RaycastingScene()
    rs.add_triangles(o3d.core.Tensor(scene.vertices.astype(np.float32)),
                     o3d.core.Tensor(scene.triangles.astype(np.uint32)))
    return rs


def cast(scene: Scene, origins: np.ndarray, model: ScannerModel = ScannerModel(), *, seed: int = 0,
         chunk: int = 4_000_000, raycaster=None):
    """Scan the scene from each origin: the first hit of every ray within the scanner's range.

    Parameters
    ----------
    scene : Scene
        What is scanned.
    origins : (k, 3) array
        Scanner positions, local metres.
    model : ScannerModel, optional
        Angular step, range limits, range noise and field of view.
    seed : int, optional
        Seed of the range noise.
    chunk : int, optional
        Rays cast at once (bounds the memory of one call to Open3D).
    raycaster : optional
        A :func:`raycasting_scene` of ``scene``, reused instead of building one.

    Returns
    -------
    xyz : (n, 3) float64 array
        The hits, with range noise.
    cls, inst : (n,) arrays
        ASPRS class and instance of the triangle hit.
    scanner : (n,) uint16 array
        Index of the origin that saw the point.
    intensity : (n,) uint16 array
        Falls with the incidence angle and the range.

    Examples
    --------
    >>> from extractors.synthetic.scene import build_scene
    >>> scene = build_scene(seed=0, size=60)
    >>> xyz, cls, inst, scanner, intensity = cast(scene, scanner_positions(scene, 1), ScannerModel(angular_step_deg=4))
    >>> len(xyz) == len(cls) == len(scanner) > 100, sorted(set(scanner.tolist()))
    (True, [0])
    """
    import open3d as o3d

    rs = raycaster or raycasting_scene(scene)
    dirs = directions(model.angular_step_deg, model.lowest_elevation_deg)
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
    """A scan of a scene: the labelled cloud, the scene, the scanner and the generator's parameters."""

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


def synthetic_scan(points: int = 1_000_000, seed: int = 0, size: float = 150.0, scanners: int = 2,
                   model: ScannerModel | None = None, *, moved: int = 0,
                   collapsed: tuple[int, ...] = ()) -> SyntheticScan:
    """Scan the seed's scene from ``scanners`` positions with exactly ``points`` points.

    The angular step is chosen from a coarse pilot scan so that the full scan
    returns at least ``points`` hits; a seeded subsample then keeps exactly
    ``points``.

    Parameters
    ----------
    points : int, optional
        Points in the scan (at least 1000).
    seed : int, optional
        Seed of the scene, the noise and the subsample.
    size : float, optional
        Edge of the scene, m (see :func:`build_scene`).
    scanners : int, optional
        Scanner positions (see :func:`scanner_positions`).
    model : ScannerModel, optional
        The scanner; its angular step is replaced by the one that gives ``points``.
    moved : int, optional
        Stations elsewhere near the same anchors (see :func:`scanner_positions`): the same scene seen anew.
    collapsed : tuple of int, optional
        Buildings (instances) that have collapsed since (see :func:`build_scene`).

    Returns
    -------
    scan : SyntheticScan
        The cloud (at :data:`WORLD_OFFSET`, with classes, instances, scanner
        indices and origins), the scene and the scanner model used.

    Examples
    --------
    >>> scan = synthetic_scan(points=2000, seed=0, size=60, scanners=1)
    >>> len(scan.cloud), scan.cloud.scanner_origins.shape, scan.cloud.offset.tolist()
    (2000, (1, 3), [500000.0, 5400000.0, 100.0])
    """
    if points < 1000:
        raise ValueError(f"ask for at least 1000 points, got {points}")
    if scanners < 1:
        raise ValueError("at least one scanner is needed")
    scene = build_scene(seed, size, collapsed=tuple(collapsed))
    base = model or ScannerModel()
    origins = scanner_positions(scene, scanners, base, moved=moved)
    rs = raycasting_scene(scene)
    pilot_step = 1.0
    pilot = cast(scene, origins, ScannerModel(**{**asdict(base), "angular_step_deg": pilot_step}), seed=seed,
                 raycaster=rs)[0]
    # hits grow as the inverse square of the step; 8 % more than needed leaves room for the estimate's error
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
    if moved or collapsed:   # absent from the default scans, whose ground truth stays as it was
        params.update(moved=moved, collapsed=sorted(collapsed))
    return SyntheticScan(cloud, scene, m, params)


def write_ground_truth(scan: SyntheticScan, path) -> None:
    """Write the scan's ground truth (:meth:`SyntheticScan.ground_truth`) as indented JSON.

    Parameters
    ----------
    scan : SyntheticScan
        The scan whose scene, scanner and generator parameters are written.
    path : str or path-like
        The JSON file (its folder must exist).

    Returns
    -------
    None
        The file is written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> scan = synthetic_scan(points=1000, seed=0, size=60, scanners=1)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_ground_truth(scan, Path(tmp) / "scan.truth.json")
    ...     truth = json.loads((Path(tmp) / "scan.truth.json").read_text())
    >>> truth["generator"], truth["objects"][0]["kind"]
    ('sss synthetic disaster scene', 'ground')
    """
    with open(path, "w", encoding="utf-8") as f:
        json.dump(scan.ground_truth(), f, indent=1)
