"""Roll-up of a cantilever by an end moment (Simo & Vu-Quoc 1986, Ex. 7.1)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import vortexfiber as vf
from vortexfiber.rod.rotations import quat_exp, quat_mul
from vortexfiber.solvers.newton import scaled_norm, solve_scales
from vortexfiber.validation.cases import cantilever, rollup_tip


@pytest.mark.parametrize("n", [5, 10, 20, 40])
def test_full_circle_closes(n: int) -> None:
    tip, model, nodes = rollup_tip(1, n)
    radius = 1 / (2 * math.pi)
    # helicoidal elements are exact for constant curvature: the exact circle (nodes on it,
    # frames turned by the arc angle) has a zero residual up to the evaluation's round-off,
    # bounded by the solver's own floor (256 eps times the largest stiffness)
    angle = np.linspace(0.0, 2 * math.pi, n + 1)
    circle = np.column_stack(
        [radius * np.sin(angle), radius * (1 - np.cos(angle)), np.zeros(n + 1)]
    )
    ref = model.rod.reference_quaternions
    frames = np.array(
        [quat_mul(quat_exp(np.array([0.0, 0.0, a])), ref[i]) for i, a in enumerate(angle)]
    )
    r, _, _ = model.residual(vf.RodState(circle, frames), 1.0, False)
    assert scaled_norm(r, 1.0) <= solve_scales(model).floor
    # so the solve closes the circle to within what its tolerance allows: a residual moment
    # of tolerance * M moves the tip by about tolerance * M L^2 / EI (L = EI = 1, M = 2 pi),
    # far below the discretisation error a non-exact element would have (h^2 ~ 1e-3)
    bound = 10 * vf.NewtonSettings().tolerance * 2 * math.pi
    assert np.linalg.norm(tip) < bound
    dist = np.linalg.norm(nodes - [0.0, radius, 0.0], axis=1)
    assert np.max(np.abs(dist - radius)) < bound
    np.testing.assert_allclose(nodes, circle, rtol=0, atol=bound)


def test_two_loops() -> None:
    tip, _, nodes = rollup_tip(2, 20)
    assert np.linalg.norm(tip) < 1e-4
    # the middle node has also come back to the clamp after one loop
    assert np.linalg.norm(nodes[10]) < 1e-4


@pytest.mark.parametrize("t", [0.5, 1.0, math.pi, 5.0])
def test_arc_shape_for_any_moment(t: float) -> None:
    model = cantilever(8).add_moment(-1, [0.0, 0.0, t])
    sol = vf.solve_static(model)
    tip = sol.positions[-1, -1]
    assert tip[0] - 1.0 == pytest.approx(math.sin(t) / t - 1.0, abs=1e-9)
    assert tip[1] == pytest.approx((1.0 - math.cos(t)) / t, abs=1e-9)
    ang = sol.rotation_vectors[-1]
    assert ang[2] == pytest.approx(t if t <= math.pi else t - 2 * math.pi, abs=1e-9)


def _relative_floor(model: vf.Model, load: float) -> float:
    """The round-off level of the relative residual that Newton uses (solve_scales): 256 eps
    times the largest stiffness, over the force scale of the relative criterion."""
    scales = solve_scales(model)
    return scales.floor / max(load, scales.base_force)


def test_quadratic_convergence_in_one_step() -> None:
    # Simo & Vu-Quoc: M = 8 pi with L = 1, EI = 2, 5 elements, one load step (a 2-loop roll-up)
    nodes = np.linspace([0, 0, 0], [1.0, 0, 0], 6)
    model = vf.Model(vf.Rod(nodes, vf.Section(EA=2e7, GA=2e7, EI=2.0, GJ=2.0))).clamp(0)
    model.add_moment(-1, [0, 0, 8 * math.pi])
    settings = vf.StaticSettings(
        increments=1, growth=1.0, newton=vf.NewtonSettings(tolerance=1e-12)
    )
    sol = vf.solve_static(model, settings=settings)
    assert np.linalg.norm(sol.positions[-1, -1]) < 1e-8
    res = np.array(sol.history[-1].residuals)
    # relative residuals; quadratic convergence shown above the round-off floor: the last
    # step taken from a residual well above it (1e3 floors) and inside the basin (< 0.05)
    # squares the residual (r_{k+1} <= r_k^2, the constant ||K^-1|| ||K'|| / 2 is below one
    # here) or lands on the floor. The floor and the tolerance come from the problem's
    # stiffness and load (solve_scales), not from this machine's round-off.
    floor = _relative_floor(model, 8 * math.pi)
    assert 1e-9 < floor < 1e-6
    pairs = [(a, b) for a, b in itertools.pairwise(res) if 1e3 * floor < a < 0.05]
    assert pairs, res
    a, b = pairs[-1]
    assert b <= max(a * a, 10 * floor), res
    # converged by the solver's criterion: below the tolerance or the round-off floor (or,
    # with a vanishing Newton step, within 100 times that: NewtonSettings.increment_tolerance)
    assert sol.converged
    assert res[-1] <= 100 * max(1e-12, floor), res


def test_quadratic_convergence_mattiasson() -> None:
    model = cantilever(50).add_force(-1, [0.0, 10.0, 0.0])
    settings = vf.StaticSettings(newton=vf.NewtonSettings(tolerance=1e-13))
    res = np.array(vf.solve_static(model, settings=settings).history[-1].residuals)
    tail = res[(res < 0.1) & (res > 1e-12)]
    assert len(tail) >= 2
    ratios = np.log(tail[1:]) / np.log(tail[:-1])
    assert ratios[-1] > 1.8, res
    assert np.all(ratios > 1.3), res
