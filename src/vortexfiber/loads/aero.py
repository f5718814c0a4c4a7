"""Aerodynamic load of the air flow on the fibre, integrated along the elements.

The paper (sec. 2.2, assumption 5) treats the air force as "continuously distributed on the
fibre surface" and simplifies it to the nodes. Here the resistive-force drag per unit length of
:mod:`vortexfiber.loads.drag` is integrated over each element with two-point Gauss quadrature
on the straight chord ``x(xi) = (1 - xi) x_a + xi x_b`` (exact for a linear integrand, fourth
order for smooth ones), using the current element length, and distributed to the two nodes
with the linear shape functions. The relative velocity is ``w = u_air(x(xi), t) - v(xi)`` with
the fibre velocity interpolated from the nodes (zero in statics). The element Jacobian is
exact: it chains ``df/dw`` through the air velocity gradient and ``df/de`` through the chord.
The air force carries no moments about the centre line. The load scales with the load factor.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vortexfiber.errors import InputError
from vortexfiber.flow.base import FlowField
from vortexfiber.loads.base import LoadTerms
from vortexfiber.loads.drag import DEFAULT_DRAG_MODEL, DragModel, drag_per_length_jacobian
from vortexfiber.rod.mesh import Rod, RodState

__all__ = ["AirDrag"]

_EZX = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # e_z x (.)


def _ez_cross(p: np.ndarray) -> np.ndarray:
    """e_z x p for points (m, 3)."""
    return np.column_stack([-p[:, 1], p[:, 0], np.zeros(len(p))])


_GAUSS_XI = np.array([0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0)])
_GAUSS_W = np.array([0.5, 0.5])


@dataclass
class AirDrag:
    """Drag of an air flow field on the fibre.

    Parameters
    ----------
    flow : a :class:`vortexfiber.flow.FlowField`.
    diameter : fibre diameter (m).
    model : drag coefficient laws.
    time : flow time (s) used in statics; dynamics passes its own time.
    scale_with_load : multiply the force by the load factor (stepwise loading of the air).
    frame_rotation : angular velocity Omega (rad/s, about +z) of the frame in which the fibre
        state is given: a fibre at rest in that frame moves with ``Omega e_z x x`` through the
        air, so the relative velocity is ``w = u - Omega e_z x x - v``.
    """

    flow: FlowField
    diameter: float
    model: DragModel = DEFAULT_DRAG_MODEL
    time: float = 0.0
    scale_with_load: bool = True
    frame_rotation: float = 0.0
    name: str = "drag"
    last_info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not np.isfinite(self.diameter) or self.diameter <= 0:
            raise InputError(f"drag: fibre diameter must be > 0, got {self.diameter!r}")

    def quadrature_points(self, x: np.ndarray) -> np.ndarray:
        """Gauss points (ne, 2, 3) of the element chords."""
        xa, xb = x[:-1], x[1:]
        return xa[:, None, :] + _GAUSS_XI[None, :, None] * (xb - xa)[:, None, :]

    def relative_velocity(
        self, x: np.ndarray, velocities: np.ndarray | None, time: float, gradient: bool
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Air velocity relative to the fibre at the Gauss points, (ne * 2, 3), and (when
        asked) its gradient in the fibre frame, (ne * 2, 3, 3)."""
        ne = len(x) - 1
        pts = self.quadrature_points(x).reshape(-1, 3)
        if gradient:
            u, grad = self.flow.velocity_and_gradient(pts, time)
        else:
            u, grad = self.flow.velocity(pts, time), None
        om = self.frame_rotation
        if om != 0.0:
            u = u - om * _ez_cross(pts)
            if grad is not None:
                grad = grad - om * _EZX[None, :, :]
        if velocities is not None:
            va, vb = velocities[:-1], velocities[1:]
            v = va[:, None, :] + _GAUSS_XI[None, :, None] * (vb - va)[:, None, :]
            u = u - v.reshape(ne * 2, 3)
        return u, grad

    def evaluate(
        self,
        rod: Rod,
        state: RodState,
        load_factor: float,
        tangent: bool,
        velocities: np.ndarray | None = None,
        time: float | None = None,
    ) -> LoadTerms:
        t = self.time if time is None else time
        x = state.positions
        ne = len(x) - 1
        e = x[1:] - x[:-1]  # (ne, 3)
        le = np.linalg.norm(e, axis=1)
        flow = self.flow
        wflat, grad = self.relative_velocity(x, velocities, t, tangent)
        w = wflat.reshape(ne, 2, 3)
        ee = np.repeat(e, 2, axis=0)
        f, df_dw, df_de = drag_per_length_jacobian(
            w.reshape(-1, 3),
            ee,
            self.diameter,
            flow.density,
            flow.viscosity,
            self.model,
        )
        scale = load_factor if self.scale_with_load else 1.0
        f = f.reshape(ne, 2, 3) * scale
        na = 1.0 - _GAUSS_XI
        nb = _GAUSS_XI
        wq = _GAUSS_W[None, :] * le[:, None]  # (ne, 2) quadrature weight x length
        fa = np.einsum("eg,egk->ek", wq * na[None, :], f)
        fb = np.einsum("eg,egk->ek", wq * nb[None, :], f)
        force = np.zeros((ne + 1, 6))
        force[:-1, :3] += fa
        force[1:, :3] += fb
        info = {
            "drag_total": float(np.sum(np.linalg.norm(fa + fb, axis=1))),
            "max_drag_per_length": float(np.max(np.linalg.norm(f, axis=2))) if ne else 0.0,
            "max_relative_air_speed": float(np.max(np.linalg.norm(wflat, axis=1))) if ne else 0.0,
        }
        self.last_info = info
        jac = None
        if tangent:
            assert grad is not None
            g = grad.reshape(ne, 2, 3, 3)
            dfw = df_dw.reshape(ne, 2, 3, 3) * scale
            dfe = df_de.reshape(ne, 2, 3, 3) * scale
            unit = e / le[:, None]
            jac = np.zeros((ne, 12, 12))
            shapes = (na, nb)
            for i, ni in enumerate(shapes):
                for j, (nj, sj) in enumerate(((na, -1.0), (nb, 1.0))):
                    # d F_i / d x_j = sum_g W l N_i [df/dw G N_j + df/de s_j] + W N_i f (x) unit s_j
                    blk = np.einsum("eg,egkl,eglm->ekm", wq * (ni * nj)[None, :], dfw, g)
                    blk += sj * np.einsum("eg,egkm->ekm", wq * ni[None, :], dfe)
                    blk += sj * np.einsum(
                        "eg,egk,em->ekm", _GAUSS_W[None, :] * ni[None, :], f, unit
                    )
                    jac[:, 6 * i : 6 * i + 3, 6 * j : 6 * j + 3] = blk
            if velocities is not None:
                # w = u - v: d F_i / d v_j = -sum_g W l N_i N_j df/dw
                damp = np.zeros((ne, 12, 12))
                for i, ni in enumerate(shapes):
                    for j, nj in enumerate(shapes):
                        damp[:, 6 * i : 6 * i + 3, 6 * j : 6 * j + 3] = -np.einsum(
                            "eg,egkm->ekm", wq * (ni * nj)[None, :], dfw
                        )
                return LoadTerms(force=force, element_jacobian=jac, info=info, element_damping=damp)
        return LoadTerms(force=force, element_jacobian=jac, info=info)

    def omega_derivative(self, rod: Rod, state: RodState, load_factor: float = 1.0) -> np.ndarray:
        """d force / d frame_rotation, (n, 6): the drag's sensitivity to the whirl rate."""
        x = state.positions
        ne = len(x) - 1
        e = x[1:] - x[:-1]
        le = np.linalg.norm(e, axis=1)
        pts = self.quadrature_points(x).reshape(-1, 3)
        u, _ = self.relative_velocity(x, None, self.time, False)
        _, df_dw, _ = drag_per_length_jacobian(
            u,
            np.repeat(e, 2, axis=0),
            self.diameter,
            self.flow.density,
            self.flow.viscosity,
            self.model,
        )
        scale = load_factor if self.scale_with_load else 1.0
        dfd = -np.einsum("gij,gj->gi", df_dw, _ez_cross(pts)).reshape(ne, 2, 3) * scale
        wq = _GAUSS_W[None, :] * le[:, None]
        out = np.zeros((ne + 1, 6))
        out[:-1, :3] += np.einsum("eg,egk->ek", wq * (1.0 - _GAUSS_XI)[None, :], dfd)
        out[1:, :3] += np.einsum("eg,egk->ek", wq * _GAUSS_XI[None, :], dfd)
        return out
