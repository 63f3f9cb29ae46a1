"""Reading and writing point clouds: LAS/LAZ, PLY, PCD, XYZ/PTS text and E57.

Every reader returns a :class:`~extractors.pointcloud.PointCloud` in metres
with world = offset + local coordinates, and refuses bad input with a
:class:`~extractors.pointcloud.PointCloudError` that names the file and the
problem (truncated or corrupt file, NaN or infinite coordinates, an empty
cloud, an unknown format or unit).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .pointcloud import PointCloud, PointCloudError

UNITS = {"m": 1.0, "metre": 1.0, "meter": 1.0, "ft": 0.3048, "foot": 0.3048, "feet": 0.3048,
         "us-ft": 1200.0 / 3937.0, "us_survey_foot": 1200.0 / 3937.0, "cm": 0.01, "mm": 0.001}
FORMATS = {".las": "las", ".laz": "las", ".ply": "ply", ".pcd": "pcd", ".xyz": "xyz", ".txt": "xyz",
           ".pts": "pts", ".e57": "e57"}
SSS_VLR_USER = "SSS"          # our LAS VLRs: scanner origins (1), processing record (2)
SSS_VLR_RECORD = 1
SSS_VLR_PROCESSING = 2


def unit_factor(units: str | float | None) -> float | None:
    """Metres per unit for ``--units`` (m, ft, us-ft, cm, mm, or a number)."""
    if units is None:
        return None
    if isinstance(units, (int, float)):
        if not units > 0:
            raise PointCloudError(f"unit factor must be positive, got {units}")
        return float(units)
    try:
        return UNITS[units.strip().lower()]
    except KeyError:
        try:
            return unit_factor(float(units))
        except ValueError:
            raise PointCloudError(f"unknown unit {units!r}; use one of {', '.join(sorted(UNITS))} "
                                  "or metres per unit as a number") from None


def detect_format(path: str | os.PathLike, fmt: str | None = None) -> str:
    if fmt:
        fmt = fmt.lower().lstrip(".")
        if fmt in FORMATS.values():
            return fmt
        if "." + fmt in FORMATS:
            return FORMATS["." + fmt]
        known = ", ".join(sorted(set(FORMATS.values())))
        raise PointCloudError(f"unknown point cloud format {fmt!r}; use one of {known}")
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise PointCloudError(f"{path}: unknown point cloud format {suffix or '(no extension)'!r}; "
                              f"known: {', '.join(sorted(FORMATS))}")
    return FORMATS[suffix]


def read_cloud(path: str | os.PathLike, *, units: str | float | None = None, fmt: str | None = None) -> PointCloud:
    """Read any supported file into a validated PointCloud in metres.

    ``units`` overrides the file's own linear unit (LAS CRS); other formats
    carry none and are taken as metres unless ``units`` says otherwise.
    """
    path = Path(path)
    if not path.is_file():
        raise PointCloudError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise PointCloudError(f"{path}: the file is empty")
    kind = detect_format(path, fmt)
    reader = {"las": _read_las, "ply": _read_ply, "pcd": _read_pcd, "xyz": _read_text, "pts": _read_text,
              "e57": _read_e57}[kind]
    try:
        cloud, file_factor = reader(path)
    except (PointCloudError, MemoryError):
        raise
    except Exception as exc:  # the libraries raise many types for a damaged file
        raise PointCloudError(f"{path}: cannot read as {kind.upper()}: {type(exc).__name__}: {exc}") from None
    factor = unit_factor(units) if units is not None else file_factor
    if factor != 1.0:
        cloud.xyz *= factor
        cloud.offset = cloud.offset * factor
        if cloud.scanner_origins is not None:
            cloud.scanner_origins = cloud.scanner_origins * factor
    cloud.source = str(path)
    cloud.unit_factor = factor
    return cloud.validate()


def _split_offset(world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Local float64 coordinates and a round offset near the cloud's minimum."""
    finite = world[np.isfinite(world).all(axis=1)]
    offset = np.floor(finite.min(axis=0)) if len(finite) else np.zeros(3)
    return world - offset, offset


# ---------------------------------------------------------------------------
# LAS / LAZ
# ---------------------------------------------------------------------------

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


def _read_las(path: Path):
    import laspy

    try:
        las = laspy.read(str(path))
    except laspy.errors.LaspyException as exc:
        raise PointCloudError(f"{path}: not a readable LAS/LAZ file: {exc}") from None
    header = las.header
    if header.point_count != len(las.points):
        raise PointCloudError(f"{path}: truncated: the header announces {header.point_count} points, "
                              f"the file holds {len(las.points)}")
    # integer coordinates are X * scale + offset: keep the file's offset, work in local units
    offset = np.asarray(header.offsets, dtype=np.float64)
    scale = np.asarray(header.scales, dtype=np.float64)
    # straight from the record array into one (n, 3) array: no per-axis temporaries
    records = las.points.array
    xyz = np.empty((len(records), 3), dtype=np.float64)
    for k, name in enumerate("XYZ"):
        np.multiply(records[name], scale[k], out=xyz[:, k])
    dims = set(las.point_format.dimension_names)
    rgb = np.c_[las.red, las.green, las.blue].astype(np.uint16) if {"red", "green", "blue"} <= dims else None
    extra_names = set(las.point_format.extra_dimension_names)
    normals = None
    if {"normal_x", "normal_y", "normal_z"} <= extra_names:
        normals = np.c_[las["normal_x"], las["normal_y"], las["normal_z"]].astype(np.float32)
    instance = np.asarray(las["instance"], np.uint32) if "instance" in extra_names else None
    scanner_index = np.asarray(las.point_source_id, np.uint16)
    origins = None
    processing = None
    for vlr in header.vlrs:
        if vlr.user_id == SSS_VLR_USER and vlr.record_id == SSS_VLR_RECORD:
            meta = json.loads(bytes(vlr.record_data).decode("utf-8"))
            origins = np.asarray(meta["scanner_origins"], np.float64).reshape(-1, 3) - offset
        if vlr.user_id == SSS_VLR_USER and vlr.record_id == SSS_VLR_PROCESSING:
            processing = json.loads(bytes(vlr.record_data).decode("utf-8"))
    if origins is None:
        scanner_index = None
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
                       scanner_index=scanner_index, scanner_origins=origins, normals=normals, extra=extra,
                       crs_wkt=wkt, processing=processing)
    return cloud, _las_unit_factor(header)


def write_las(cloud: PointCloud, path: str | os.PathLike, *, classification: np.ndarray | None = None,
              processing: dict | None = None) -> Path:
    """Write LAS or LAZ (by extension): ASPRS classes, normals and instance ids as extra dimensions.

    Coordinates are stored at 1 mm resolution relative to the cloud's offset.
    Scanner origins go to a VLR (user id "SSS") and the scanner index to
    ``point_source_id``, so that reading the file back restores them.
    ``processing`` (parameters and statistics of the stage that made the
    file) is saved as JSON in a second SSS VLR.
    """
    import laspy

    path = Path(path)
    fmt = 7 if cloud.rgb is not None else 6
    header = laspy.LasHeader(point_format=fmt, version="1.4")
    header.offsets = cloud.offset
    header.scales = np.array([0.001, 0.001, 0.001])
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
    las = laspy.LasData(header)
    local = cloud.xyz
    if np.abs(local).max(initial=0) / 0.001 >= 2 ** 31:
        raise PointCloudError(f"{path}: local coordinates exceed the LAS integer range at 1 mm; reduce the extent")
    las.X = np.round(local[:, 0] / 0.001).astype(np.int32)
    las.Y = np.round(local[:, 1] / 0.001).astype(np.int32)
    las.Z = np.round(local[:, 2] / 0.001).astype(np.int32)
    cls = classification if classification is not None else cloud.classification
    if cls is not None:
        las.classification = np.asarray(cls, np.uint8)
    if cloud.intensity is not None:
        las.intensity = cloud.intensity
    if cloud.rgb is not None:
        las.red, las.green, las.blue = cloud.rgb[:, 0], cloud.rgb[:, 1], cloud.rgb[:, 2]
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


# ---------------------------------------------------------------------------
# PLY
# ---------------------------------------------------------------------------

def _read_ply(path: Path):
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
        xyz, offset = _split_offset(world)
    get = lambda *ks: np.c_[tuple(v[k] for k in ks)] if set(ks) <= names else None  # noqa: E731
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
    """Write binary little-endian PLY; local float64 coordinates with the offset in a comment."""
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


# ---------------------------------------------------------------------------
# PCD
# ---------------------------------------------------------------------------

def _read_pcd(path: Path):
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
    xyz, offset = _split_offset(world)
    inten = col["intensity"].astype(np.uint16) if "intensity" in col else None
    normals = np.c_[col["normal_x"], col["normal_y"], col["normal_z"]].astype(np.float32) \
        if {"normal_x", "normal_y", "normal_z"} <= set(col) else None
    vp = np.asarray(pcd.metadata.viewpoint[:3], np.float64)
    origins = None if not vp.any() else (vp - offset).reshape(1, 3)
    cloud = PointCloud(xyz, offset=offset, intensity=inten, normals=normals, scanner_origins=origins,
                       scanner_index=None if origins is None else np.zeros(len(xyz), np.uint16))
    return cloud, 1.0


# ---------------------------------------------------------------------------
# XYZ / PTS text
# ---------------------------------------------------------------------------

def _read_text(path: Path):
    """XYZ (x y z [i] [r g b]) or PTS (a count line, then x y z i r g b). Commas or spaces."""
    text = path.read_text(encoding="utf-8", errors="strict")
    lines = text.splitlines()
    body_start = 0
    announced = None
    first = lines[0].strip() if lines else ""
    if path.suffix.lower() == ".pts" or (first.isdigit() and len(lines) > 1 and len(lines[1].split()) >= 3):
        if not first.isdigit():
            raise PointCloudError(f"{path}:1: a PTS file starts with the point count, found {first[:40]!r}")
        announced = int(first)
        body_start = 1
    rows = [ln.replace(",", " ").split() for ln in lines[body_start:] if ln.strip() and not ln.lstrip().startswith("#")]
    if not rows:
        raise PointCloudError(f"{path}: the cloud is empty")
    ncol = len(rows[0])
    if ncol < 3:
        raise PointCloudError(f"{path}:{body_start + 1}: need at least x y z, found {ncol} column(s)")
    for k, r in enumerate(rows):
        if len(r) != ncol:
            raise PointCloudError(f"{path}: line {body_start + k + 1} has {len(r)} columns, the first point has {ncol} "
                                  "(truncated or malformed file)")
    try:
        data = np.array(rows, dtype=np.float64)
    except ValueError as exc:
        raise PointCloudError(f"{path}: non-numeric value in the point data: {exc}") from None
    if announced is not None and announced != len(data):
        raise PointCloudError(f"{path}: truncated: the header announces {announced} points, the file holds {len(data)}")
    xyz, offset = _split_offset(data[:, :3])
    inten = rgb = None
    if ncol in (4, 7):
        inten = data[:, 3]
        if announced is not None:   # PTS intensity is -2048..2047
            inten = inten + 2048
        inten = np.clip(inten, 0, 65535).astype(np.uint16)
    if ncol in (6, 7):
        rgb = np.clip(data[:, ncol - 3:ncol], 0, 65535).astype(np.uint16)
    return PointCloud(xyz, offset=offset, intensity=inten, rgb=rgb), 1.0


# ---------------------------------------------------------------------------
# E57
# ---------------------------------------------------------------------------

def _read_e57(path: Path):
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
    xyz, offset = _split_offset(world)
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
    """Write one E57 scan per scanner (with its origin as the scan pose); used by tests and exports."""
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


def write_cloud(cloud: PointCloud, path: str | os.PathLike, *, processing: dict | None = None, **kw) -> Path:
    """Write by extension: .las/.laz or .ply.

    ``processing`` (the record of the stage that made the cloud) is kept in
    a LAS VLR; a PLY file has no place for it, so it is left out there.
    """
    kind = detect_format(path)
    if kind == "las":
        return write_las(cloud, path, processing=processing, **kw)
    if kind == "ply":
        return write_ply(cloud, path, **kw)
    raise PointCloudError(f"{path}: writing {kind.upper()} is not supported; write .las, .laz or .ply")
