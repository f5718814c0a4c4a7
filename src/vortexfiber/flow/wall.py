"""Making a flow slide along a solid wall (the spindle) with a smooth blending layer.

An analytic vortex knows nothing of the spindle; close to it the air must move along the
surface, not through it. With the wall's signed distance ``d`` (> 0 in the air), unit normal
``n = grad d`` (pointing into the air) and Hessian ``K = grad grad d`` (docs/CONVENTIONS.md,
geometry API), the blended field is

    u_w = u - w(d) (u . n) n,        w(d) = 1 - S(d / delta),

with ``delta`` the layer thickness (``wall_layer``, m) and ``S`` the C2 quintic smoothstep
``S(s) = 10 s^3 - 15 s^4 + 6 s^5`` on [0, 1] (0 below, 1 above). So ``u_w . n = 0`` on the wall
(w = 1), ``u_w = u`` beyond ``d >= delta``, and the slip (tangential) part is kept: an inviscid
slip wall, not a no-slip boundary layer. Inside the solid (d < 0) the same formula holds with
w = 1. Its exact gradient, used for the drag's Newton tangent, is

    dU_i/dx_j = G_ij - w' n_j (u.n) n_i - w (G_kj n_k + u_k K_kj) n_i - w (u.n) K_ij,

with ``w' = dw/dd`` and ``d d/dx_j = n_j``.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numba import njit

from vortexfiber.errors import ConfigError, InputError
from vortexfiber.flow.base import FloatArray


@runtime_checkable
class WallSurface(Protocol):
    """A solid surface as the geometry code describes it (docs/CONVENTIONS.md)."""

    def signed_distance(self, points: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Return ``d`` (n,) m (> 0 in air), normal ``grad d`` (n, 3), Hessian (n, 3, 3) 1/m."""
        ...


def check_wall(wall: object) -> WallSurface | None:
    """Return ``wall`` if it is None or has a callable ``signed_distance``; else ConfigError."""
    if wall is None:
        return None
    if not callable(getattr(wall, "signed_distance", None)):
        raise ConfigError(
            "wall must be None or an object with signed_distance(points) -> "
            f"(d, normal, hessian) (the spindle geometry), got {type(wall).__name__}"
        )
    return wall  # type: ignore[return-value]


@njit(cache=True, inline="always")
def _smoothstep5_point(s):
    q = min(max(s, 0.0), 1.0)
    return q * q * q * (10.0 + q * (-15.0 + 6.0 * q)), 30.0 * q * q * (1.0 - q) * (1.0 - q)


@njit(cache=True)
def _smoothstep5_loop(s, value, slope):
    for i in range(s.shape[0]):
        value[i], slope[i] = _smoothstep5_point(s[i])


def smoothstep5(s: FloatArray) -> tuple[FloatArray, FloatArray]:
    """C2 quintic step ``S(s)`` on [0, 1] (0 below, 1 above) and its derivative ``S'(s)``."""
    a = np.asarray(s, dtype=np.float64)
    flat = np.ascontiguousarray(a.reshape(-1))
    value, slope = np.empty_like(flat), np.empty_like(flat)
    _smoothstep5_loop(flat, value, slope)
    return value.reshape(a.shape), slope.reshape(a.shape)


@njit(cache=True)
def blend_kernel(u, grad, d, normal, hess, layer, want_grad):
    """In place: ``u <- u - w (u . n) n`` and, if ``want_grad``, its exact gradient into grad.

    One loop over points with the formulas of the module docstring.
    """
    for p in range(u.shape[0]):
        step, step_slope = _smoothstep5_point(d[p] / layer)
        w = 1.0 - step
        n0 = normal[p, 0]
        n1 = normal[p, 1]
        n2 = normal[p, 2]
        u0 = u[p, 0]
        u1 = u[p, 1]
        u2 = u[p, 2]
        un = u0 * n0 + u1 * n1 + u2 * n2
        wun = w * un
        if want_grad:
            w_slope = -step_slope / layer
            for j in range(3):
                # d(u.n)/dx_j = G_kj n_k + u_k K_kj
                dun = (
                    grad[p, 0, j] * n0
                    + grad[p, 1, j] * n1
                    + grad[p, 2, j] * n2
                    + (u0 * hess[p, 0, j] + u1 * hess[p, 1, j] + u2 * hess[p, 2, j])
                )
                outer = w_slope * un * normal[p, j] + w * dun
                for i in range(3):
                    grad[p, i, j] = grad[p, i, j] - normal[p, i] * outer - wun * hess[p, i, j]
        u[p, 0] = u0 - wun * n0
        u[p, 1] = u1 - wun * n1
        u[p, 2] = u2 - wun * n2


def blend_tangent_to_wall(
    x: FloatArray,
    u: FloatArray,
    grad: FloatArray | None,
    wall: WallSurface,
    layer: float,
) -> tuple[FloatArray, FloatArray | None]:
    """Remove the wall-normal velocity inside a layer of thickness ``layer`` (m) at ``wall``.

    Parameters
    ----------
    x
        Points (n, 3), m.
    u
        Velocity there (n, 3), m/s.
    grad
        Its gradient (n, 3, 3), 1/s, or None if not needed.
    wall
        Surface with ``signed_distance``.
    layer
        Blending thickness ``delta``, m (> 0).

    Returns
    -------
    u_w, grad_w
        The blended velocity (n, 3) and, if ``grad`` was given, its exact gradient (n, 3, 3)
        (new arrays; ``u`` and ``grad`` are not modified).
    """
    n_pts = x.shape[0]
    d, normal, hess = wall.signed_distance(x)
    d = np.ascontiguousarray(d, dtype=np.float64)
    normal = np.ascontiguousarray(normal, dtype=np.float64)
    hess = np.ascontiguousarray(hess, dtype=np.float64)
    if d.shape != (n_pts,) or normal.shape != (n_pts, 3) or hess.shape != (n_pts, 3, 3):
        raise InputError(
            "wall.signed_distance(points) must return d (n,), normal (n, 3) and hessian "
            f"(n, 3, 3) for n = {n_pts}; got {d.shape}, {normal.shape}, {hess.shape}"
        )
    u_w = np.array(u, dtype=np.float64, order="C")
    grad_w = np.zeros((0, 3, 3)) if grad is None else np.array(grad, dtype=np.float64, order="C")
    blend_kernel(u_w, grad_w, d, normal, hess, float(layer), grad is not None)
    return u_w, (None if grad is None else grad_w)
