"""Which reader and writer a file needs: formats by suffix, units by name, and the two entry points.

Every reader returns a :class:`~extractors.pointcloud.PointCloud` in metres
with world = offset + local coordinates, and refuses bad input with a
:class:`~extractors.pointcloud.PointCloudError` that names the file and the
problem (truncated or corrupt file, NaN or infinite coordinates, an empty
cloud, an unknown format or unit).
"""

from __future__ import annotations

import os
from pathlib import Path

from ..pointcloud import PointCloud, PointCloudError
from .e57 import read_e57
from .las import read_las, write_las
from .pcd import read_pcd
from .ply import read_ply, write_ply
from .text import read_text

UNITS = {"m": 1.0, "metre": 1.0, "meter": 1.0, "ft": 0.3048, "foot": 0.3048, "feet": 0.3048,
         "us-ft": 1200.0 / 3937.0, "us_survey_foot": 1200.0 / 3937.0, "cm": 0.01, "mm": 0.001}
FORMATS = {".las": "las", ".laz": "las", ".ply": "ply", ".pcd": "pcd", ".xyz": "xyz", ".txt": "xyz",
           ".pts": "pts", ".e57": "e57"}
# Each reader returns the cloud in the file's units and the file's metres per unit.
READERS = {"las": read_las, "ply": read_ply, "pcd": read_pcd, "xyz": read_text, "pts": read_text, "e57": read_e57}


def unit_factor(units: str | float | None) -> float | None:
    """Metres per unit of a unit name or number, as ``--units`` takes it.

    Parameters
    ----------
    units : str, float or None
        A name of :data:`UNITS` (m, ft, us-ft, cm, mm, ...; any case), metres
        per unit as a positive number or a numeric string, or None.

    Returns
    -------
    factor : float or None
        Metres per unit; None when ``units`` is None.

    Examples
    --------
    >>> unit_factor("ft")
    0.3048
    >>> unit_factor("0.5"), unit_factor(None)
    (0.5, None)
    >>> unit_factor("furlong")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    extractors.pointcloud.PointCloudError: unknown unit 'furlong'; use one of cm, feet, foot, ft, m, ...
    """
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
    """The format name of a file: from ``fmt`` when given, else from the file's suffix.

    Parameters
    ----------
    path : str or path-like
        The file; only its suffix is looked at.
    fmt : str, optional
        A format name ("las", "ply", ...) or a suffix ("laz", ".txt") that
        overrides the suffix of ``path``.

    Returns
    -------
    name : str
        One of the values of :data:`FORMATS`: las, ply, pcd, xyz, pts or e57.

    Examples
    --------
    >>> detect_format("scan.LAZ"), detect_format("points.txt"), detect_format("cloud.bin", fmt="ply")
    ('las', 'xyz', 'ply')
    """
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

    Parameters
    ----------
    path : str or path-like
        A LAS/LAZ, PLY, PCD, XYZ/TXT, PTS or E57 file.
    units : str or float, optional
        The file's linear unit (see :func:`unit_factor`), overriding the unit
        of a LAS file's CRS; the other formats carry none and are read as
        metres unless ``units`` says otherwise.
    fmt : str, optional
        The format, when the suffix does not tell it (see :func:`detect_format`).

    Returns
    -------
    cloud : PointCloud
        Local coordinates in metres, the offset, the attributes the file
        holds, ``source`` (the path) and ``unit_factor`` (metres per file unit).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "two.xyz"
    ...     _ = path.write_text("10 20 3\\n11 22 4\\n")
    ...     cloud = read_cloud(path, units="cm")
    >>> len(cloud), cloud.unit_factor, cloud.world[1].tolist()
    (2, 0.01, [0.11, 0.22, 0.04])
    """
    path = Path(path)
    if not path.is_file():
        raise PointCloudError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise PointCloudError(f"{path}: the file is empty")
    kind = detect_format(path, fmt)
    try:
        cloud, file_factor = READERS[kind](path)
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


def write_cloud(cloud: PointCloud, path: str | os.PathLike, *, processing: dict | None = None, **kw) -> Path:
    """Write a cloud as LAS/LAZ or PLY, by the suffix of ``path``.

    Parameters
    ----------
    cloud : PointCloud
        The points and their attributes.
    path : str or path-like
        A .las, .laz or .ply file; its folder is made if missing.
    processing : dict, optional
        The record of the stage that made the cloud (its parameters and
        statistics), kept in a LAS VLR; a PLY file has no place for it.
    **kw
        Passed to :func:`write_las` or :func:`write_ply` (``classification``,
        and ``binary`` for PLY).

    Returns
    -------
    path : Path
        The file written.

    Examples
    --------
    >>> import tempfile
    >>> import numpy as np
    >>> cloud = PointCloud(np.array([[0.0, 0, 0], [1, 2, 3]]), offset=[500000.0, 5400000.0, 100.0])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_cloud(cloud, Path(tmp) / "two.las", processing={"stage": "example"})
    ...     back = read_cloud(path)
    >>> back.world[1].tolist(), back.processing
    ([500001.0, 5400002.0, 103.0], {'stage': 'example'})
    """
    kind = detect_format(path)
    if kind == "las":
        return write_las(cloud, path, processing=processing, **kw)
    if kind == "ply":
        return write_ply(cloud, path, **kw)
    raise PointCloudError(f"{path}: writing {kind.upper()} is not supported; write .las, .laz or .ply")
