"""E57 (ASTM E2807): one scan per scanner position, each with its pose."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..pointcloud import PointCloud, PointCloudError
from .offset import split_offset


def read_e57(path: Path) -> tuple[PointCloud, float]:
    """The E57 reader behind :func:`~extractors.io.read_cloud`: every scan in world coordinates, 1.0.

    Each scan's points are moved by the scan's pose into world coordinates;
    the scan's number becomes the points' scanner index and its pose's
    translation the scanner's origin.

    Parameters
    ----------
    path : Path
        The .e57 file.

    Returns
    -------
    cloud : PointCloud
        Local coordinates and a round offset, the scanner index and origins,
        and the intensity scaled to 0..65535 when every scan has one.
    metres_per_unit : float
        1.0: E57 coordinates are metres.

    Examples
    --------
    >>> import tempfile
    >>> cloud = PointCloud(np.array([[1.0, 0, 0], [0, 1, 0], [9, 0, 0]]), offset=[500000.0, 0, 0],
    ...                    scanner_origins=[[0, 0, 0], [10, 0, 0]], scanner_index=np.array([0, 0, 1], np.uint16))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     back, metres_per_unit = read_e57(write_e57(cloud, Path(tmp) / "two-scans.e57"))
    >>> back.world.tolist(), back.scanner_index.tolist(), metres_per_unit
    ([[500001.0, 0.0, 0.0], [500000.0, 1.0, 0.0], [500009.0, 0.0, 0.0]], [0, 0, 1], 1.0)
    """
    import pye57

    e57 = pye57.E57(str(path))
    parts, origins, scanner, inten = [], [], [], []
    for k in range(e57.scan_count):
        data = e57.read_scan(k, ignore_missing_fields=True, intensity=True, transform=True)
        xyz = np.c_[data["cartesianX"], data["cartesianY"], data["cartesianZ"]]
        parts.append(xyz)
        scanner.append(np.full(len(xyz), k, np.uint16))
        if "intensity" in data:
            inten.append(np.asarray(data["intensity"], np.float64))
        header = e57.get_header(k)
        origins.append(np.asarray(header.translation, np.float64))
    if not parts:
        raise PointCloudError(f"{path}: the E57 file holds no scan")
    world = np.vstack(parts)
    xyz, offset = split_offset(world)
    intensity = None
    if len(inten) == len(parts):
        i = np.concatenate(inten)
        top = i.max() if len(i) else 1.0
        scaled = i / (top if top > 0 else 1.0) if top > 1.0 else i
        intensity = (scaled * 65535).astype(np.uint16)
    cloud = PointCloud(xyz, offset=offset, intensity=intensity, scanner_index=np.concatenate(scanner),
                       scanner_origins=np.vstack(origins) - offset)
    return cloud, 1.0


def write_e57(cloud: PointCloud, path: str | os.PathLike) -> Path:
    """Write E57: one scan per scanner, with the scanner's origin as the scan's pose.

    Parameters
    ----------
    cloud : PointCloud
        The points; without scanner origins, all of them form one scan posed
        at the offset.
    path : str or path-like
        The .e57 file.

    Returns
    -------
    path : Path
        The file written.

    Examples
    --------
    >>> import tempfile
    >>> cloud = PointCloud(np.array([[1.0, 0, 0], [0, 1, 0], [9, 0, 0]]), scanner_origins=[[0, 0, 0], [10, 0, 0]],
    ...                    scanner_index=np.array([0, 0, 1], np.uint16))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     back, _ = read_e57(write_e57(cloud, Path(tmp) / "two-scans.e57"))
    >>> back.scanner_index.tolist(), (back.scanner_origins + back.offset).tolist()
    ([0, 0, 1], [[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]])
    """
    import pye57

    path = Path(path)
    e57 = pye57.E57(str(path), mode="w")
    index = cloud.scanner_index if cloud.scanner_index is not None else np.zeros(len(cloud), np.uint16)
    origins = cloud.scanner_origins if cloud.scanner_origins is not None else np.zeros((1, 3))
    world = cloud.world
    for k in range(len(origins)):
        m = index == k
        if not m.any():
            continue
        o = origins[k] + cloud.offset
        local = world[m] - o
        data = {"cartesianX": local[:, 0], "cartesianY": local[:, 1], "cartesianZ": local[:, 2]}
        if cloud.intensity is not None:
            data["intensity"] = cloud.intensity[m].astype(np.float64) / 65535.0
        e57.write_scan_raw(data, translation=o, rotation=np.array([1.0, 0.0, 0.0, 0.0]))
    e57.close()
    return path
