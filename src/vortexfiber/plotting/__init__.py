"""Figures of fibre solutions (matplotlib imported lazily, no pyplot state)."""

from .trajectory import COLOR_BY, outer_envelope, plot_trajectory

__all__ = ["COLOR_BY", "outer_envelope", "plot_trajectory"]
