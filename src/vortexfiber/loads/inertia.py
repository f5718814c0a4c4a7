"""Inertial loads of a fibre at rest in a frame rotating about the spindle axis.

A fibre that whirls steadily with angular velocity ``Omega`` about +z is at rest in the
co-rotating frame, where each lumped micro-segment mass ``m_i`` (the paper's eq. 1 mass) feels
the centrifugal force ``m_i Omega^2 (x_i, y_i, 0)``; the Coriolis force vanishes for a body at
rest in that frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vortexfiber.loads.base import LoadTerms
from vortexfiber.rod.mesh import Rod, RodState

__all__ = ["CentrifugalLoad"]


@dataclass
class CentrifugalLoad:
    """Centrifugal force on the lumped masses for a frame rotating at ``omega`` (rad/s)."""

    omega: float = 0.0
    name: str = "centrifugal"
    last_info: dict = field(default_factory=dict)

    def evaluate(
        self,
        rod: Rod,
        state: RodState,
        load_factor: float,
        tangent: bool,
        velocities: np.ndarray | None = None,
    ) -> LoadTerms:
        mass, _ = rod.lumped_inertia()
        x = state.positions
        w2 = self.omega**2
        force = np.zeros((len(x), 6))
        force[:, 0] = mass * w2 * x[:, 0]
        force[:, 1] = mass * w2 * x[:, 1]
        jac = None
        if tangent:
            jac = np.zeros((len(x), 6, 6))
            jac[:, 0, 0] = jac[:, 1, 1] = mass * w2
        return LoadTerms(force=force, node_jacobian=jac)

    def omega_derivative(self, rod: Rod, state: RodState) -> np.ndarray:
        mass, _ = rod.lumped_inertia()
        out = np.zeros((rod.n_nodes, 6))
        out[:, 0] = 2 * mass * self.omega * state.positions[:, 0]
        out[:, 1] = 2 * mass * self.omega * state.positions[:, 1]
        return out
