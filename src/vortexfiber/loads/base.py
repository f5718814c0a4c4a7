"""The interface through which configuration-dependent loads enter the rod equations.

A load is a pure function of the rod state: state in, generalised external force and its
derivative out. The paper lumps every external force "to the nodes" (sec. 2.2, eq. 4); here a
load returns nodal forces and moments ``(n, 6)`` and their Jacobian with respect to the nodal
DOFs (translations and spatial rotation increments, the same update the Newton solver uses),
either per node ``(n, 6, 6)`` or per element ``(ne, 12, 12)`` for loads integrated along
elements. The solver subtracts them: residual = internal - external.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from vortexfiber.rod.mesh import Rod, RodState

__all__ = ["Load", "LoadTerms"]


@dataclass(frozen=True)
class LoadTerms:
    """External generalised forces of one load and their derivative.

    force : (n, 6) nodal forces (N) and moments (N m), spatial components.
    node_jacobian : optional (n, 6, 6), d force_i / d dof_i.
    element_jacobian : optional (ne, 12, 12), d force_{a,b} / d dof_{a,b} of each element.
    node_damping, element_damping : optional, the same layouts for the derivative with respect
        to the nodal translational velocities (only the translational columns are non-zero):
        velocity-dependent loads (drag on a moving fibre, friction) in dynamics.
    info : free-form diagnostics (for example the largest contact penetration).
    """

    force: np.ndarray
    node_jacobian: np.ndarray | None = None
    element_jacobian: np.ndarray | None = None
    info: dict | None = None
    node_damping: np.ndarray | None = None
    element_damping: np.ndarray | None = None


@runtime_checkable
class Load(Protocol):
    """A configuration-dependent load.

    ``evaluate(rod, state, load_factor, tangent, velocities)`` returns :class:`LoadTerms`;
    ``load_factor`` in [0, 1] is the stepwise-loading parameter (a load decides whether it
    scales with it: drag does, a wall does not), ``velocities`` the nodal translational
    velocities (n, 3) in m/s or None in statics. With ``tangent=False`` the Jacobians may be
    omitted.
    """

    name: str

    def evaluate(
        self,
        rod: Rod,
        state: RodState,
        load_factor: float,
        tangent: bool,
        velocities: np.ndarray | None = None,
    ) -> LoadTerms: ...
