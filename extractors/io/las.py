"""LAS and LAZ: ASPRS classes, normals and instance ids as extra dimensions, scanners and records in VLRs."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..pointcloud import PointCloud, PointCloudError

SSS_VLR_USER = "SSS"          # our LAS VLRs: scanner origins (1), processing record (2)
SSS_VLR_RECORD = 1
SSS_VLR_PROCESSING = 2
# local coordinates farther than this (m) from the offset are moved nearer: float32 keeps 1 mm up to here
LOCAL_LIMIT = 10_000.0


def _las_unit_factor(header) -> float:
    """Metres per CRS linear unit (feet -> 0.3048); 1 when the file names no CRS."""
    try:
        crs = header.parse_crs()
    except Exception:
        crs = None
    if crs is None:
        return 1.0
    axes = [a for a in crs.axis_info if a.unit_conversion_factor]
    return float(axes[0].unit_conversion_factor) if axes else 1.0


def _sss_records(header, offset: np.ndarray) -> tuple[np.ndarray | None, dict | None]:
    """The scanner origins (local coordinates) and the processing record in our VLRs, None where absent."""
    origins = processing = None
    for vlr in header.vlrs:
        if vlr.user_id == SSS_VLR_USER and vlr.record_id == SSS_VLR_RECORD:
            meta = json.loads(bytes(vlr.record_data).decode("utf-8"))
            origins = np.asarray(meta["scanner_origins"], np.float64).reshape(-1, 3) - offset
        if vlr.user_id == SSS_VLR_USER and vlr.record_id == SSS_VLR_PROCESSING:
            processing = json.loads(bytes(vlr.record_data).decode("utf-8"))
    return origins, processing


def read_las(path: Path) -> tuple[PointCloud, float]:
    """The LAS/LAZ reader behind :func:`~extractors.io.read_cloud`: the cloud in file units, metres per unit.

    The cloud's offset is the file's; where that leaves local coordinates
    beyond 10 km (a header with offsets of 0 and coordinates in the millions),
    the whole metres below the smallest coordinate move into the offset. Normals and instance ids
    come from the extra dimensions :func:`write_las` writes, the scanner
    origins and the processing record from its SSS VLRs; other extra
    dimensions go to ``cloud.extra``.

    Parameters
    ----------
    path : Path
        The .las or .laz file.

    Returns
    -------
    cloud : PointCloud
        Local coordinates in the file's units, the offset, and the attributes
        the file holds (intensity, classes, colours, near infrared, returns,
        normals, instance ids, scanners, CRS, processing record).
    metres_per_unit : float
        Metres per linear unit of the file's CRS (0.3048 for feet); 1.0 when
        the file names no CRS.

    Examples
    --------
    >>> import tempfile
    >>> cloud = PointCloud(np.array([[0.0, 0, 0], [1.5, 2, 3]]), offset=[500000.0, 5400000.0, 100.0],
    ...                    intensity=np.array([10, 20], np.uint16))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     back, metres_per_unit = read_las(write_las(cloud, Path(tmp) / "two.las", classification=np.array([2, 6])))
    >>> back.world[1].tolist(), back.intensity.tolist(), back.classification.tolist(), metres_per_unit
    ([500001.5, 5400002.0, 103.0], [10, 20], [2, 6], 1.0)
    """
    import laspy

    try:
        las = laspy.read(str(path))
    except laspy.errors.LaspyException as exc:
        raise PointCloudError(f"{path}: not a readable LAS/LAZ file: {exc}") from None
    header = las.header
    if header.point_count != len(las.points):
        raise PointCloudError(f"{path}: truncated: the header announces {header.point_count} points, "
                              f"the file holds {len(las.points)}")
    # integer coordinates are X * scale + offset. A header may hold offsets of 0 with coordinates in the
    # millions (Lambert-93, UTM): move a round part of them into the offset, so that the local numbers
    # stay small and float32 work on them stays precise
    offset = np.asarray(header.offsets, dtype=np.float64)
    scale = np.asarray(header.scales, dtype=np.float64)
    # straight from the record array into one (n, 3) array: no per-axis temporaries
    records = las.points.array
    xyz = np.empty((len(records), 3), dtype=np.float64)
    for k, name in enumerate("XYZ"):
        np.multiply(records[name], scale[k], out=xyz[:, k])
    if len(xyz) and np.abs(xyz).max() > LOCAL_LIMIT:
        shift = np.floor(xyz.min(axis=0))
        xyz -= shift
        offset = offset + shift
    dims = set(las.point_format.dimension_names)
    rgb = np.c_[las.red, las.green, las.blue].astype(np.uint16) if {"red", "green", "blue"} <= dims else None
    nir = np.asarray(las.nir, np.uint16) if "nir" in dims else None
    returns = number = None
    if {"return_number", "number_of_returns"} <= dims:
        returns = np.asarray(las.return_number, np.uint8)
        number = np.asarray(las.number_of_returns, np.uint8)
    extra_names = set(las.point_format.extra_dimension_names)
    normals = None
    if {"normal_x", "normal_y", "normal_z"} <= extra_names:
        normals = np.c_[las["normal_x"], las["normal_y"], las["normal_z"]].astype(np.float32)
    instance = np.asarray(las["instance"], np.uint32) if "instance" in extra_names else None
    origins, processing = _sss_records(header, offset)
    # point_source_id means a scanner only in the files that name the scanners
    scanner_index = None if origins is None else np.asarray(las.point_source_id, np.uint16)
    extra = {}
    for name in extra_names - {"normal_x", "normal_y", "normal_z", "instance"}:
        extra[name] = np.asarray(las[name])
    wkt = None
    try:
        crs = header.parse_crs()
        wkt = crs.to_wkt() if crs is not None else None
    except Exception:
        pass
    cloud = PointCloud(xyz, offset=offset, intensity=np.asarray(las.intensity, np.uint16),
                       rgb=rgb, classification=np.asarray(las.classification, np.uint8), instance=instance,
                       scanner_index=scanner_index, scanner_origins=origins, normals=normals,
                       return_number=returns, number_of_returns=number, nir=nir, extra=extra,
                       crs_wkt=wkt, processing=processing)
    return cloud, _las_unit_factor(header)


# the finest scale written (m), and the coarsest a writer may fall back to for a very wide cloud
FINEST_SCALE = 0.001
COARSEST_SCALE = 1.0


def frame_for(world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The LAS offset and scale for points at ``world``: whole metres at the smallest coordinate, and
    per axis the finest power-of-ten scale from 1 mm at which the extent fits LAS's 32-bit integers.

    Whatever offset the cloud came with (a source header may hold 0 with coordinates in the millions),
    the integers then stay small.

    Examples
    --------
    >>> offset, scale = frame_for(np.array([[770550.25, 6277550.5, 60.0], [770600.0, 6277600.0, 79.0]]))
    >>> offset.tolist(), scale.tolist()
    ([770550.0, 6277550.0, 60.0], [0.001, 0.001, 0.001])
    >>> frame_for(np.array([[0.0, 0, 0], [5e6, 1.0, 1.0]]))[1].tolist()
    [0.01, 0.001, 0.001]
    """
    world = np.asarray(world, dtype=np.float64).reshape(-1, 3)
    if len(world) == 0:
        return np.zeros(3), np.full(3, FINEST_SCALE)
    offset = np.floor(world.min(axis=0))
    span = world.max(axis=0) - offset
    scale = np.full(3, FINEST_SCALE)
    for k in range(3):
        while span[k] / scale[k] >= 2 ** 31 - 1:
            if scale[k] >= COARSEST_SCALE:
                raise PointCloudError(f"the cloud spans {span[k]:,.0f} m on axis {'xyz'[k]}, beyond what LAS's "
                                      f"32-bit integers hold at {COARSEST_SCALE} m")
            scale[k] *= 10
    return offset, scale


def _header(cloud: PointCloud, processing: dict | None, offset: np.ndarray, scale: np.ndarray):
    """A LAS 1.4 header for ``cloud`` at ``offset`` and ``scale``, its extra dimensions and our VLRs."""
    import laspy

    fmt = 8 if cloud.nir is not None else 7 if cloud.rgb is not None else 6
    header = laspy.LasHeader(point_format=fmt, version="1.4")
    header.offsets = offset
    header.scales = scale
    extras = []
    if cloud.normals is not None:
        extras += [laspy.ExtraBytesParams(name=f"normal_{a}", type=np.float32) for a in "xyz"]
    if cloud.instance is not None:
        extras.append(laspy.ExtraBytesParams(name="instance", type=np.uint32))
    for name, v in cloud.extra.items():
        extras.append(laspy.ExtraBytesParams(name=name, type=np.asarray(v).dtype))
    if extras:
        header.add_extra_dims(extras)
    if cloud.scanner_origins is not None:
        meta = {"scanner_origins": (cloud.scanner_origins + cloud.offset).tolist()}
        header.vlrs.append(laspy.VLR(user_id=SSS_VLR_USER, record_id=SSS_VLR_RECORD,
                                     description="SSS scanner origins", record_data=json.dumps(meta).encode()))
    if processing is not None:
        header.vlrs.append(laspy.VLR(user_id=SSS_VLR_USER, record_id=SSS_VLR_PROCESSING,
                                     description="SSS processing record",
                                     record_data=json.dumps(processing).encode()))
    return header


def write_las(cloud: PointCloud, path: str | os.PathLike, *, classification: np.ndarray | None = None,
              processing: dict | None = None) -> Path:
    """Write LAS 1.4 or LAZ (by extension), with normals and instance ids as extra dimensions.

    Coordinates are stored at 1 mm resolution relative to the cloud's offset.
    Where that does not fit LAS's 32-bit integers (a cloud whose offset is 0
    and whose coordinates are in the millions), the file takes the offset and
    scale of :func:`frame_for` instead: whole metres at the smallest
    coordinate, and 1 mm unless an axis is wider than 2,000 km.
    Scanner origins go to a VLR (user id "SSS") and the scanner index to
    ``point_source_id``, so that reading the file back restores them. The
    file is written beside its final name and renamed, so that a reader never
    sees half a file.

    Parameters
    ----------
    cloud : PointCloud
        The points; every attribute it holds is written (``extra`` arrays as
        extra dimensions of their dtype).
    path : str or path-like
        A .las or .laz file; its folder is made if missing.
    classification : (n,) array, optional
        ASPRS codes written instead of ``cloud.classification``.
    processing : dict, optional
        The parameters and statistics of the stage that made the file, saved
        as JSON in a second SSS VLR (``read_cloud(...).processing``).

    Returns
    -------
    path : Path
        The file written.

    Examples
    --------
    >>> import tempfile
    >>> cloud = PointCloud(np.array([[0.0, 0, 0], [0.5, 0, 0]]), scanner_origins=np.zeros((1, 3)),
    ...                    scanner_index=np.zeros(2, np.uint16), instance=np.array([3, 4], np.uint32))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_las(cloud, Path(tmp) / "two.laz", classification=np.array([2, 6]))
    ...     back, metres_per_unit = read_las(path)
    >>> back.classification.tolist(), back.instance.tolist(), back.scanner_origins.tolist(), metres_per_unit
    ([2, 6], [3, 4], [[0.0, 0.0, 0.0]], 1.0)
    """
    import laspy

    path = Path(path)
    world = cloud.world
    if not np.isfinite(world).all():
        raise PointCloudError(f"{path}: cannot write NaN or infinite coordinates")
    offset, scale = cloud.offset, np.full(3, FINEST_SCALE)
    if len(world) and np.abs(cloud.xyz).max() / FINEST_SCALE >= 2 ** 31 - 1:
        try:
            offset, scale = frame_for(world)
        except PointCloudError as exc:
            raise PointCloudError(f"{path}: {exc}") from None
    las = laspy.LasData(_header(cloud, processing, offset, scale))
    # from the cloud's own offset to the file's, in float64 on numbers near the data
    local = cloud.xyz + (cloud.offset - offset)
    las.X = np.round(local[:, 0] / scale[0]).astype(np.int32)
    las.Y = np.round(local[:, 1] / scale[1]).astype(np.int32)
    las.Z = np.round(local[:, 2] / scale[2]).astype(np.int32)
    cls = classification if classification is not None else cloud.classification
    if cls is not None:
        las.classification = np.asarray(cls, np.uint8)
    if cloud.intensity is not None:
        las.intensity = cloud.intensity
    if cloud.rgb is not None:
        las.red, las.green, las.blue = cloud.rgb[:, 0], cloud.rgb[:, 1], cloud.rgb[:, 2]
    if cloud.nir is not None:
        las.nir = cloud.nir
    if cloud.return_number is not None and cloud.number_of_returns is not None:
        las.return_number = cloud.return_number
        las.number_of_returns = cloud.number_of_returns
    if cloud.scanner_index is not None:
        las.point_source_id = cloud.scanner_index
    if cloud.normals is not None:
        for k, a in enumerate("xyz"):
            las[f"normal_{a}"] = cloud.normals[:, k]
    if cloud.instance is not None:
        las["instance"] = cloud.instance
    for name, v in cloud.extra.items():
        las[name] = v
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part" + path.suffix)
    las.write(str(tmp))
    tmp.replace(path)
    return path
