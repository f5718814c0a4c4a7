"""Linearised stability (buckling) analysis about a pre-buckling equilibrium.

The tangent is linear in the load factor for a dead load on a straight pre-buckling state,
``K(lambda) = K_0 + lambda (K_1 - K_0)``; the critical load factors solve the generalised
eigenproblem ``K_0 phi = -lambda (K_1 - K_0) phi`` on the free DOFs. The matrices are small
(6 DOFs per node), so the dense QZ algorithm is used; this is an analysis step, not the Newton
solve.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from vortexfiber.errors import SolverError
from vortexfiber.problem import Model
from vortexfiber.rod.assembly import banded_to_dense
from vortexfiber.solvers.static import solve_static

__all__ = ["critical_load_factors"]


def critical_load_factors(model: Model, n_modes: int = 3) -> np.ndarray:
    """Smallest positive critical load factors of the model's dead loads, ascending.

    The pre-buckling state is the static solution at load factor 1 (keep the reference load
    below the critical one so the straight state is the one found).
    """
    model.check()
    ref = model.rod.reference_state()
    free = ~model.fixed_mask()
    _, ab0, _ = model.residual(ref, 0.0, True)
    pre = solve_static(model).state
    _, ab1, _ = model.residual(pre, 1.0, True)
    assert ab0 is not None and ab1 is not None
    k0 = banded_to_dense(ab0)[np.ix_(free, free)]
    k1 = banded_to_dense(ab1)[np.ix_(free, free)]
    vals = scipy.linalg.eigvals(k0, -(k1 - k0))
    vals = vals[np.isfinite(vals)]
    real = vals[np.abs(vals.imag) <= 1e-8 * np.maximum(1.0, np.abs(vals.real))].real
    pos = np.sort(real[real > 0])
    if pos.size == 0:
        raise SolverError("no positive critical load factor: the load does not destabilise")
    # symmetric sections give pairs of equal eigenvalues (two bending planes)
    uniq: list[float] = []
    for v in pos:
        if not uniq or abs(v - uniq[-1]) > 1e-6 * v:
            uniq.append(float(v))
    return np.array(uniq[:n_modes])
