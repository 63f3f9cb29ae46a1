"""The ground step of area classification: the paper's seed plane, ground growth, and a lowest-surface filter.

- :func:`ground_seed`: the paper's seed, a RANSAC plane on the most populous
  group of upward normals, and the points within A of it whose normals agree.
- :func:`grow_ground`: grows the ground from the seed over smooth surfaces
  (our extension for hills and rubble, where one plane fails).
- :func:`surface_ground`: the ground as the lowest smooth surface, found by a
  progressive morphological opening of the minimum-elevation grid with a slope
  limit (the idea of Pingel et al. 2013, SMRF), for airborne scans and steep
  built-up slopes, where normals alone do not tell a roof from a hillside.
"""

from .growth import connected_to, grow_ground
from .seed import ground_seed
from .surface import _disk as _disk  # the tests compare open_disk with a brute-force opening over it
from .surface import open_disk, surface_ground

__all__ = ["connected_to", "ground_seed", "grow_ground", "open_disk", "surface_ground"]
