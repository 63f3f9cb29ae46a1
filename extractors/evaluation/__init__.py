"""Evaluating an extraction: accuracy against ground truth, and figures like the paper's.

:mod:`~extractors.evaluation.accuracy` scores classes, instances, ground
filters and damage estimates; :mod:`~extractors.evaluation.figures` draws the space cells, the area
classes and the segments as PNG files.
"""

from .accuracy import STATE_OF_LEVEL, best_iou, class_scores, damage_confusion, ground_errors, reference_mask
from .figures import class_figure, segment_figure, space_figure, write_extraction_figures, write_figures

__all__ = ["STATE_OF_LEVEL", "best_iou", "class_figure", "class_scores", "damage_confusion", "ground_errors",
           "reference_mask", "segment_figure", "space_figure", "write_extraction_figures", "write_figures"]
