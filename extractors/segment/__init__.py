"""Segmentation: a classified cloud cut into objects by seed growth, then pieces made into objects.

- :mod:`.grow`: the paper's seed growth over voxels (union-find), :func:`point_components`, :func:`voxelise`;
- :mod:`.measure`: boxes, moments and oriented boxes of pieces and segments;
- :mod:`.merge`: pieces of one object brought together, fragments attached;
- :mod:`.walls`: wall pieces joined across openings and hidden gaps;
- :mod:`.heaps`: rubble and crowns settled on one class, poles standing in rubble;
- :mod:`.shapes`: the shape check (pillars, blocks, lines);
- :mod:`.stage`: :func:`segment`, the stage that runs them in order.
"""

from ..params import SegmentParams
from .grow import Voxels, point_components, voxelise
from .stage import Segments, segment

__all__ = ["SegmentParams", "Segments", "Voxels", "point_components", "segment", "voxelise"]
