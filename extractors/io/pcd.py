"""PCD (the Point Cloud Library's format): x y z, intensity and normals, the viewpoint as the scanner."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..pointcloud import PointCloud, PointCloudError
from .offset import split_offset


def read_pcd(path: Path) -> tuple[PointCloud, float]:
    """The PCD reader behind :func:`~extractors.io.read_cloud`: the cloud (PCD carries no unit), 1.0.

    The fields x, y, z are needed; intensity and normal_x, normal_y, normal_z
    are read when present. A viewpoint other than the origin becomes the one
    scanner of every point.

    Parameters
    ----------
    path : Path
        The .pcd file (ASCII or binary).

    Returns
    -------
    cloud : PointCloud
        Local coordinates and a round offset, with the intensity, normals and
        scanner origin the file holds.
    metres_per_unit : float
        1.0: the coordinates are taken as metres.

    Examples
    --------
    >>> import tempfile
    >>> pcd = ("VERSION 0.7\\nFIELDS x y z intensity\\nSIZE 4 4 4 4\\nTYPE F F F F\\nCOUNT 1 1 1 1\\n"
    ...        "WIDTH 2\\nHEIGHT 1\\nVIEWPOINT 10 20 1 1 0 0 0\\nPOINTS 2\\nDATA ascii\\n10.5 20 1 7\\n12 21 1.5 9\\n")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "two.pcd"
    ...     _ = path.write_text(pcd)
    ...     cloud, metres_per_unit = read_pcd(path)
    >>> cloud.world.tolist(), cloud.intensity.tolist(), metres_per_unit
    ([[10.5, 20.0, 1.0], [12.0, 21.0, 1.5]], [7, 9], 1.0)
    >>> (cloud.scanner_origins + cloud.offset).tolist(), cloud.scanner_index.tolist()
    ([[10.0, 20.0, 1.0]], [0, 0])
    """
    from pypcd4 import PointCloud as Pcd

    pcd = Pcd.from_path(str(path))
    fields = list(pcd.fields)
    if not {"x", "y", "z"} <= set(fields):
        raise PointCloudError(f"{path}: PCD fields lack x, y, z (have {fields})")
    arr = pcd.numpy()
    if len(arr) != pcd.metadata.points:
        raise PointCloudError(f"{path}: truncated: the header announces {pcd.metadata.points} points, "
                              f"the data holds {len(arr)}")
    col = {f: arr[:, k] for k, f in enumerate(fields)}
    world = np.c_[col["x"], col["y"], col["z"]].astype(np.float64)
    xyz, offset = split_offset(world)
    inten = col["intensity"].astype(np.uint16) if "intensity" in col else None
    normals = np.c_[col["normal_x"], col["normal_y"], col["normal_z"]].astype(np.float32) \
        if {"normal_x", "normal_y", "normal_z"} <= set(col) else None
    vp = np.asarray(pcd.metadata.viewpoint[:3], np.float64)
    origins = None if not vp.any() else (vp - offset).reshape(1, 3)
    cloud = PointCloud(xyz, offset=offset, intensity=inten, normals=normals, scanner_origins=origins,
                       scanner_index=None if origins is None else np.zeros(len(xyz), np.uint16))
    return cloud, 1.0
