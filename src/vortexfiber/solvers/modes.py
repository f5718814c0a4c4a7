"""Small-amplitude vibration: natural frequencies and mode shapes of the linearised rod.

About a configuration ``q0`` in equilibrium the motion obeys ``M ddq + K dq = 0`` with the
exact tangent ``K`` of the residual (elements and configuration-dependent loads) and the
lumped mass ``M`` (segment masses, spatial rotary inertia ``R J R^T``). The free DOFs give the
symmetric generalised eigenproblem ``K phi = omega^2 M phi``, solved densely (scipy.linalg.eigh:
meant for the few hundred DOFs of a verification model or a coarse fibre) with the BLAS limited
to one thread (:func:`vortexfiber.solvers.linalg.small_dense_blas`).

About an unstable equilibrium (a column above its buckling load) ``K`` has negative
eigenvalues: ``omega^2 < 0`` is returned as such, the motion grows like ``exp(|omega| t)``
instead of oscillating. ``Modes.omega`` is then negative (``-sqrt(-omega^2)``, the imaginary
frequency's modulus with a minus sign) and ``Modes.stable`` is False for that mode.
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
from vortexfiber.solvers.linalg import small_dense_blas

__all__ = ["Modes", "mass_matrix", "natural_modes"]


@dataclass(frozen=True)
class Modes:
    """Natural modes, ascending in ``omega^2``.

    omega_squared : eigenvalues omega^2 (rad^2/s^2); negative about an unstable equilibrium.
    shapes : mode shapes (k, n, 6), mass-normalised, zero on the fixed DOFs.
    """

    omega_squared: np.ndarray
    shapes: np.ndarray

    @property
    def omega(self) -> np.ndarray:
        """Angular frequencies (rad/s): ``sqrt(omega^2)``, or ``-sqrt(-omega^2)`` for an
        unstable mode (an imaginary frequency: growth rate ``|omega|`` in 1/s)."""
        w2 = self.omega_squared
        return np.sign(w2) * np.sqrt(np.abs(w2))

    @property
    def stable(self) -> np.ndarray:
        """Per mode: ``omega^2 >= 0`` (an oscillation, not an exponential growth)."""
        return np.asarray(self.omega_squared >= 0)

    @property
    def frequency_hz(self) -> np.ndarray:
        """Frequencies (Hz), signed like :attr:`omega`."""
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
        For a rod without mass or rotary inertia, or ``count`` not in 1 .. free DOFs.
    """
    rod = model.rod
    if rod.section.mass_per_length <= 0:
        raise InputError("natural_modes: the rod has no mass (Section.mass_per_length = 0)")
    rod.section.check_rotary_inertia("natural_modes")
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
    with small_dense_blas():
        w2, vec = scipy.linalg.eigh(kf, mf, subset_by_index=[0, count - 1])
    shapes = np.zeros((count, rod.n_dofs))
    shapes[:, free] = vec.T
    return Modes(omega_squared=w2, shapes=shapes.reshape(count, rod.n_nodes, 6))
