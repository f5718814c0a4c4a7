"""Solve status and convergence records."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

__all__ = ["IncrementRecord", "Status", "iteration_effort"]


class Status(enum.Enum):
    """Outcome of a solve."""

    CONVERGED = "converged"
    FAILED = "failed"
    MAX_INCREMENTS = "max_increments"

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


def iteration_effort(
    steps: list[tuple[int, bool]], wall_time: float
) -> dict[str, float | int | None]:
    """Effort of a solve from its ``(Newton iterations, converged)`` per step (increment,
    pseudo-time step or time step; a rejected time step counts as failed): the failed steps,
    the Newton iterations they took and their share of all iterations, and the wall time per
    Newton iteration (s; None without iterations)."""
    total = sum(it for it, _ in steps)
    wasted = sum(it for it, ok in steps if not ok)
    return {
        "newton_iterations": total,
        "failed_steps": sum(1 for _, ok in steps if not ok),
        "wasted_newton_iterations": wasted,
        "wasted_iteration_fraction": wasted / total if total else 0.0,
        "time_per_iteration_s": wall_time / total if total else None,
    }
