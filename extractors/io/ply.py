"""PLY: binary or text vertices with normals, colours, classes and instance ids; the offset in a comment."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..pointcloud import PointCloud, PointCloudError
from .offset import split_offset


def read_ply(path: Path) -> tuple[PointCloud, float]:
    """The PLY reader behind :func:`~extractors.io.read_cloud`: the cloud (PLY carries no unit), 1.0.

    The vertices need x, y, z; normals (nx, ny, nz), colours, classification,
    instance and intensity are read when present. The offset comes from the
    ``sss_offset`` comment that :func:`write_ply` writes, else it is split off
    the coordinates.

    Parameters
    ----------
    path : Path
        The .ply file (binary or ASCII).

    Returns
    -------
    cloud : PointCloud
        Local coordinates, the offset and the attributes the file holds.
    metres_per_unit : float
        1.0: the coordinates are taken as metres.

    Examples
    --------
    >>> import tempfile
    >>> cloud = PointCloud(np.array([[0.0, 0, 0], [1.5, 2, 3]]), offset=[500000.0, 5400000.0, 100.0],
    ...                    normals=np.array([[0, 0, 1], [0, 0, 1]], np.float32))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     back, metres_per_unit = read_ply(write_ply(cloud, Path(tmp) / "two.ply", binary=False))
    >>> back.offset.tolist(), back.xyz[1].tolist(), back.normals.dtype, metres_per_unit
    ([500000.0, 5400000.0, 100.0], [1.5, 2.0, 3.0], dtype('float32'), 1.0)
    """
    from plyfile import PlyData

    ply = PlyData.read(str(path))
    if "vertex" not in ply:
        raise PointCloudError(f"{path}: PLY file has no vertex element")
    v = ply["vertex"].data
    names = set(v.dtype.names)
    if not {"x", "y", "z"} <= names:
        raise PointCloudError(f"{path}: PLY vertices lack x, y, z (have {sorted(names)})")
    world = np.c_[v["x"], v["y"], v["z"]].astype(np.float64)
    offset = None
    for c in ply.comments:
        if c.startswith("sss_offset "):
            offset = np.array([float(t) for t in c.split()[1:4]])
    if offset is not None:
        xyz = world
    else:
        xyz, offset = split_offset(world)

    def get(*ks):
        return np.c_[tuple(v[k] for k in ks)] if set(ks) <= names else None

    rgb = get("red", "green", "blue")
    normals = get("nx", "ny", "nz")
    cls = np.asarray(v["classification"], np.uint8) if "classification" in names else None
    inst = np.asarray(v["instance"], np.uint32) if "instance" in names else None
    inten = np.asarray(v["intensity"]).astype(np.uint16) if "intensity" in names else None
    cloud = PointCloud(xyz, offset=offset, rgb=None if rgb is None else rgb.astype(np.uint16),
                       normals=None if normals is None else normals.astype(np.float32), classification=cls,
                       instance=inst, intensity=inten)
    return cloud, 1.0


def write_ply(cloud: PointCloud, path: str | os.PathLike, *, classification: np.ndarray | None = None,
              binary: bool = True) -> Path:
    """Write PLY: local float64 coordinates, with the offset in an ``sss_offset`` comment.

    Parameters
    ----------
    cloud : PointCloud
        The points; normals, colours, classes, instance ids and intensity are
        written when the cloud holds them.
    path : str or path-like
        The .ply file; its folder is made if missing.
    classification : (n,) array, optional
        ASPRS codes written instead of ``cloud.classification``.
    binary : bool, optional
        Binary little-endian (the default) or ASCII.

    Returns
    -------
    path : Path
        The file written.

    Examples
    --------
    >>> import tempfile
    >>> cloud = PointCloud(np.array([[0.25, 0, 0], [1, 2, 3]]), offset=[700000.0, 0, 0])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     back, _ = read_ply(write_ply(cloud, Path(tmp) / "two.ply", classification=np.array([2, 5])))
    >>> back.world[0].tolist(), back.classification.tolist()
    ([700000.25, 0.0, 0.0], [2, 5])
    """
    from plyfile import PlyData, PlyElement

    path = Path(path)
    fields = [("x", "f8"), ("y", "f8"), ("z", "f8")]
    cols = [cloud.xyz[:, 0], cloud.xyz[:, 1], cloud.xyz[:, 2]]
    if cloud.normals is not None:
        fields += [("nx", "f4"), ("ny", "f4"), ("nz", "f4")]
        cols += [cloud.normals[:, 0], cloud.normals[:, 1], cloud.normals[:, 2]]
    if cloud.rgb is not None:
        fields += [("red", "u2"), ("green", "u2"), ("blue", "u2")]
        cols += [cloud.rgb[:, 0], cloud.rgb[:, 1], cloud.rgb[:, 2]]
    cls = classification if classification is not None else cloud.classification
    if cls is not None:
        fields.append(("classification", "u1"))
        cols.append(cls)
    if cloud.instance is not None:
        fields.append(("instance", "u4"))
        cols.append(cloud.instance)
    if cloud.intensity is not None:
        fields.append(("intensity", "u2"))
        cols.append(cloud.intensity)
    data = np.empty(len(cloud), dtype=fields)
    for (name, _), col in zip(fields, cols, strict=True):
        data[name] = col
    comments = ["sss_offset " + " ".join(repr(float(v)) for v in cloud.offset)]
    path.parent.mkdir(parents=True, exist_ok=True)
    PlyData([PlyElement.describe(data, "vertex")], text=not binary, comments=comments).write(str(path))
    return path
