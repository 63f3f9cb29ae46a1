"""A synthetic disaster scene with ground truth, scanned the way a terrestrial laser scanner scans it.

:mod:`~extractors.synthetic.scene` builds the scene (terrain, buildings and
rubble, vegetation, vehicles, poles, a cable) as a labelled triangle mesh;
:mod:`~extractors.synthetic.scanner` ray-casts it from scanner positions;
:mod:`~extractors.synthetic.surface` samples its surfaces uniformly instead.
"""

from .scanner import ScannerModel, SyntheticScan, cast, scanner_positions, synthetic_scan, write_ground_truth
from .scene import WORLD_OFFSET, Scene, SceneObject, build_scene
from .surface import surface_sample
from .terrain import hill_slope_deg

__all__ = ["WORLD_OFFSET", "Scene", "SceneObject", "ScannerModel", "SyntheticScan", "build_scene", "cast",
           "hill_slope_deg", "scanner_positions", "surface_sample", "synthetic_scan", "write_ground_truth"]
