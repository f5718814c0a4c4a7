"""Post-processing of fibre solutions: wrapping angles, turns and lead on the spindle."""

from .wrapping import PAPER_WRAP_ANGLES_DEG, WrapMetrics, wrap_metrics

__all__ = ["PAPER_WRAP_ANGLES_DEG", "WrapMetrics", "wrap_metrics"]
