"""Cross-section properties of a thin rod.

Stiffnesses are given about the section's principal axes: ``d1`` is the rod axis, ``d2`` and
``d3`` lie in the cross-section (the paper's u, v, w of Fig. 2). Units: EA, GA in N; EI, GJ in
N m^2; mass per length in kg/m; rotary inertia per length in kg m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from vortexfiber.errors import InputError

__all__ = ["Section"]


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"Section.{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise InputError(f"Section.{name} must be finite and {bound}, got {value!r}")
    return v


@dataclass(frozen=True, kw_only=True)
class Section:
    """Elastic and inertial section properties.

    Parameters
    ----------
    EA : axial stiffness (N).
    EI : bending stiffness (N m^2); one number (isotropic) or ``(EI2, EI3)`` about d2 and d3.
    GJ : torsional stiffness (N m^2).
    GA : shear stiffness (N); one number or ``(GA2, GA3)``. ``None`` (default) is the
        unshearable Kirchhoff rod, enforced by a penalty (see ``constraint_factor``).
    mass_per_length : kg/m (0 for statics only).
    rotary_inertia : kg m, ``(rho J, rho I2, rho I3)`` per unit length; default from a round
        solid section of the same mass (``mass_per_length * d^2 / 16`` about d2, d3).
    diameter : m, used for aerodynamics and contact; optional.
    inextensible : the paper's assumption 3, no tensile elasticity: the rod is made
        inextensible by a penalty axial stiffness.
    torsion_free : the paper's assumption 3, no torsional elasticity: GJ is replaced by a tiny
        regularising value (``torsion_regularisation * min(EI)``) so twist carries no moment but
        the Newton matrix stays regular.
    constraint_factor : penalty stiffnesses for inextensible / unshearable rods are
        ``constraint_factor * max(EI) / h^2`` per element of length h (strain of order
        ``1 / constraint_factor`` of the bending strain), or the given EA/GA if that is larger.
    """

    EA: float
    EI: float | tuple[float, float]
    GJ: float
    GA: float | tuple[float, float] | None = None
    mass_per_length: float = 0.0
    rotary_inertia: tuple[float, float, float] | None = None
    diameter: float | None = None
    inextensible: bool = False
    torsion_free: bool = False
    constraint_factor: float = 1e4
    torsion_regularisation: float = 1e-3

    def __post_init__(self) -> None:
        _positive("EA", self.EA)
        for name in ("EI", "GA"):
            val = getattr(self, name)
            if val is None:
                continue
            vals = val if isinstance(val, tuple | list) else (val,)
            if len(vals) not in (1, 2):
                raise InputError(f"Section.{name} must be one number or a pair, got {val!r}")
            for v in vals:
                _positive(name, v)
        _positive("GJ", self.GJ, allow_zero=self.torsion_free)
        _positive("mass_per_length", self.mass_per_length, allow_zero=True)
        _positive("constraint_factor", self.constraint_factor)
        if self.diameter is not None:
            _positive("diameter", self.diameter)
        if self.rotary_inertia is not None:
            if len(self.rotary_inertia) != 3:
                raise InputError("Section.rotary_inertia must be (rhoJ, rhoI2, rhoI3)")
            for v in self.rotary_inertia:
                _positive("rotary_inertia", v, allow_zero=True)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def circular(
        cls,
        *,
        diameter: float,
        E: float,
        G: float | None = None,
        density: float = 0.0,
        shear_correction: float = 0.9,
        **kw: object,
    ) -> Section:
        """Solid round section of ``diameter`` (m), Young's modulus E and shear modulus G (Pa).

        ``G`` defaults to ``E / (2 (1 + 0.3))``. ``shear_correction`` is the Timoshenko factor
        of a circle (0.9 is Cowper's value for nu = 0.3). Pass ``GA=None`` in ``kw`` for a
        Kirchhoff rod.
        """
        d = _positive("diameter", diameter)
        E = _positive("E", E)
        G = E / 2.6 if G is None else _positive("G", G)
        area = math.pi * d * d / 4.0
        inertia = math.pi * d**4 / 64.0
        ga = kw.pop("GA", shear_correction * G * area)
        mass = density * area
        return cls(
            EA=E * area,
            EI=E * inertia,
            GJ=G * 2.0 * inertia,
            GA=ga,  # type: ignore[arg-type]
            mass_per_length=mass,
            rotary_inertia=(density * 2 * inertia, density * inertia, density * inertia),
            diameter=d,
            **kw,  # type: ignore[arg-type]
        )

    def with_assumptions(self, *, inextensible: bool, torsion_free: bool) -> Section:
        """A copy with the paper's assumption 3 switched on or off."""
        return replace(self, inextensible=inextensible, torsion_free=torsion_free)

    # ------------------------------------------------------------------ derived arrays
    @property
    def bending(self) -> tuple[float, float]:
        ei = self.EI
        return (float(ei[0]), float(ei[1])) if isinstance(ei, tuple | list) else (ei, ei)

    def stiffness_arrays(self, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-element ``C_G = (EA, GA2, GA3)`` and ``C_K = (GJ, EI2, EI3)``, shapes (ne, 3)."""
        h = np.asarray(h, dtype=float)
        ei2, ei3 = self.bending
        penalty = self.constraint_factor * max(ei2, ei3) / h**2
        ea = np.full_like(h, self.EA)
        if self.inextensible:
            ea = np.maximum(ea, penalty)
        if self.GA is None:
            ga2 = ga3 = penalty
        else:
            ga = self.GA
            g2, g3 = (ga[0], ga[1]) if isinstance(ga, tuple | list) else (ga, ga)
            ga2 = np.full_like(h, g2)
            ga3 = np.full_like(h, g3)
        gj = self.torsion_regularisation * min(ei2, ei3) if self.torsion_free else self.GJ
        cg = np.column_stack([ea, np.broadcast_to(ga2, h.shape), np.broadcast_to(ga3, h.shape)])
        ck = np.column_stack([np.full_like(h, gj), np.full_like(h, ei2), np.full_like(h, ei3)])
        return cg, ck

    def check_rotary_inertia(self, caller: str) -> None:
        """Raise :class:`InputError` when the rod has mass but no rotary inertia about its
        axis: the rotational DOFs then have no inertia and the mass matrix is singular."""
        _, rot = self.inertia_per_length()
        if self.mass_per_length > 0 and not np.all(rot > 0):
            raise InputError(
                f"{caller}: the section has mass but no rotary inertia; set "
                "Section.rotary_inertia = (rhoJ, rhoI2, rhoI3) in kg m (for a homogeneous "
                "section rhoI = mass_per_length * EI / EA and rhoJ = rhoI2 + rhoI3) or "
                "Section.diameter (a solid round section), all > 0"
            )

    def inertia_per_length(self) -> tuple[float, np.ndarray]:
        """Mass per length (kg/m) and rotary inertia per length (3,) in kg m (material axes)."""
        if self.rotary_inertia is not None:
            return self.mass_per_length, np.asarray(self.rotary_inertia, dtype=float)
        d = self.diameter or 0.0
        i = self.mass_per_length * d * d / 16.0
        return self.mass_per_length, np.array([2 * i, i, i])
