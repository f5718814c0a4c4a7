"""The assembled problem: a rod, its constraints and its loads. No solve logic lives here.

The residual is ``r(q, lambda) = f_int(q) - f_ext(q, lambda)`` over the 6 DOFs of every node
(the paper's eq. 4 summed over micro-segments and elements); ``tangent`` is its exact derivative
along the multiplicative update used by the solvers.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from vortexfiber.errors import InputError, ModelError
from vortexfiber.loads.base import Load, LoadTerms
from vortexfiber.rod.assembly import (
    ROWS,
    add_element_blocks,
    add_node_blocks,
    apply_dirichlet,
    assemble_internal,
    internal_energy,
)
from vortexfiber.rod.mesh import Rod, RodState
from vortexfiber.rod.rotations import quat_exp, quat_mul

__all__ = ["DOF_NAMES", "Model"]

DOF_NAMES = ("x", "y", "z", "rx", "ry", "rz")


def _vec3(name: str, value: object) -> np.ndarray:
    try:
        v = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a 3-vector of numbers, got {value!r}") from None
    if v.shape != (3,):
        raise InputError(f"{name} must be a 3-vector, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"{name} contains NaN or infinity: {v.tolist()}")
    return v


class Model:
    """A rod with constraints and loads, ready for :func:`vortexfiber.solve_static`.

    Node indices may be negative (``-1`` is the last node). Forces are in N, moments in N m,
    displacements in m, rotations as rotation vectors in rad, all in the fixed global frame.
    Dead loads and prescribed values are scaled by the load factor during stepwise loading.
    """

    def __init__(self, rod: Rod) -> None:
        if not isinstance(rod, Rod):
            raise InputError("Model(rod): rod must be a vortexfiber.Rod")
        self.rod = rod
        n = rod.n_nodes
        self.fixed = np.zeros((n, 6), dtype=bool)
        self.prescribed_displacement = np.zeros((n, 3))
        self.prescribed_rotation = np.zeros((n, 3))
        self.dead = np.zeros((n, 6))
        self.loads: list[Load] = []
        self._ab: np.ndarray | None = None

    # ------------------------------------------------------------------ constraints
    def _node(self, node: int) -> int:
        n = self.rod.n_nodes
        if not isinstance(node, int | np.integer) or not -n <= int(node) < n:
            raise InputError(f"node index {node!r} out of range for a rod with {n} nodes")
        return int(node) % n

    def fix(self, node: int, dofs: str | Iterable[str] = "all") -> Model:
        """Fix DOFs of a node: ``"all"``, ``"translations"``, ``"rotations"`` or names from
        ``x, y, z, rx, ry, rz``. Fixing single rotation components holds the spatial rotation
        increment about that axis at zero (exact for planar problems)."""
        i = self._node(node)
        if isinstance(dofs, str):
            key = dofs.lower()
            groups = {"all": DOF_NAMES, "translations": DOF_NAMES[:3], "rotations": DOF_NAMES[3:]}
            names: Sequence[str] = groups.get(key, tuple(key.replace(",", " ").split()))
        else:
            names = tuple(dofs)
        for name in names:
            if name not in DOF_NAMES:
                raise InputError(
                    f"unknown DOF {name!r}; allowed: {', '.join(DOF_NAMES)}, 'all', "
                    "'translations', 'rotations'"
                )
            self.fixed[i, DOF_NAMES.index(name)] = True
        self._ab = None
        return self

    def clamp(self, node: int) -> Model:
        """Clamp a node: all six DOFs fixed."""
        return self.fix(node, "all")

    def pin(self, node: int) -> Model:
        """Pin a node: translations fixed, rotations free."""
        return self.fix(node, "translations")

    def prescribe(
        self,
        node: int,
        *,
        displacement: object | None = None,
        rotation: object | None = None,
    ) -> Model:
        """Prescribe the displacement (m) and/or rotation vector (rad) of a node at load
        factor 1; the DOFs are fixed and driven linearly with the load factor."""
        i = self._node(node)
        if displacement is not None:
            self.prescribed_displacement[i] = _vec3("displacement", displacement)
            self.fixed[i, :3] = True
        if rotation is not None:
            self.prescribed_rotation[i] = _vec3("rotation", rotation)
            self.fixed[i, 3:] = True
        self._ab = None
        return self

    # ------------------------------------------------------------------ loads
    def add_force(self, node: int, force: object) -> Model:
        """Dead nodal force (N), global components, at load factor 1."""
        self.dead[self._node(node), :3] += _vec3("force", force)
        return self

    def add_moment(self, node: int, moment: object) -> Model:
        """Dead nodal moment (N m), global components, at load factor 1."""
        self.dead[self._node(node), 3:] += _vec3("moment", moment)
        return self

    def add_distributed_force(self, force_per_length: object) -> Model:
        """Dead distributed force (N/m), one 3-vector or one per element (ne, 3), lumped to
        the nodes with the trapezoidal rule (half of each element's resultant per node)."""
        q = np.array(force_per_length, dtype=float)
        ne = self.rod.n_elements
        if q.shape == (3,):
            q = np.broadcast_to(q, (ne, 3))
        if q.shape != (ne, 3) or not np.all(np.isfinite(q)):
            raise InputError(
                f"distributed force must be a finite 3-vector or ({ne}, 3) array (N/m)"
            )
        resultant = q * self.rod.lengths[:, None]
        self.dead[:-1, :3] += 0.5 * resultant
        self.dead[1:, :3] += 0.5 * resultant
        return self

    def add_load(self, load: Load) -> Model:
        """Add a configuration-dependent load (drag, contact, ...): see :class:`Load`."""
        if not isinstance(load, Load):
            raise InputError("add_load: the object must implement the Load protocol")
        self.loads.append(load)
        return self

    # ------------------------------------------------------------------ checks
    def check(self) -> None:
        """Raise :class:`ModelError` if the model cannot have a unique static solution."""
        if not np.all(np.isfinite(self.dead)):
            raise ModelError("a nodal load contains NaN or infinity")
        if self.loads:
            return  # configuration-dependent loads (contact, drag) may hold the rod
        # the six rigid-body modes restricted to the fixed DOFs must have full rank
        x = self.rod.nodes
        modes = np.zeros((6, self.rod.n_nodes, 6))
        for k in range(3):
            modes[k, :, k] = 1.0
            e = np.eye(3)[k]
            modes[3 + k, :, :3] = np.cross(e, x)
            modes[3 + k, :, 3 + k] = 1.0
        restricted = modes[:, self.fixed]
        if np.linalg.matrix_rank(restricted, tol=1e-9 * max(1.0, np.abs(x).max())) < 6:
            raise ModelError(
                "the model is not constrained against rigid-body motion: clamp a node "
                "(model.clamp(0)) or fix enough DOFs of several nodes"
            )

    # ------------------------------------------------------------------ state
    def fixed_mask(self) -> np.ndarray:
        return self.fixed.reshape(-1)

    def impose(self, state: RodState, load_factor: float) -> RodState:
        """Set the fixed DOFs of ``state`` to their prescribed values at ``load_factor``."""
        x = state.positions.copy()
        q = state.quaternions.copy()
        ref = self.rod.reference_state()
        for i in np.flatnonzero(self.fixed.any(axis=1)):
            for k in range(3):
                if self.fixed[i, k]:
                    x[i, k] = ref.positions[i, k] + load_factor * self.prescribed_displacement[i, k]
            if self.fixed[i, 3:].all():
                q[i] = quat_mul(
                    quat_exp(load_factor * self.prescribed_rotation[i]), ref.quaternions[i]
                )
        return RodState(x, q)

    def external(
        self,
        state: RodState,
        load_factor: float,
        tangent: bool,
        velocities: np.ndarray | None = None,
    ) -> list[LoadTerms]:
        return [ld.evaluate(self.rod, state, load_factor, tangent, velocities) for ld in self.loads]

    def residual(
        self,
        state: RodState,
        load_factor: float,
        tangent: bool = True,
        velocities: np.ndarray | None = None,
        extra: Sequence[LoadTerms] = (),
        velocity_factor: float = 0.0,
        stiffness_scale: float = 1.0,
    ) -> tuple[np.ndarray, np.ndarray | None, list[LoadTerms]]:
        """Residual (6n,) and banded tangent (34, 6n) (see assembly); fixed DOFs get identity rows.

        The band array is in Fortran order, as LAPACK takes it.

        ``extra`` are further external terms (for example inertia in dynamics) added like loads.
        In time integration the velocities depend on the unknown configuration: the tangent of
        the rod and its loads is then ``stiffness_scale * (K + velocity_factor * C)`` with
        ``C = -d f_ext / d v`` from the loads' damping blocks; the ``extra`` terms' Jacobians
        are added unscaled.
        """
        rod = self.rod
        n6 = rod.n_dofs
        r = np.zeros(n6)
        # Fortran order: LAPACK's dgbtrf factorises it in place (a C-ordered band is transposed
        # into a copy first, which costs more than the factorisation), and each column of the
        # band is contiguous for the assembly. The dummy is Fortran-only too (one compiled
        # specialisation of the assembly kernels).
        ab = np.zeros((ROWS, n6), order="F") if tangent else np.zeros((2, 2), order="F")
        assemble_internal(
            state.positions,
            state.quaternions,
            *rod.element_arrays,
            r,
            ab,
            tangent,
        )
        r -= load_factor * self.dead.reshape(-1)
        terms = self.external(state, load_factor, tangent, velocities)
        for t in terms:
            r -= t.force.reshape(-1)
            if tangent:
                if t.node_jacobian is not None:
                    add_node_blocks(ab, t.node_jacobian, -1.0)
                if t.element_jacobian is not None:
                    add_element_blocks(ab, t.element_jacobian, -1.0)
                if velocity_factor != 0.0:
                    if t.node_damping is not None:
                        add_node_blocks(ab, t.node_damping, -velocity_factor)
                    if t.element_damping is not None:
                        add_element_blocks(ab, t.element_damping, -velocity_factor)
        if tangent and stiffness_scale != 1.0:
            ab *= stiffness_scale
        for t in extra:
            r -= t.force.reshape(-1)
            if tangent:
                if t.node_jacobian is not None:
                    add_node_blocks(ab, t.node_jacobian, -1.0)
                if t.element_jacobian is not None:
                    add_element_blocks(ab, t.element_jacobian, -1.0)
        if tangent:
            apply_dirichlet(ab, r, self.fixed_mask())
            return r, ab, terms
        r[self.fixed_mask()] = 0.0
        return r, None, terms

    def energy(self, state: RodState) -> float:
        """Stored strain energy (J)."""
        rod = self.rod
        return float(internal_energy(state.positions, state.quaternions, *rod.element_arrays))

    def __repr__(self) -> str:
        nfix = int(self.fixed.sum())
        return f"Model({self.rod!r}, fixed_dofs={nfix}, loads={[ld.name for ld in self.loads]})"
