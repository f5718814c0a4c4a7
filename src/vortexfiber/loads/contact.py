"""Penalty contact between the fibre and a rigid wall (the hollow spindle).

The paper (sec. 3.1) keeps the fibre out of the spindle by "the penalty function method": a
repulsion that grows quickly as the gap closes and vanishes beyond a small distance. Here the
fibre centre line at each node is tested against the wall's signed distance ``d(x)``; with the
fibre radius ``a`` the gap is ``g = d - a``. The contact pressure per unit length is the C1
penalty function

    p(g) = k (delta / 2 - g)           for g < 0,
    p(g) = k (delta - g)^2 / (2 delta) for 0 <= g < delta,
    p(g) = 0                           for g >= delta,

acting along the wall normal, lumped to the nodes with their micro-segment lengths. ``k``
(N/m^2) is chosen so that a reference load per unit length ``q`` is carried at a penetration
of ``penetration_fraction * diameter``: ``k = q / (fraction * d)``; ``delta`` is half the
allowed penetration. The node-block tangent is exact:
``dF/dx = l (p'(g) n n^T + p(g) H)`` with ``H`` the Hessian of the signed distance.

Friction (regularised Coulomb, ``mu p v_t / sqrt(|v_t|^2 + v_eps^2)`` against the sliding
velocity) needs nodal velocities: it acts in dynamics and is absent from static solves.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from vortexfiber.errors import InputError
from vortexfiber.loads.base import LoadTerms
from vortexfiber.rod.mesh import Rod, RodState

__all__ = ["PenaltyContact", "Wall", "penalty"]


class Wall(Protocol):
    def signed_distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(d (n,), normal (n, 3), hessian (n, 3, 3)); d > 0 in the air."""
        ...


def penalty(g: np.ndarray, k: float, delta: float) -> tuple[np.ndarray, np.ndarray]:
    """Contact pressure per length p(g) (N/m) and dp/dg (N/m^2), C1 in g."""
    g = np.asarray(g, dtype=float)
    p = np.zeros_like(g)
    dp = np.zeros_like(g)
    pen = g < 0
    soft = (g >= 0) & (g < delta)
    p[pen] = k * (0.5 * delta - g[pen])
    dp[pen] = -k
    p[soft] = k * (delta - g[soft]) ** 2 / (2 * delta)
    dp[soft] = -k * (delta - g[soft]) / delta
    return p, dp


@dataclass
class PenaltyContact:
    """Penalty contact of the fibre nodes with a rigid wall.

    Parameters
    ----------
    wall : object with ``signed_distance(points)`` (see :class:`Wall`).
    radius : fibre radius a (m): the gap is the centre-line distance minus a.
    stiffness : penalty stiffness k (N/m^2).
    smoothing : delta (m), the width of the quadratic onset of the penalty.
    friction : Coulomb coefficient (dynamics only).
    slip_velocity : regularisation velocity of friction (m/s).
    """

    wall: Wall
    radius: float
    stiffness: float
    smoothing: float
    friction: float = 0.0
    slip_velocity: float = 0.1
    name: str = "contact"
    last_info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        for key in ("radius", "stiffness", "smoothing", "slip_velocity"):
            v = getattr(self, key)
            if not np.isfinite(v) or v <= 0:
                raise InputError(f"contact {key} must be > 0, got {v!r}")
        if not 0 <= self.friction <= 1:
            raise InputError(f"contact friction must be in [0, 1], got {self.friction!r}")

    @classmethod
    def from_allowed_penetration(
        cls,
        wall: Wall,
        *,
        diameter: float,
        load_per_length: float,
        penetration_fraction: float = 0.1,
        **kw: object,
    ) -> PenaltyContact:
        """Stiffness such that ``load_per_length`` (N/m) is carried at a penetration of
        ``penetration_fraction * diameter``; smoothing is half of that."""
        if not 0 < penetration_fraction < 1:
            raise InputError("penetration_fraction must be in (0, 1)")
        allowed = penetration_fraction * diameter
        # p(-x) = k (delta/2 + x), delta = allowed/2: the load is carried at x = allowed/2
        k = load_per_length / (0.75 * allowed)
        return cls(wall, radius=0.5 * diameter, stiffness=k, smoothing=0.5 * allowed, **kw)  # type: ignore[arg-type]

    def gaps(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        d, n, h = self.wall.signed_distance(positions)
        return d - self.radius, n, h

    def evaluate(
        self,
        rod: Rod,
        state: RodState,
        load_factor: float,
        tangent: bool,
        velocities: np.ndarray | None = None,
    ) -> LoadTerms:
        x = state.positions
        g, n, hess = self.gaps(x)
        p, dp = penalty(g, self.stiffness, self.smoothing)
        ell = rod.segment_lengths()
        force = np.zeros((len(x), 6))
        force[:, :3] = (ell * p)[:, None] * n
        jac = None
        active = p > 0
        if tangent:
            jac = np.zeros((len(x), 6, 6))
            jac[:, :3, :3] = ell[:, None, None] * (
                dp[:, None, None] * n[:, :, None] * n[:, None, :] + p[:, None, None] * hess
            )
        damp = None
        if self.friction > 0 and velocities is not None and np.any(active):
            v = velocities
            vt = v - np.sum(v * n, axis=1, keepdims=True) * n
            s = np.sqrt(np.sum(vt * vt, axis=1) + self.slip_velocity**2)
            c = self.friction * ell * p / s
            force[:, :3] -= c[:, None] * vt
            if tangent:
                # d(-c v_t)/dv = -c (P - v_t v_t^T / s^2), P = I - n n^T (position part of
                # the friction tangent left out: it is of the order of mu p H)
                proj = np.eye(3)[None] - n[:, :, None] * n[:, None, :]
                damp = np.zeros((len(x), 6, 6))
                damp[:, :3, :3] = -c[:, None, None] * (
                    proj - vt[:, :, None] * vt[:, None, :] / (s * s)[:, None, None]
                )
        penetration = float(np.max(np.maximum(-g, 0.0))) if len(g) else 0.0
        info = {
            "max_penetration": penetration,
            "min_gap": float(np.min(g)),
            "contact_nodes": int(np.count_nonzero(active)),
            "contact_force": float(np.sum(ell * p)),
        }
        self.last_info = info
        return LoadTerms(force=force, node_jacobian=jac, info=info, node_damping=damp)
