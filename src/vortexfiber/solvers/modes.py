"""Small-amplitude vibration: natural frequencies and mode shapes of the linearised rod.

About a configuration ``q0`` in equilibrium the motion obeys ``M ddq + K dq = 0`` with the
exact tangent ``K`` of the residual (elements and configuration-dependent loads) and the
lumped mass ``M`` (segment masses, spatial rotary inertia ``R J R^T``). The free DOFs give the
symmetric generalised eigenproblem ``K phi = omega^2 M phi``, solved densely (scipy.linalg.eigh:
meant for the few hundred DOFs of a verification model or a coarse fibre).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from vortexfiber.errors import InputError
from vortexfiber.problem import Model
from vortexfiber.rod.assembly import banded_to_dense
from vortexfiber.rod.mesh import RodState
from vortexfiber.solvers.dynamic import spatial_inertia

__all__ = ["Modes", "mass_matrix", "natural_modes"]


@dataclass(frozen=True)
class Modes:
    """Angular frequencies (rad/s, ascending), frequencies (Hz) and mode shapes (k, n, 6),
    mass-normalised, zero on the fixed DOFs."""

    omega: np.ndarray
    shapes: np.ndarray

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.omega / (2 * np.pi)


def mass_matrix(model: Model, state: RodState) -> np.ndarray:
    """Diagonal-block lumped mass (6n, 6n) of the rod at ``state``."""
    mass, inertia = model.rod.lumped_inertia()
    n = model.rod.n_nodes
    m = np.zeros((n, 6, n, 6))
    i_s = spatial_inertia(state.quaternions, inertia)
    for i in range(n):
        m[i, :3, i, :3] = mass[i] * np.eye(3)
        m[i, 3:, i, 3:] = i_s[i]
    return m.reshape(6 * n, 6 * n)


def natural_modes(
    model: Model, state: RodState | None = None, count: int = 6, load_factor: float = 1.0
) -> Modes:
    """The ``count`` lowest natural modes of ``model`` linearised about ``state``.

    Raises
    ------
    InputError
        For a rod without mass, or ``count`` not in 1 .. free DOFs.
    """
    rod = model.rod
    if rod.section.mass_per_length <= 0:
        raise InputError("natural_modes: the rod has no mass (Section.mass_per_length = 0)")
    st = rod.reference_state() if state is None else state
    _, ab, _ = model.residual(st, load_factor, True)
    assert ab is not None
    k = banded_to_dense(ab)
    free = ~model.fixed_mask()
    nfree = int(free.sum())
    if not 1 <= count <= nfree:
        raise InputError(f"natural_modes: count = {count!r}; allowed 1 .. {nfree}")
    kf = k[np.ix_(free, free)]
    kf = 0.5 * (kf + kf.T)
    mf = mass_matrix(model, st)[np.ix_(free, free)]
    w2, vec = scipy.linalg.eigh(kf, mf, subset_by_index=[0, count - 1])
    shapes = np.zeros((count, rod.n_dofs))
    shapes[:, free] = vec.T
    omega = np.sqrt(np.clip(w2, 0.0, None))
    return Modes(omega=omega, shapes=shapes.reshape(count, rod.n_nodes, 6))
