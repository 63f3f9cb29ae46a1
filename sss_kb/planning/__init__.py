"""Mission reasoning for ground robots: traversability by label and by robot, and paths across it.

:mod:`extractors.terrain` gives the terrain grid, :mod:`.traversability` what a robot can cross,
:mod:`.planners` the two planners, and :mod:`.plan` puts them together in site coordinates.
"""

from .plan import PlannedPath, no_path_feature, plan_on_site, plan_path, robot_limits, site_terrain
from .planners import NoPath, diffusion_path, path_length, shortest_path
from .traversability import RobotLimits, traversable

__all__ = ["NoPath", "PlannedPath", "RobotLimits", "diffusion_path", "no_path_feature", "path_length",
           "plan_on_site", "plan_path", "robot_limits", "shortest_path", "site_terrain", "traversable"]
