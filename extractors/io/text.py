"""XYZ and PTS text: one point per line, comma or space separated."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..pointcloud import PointCloud, PointCloudError
from .offset import split_offset


def read_text(path: Path) -> tuple[PointCloud, float]:
    """The XYZ and PTS reader behind :func:`~extractors.io.read_cloud`: the cloud (text carries no unit), 1.0.

    XYZ is ``x y z [i] [r g b]`` per line, or ``x y z label`` (a fourth column
    that :func:`is_label_column` calls labels goes to ``cloud.extra["label"]``,
    never to the coordinates or the intensity); PTS is a line with the point
    count, then ``x y z i r g b`` per line. Columns are split by commas or
    spaces; lines starting with ``#`` are comments. A PTS intensity
    (-2048..2047) is moved up by 2048.

    Parameters
    ----------
    path : Path
        The .xyz, .txt or .pts file; a .pts suffix, or a first line that is a
        number followed by point lines, means PTS.

    Returns
    -------
    cloud : PointCloud
        Local coordinates and a round offset, with the intensity (4 or 7
        columns) and colours (6 or 7 columns) the file holds.
    metres_per_unit : float
        1.0: the coordinates are taken as metres.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "two.pts"
    ...     _ = path.write_text("2\\n500000.5 5400000 100 -48 255 0 0\\n500001 5400001 101 952 0 255 0\\n")
    ...     cloud, metres_per_unit = read_text(path)
    >>> cloud.offset.tolist(), cloud.xyz.tolist(), metres_per_unit
    ([500000.0, 5400000.0, 100.0], [[0.5, 0.0, 0.0], [1.0, 1.0, 1.0]], 1.0)
    >>> cloud.intensity.tolist(), cloud.rgb.tolist()
    ([2000, 3000], [[255, 0, 0], [0, 255, 0]])
    """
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
    xyz, offset = split_offset(data[:, :3])
    inten = rgb = None
    extra = {}
    if ncol == 4 and announced is None and is_label_column(data[:, 3]):
        extra["label"] = data[:, 3].astype(np.int32)
    elif ncol in (4, 7):
        inten = data[:, 3]
        if announced is not None:   # PTS intensity is -2048..2047
            inten = inten + 2048
        inten = np.clip(inten, 0, 65535).astype(np.uint16)
    if ncol in (6, 7):
        rgb = np.clip(data[:, ncol - 3:ncol], 0, 65535).astype(np.uint16)
    return PointCloud(xyz, offset=offset, intensity=inten, rgb=rgb, extra=extra), 1.0


# a label column: whole numbers, this few distinct values, over at least this many points
LABEL_MAX_VALUES = 16
LABEL_MIN_POINTS = 100


def is_label_column(values: np.ndarray) -> bool:
    """Whether an XYZ file's fourth column holds labels rather than intensities: whole numbers with at
    most 16 distinct values over at least 100 points (the ISPRS filter test's 0 and 1, or class codes).
    A scanner's intensities take many more values over so many points.

    Examples
    --------
    >>> is_label_column(np.tile([0.0, 1.0], 60)), is_label_column(np.arange(120.0)), is_label_column(np.zeros(5))
    (True, False, False)
    """
    v = np.asarray(values, dtype=np.float64)
    if len(v) < LABEL_MIN_POINTS or not np.isfinite(v).all() or (v != np.round(v)).any():
        return False
    return len(np.unique(v)) <= LABEL_MAX_VALUES
