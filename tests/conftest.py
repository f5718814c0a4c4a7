"""Shared test helpers."""

from __future__ import annotations

import numpy as np
import pytest

from vortexfiber.rod.assembly import banded_to_dense, update_state
from vortexfiber.rod.mesh import RodState


def perturbed(state: RodState, d: np.ndarray) -> RodState:
    """State after the solver's update with increment d (6n,)."""
    x = np.empty_like(state.positions)
    q = np.empty_like(state.quaternions)
    update_state(state.positions, state.quaternions, d, 1.0, x, q)
    return RodState(x, q)


def fd_tangent(model, state: RodState, load_factor: float = 1.0, eps: float = 1e-6) -> np.ndarray:
    """Central finite-difference derivative of the model residual along the update."""
    n = model.rod.n_dofs
    k = np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = eps
        rp, _, _ = model.residual(perturbed(state, e), load_factor, False)
        rm, _, _ = model.residual(perturbed(state, -e), load_factor, False)
        k[:, j] = (rp - rm) / (2 * eps)
    return k


def dense_tangent(model, state: RodState, load_factor: float = 1.0) -> np.ndarray:
    _, ab, _ = model.residual(state, load_factor, True)
    return banded_to_dense(ab)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def relative_tolerance(model, newton=None) -> float:
    """The relative residual a converged Newton solve of ``model`` guarantees, whatever the
    machine: the solver's own criterion (:func:`vortexfiber.solvers.newton.newton`), the
    tolerance or the round-off floor (256 eps times the largest stiffness) over the force
    scale, times 100 when it stops on a vanishing step."""
    import vortexfiber as vf
    from vortexfiber.solvers.newton import scaled_norm, solve_scales

    newton = newton or vf.NewtonSettings()
    scales = solve_scales(model)
    ref = max(scaled_norm(model.dead.reshape(-1), scales.length), scales.base_force)
    return 100 * max(newton.tolerance, scales.floor / ref)


def newton_correction(model, state: RodState, load_factor: float = 1.0) -> float:
    """Largest node displacement (m) of one more Newton step from ``state``: how far a
    converged state can be from the exact equilibrium near it, to first order.

    Two converged solutions that are the same equilibrium agree to within the sum of their
    corrections (plus round-off); a bound built from it holds however early or late the
    last Newton step stopped on a given machine (round-off, BLAS threads, library versions).
    """
    from vortexfiber.solvers.linalg import solve_band

    r, ab, _ = model.residual(state, load_factor, True)
    d = solve_band(ab, -r)
    return float(np.max(np.abs(d.reshape(-1, 6)[:, :3])))
