"""Evaluating an extraction: accuracy against ground truth, and figures like the paper's.

:mod:`~extractors.evaluation.accuracy` scores classes, instances and ground
filters; :mod:`~extractors.evaluation.figures` draws the space cells, the area
classes and the segments as PNG files.
"""

from .accuracy import best_iou, class_scores, ground_errors, reference_mask
from .figures import class_figure, segment_figure, space_figure, write_extraction_figures, write_figures

__all__ = ["best_iou", "class_figure", "class_scores", "ground_errors", "reference_mask", "segment_figure",
           "space_figure", "write_extraction_figures", "write_figures"]
