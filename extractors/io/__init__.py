"""Reading and writing point clouds: LAS/LAZ, PLY, PCD, XYZ/PTS text and E57, one module per format.

:func:`read_cloud` and :func:`write_cloud` pick the format by the file's
suffix (:mod:`extractors.io.registry`); every reader returns a
:class:`~extractors.pointcloud.PointCloud` in metres.
"""

from .e57 import read_e57, write_e57
from .las import SSS_VLR_PROCESSING, SSS_VLR_RECORD, SSS_VLR_USER, read_las, write_las
from .offset import split_offset
from .pcd import read_pcd
from .ply import read_ply, write_ply
from .registry import FORMATS, READERS, UNITS, detect_format, read_cloud, unit_factor, write_cloud
from .text import read_text

__all__ = ["FORMATS", "READERS", "SSS_VLR_PROCESSING", "SSS_VLR_RECORD", "SSS_VLR_USER", "UNITS", "detect_format",
           "read_cloud", "read_e57", "read_las", "read_pcd", "read_ply", "read_text", "split_offset", "unit_factor",
           "write_cloud", "write_e57", "write_las", "write_ply"]
