"""Solve status and convergence records."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

__all__ = ["IncrementRecord", "Status"]


class Status(enum.Enum):
    """Outcome of a solve.

    ``UNSTABLE``: Newton converged, but the equilibrium found is unstable (the tangent has a
    negative eigenvalue, :func:`vortexfiber.solvers.stability.tangent_stability`); a rod above
    a buckling load, for example, stays on the straight branch that it will not take.
    """

    CONVERGED = "converged"
    UNSTABLE = "unstable"
    FAILED = "failed"
    MAX_INCREMENTS = "max_increments"
    #: a time integration that ran to its end time without meeting its stop test (a dynamic
    #: scenario run that did not settle within ``solver.t_end``)
    REACHED_T_END = "reached_t_end"

    def __str__(self) -> str:
        return self.value


@dataclass
class IncrementRecord:
    """One load increment: load factor reached, Newton iterations, residual history."""

    load_factor: float
    step: float
    iterations: int
    residuals: list[float] = field(default_factory=list)
    converged: bool = False
    line_search_cuts: int = 0
