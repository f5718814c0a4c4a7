"""Pseudo-transient continuation reaches the same static equilibrium as load stepping."""

from __future__ import annotations

import numpy as np
import pytest
from tests.conftest import newton_correction

import vortexfiber as vf
from vortexfiber.solvers.pseudo import PseudoTransientSettings, solve_pseudo_transient
from vortexfiber.validation.cases import MATTIASSON, cantilever


def test_pseudo_transient_matches_mattiasson() -> None:
    model = cantilever(20).add_force(-1, [0.0, 10.0, 0.0])
    stepped = vf.solve_static(model)
    direct = stepped.positions[-1]
    sol = solve_pseudo_transient(model, settings=PseudoTransientSettings(initial_motion=0.05))
    assert sol.converged
    # the final state is a true static equilibrium: same as load stepping, to within what
    # both states' residuals allow (their next Newton corrections) plus round-off
    bound = 2 * (newton_correction(model, sol.state) + newton_correction(model, stepped.state))
    np.testing.assert_allclose(sol.positions[-1], direct, rtol=0, atol=bound + 1e-12)
    assert sol.positions[-1, -1, 1] == pytest.approx(MATTIASSON[10][0], rel=2e-3)
    # it marched in pseudo-time through more than one step
    assert len(sol.history) > 3
    assert np.all(np.diff(sol.diagnostics["pseudo_time"]) >= 0)
    assert sol.diagnostics["pseudo_time"][-1] > 0


def test_pseudo_transient_failure_is_reported() -> None:
    model = cantilever(10).add_force(-1, [0.0, 10.0, 0.0])
    settings = PseudoTransientSettings(max_steps=2, initial_motion=1e-4)
    with pytest.raises(vf.SolverError, match="max_steps"):
        solve_pseudo_transient(model, settings=settings)
    sol = solve_pseudo_transient(model, settings=settings, raise_on_failure=False)
    assert sol.status is vf.Status.FAILED


def test_bad_settings() -> None:
    with pytest.raises(vf.InputError, match="initial_motion"):
        PseudoTransientSettings(initial_motion=2.0)
