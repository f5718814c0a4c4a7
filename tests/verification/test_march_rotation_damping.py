"""The steady whirl's march damps the node rotations (PseudoTransientSettings.rotation_damping):
it ends at the same steady whirl as the march without, and it gets the default scenario on 60
elements from the laid-back start, where the undamped twist stalled the march at any
regularisation (the solver docstring gives the measurements)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import vortexfiber as vf
from vortexfiber.config import apply_overrides, load_preset
from vortexfiber.scenario import pseudo_settings
from vortexfiber.scenario_problem import build_problem
from vortexfiber.solvers.whirl import solve_whirl


def _march(elements: int, rotation_damping: bool, **kw):
    s = apply_overrides(load_preset(), [f"mesh.elements={elements}", "solver.coarse_elements=0"])
    p = build_problem(s)
    settings = replace(pseudo_settings(p), rotation_damping=rotation_damping)
    return solve_whirl(
        p.model,
        p.drag,
        p.centrifugal,
        initial=p.initial,
        settings=settings,
        stability_check=False,
        **kw,
    )


@pytest.mark.slow
def test_damped_rotations_reach_the_same_steady_whirl() -> None:
    on, off = _march(100, True), _march(100, False)
    assert on.converged and off.converged
    assert on.diagnostics["omega"] == pytest.approx(off.diagnostics["omega"], rel=1e-7)
    # the same shape to within the solves' tolerance (a 10 um diameter fibre)
    np.testing.assert_allclose(on.positions[-1], off.positions[-1], rtol=0, atol=1e-9)
    # and fewer Newton iterations in failed steps (155 against 221 on 2026-12-25)
    wasted = [sum(h.iterations for h in sol.history if not h.converged) for sol in (on, off)]
    assert wasted[0] < wasted[1]


@pytest.mark.slow
def test_damped_rotations_let_the_coarse_march_converge() -> None:
    with pytest.raises(vf.SolverError, match="stalled"):
        _march(60, False)
    sol = _march(60, True)
    assert sol.converged
    # the whirl rate of the 100-element mesh to within the mesh error (14397.5 rad/s there)
    assert sol.diagnostics["omega"] == pytest.approx(14397.5, rel=0.01)
