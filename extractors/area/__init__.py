"""Area classification: every point becomes ground, building, vegetation or other.

The paper's phases, on a 2D grid (B x B columns) or a 3D grid (B x B x H cells):

1. **Ground seed** (:func:`extractors.ground.ground_seed`): normals are
   grouped in a direction histogram; on the most populous group of upward
   normals a RANSAC plane is searched; the points within A of the plane whose
   normals agree with it (within E) are the seed. Unlike the paper, the plane
   chosen is the best supported one with (almost) nothing below it, not the
   one with the most inliers: in an airborne scan of a dense town roofs
   outnumber the ground.
2. **Ground growth** (our extension, :func:`extractors.ground.grow_ground`;
   a single plane fails on hills and rubble): the ground grows from the seed
   over voxels of upward-facing points whose mean normals differ by less than
   E and whose centroids lie within ``ground_step`` of each other's tangent
   plane. Walls, kerbs and rubble edges stop it. ``ground_method="plane"``
   gives the paper's single plane, and ``"surface"`` the lowest smooth surface
   (see :mod:`extractors.ground`), for airborne scans of steep built-up slopes.
3. **Direction histograms** per grid cell (:mod:`.directions`, :mod:`.cells`):
   building when a dominating or major group exists (on the 2D grid, with a
   RANSAC plane that agrees with it), vegetation when there are more than D
   groups, else other.
4. **Ground extension** (:mod:`.extension`): a building cell next to a ground
   cell becomes ground where its normals differ from the neighbouring
   ground's by less than E.
5. **Correction** (:mod:`.correction`): an orphan cell (building, vegetation
   or other with no neighbour of its class) takes the majority class of its
   neighbours; an "other" cell does the same when one class holds most of its
   neighbours. Cells with too few points to be checked take the majority
   class of their checked neighbours, and "other" when they have none.

Normals must be unit vectors; they are used up to sign for ground (a normal
pointing down is flipped) and as given for the direction groups.
:func:`classify_area` (in :mod:`.stage`) runs the phases.
"""

from ..params import AreaParams
from .cells import _cell_index as _cell_index  # the tests check the cell index on its own
from .directions import Directions, bin_normals, bin_normals_both, direction_bins
from .stage import AreaResult, classify_area, dim_points

__all__ = ["AreaParams", "AreaResult", "Directions", "bin_normals", "bin_normals_both", "classify_area", "dim_points",
           "direction_bins"]
