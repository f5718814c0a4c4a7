"""Cylindrical components about the z axis and their conversion to Cartesian ones.

Conventions (docs/CONVENTIONS.md): ``e_r = (cos th, sin th, 0)``,
``e_theta = (-sin th, cos th, 0)`` (counter-clockwise about +z), ``e_z``. On the axis the
radial direction is undefined; :func:`cylindrical_basis` then picks ``th = 0``. That choice is
harmless for fields that are smooth at the axis (u_r, u_theta -> 0 linearly, which every model
here guarantees), because their Cartesian gradient there does not depend on the angle.
"""

from __future__ import annotations

import numpy as np

from vortexfiber.flow.base import FloatArray


def cylindrical_basis(x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Radius and the direction cosines of ``e_r`` at points ``x`` (n, 3).

    Returns
    -------
    r, c, s
        ``r = hypot(x, y)`` in m, ``c = cos(theta)``, ``s = sin(theta)``, each (n,). On the
        axis (r = 0) ``c = 1, s = 0``.
    """
    r = np.hypot(x[:, 0], x[:, 1])
    on_axis = r == 0.0
    r_safe = np.where(on_axis, 1.0, r)
    c = np.where(on_axis, 1.0, x[:, 0] / r_safe)
    s = np.where(on_axis, 0.0, x[:, 1] / r_safe)
    return r, c, s


def cylindrical_to_cartesian(
    c: FloatArray, s: FloatArray, u_r: FloatArray, u_t: FloatArray, u_z: FloatArray
) -> FloatArray:
    """Cartesian vector (n, 3) from cylindrical components (n,) each."""
    u = np.empty((c.shape[0], 3))
    u[:, 0] = c * u_r - s * u_t
    u[:, 1] = s * u_r + c * u_t
    u[:, 2] = u_z
    return u


def cylindrical_gradient_to_cartesian(c: FloatArray, s: FloatArray, m: FloatArray) -> FloatArray:
    """Rotate a gradient given in the cylindrical frame to the Cartesian one.

    Parameters
    ----------
    c, s
        cos and sin of the polar angle, (n,).
    m
        Physical gradient components in the local frame (n, 3, 3): ``m[k, a, b]`` is the
        derivative of the ``a`` component along direction ``b`` (a, b in r, theta, z), already
        including the curvature terms, e.g. for an axisymmetric field
        ``m = [[du_r/dr, -u_t/r, du_r/dz], [du_t/dr, u_r/r, du_t/dz], [du_z/dr, 0, du_z/dz]]``.

    Returns
    -------
    numpy.ndarray
        ``G = R m R^T`` with ``R = [e_r, e_theta, e_z]``, shape (n, 3, 3).
    """
    m00, m01, m02 = m[:, 0, 0], m[:, 0, 1], m[:, 0, 2]
    m10, m11, m12 = m[:, 1, 0], m[:, 1, 1], m[:, 1, 2]
    m20, m21 = m[:, 2, 0], m[:, 2, 1]
    cc, ss, cs = c * c, s * s, c * s
    g = np.empty_like(m)
    g[:, 0, 0] = cc * m00 - cs * (m01 + m10) + ss * m11
    g[:, 0, 1] = cs * (m00 - m11) + cc * m01 - ss * m10
    g[:, 1, 0] = cs * (m00 - m11) + cc * m10 - ss * m01
    g[:, 1, 1] = ss * m00 + cs * (m01 + m10) + cc * m11
    g[:, 0, 2] = c * m02 - s * m12
    g[:, 1, 2] = s * m02 + c * m12
    g[:, 2, 0] = c * m20 - s * m21
    g[:, 2, 1] = s * m20 + c * m21
    g[:, 2, 2] = m[:, 2, 2]
    return g


def axisymmetric_gradient(
    c: FloatArray,
    s: FloatArray,
    *,
    ur_r: FloatArray,
    ur_over_r: FloatArray,
    ur_z: FloatArray,
    ut_r: FloatArray,
    ut_over_r: FloatArray,
    ut_z: FloatArray,
    uz_r: FloatArray,
    uz_z: FloatArray,
) -> FloatArray:
    """Cartesian gradient (n, 3, 3) of an axisymmetric field from its (r, z) derivatives.

    ``ur_over_r = u_r / r`` and ``ut_over_r = u_theta / r`` are passed separately so that each
    model can give their finite limits on the axis.
    """
    n = c.shape[0]
    m = np.empty((n, 3, 3))
    m[:, 0, 0] = ur_r
    m[:, 0, 1] = -ut_over_r
    m[:, 0, 2] = ur_z
    m[:, 1, 0] = ut_r
    m[:, 1, 1] = ur_over_r
    m[:, 1, 2] = ut_z
    m[:, 2, 0] = uz_r
    m[:, 2, 1] = 0.0
    m[:, 2, 2] = uz_z
    return cylindrical_gradient_to_cartesian(c, s, m)
