"""Assembly of element forces and tangents into the global residual and banded matrix.

Global unknowns are ordered node by node, six per node ``(x, y, z, theta_x, theta_y,
theta_z)``: three translations and a spatial rotation increment (the paper's six coordinate
parameters per node, sec. 2.1). A chain of two-node elements couples DOFs at most 11 apart,
so the tangent is stored in LAPACK band form with ``l = u = 11``, with the ``l`` extra rows that
the LU factorisation (dgbtrf) fills in: ``ab[2 * 11 + i - j, j] = K[i, j]``, ``ab`` of shape
(3 * 11 + 1, 6 n).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vortexfiber.rod.element import _forces_into, _tangent_into, element_energy
from vortexfiber.rod.rotations import quat_exp, quat_mul, quat_rotate

BAND = 11
DIAG = 2 * BAND
ROWS = 3 * BAND + 1
NDOF = 6


_NO_BAND = np.zeros((2, 2), order="F")


def assemble_internal(x, q, h, gam0, kap0, cg, ck, r, ab, with_tangent) -> None:
    """Add internal forces to ``r`` (6n,) and, if ``with_tangent``, the tangent to ``ab``.

    The element tangent is written straight into the band storage (no element matrices);
    ``ab`` is ignored without the tangent (one compiled specialisation whatever is passed).
    """
    if not with_tangent:
        ab = _NO_BAND
    _assemble_internal(x, q, h, gam0, kap0, cg, ck, r, ab, bool(with_tangent))


@njit(cache=True)
def _assemble_internal(x, q, h, gam0, kap0, cg, ck, r, ab, with_tangent):
    ne = h.shape[0]
    for e in range(ne):
        base = NDOF * e
        if with_tangent:
            _tangent_into(
                x[e],
                x[e + 1],
                q[e],
                q[e + 1],
                h[e],
                gam0[e],
                kap0[e],
                cg[e],
                ck[e],
                r,
                base,
                ab,
                True,
                DIAG,
            )
        else:
            _forces_into(
                x[e], x[e + 1], q[e], q[e + 1], h[e], gam0[e], kap0[e], cg[e], ck[e], r, base
            )


@njit(cache=True)
def internal_energy(x, q, h, gam0, kap0, cg, ck):
    """Total stored strain energy (J)."""
    total = 0.0
    for e in range(h.shape[0]):
        total += element_energy(
            x[e], x[e + 1], q[e], q[e + 1], h[e], gam0[e], kap0[e], cg[e], ck[e]
        )
    return total


@njit(cache=True)
def add_element_blocks(ab, blocks, scale):
    """Add ``scale * blocks[e]`` (ne, 12, 12) into the band matrix."""
    for e in range(blocks.shape[0]):
        base = NDOF * e
        for i in range(12):
            for j in range(12):
                ab[DIAG + i - j, base + j] += scale * blocks[e, i, j]


@njit(cache=True)
def add_node_blocks(ab, blocks, scale):
    """Add ``scale * blocks[i]`` (n, 6, 6) into the band matrix."""
    for k in range(blocks.shape[0]):
        base = NDOF * k
        for i in range(6):
            for j in range(6):
                ab[DIAG + i - j, base + j] += scale * blocks[k, i, j]


@njit(cache=True)
def apply_dirichlet(ab, r, fixed):
    """Replace the rows and columns of fixed DOFs by identity, zero their residual."""
    n = r.shape[0]
    for k in range(n):
        if fixed[k]:
            r[k] = 0.0
            lo = max(0, k - BAND)
            hi = min(n, k + BAND + 1)
            for j in range(lo, hi):
                ab[DIAG + k - j, j] = 0.0  # row k
                ab[DIAG + j - k, k] = 0.0  # column k
            ab[DIAG, k] = 1.0


@njit(cache=True)
def update_state(x, q, d, alpha, x_out, q_out):
    """Multiplicative update: ``x += alpha d_x``, ``q = exp(alpha d_theta) q``."""
    th = np.empty(3)
    for i in range(x.shape[0]):
        for k in range(3):
            x_out[i, k] = x[i, k] + alpha * d[NDOF * i + k]
            th[k] = alpha * d[NDOF * i + 3 + k]
        qn = quat_mul(quat_exp(th), q[i])
        nrm = np.sqrt(qn[0] ** 2 + qn[1] ** 2 + qn[2] ** 2 + qn[3] ** 2)
        for k in range(4):
            q_out[i, k] = qn[k] / nrm


def banded_to_dense(ab: np.ndarray) -> np.ndarray:
    """Dense copy of a band matrix (for tests and small eigen-analyses)."""
    n = ab.shape[1]
    a = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - BAND), min(n, j + BAND + 1)):
            a[i, j] = ab[DIAG + i - j, j]
    return a


@njit(cache=True)
def update_state_geometric(x, q, d, alpha, x_out, q_out, anchor):
    """Update that rotates each element chord with its nodes (O(d^2) from the additive one).

    The chord ``x_{i+1} - x_i`` is rotated exactly by the mean rotation increment of its nodes
    and the rest of the displacement difference is added; positions are re-accumulated from
    ``anchor``. To first order this equals :func:`update_state`, so Newton keeps its quadratic
    convergence, but a large rotation no longer stretches the elements (which for a nearly
    inextensible rod turns every big Newton step into a huge axial residual).
    """
    n = x.shape[0]
    th = np.empty(3)
    for i in range(n):
        for k in range(3):
            th[k] = alpha * d[NDOF * i + 3 + k]
        qn = quat_mul(quat_exp(th), q[i])
        nrm = np.sqrt(qn[0] ** 2 + qn[1] ** 2 + qn[2] ** 2 + qn[3] ** 2)
        for k in range(4):
            q_out[i, k] = qn[k] / nrm
    for k in range(3):
        x_out[anchor, k] = x[anchor, k] + alpha * d[NDOF * anchor + k]
    c = np.empty(3)
    for step in (1, -1):
        i = anchor
        while 0 <= i + step < n:
            j = i + step
            for k in range(3):
                th[k] = 0.5 * alpha * (d[NDOF * i + 3 + k] + d[NDOF * j + 3 + k])
                c[k] = x[j, k] - x[i, k]
            rq = quat_exp(th)
            rc = quat_rotate(rq, c)
            tc0 = th[1] * c[2] - th[2] * c[1]
            tc1 = th[2] * c[0] - th[0] * c[2]
            tc2 = th[0] * c[1] - th[1] * c[0]
            x_out[j, 0] = x_out[i, 0] + rc[0] - tc0 + alpha * (d[NDOF * j] - d[NDOF * i])
            x_out[j, 1] = x_out[i, 1] + rc[1] - tc1 + alpha * (d[NDOF * j + 1] - d[NDOF * i + 1])
            x_out[j, 2] = x_out[i, 2] + rc[2] - tc2 + alpha * (d[NDOF * j + 2] - d[NDOF * i + 2])
            i = j
