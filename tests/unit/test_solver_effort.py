"""Solver effort: no tangent at a converged iterate, the stall test, modified Newton, the
pseudo-time controller's memory of failed steps and the scaled error of the time step."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vortexfiber as vf
from vortexfiber.solvers.dynamic import DynamicSettings, solve_dynamic
from vortexfiber.solvers.newton import NewtonSettings, newton, solve_scales
from vortexfiber.solvers.pseudo import DampingController, PseudoTransientSettings
from vortexfiber.validation.cases import MATTIASSON, cantilever


def _counting(model: vf.Model, load: float = 1.0):
    """The static residual of ``model`` with a count of the tangent assemblies."""
    calls = {"tangent": 0, "residual": 0}

    def residual(state, tangent: bool):
        calls["tangent" if tangent else "residual"] += 1
        r, ab, _ = model.residual(state, load, tangent)
        return r, ab, 10.0

    return residual, calls


def test_no_tangent_at_the_converged_iterate() -> None:
    # Mattiasson P L^2/EI = 10 in one Newton solve from the straight rod (20 elements)
    model = cantilever(20).add_force(-1, [0.0, 10.0, 0.0])
    residual, calls = _counting(model)
    sc = solve_scales(model)
    res = newton(
        residual,
        model.impose(model.rod.reference_state(), 1.0),
        sc.length,
        NewtonSettings(max_iterations=40),
        sc.floor,
        sc.base_force,
        sc.anchor,
    )
    assert res.converged
    # every tangent assembled was factorised and used: one per iteration, none at the end
    assert calls["tangent"] == res.tangents == res.iterations
    assert res.state.positions[-1, 1] == pytest.approx(MATTIASSON[10][0], rel=2e-3)
    # the same equilibrium as load stepping
    direct = vf.solve_static(model).positions[-1]
    np.testing.assert_allclose(res.state.positions, direct, atol=1e-9)


def test_modified_newton_same_answer_fewer_tangents() -> None:
    model = cantilever(20).add_force(-1, [0.0, 1.0, 0.0])
    sc = solve_scales(model)
    start = model.impose(model.rod.reference_state(), 1.0)
    full = newton(_counting(model)[0], start, sc.length, NewtonSettings(), sc.floor, 1.0)
    residual, calls = _counting(model)
    mod = newton(
        residual,
        start,
        sc.length,
        NewtonSettings(max_iterations=200, reuse_factorisation=0.9),
        sc.floor,
        1.0,
    )
    assert full.converged and mod.converged
    np.testing.assert_allclose(mod.state.positions, full.state.positions, atol=1e-9)
    # linear convergence with old factorisations: more iterations, fewer tangents
    assert mod.iterations > full.iterations
    assert calls["tangent"] == mod.tangents < mod.iterations


def test_stall_ends_a_hopeless_solve_early() -> None:
    # Newton on arctan(x) = 0 (each translation DOF) from x0 = 2 diverges: the iterates grow
    # in magnitude (x1 = x0 - (1 + x0^2) arctan(x0) = -3.54, then 21.0, ...) while the
    # residual creeps up to pi/2, never reaching the 1e12 divergence bound
    from vortexfiber.rod.assembly import BAND, DIAG

    n = 3

    def residual(state, tangent: bool):
        x = state.positions
        r = np.zeros((n, 6))
        r[:, :3] = np.arctan(x)
        ab = None
        if tangent:
            ab = np.zeros((3 * BAND + 1, 6 * n))
            diag = np.ones((n, 6))
            diag[:, :3] = 1.0 / (1.0 + x**2)
            ab[DIAG] = diag.reshape(-1)
        return r.reshape(-1), ab, 1.0

    start = vf.RodState(np.full((n, 3), 2.0), np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)))
    settings = NewtonSettings(max_iterations=6, tolerance=1e-10)
    plain = newton(residual, start, 1.0, settings)
    stalled = newton(
        residual, start, 1.0, NewtonSettings(max_iterations=6, tolerance=1e-10, stall_iterations=3)
    )
    assert not plain.converged and plain.iterations == 6
    assert plain.state.positions[0, 0] != pytest.approx(0.0)
    assert plain.residuals[1] == pytest.approx(np.arctan(2 - 5 * np.arctan(2)) * -1, rel=1e-12)
    assert not stalled.converged and stalled.reason.startswith("stalled")
    assert stalled.iterations == 3
    assert stalled.residuals[-1] > stalled.residuals[0] == pytest.approx(np.arctan(2.0))
    # from x0 = 1 Newton converges (cubically near 0) and the stall test leaves it alone
    near = vf.RodState(np.full((n, 3), 1.0), start.quaternions)
    ok = newton(residual, near, 1.0, NewtonSettings(tolerance=1e-10, stall_iterations=2))
    assert ok.converged and float(np.max(np.abs(ok.state.positions))) < 1e-10


def test_controller_remembers_the_failed_regularisation() -> None:
    settings = PseudoTransientSettings(failure_margin=1.5, memory_decay=0.9)
    ctl = DampingController(100.0, settings)
    assert ctl.failed() is False
    assert ctl.c == 400.0
    seen = []
    for _ in range(12):  # easy steps: the plain controller would halve c every step
        ctl.converged(residual=1.0, last_residual=1.0, motion=0.0, iterations=1)
        seen.append(ctl.c)
    # never below the fading floor 1.5 * 100 * 0.9^k, and never back to 100 within 3 steps
    for k, c in enumerate(seen, start=1):
        assert c >= min(150.0 * 0.9**k, seen[k - 2] if k > 1 else 400.0) - 1e-9
    assert min(seen[:3]) > 100.0
    # the memory fades: c goes on falling below the failed value eventually
    assert seen[-1] < 100.0
    # without failures the controller is next_damping's: halving per easy step
    free = DampingController(100.0, settings)
    free.converged(residual=1.0, last_residual=1.0, motion=0.0, iterations=1)
    assert free.c == 50.0


def test_controller_bad_settings() -> None:
    with pytest.raises(vf.InputError, match="failure_margin"):
        PseudoTransientSettings(failure_margin=0.5)


def _release_model():
    """A 10-element 38 mm viscose cantilever bent by a tip load, and the unloaded model."""
    section = vf.Section.circular(diameter=10.56e-6, E=9.88e9, G=0.075 * 9.88e9, density=1520.0)
    nodes = np.linspace([0.0, 0.0, 0.0], [0.038, 0.0, 0.0], 11)
    rod = vf.Rod(nodes, section)
    load = 2.0 * section.bending[0] / 0.038**2
    static = vf.solve_static(vf.Model(rod).clamp(0).add_force(-1, [0.0, load, 0.0]))
    return vf.Model(rod).clamp(0), static.state


def test_scaled_error_and_factorisation_reuse_keep_the_trajectory() -> None:
    model, start = _release_model()
    base = dict(t_end=2e-3, dt=1e-5, output_interval=5e-4)
    ref = solve_dynamic(
        model,
        start,
        settings=DynamicSettings(**base, error_tolerance=1e-9, reuse_factorisation=0.0),
    )
    full = solve_dynamic(
        model,
        start,
        settings=DynamicSettings(**base, error_tolerance=1e-6, reuse_factorisation=0.0),
    )
    reuse = solve_dynamic(
        model,
        start,
        settings=DynamicSettings(**base, error_tolerance=1e-6, reuse_factorisation=0.25),
    )
    scaled = solve_dynamic(
        model,
        start,
        settings=DynamicSettings(
            **base, error_tolerance=1e-6, reuse_factorisation=0.25, relative_tolerance=1.0
        ),
    )

    def tangents(sol):
        return sum(r.tangents for r in sol.history)

    def err(sol):
        return float(np.max(np.abs(sol.positions - ref.positions)))

    # modified Newton: the same steps within the tolerance, fewer tangent assemblies
    assert tangents(reuse) < tangents(full)
    assert err(reuse) < 1e-6 and err(full) < 1e-6
    # a relative part of the tolerance never makes the step smaller
    assert scaled.diagnostics["accepted_steps"] <= reuse.diagnostics["accepted_steps"]
    assert math.isfinite(err(scaled)) and err(scaled) < 1e-5
    # the default absolute part is 1e-4 of the rod length
    assert DynamicSettings(t_end=1.0, dt=0.1).error_tolerance is None


@pytest.mark.parametrize(
    ("kw", "word"),
    [({"relative_tolerance": -1.0}, "relative_tolerance"), ({"step_hold": 0.5}, "step_hold")],
)
def test_dynamic_settings_bad_input(kw, word) -> None:
    with pytest.raises(vf.InputError, match=word):
        DynamicSettings(t_end=1.0, dt=0.1, **kw)
