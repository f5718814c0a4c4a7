"""The two-node geometrically exact thin-rod element (helicoidal, Simo-Reissner kinematics).

The seed paper (sec. 2.1) joins the rigid micro-segments of adjacent nodes by a massless
"space elastic thin rod unit" and writes its nodal forces as ``{F}^e = [k]^e {delta}^e``
(eq. 3). Here that unit is the exact solution of a rod with constant strain between its two
nodes (a helix), which is objective, path independent and exact for constant curvature:

- relative rotation ``psi = log(R_a^T R_b)`` (the same vector in the frames of a, b and of the
  element), curvature ``kappa = psi / h``;
- force strain ``Gamma = J_l^{-1}(psi) R_a^T (x_b - x_a) / h - e_1``, where ``J_l`` is the left
  Jacobian of SO(3): the chord of a helicoid of constant strains ``(Gamma, kappa)`` is
  ``R_a J_l(psi) (e_1 + Gamma) h`` (Borri & Bottasso 1994; Jelenic & Crisfield 1999);
- stored energy ``h (1/2 dGamma . C_G dGamma + 1/2 dkappa . C_K dkappa)`` with
  ``C_G = diag(EA, GA_2, GA_3)``, ``C_K = diag(GJ, EI_2, EI_3)`` and ``d`` meaning the change
  from the reference strains (so any reference geometry is stress free).

The nodal forces are the exact first variation (with spatial spins as rotational DOFs). The
element tangent is the exact derivative of those forces along the multiplicative update,
obtained by complex-step differentiation of the analytic force kernel (Squire & Trapp 1998;
Martins et al. 2003): machine-precision, no truncation error, and no hand-derived third-order
tensors of the SO(3) logarithm to get wrong. Translations enter only as ``x_b - x_a``, so 9
complex evaluations give all 12 columns.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vortexfiber.rod.rotations import (
    jl_inv_coefficient,
    quat_conj,
    quat_exp,
    quat_log,
    quat_mul,
    quat_rotate,
)

CS_STEP = 1e-30


@njit(cache=True, inline="always")
def _cross(a, b):
    out = np.empty(3, dtype=a.dtype)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@njit(cache=True, inline="always")
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def element_strains(xa, xb, qa, qb, h):
    """Relative rotation ``psi``, material chord ``c = R_a^T (x_b - x_a)`` and the strains.

    Returns ``(psi, c, gamma, kappa, a, da)`` with ``a, da`` the J_l^{-1} coefficient and its
    derivative in ``|psi|^2``.
    """
    qrel = quat_mul(quat_conj(qa), qb)
    psi = quat_log(qrel)
    z = _dot(psi, psi)
    a, da = jl_inv_coefficient(z)
    dx = xb - xa
    c = quat_rotate(quat_conj(qa), dx)
    # J_l^{-1} c = c - psi x c / 2 + a (psi (psi . c) - z c)
    pc = _cross(psi, c)
    psc = _dot(psi, c)
    gamma = (c - 0.5 * pc + a * (psi * psc - z * c)) / h
    gamma[0] -= 1.0
    kappa = psi / h
    return psi, c, gamma, kappa, a, da


@njit(cache=True)
def element_forces(xa, xb, qa, qb, h, gam0, kap0, cg, ck):
    """Internal nodal forces (12,) ``[f_xa, m_a, f_xb, m_b]`` (spatial) of one element."""
    psi, c, gamma, kappa, a, da = element_strains(xa, xb, qa, qb, h)
    z = _dot(psi, psi)
    nmat = cg * (gamma - gam0)
    mmat = ck * (kappa - kap0)
    # g_s = grad_psi [ N . J_l^{-1}(psi) c ] at fixed N, c
    npsi = _dot(nmat, psi)
    cpsi = _dot(c, psi)
    nc = _dot(nmat, c)
    gs = (
        -0.5 * _cross(c, nmat)
        + (2.0 * da * (npsi * cpsi - z * nc)) * psi
        + a * (nmat * cpsi + c * npsi - 2.0 * nc * psi)
    )
    # n = J_l^{-T} N, m = J_l^{-T} (M + g_s); J_l^{-T} v = v + psi x v / 2 + a (psi (psi.v) - z v)
    n = nmat + 0.5 * _cross(psi, nmat) + a * (psi * npsi - z * nmat)
    mv = mmat + gs
    m = mv + 0.5 * _cross(psi, mv) + a * (psi * _dot(psi, mv) - z * mv)
    out = np.empty(12, dtype=n.dtype)
    fx = quat_rotate(qa, n)
    ma = quat_rotate(qa, _cross(n, c) - m)
    mb = quat_rotate(qa, m)
    for k in range(3):
        out[k] = -fx[k]
        out[3 + k] = ma[k]
        out[6 + k] = fx[k]
        out[9 + k] = mb[k]
    return out


@njit(cache=True)
def element_energy(xa, xb, qa, qb, h, gam0, kap0, cg, ck):
    """Stored strain energy of one element (J)."""
    _, _, gamma, kappa, _, _ = element_strains(xa, xb, qa, qb, h)
    dg = gamma - gam0
    dk = kappa - kap0
    return 0.5 * h * (_dot(dg, cg * dg) + _dot(dk, ck * dk))


@njit(cache=True)
def element_tangent(xa, xb, qa, qb, h, gam0, kap0, cg, ck, out):
    """Fill ``out`` (12, 12) with d(forces)/d(dofs) along the update; return the forces."""
    f = element_forces(xa, xb, qa, qb, h, gam0, kap0, cg, ck)
    xac = xa.astype(np.complex128)
    xbc = xb.astype(np.complex128)
    qac = qa.astype(np.complex128)
    qbc = qb.astype(np.complex128)
    e = np.zeros(3, dtype=np.complex128)
    for j in range(3):
        # translation: forces depend on x_b - x_a only
        xbc[j] += 1j * CS_STEP
        fc = element_forces(xac, xbc, qac, qbc, h, gam0, kap0, cg, ck)
        xbc[j] = xb[j]
        for i in range(12):
            d = fc[i].imag / CS_STEP
            out[i, 6 + j] = d
            out[i, j] = -d
        # rotation of node a: q_a -> exp(i eps e_j) q_a
        e[:] = 0.0
        e[j] = 1j * CS_STEP
        qp = quat_mul(quat_exp(e), qac)
        fc = element_forces(xac, xbc, qp, qbc, h, gam0, kap0, cg, ck)
        for i in range(12):
            out[i, 3 + j] = fc[i].imag / CS_STEP
        qp = quat_mul(quat_exp(e), qbc)
        fc = element_forces(xac, xbc, qac, qp, h, gam0, kap0, cg, ck)
        for i in range(12):
            out[i, 9 + j] = fc[i].imag / CS_STEP
    return f
