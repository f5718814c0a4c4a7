"""A constant air velocity everywhere: the simplest flow, for tests and drag checks."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from vortexfiber.errors import ConfigError
from vortexfiber.flow.base import AIR_DENSITY, AIR_VISCOSITY, BaseFlowField, FloatArray, check_air


class UniformFlow(BaseFlowField):
    """Uniform air velocity ``u(x, t) = U``; the gradient is zero.

    Parameters
    ----------
    velocity
        The constant velocity (u_x, u_y, u_z), m/s; each component finite, |u_i| <= 1000.
        Default (0, 0, 0).
    density
        Air density, kg/m^3, 0 < density <= 100. Default 1.2.
    viscosity
        Dynamic viscosity, Pa s, 0 < viscosity <= 1. Default 1.81e-5.
    """

    def __init__(
        self,
        *,
        velocity: Sequence[float] = (0.0, 0.0, 0.0),
        density: float = AIR_DENSITY,
        viscosity: float = AIR_VISCOSITY,
    ) -> None:
        try:
            vec = np.asarray(velocity, dtype=np.float64)
        except (TypeError, ValueError):
            raise ConfigError(
                f"velocity must be three numbers (u_x, u_y, u_z) in m/s, got {velocity!r}"
            ) from None
        if vec.shape != (3,) or not np.isfinite(vec).all() or np.abs(vec).max() > 1000.0:
            raise ConfigError(
                "velocity must be three finite numbers (u_x, u_y, u_z) in m/s with "
                f"|u_i| <= 1000, got {velocity!r}"
            )
        rho, mu = check_air(density, viscosity)
        #: The constant velocity (u_x, u_y, u_z), m/s.
        self.velocity_vector = (float(vec[0]), float(vec[1]), float(vec[2]))
        self.density = rho
        self.viscosity = mu

    def __repr__(self) -> str:
        return (
            f"UniformFlow(velocity={self.velocity_vector!r}, density={self.density!r}, "
            f"viscosity={self.viscosity!r})"
        )

    def _evaluate(
        self, x: FloatArray, t: float, gradient: bool
    ) -> tuple[FloatArray, FloatArray | None]:
        n = x.shape[0]
        u = np.empty((n, 3))
        u[:] = self.velocity_vector
        return u, (np.zeros((n, 3, 3)) if gradient else None)

    def describe(self) -> str:
        ux, uy, uz = self.velocity_vector
        return (
            f"uniform flow u = ({ux:g}, {uy:g}, {uz:g}) m/s; air density {self.density:g} "
            f"kg/m^3, viscosity {self.viscosity:g} Pa s"
        )
