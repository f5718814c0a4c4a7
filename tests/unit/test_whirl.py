"""Steady whirl solver: torque balance in a rotating frame."""

from __future__ import annotations

import numpy as np
import pytest
from tests.conftest import perturbed

import vortexfiber as vf
from vortexfiber.flow.registry import make_flow
from vortexfiber.loads.aero import AirDrag
from vortexfiber.loads.inertia import CentrifugalLoad
from vortexfiber.solvers.pseudo import PseudoTransientSettings
from vortexfiber.solvers.whirl import _torque_gradient, air_torque, solve_whirl

D = 10.56e-6


def _solid_body_case(n: int = 20):
    # Rankine vortex: solid-body rotation Omega0 = U / r_c inside the core, no axial flow
    u_peak, r_c = 50.0, 5e-3
    flow = make_flow(
        "swirl",
        profile="rankine",
        peak_tangential_velocity=u_peak,
        core_radius=r_c,
        axial_velocity=0.0,
        radial_velocity=0.0,
        swirl_decay_length=float("inf"),
    )
    nodes = np.column_stack([np.linspace(0.2e-3, 2.2e-3, n + 1), np.zeros(n + 1), np.zeros(n + 1)])
    section = vf.Section.circular(diameter=D, E=9.9e9, G=0.075 * 9.9e9, density=1520.0)
    model = vf.Model(vf.Rod(nodes, section)).clamp(0)
    drag = AirDrag(flow, D)
    centrifugal = CentrifugalLoad()
    model.add_load(drag).add_load(centrifugal)
    return model, drag, centrifugal, u_peak / r_c


def test_whirl_rate_of_solid_body_rotation() -> None:
    model, drag, centrifugal, omega0 = _solid_body_case()
    sol = solve_whirl(
        model,
        drag,
        centrifugal,
        omega0=0.5 * omega0,
        settings=PseudoTransientSettings(initial_motion=0.05),
    )
    assert sol.converged
    # no relative air motion at the whirl rate of the air: zero torque
    assert sol.diagnostics["omega"] == pytest.approx(omega0, rel=1e-6)
    # the fibre stays radial and straight (the centrifugal force only stretches it)
    x = sol.positions[-1]
    assert np.max(np.abs(x[:, 1:])) < 1e-9
    assert x[-1, 0] > 2.2e-3  # stretched, not shortened


def test_torque_gradient_matches_finite_differences() -> None:
    model, drag, _, omega0 = _solid_body_case(6)
    drag.frame_rotation = 0.3 * omega0
    rng = np.random.default_rng(7)
    state = perturbed(model.rod.reference_state(), 1e-5 * rng.normal(size=model.rod.n_dofs))
    terms = drag.evaluate(model.rod, state, 1.0, True)
    grad = _torque_gradient(terms.force, terms.element_jacobian, state.positions)
    eps = 1e-9
    fd = np.zeros_like(grad)
    for j in range(len(grad)):
        e = np.zeros_like(grad)
        e[j] = eps
        sp, sm = perturbed(state, e), perturbed(state, -e)
        tp = air_torque(drag.evaluate(model.rod, sp, 1.0, False).force, sp.positions)
        tm = air_torque(drag.evaluate(model.rod, sm, 1.0, False).force, sm.positions)
        fd[j] = (tp - tm) / (2 * eps)
    assert np.max(np.abs(grad - fd)) <= 1e-6 * np.max(np.abs(fd))
    # the whirl-rate derivative of the drag against finite differences
    base = drag.frame_rotation
    dom = 1e-3 * omega0
    drag.frame_rotation = base + dom
    fp = drag.evaluate(model.rod, state, 1.0, False).force
    drag.frame_rotation = base - dom
    fm = drag.evaluate(model.rod, state, 1.0, False).force
    drag.frame_rotation = base
    np.testing.assert_allclose(
        drag.omega_derivative(model.rod, state),
        (fp - fm) / (2 * dom),
        rtol=1e-6,
        atol=1e-12 * np.max(np.abs(fp)) / dom,
    )
