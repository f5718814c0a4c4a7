"""Clamped-free Euler column: P_cr = pi^2 EI / (4 L^2)."""

from __future__ import annotations

import math

from vortexfiber.solvers.stability import critical_load_factors
from vortexfiber.validation.cases import cantilever


def test_euler_critical_load() -> None:
    model = cantilever(20).add_force(-1, [-1.0, 0.0, 0.0])
    lam = critical_load_factors(model, 2)
    assert abs(lam[0] - math.pi**2 / 4) / (math.pi**2 / 4) < 5e-3
    assert abs(lam[0] - math.pi**2 / 4) / (math.pi**2 / 4) < 1e-3
    fine = critical_load_factors(cantilever(40).add_force(-1, [-1.0, 0.0, 0.0]), 2)
    # second order: four times closer at twice the elements
    e20 = abs(lam[0] - math.pi**2 / 4)
    e40 = abs(fine[0] - math.pi**2 / 4)
    assert 3.5 < e20 / e40 < 4.5
    assert abs(fine[1] - 9 * math.pi**2 / 4) / (9 * math.pi**2 / 4) < 5e-3
