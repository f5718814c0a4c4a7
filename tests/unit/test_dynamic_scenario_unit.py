"""Unit tests of the dynamic scenario's helpers: impact stiffness, the resolution hint."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from vortexfiber.config import load_preset
from vortexfiber.rod.mesh import RodState
from vortexfiber.rod.rotations import quat_exp, quat_mul
from vortexfiber.scenario import build_problem, impact_stiffness
from vortexfiber.scenario_dynamic import RESOLVED_ELEMENT, release_state, resolution_hint


@pytest.fixture(scope="module")
def problem():
    s = load_preset()
    return build_problem(replace(s, mesh=replace(s.mesh, elements=40)))


def test_dynamic_walls_stop_an_impact_within_the_allowed_penetration(problem) -> None:
    from vortexfiber.scenario_dynamic import solve_dynamic_scenario

    p = problem
    v = 20.0
    s20 = replace(p.scenario, contact=replace(p.scenario.contact, impact_speed=v))
    k = impact_stiffness(p.fibre.linear_mass, s20, p.allowed_penetration)
    # kinetic energy per length m' v^2 / 2 = k x^2 / 2 at x = allowed penetration
    assert v * math.sqrt(p.fibre.linear_mass / k) == pytest.approx(p.allowed_penetration)
    assert p.contact.stiffness < k  # the static walls are softer
    dyn = replace(
        s20,
        solver=replace(p.scenario.solver, mode="dynamic", t_end=2e-6, output_interval=1e-6),
    )
    run = solve_dynamic_scenario(dyn)
    walls = run.diagnostics["penalty_stiffness_walls"]
    assert walls == [k, k]  # spindle and casing, raised for impacts
    # the default (0) keeps the static walls
    dyn0 = replace(dyn, contact=p.scenario.contact)
    walls0 = solve_dynamic_scenario(dyn0).diagnostics["penalty_stiffness_walls"]
    assert walls0 == [p.contact.stiffness] * 2


def test_resolution_hint_names_the_mesh_settings(problem) -> None:
    start = release_state(problem, 0.2e-3)
    assert resolution_hint(problem, start) == ""
    assert resolution_hint(problem, None) == ""
    # the tail node twisted 170 deg against its neighbour about the fibre axis (z)
    q = start.quaternions.copy()
    q[-1] = quat_mul(quat_exp(np.array([0.0, 0.0, math.radians(170.0)])), q[-1])
    hint = resolution_hint(problem, RodState(start.positions, q))
    assert "element 39" in hint and "170 deg" in hint
    assert "mesh.elements" in hint and "mesh.grading" in hint
    longest = float(np.max(np.diff(problem.model.rod.arc_length)))
    assert f"about {math.ceil(40 * longest / RESOLVED_ELEMENT)}" in hint
