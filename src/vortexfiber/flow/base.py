"""The :class:`FlowField` interface and the helpers that every flow model shares.

A flow field gives the air velocity ``u(x, t)`` (m/s) and its gradient
``G[k, i, j] = d u_i / d x_j`` (1/s) at many points at once. The gradient is what the Newton
tangent of the aerodynamic drag on a fibre needs (docs/physics.md sec. 5: the drag depends on the
fibre's own position through ``u_air(x)``).

Every model in :mod:`vortexfiber.flow` derives from :class:`BaseFlowField`, which validates the
points once and calls one fused ``_evaluate`` that returns the velocity and, when asked, the
gradient, so that ``velocity_and_gradient`` costs one pass. Code outside the package only needs
the structural :class:`FlowField` protocol.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vortexfiber.errors import ConfigError, InputError

FloatArray = NDArray[np.float64]

#: Default air density at the twisting chamber, kg/m^3 (docs/physics.md sec. 4).
AIR_DENSITY = 1.2
#: Default dynamic viscosity of air, Pa s (docs/physics.md sec. 4).
AIR_VISCOSITY = 1.81e-5


@runtime_checkable
class FlowField(Protocol):
    """A steady or unsteady air velocity field (the interface the drag loads use).

    Attributes
    ----------
    density
        Air density in kg/m^3 (default 1.2).
    viscosity
        Dynamic viscosity of the air in Pa s (default 1.81e-5).
    """

    @property
    def density(self) -> float: ...

    @property
    def viscosity(self) -> float: ...

    def velocity(self, points: ArrayLike, t: float = 0.0) -> FloatArray:
        """Air velocity, shape (n, 3), m/s, at ``points`` (n, 3), m, and time ``t``, s."""
        ...

    def velocity_gradient(self, points: ArrayLike, t: float = 0.0) -> FloatArray:
        """Velocity gradient ``G[k, i, j] = d u_i / d x_j``, shape (n, 3, 3), 1/s."""
        ...

    def velocity_and_gradient(
        self, points: ArrayLike, t: float = 0.0
    ) -> tuple[FloatArray, FloatArray]:
        """Both of the above from one evaluation: ((n, 3), (n, 3, 3))."""
        ...

    def describe(self) -> str:
        """One human-readable paragraph naming the model and its parameters with units."""
        ...


class BaseFlowField(ABC):
    """Base class of the flow models: point validation and the public methods.

    Subclasses implement :meth:`_evaluate` (fused velocity and gradient) and
    :meth:`describe`, and provide ``density`` and ``viscosity``. All models in this package are
    steady: ``t`` is accepted for the interface and ignored.
    """

    density: float
    viscosity: float

    def velocity(self, points: ArrayLike, t: float = 0.0) -> FloatArray:
        """Air velocity at ``points``.

        Parameters
        ----------
        points
            Positions, shape (n, 3), m.
        t
            Time, s (ignored by the steady models).

        Returns
        -------
        numpy.ndarray
            Velocity, shape (n, 3), m/s.
        """
        u, _ = self._evaluate(as_points(points), float(t), False)
        return u

    def velocity_gradient(self, points: ArrayLike, t: float = 0.0) -> FloatArray:
        """Velocity gradient ``G[k, i, j] = d u_i / d x_j`` at ``points``.

        Parameters
        ----------
        points
            Positions, shape (n, 3), m.
        t
            Time, s (ignored by the steady models).

        Returns
        -------
        numpy.ndarray
            Gradient, shape (n, 3, 3), 1/s.
        """
        _, grad = self._evaluate(as_points(points), float(t), True)
        assert grad is not None
        return grad

    def velocity_and_gradient(
        self, points: ArrayLike, t: float = 0.0
    ) -> tuple[FloatArray, FloatArray]:
        """Velocity (n, 3), m/s, and gradient (n, 3, 3), 1/s, from one evaluation."""
        u, grad = self._evaluate(as_points(points), float(t), True)
        assert grad is not None
        return u, grad

    @abstractmethod
    def _evaluate(
        self, x: FloatArray, t: float, gradient: bool
    ) -> tuple[FloatArray, FloatArray | None]:
        """Velocity (n, 3) and, if ``gradient``, the gradient (n, 3, 3) at validated points."""

    @abstractmethod
    def describe(self) -> str:
        """One human-readable paragraph naming the model and its parameters with units."""


def as_points(points: ArrayLike, name: str = "points") -> FloatArray:
    """Validate and convert query points to a float64 array of shape (n, 3).

    Raises
    ------
    InputError
        If the array is not (n, 3) or holds NaN or infinite coordinates.
    """
    try:
        x = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be an (n, 3) array of floats in m: {exc}") from None
    if x.ndim != 2 or x.shape[1] != 3:
        raise InputError(f"{name} must have shape (n, 3) (positions in m), got {x.shape}")
    if not np.isfinite(x).all():
        raise InputError(f"{name} contain NaN or infinite coordinates")
    return x


def check_real(
    name: str,
    value: object,
    *,
    unit: str,
    lo: float = -math.inf,
    hi: float = math.inf,
    lo_open: bool = False,
    hi_open: bool = False,
    allow_inf: bool = False,
) -> float:
    """Return ``value`` as a float after checking that it lies in the stated range.

    Raises
    ------
    ConfigError
        Naming ``name``, the value, the allowed range and the unit.
    """
    left = "<" if lo_open else "<="
    right = "<" if hi_open else "<="
    allowed = f"{lo:g} {left} {name} {right} {hi:g}" + (f" ({unit})" if unit else "")
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ConfigError(f"{name} must be a number ({allowed}), got {value!r}")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ConfigError(f"{name} must be finite ({allowed}), got {value!r}")
    too_low = v <= lo if lo_open else v < lo
    too_high = v >= hi if hi_open else v > hi
    if too_low or too_high:
        raise ConfigError(f"{name} = {v:g} is out of range; allowed: {allowed}")
    return v


def check_choice(name: str, value: object, choices: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise ConfigError naming them."""
    if not isinstance(value, str) or value not in choices:
        allowed = ", ".join(repr(c) for c in choices)
        raise ConfigError(f"{name} = {value!r} is not allowed; allowed: {allowed}")
    return value


def check_sign(name: str, value: object) -> int:
    """Return ``value`` as +1 or -1, else raise ConfigError naming ``name``."""
    if isinstance(value, bool) or value not in (1, -1, 1.0, -1.0):
        raise ConfigError(f"{name} must be +1 or -1, got {value!r}")
    return 1 if float(value) > 0 else -1  # type: ignore[arg-type]


def check_air(density: object, viscosity: object) -> tuple[float, float]:
    """Validate the air properties shared by every model; returns (density, viscosity)."""
    rho = check_real("density", density, unit="kg/m^3", lo=0.0, hi=100.0, lo_open=True)
    mu = check_real("viscosity", viscosity, unit="Pa s", lo=0.0, hi=1.0, lo_open=True)
    return rho, mu
