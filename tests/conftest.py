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
