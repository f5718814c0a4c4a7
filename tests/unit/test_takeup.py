"""Quasi-steady take-up: the inertia and relative-air terms, their exact tangents, the whirl
border, and the limit of zero take-up speed (docs/physics.md sec. 10)."""

from __future__ import annotations

import numpy as np
import pytest
from tests.conftest import perturbed

import vortexfiber as vf
from vortexfiber.flow.registry import make_flow
from vortexfiber.loads.aero import AirDrag
from vortexfiber.loads.takeup import TakeUpInertia
from vortexfiber.rod.mesh import RodState
from vortexfiber.solvers.pseudo import PseudoTransientSettings
from vortexfiber.solvers.whirl import _torque_gradient, air_torque, solve_whirl

D = 10.56e-6


def _curved_case(n: int = 8):
    """A fibre on a helix-like curve in a swirl (no symmetry that would hide a wrong term)."""
    flow = make_flow(
        "swirl",
        profile="vatistas",
        peak_tangential_velocity=80.0,
        core_radius=1e-3,
        axial_velocity=20.0,
        radial_velocity=3.0,
        swirl_decay_length=float("inf"),
    )
    s = np.linspace(0.0, 1.0, n + 1)
    nodes = np.column_stack(
        [0.3e-3 + 1.2e-3 * s, 0.8e-3 * s**2, -2e-3 * s + 0.3e-3 * np.sin(3 * s)]
    )
    section = vf.Section.circular(diameter=D, E=9.9e9, G=0.075 * 9.9e9, density=1520.0)
    rod = vf.Rod(nodes, section)
    state = RodState(nodes.copy(), rod.reference_quaternions.copy())
    return rod, flow, state


def _fd_force_jacobian(evaluate, state: RodState, n: int, eps: float = 1e-9) -> np.ndarray:
    """d force (n*3) / d positions (n*3) by central differences."""
    jac = np.zeros((3 * n, 3 * n))
    for j in range(3 * n):
        d = np.zeros(6 * n)
        d[6 * (j // 3) + j % 3] = eps
        fp = evaluate(perturbed(state, d))[:, :3].reshape(-1)
        fm = evaluate(perturbed(state, -d))[:, :3].reshape(-1)
        jac[:, j] = (fp - fm) / (2 * eps)
    return jac


def _dense_translations(element_jacobian: np.ndarray, n: int) -> np.ndarray:
    out = np.zeros((3 * n, 3 * n))
    for e, blk in enumerate(element_jacobian):
        for a in range(2):
            for b in range(2):
                out[3 * (e + a) : 3 * (e + a) + 3, 3 * (e + b) : 3 * (e + b) + 3] += blk[
                    6 * a : 6 * a + 3, 6 * b : 6 * b + 3
                ]
    return out


def test_takeup_inertia_tangent_and_whirl_derivative_match_finite_differences() -> None:
    rod, _, state = _curved_case()
    load = TakeUpInertia(speed=6.0, omega=3e4)
    n = rod.n_nodes
    terms = load.evaluate(rod, state, 1.0, True)
    fd = _fd_force_jacobian(lambda st: load.evaluate(rod, st, 1.0, False).force, state, n)
    exact = _dense_translations(terms.element_jacobian, n)
    assert np.max(np.abs(exact - fd)) <= 1e-6 * np.max(np.abs(fd))
    # no moments
    assert np.all(terms.force[:, 3:] == 0.0)
    dom = 1.0
    load.omega = 3e4 + dom
    fp = load.evaluate(rod, state, 1.0, False).force
    load.omega = 3e4 - dom
    fm = load.evaluate(rod, state, 1.0, False).force
    load.omega = 3e4
    np.testing.assert_allclose(load.omega_derivative(rod, state), (fp - fm) / (2 * dom), rtol=1e-9)


def test_takeup_inertia_against_the_closed_forms() -> None:
    # a circle of radius R in the plane z = 0, material moving along it at U: the transport
    # force on an inner node is its lumped mass times U^2 / R towards the centre, the Coriolis
    # force 2 m Omega U e_z x t per length
    radius, n, u, om = 2e-3, 60, 6.0, 2e4
    phi = np.linspace(0.0, 0.5 * np.pi, n + 1)
    nodes = np.column_stack([radius * np.cos(phi), radius * np.sin(phi), np.zeros(n + 1)])
    section = vf.Section.circular(diameter=D, E=9.9e9, G=0.075 * 9.9e9, density=1520.0)
    rod = vf.Rod(nodes, section)
    state = RodState(nodes.copy(), rod.reference_quaternions.copy())
    f = TakeUpInertia(speed=u, omega=0.0).evaluate(rod, state, 1.0, False).force[:, :3]
    m = section.inertia_per_length()[0]
    outward = nodes / radius  # -m a: the inertial force of material turning on the circle
    k = slice(1, -1)
    # the tangent turns by the element angle dphi at each inner node: |t_i - t_(i-1)| =
    # 2 sin(dphi / 2), i.e. the lumped mass m h times U^2 / R to second order in h / R
    dphi = phi[1]
    np.testing.assert_allclose(
        f[k], m * u**2 * 2 * np.sin(dphi / 2) * outward[k], rtol=1e-9, atol=1e-22
    )
    h = radius * dphi
    assert 2 * np.sin(dphi / 2) == pytest.approx(h / radius, rel=1e-3)
    assert np.all(f[[0, -1]] == 0.0)
    fc = TakeUpInertia(speed=u, omega=om).evaluate(rod, state, 1.0, False).force[:, :3] - f
    # tangent from the head (node 0) to the tail: +e_phi; e_z x e_phi = -e_r
    chord = np.diff(nodes, axis=0)
    t = chord / np.linalg.norm(chord, axis=1)[:, None]
    np.testing.assert_allclose(
        np.sum(fc, axis=0),
        # material length l0 (the rod's reference element length) times the unit tangent
        2 * om * u * m * np.sum(rod.lengths[:, None] * np.cross([0.0, 0.0, 1.0], t), axis=0),
        rtol=1e-12,
    )


def test_drag_with_takeup_speed_tangent_matches_finite_differences() -> None:
    rod, flow, state = _curved_case()
    n = rod.n_nodes
    drag = AirDrag(flow, D, frame_rotation=2e4, axial_speed=6.0)
    terms = drag.evaluate(rod, state, 1.0, True)
    fd = _fd_force_jacobian(lambda st: drag.evaluate(rod, st, 1.0, False).force, state, n)
    exact = _dense_translations(terms.element_jacobian, n)
    assert np.max(np.abs(exact - fd)) <= 1e-6 * np.max(np.abs(fd))
    # the take-up speed enters as material moving along -t: the relative air velocity gains + U t
    still = AirDrag(flow, D, frame_rotation=2e4)
    w_take = drag.relative_velocity(state.positions, None, 0.0, False)[0]
    w_still = still.relative_velocity(state.positions, None, 0.0, False)[0]
    chord = np.diff(state.positions, axis=0)
    t = np.repeat(chord / np.linalg.norm(chord, axis=1)[:, None], 2, axis=0)
    np.testing.assert_allclose(w_take - w_still, 6.0 * t, rtol=1e-12)
    assert not np.allclose(terms.force, still.evaluate(rod, state, 1.0, False).force)
    # the whirl-rate derivative with the take-up speed
    dom = 5.0
    drag.frame_rotation = 2e4 + dom
    fp = drag.evaluate(rod, state, 1.0, False).force
    drag.frame_rotation = 2e4 - dom
    fm = drag.evaluate(rod, state, 1.0, False).force
    drag.frame_rotation = 2e4
    np.testing.assert_allclose(
        drag.omega_derivative(rod, state),
        (fp - fm) / (2 * dom),
        rtol=1e-6,
        atol=1e-9 * np.max(np.abs(fp)) / dom,
    )


def test_whirl_border_with_takeup_matches_finite_differences() -> None:
    """The torque balance row dT/dq and dT/dOmega of the bordered system, with the take-up."""
    rod, flow, state = _curved_case(6)
    drag = AirDrag(flow, D, frame_rotation=2e4, axial_speed=6.0)
    take = TakeUpInertia(speed=6.0, omega=2e4)

    def torque(st: RodState, om: float) -> float:
        drag.frame_rotation = take.omega = om
        f = drag.evaluate(rod, st, 1.0, False).force + take.evaluate(rod, st, 1.0, False).force
        return air_torque(f, st.positions)

    dterm = drag.evaluate(rod, state, 1.0, True)
    tterm = take.evaluate(rod, state, 1.0, True)
    grad = _torque_gradient(dterm.force, dterm.element_jacobian, state.positions)
    grad += _torque_gradient(tterm.force, tterm.element_jacobian, state.positions)
    eps = 1e-9
    fd = np.zeros_like(grad)
    for j in range(len(grad)):
        d = np.zeros_like(grad)
        d[j] = eps
        fd[j] = (torque(perturbed(state, d), 2e4) - torque(perturbed(state, -d), 2e4)) / (2 * eps)
    assert np.max(np.abs(grad - fd)) <= 1e-6 * np.max(np.abs(fd))
    dT = float(
        np.sum(
            (drag.omega_derivative(rod, state) + take.omega_derivative(rod, state))[:, :3]
            * np.column_stack(
                [-state.positions[:, 1], state.positions[:, 0], np.zeros(rod.n_nodes)]
            )
        )
    )
    fd_om = (torque(state, 2e4 + 5.0) - torque(state, 2e4 - 5.0)) / 10.0
    assert dT == pytest.approx(fd_om, rel=1e-6)


def _whirl(speed: float | None):
    from tests.unit.test_whirl import _solid_body_case

    model, drag, centrifugal, omega0 = _solid_body_case(12)
    take = None
    if speed is not None:
        drag.axial_speed = speed
        take = TakeUpInertia(speed=speed)
        model.add_load(take)
    sol = solve_whirl(
        model,
        drag,
        centrifugal,
        omega0=0.5 * omega0,
        settings=PseudoTransientSettings(initial_motion=0.05),
        stability_check=False,
        takeup=take,
    )
    assert sol.converged
    return sol


def test_zero_takeup_speed_is_the_steady_whirl_and_small_speeds_respond_linearly() -> None:
    plain = _whirl(None)
    zero = _whirl(0.0)
    om = plain.diagnostics["omega"]
    # the same solve: equal within the solver tolerance (1e-8 relative)
    assert zero.diagnostics["omega"] == pytest.approx(om, rel=1e-8)
    np.testing.assert_allclose(zero.state.positions, plain.state.positions, rtol=0, atol=1e-12)
    # a radial fibre in solid-body rotation: material drawn inwards is pushed forward by the
    # Coriolis force, so the fibre whirls faster than the air. The excess grows with U, more
    # slowly than U: the Coriolis torque is linear in U, the drag that balances it grows faster
    # than linearly with the relative speed (C_n ~ Re^-1/2 at these Re, f ~ |w|^1.5)
    d1 = _whirl(0.01).diagnostics["omega"] - om
    d2 = _whirl(0.02).diagnostics["omega"] - om
    assert 0 < d1 < d2
    assert 2 ** (1 / 1.5) * 0.95 < d2 / d1 < 2.0


def test_shortened_mesh_keeps_the_nodes_and_the_warm_start_is_exact_there() -> None:
    from vortexfiber.rod.resample import resample_state
    from vortexfiber.solvers.takeup import shortened_arc

    rod, _, state = _curved_case(10)
    arc = rod.arc_length
    new = shortened_arc(arc, arc[-1] - 0.35 * (arc[-1] - arc[-2]))
    np.testing.assert_array_equal(new[:-1], arc[:-1])
    # a cut closer than 30 % of an element to the node before joins that element
    merged = shortened_arc(arc, arc[-2] + 0.1 * (arc[-1] - arc[-2]))
    assert len(merged) == len(arc) - 1
    assert merged[-1] == pytest.approx(arc[-2] + 0.1 * (arc[-1] - arc[-2]))
    warm = resample_state(state, arc, new)
    np.testing.assert_array_equal(warm.positions[:-1], state.positions[:-1])
    np.testing.assert_array_equal(warm.quaternions[:-1], state.quaternions[:-1])
    # the cut node lies on the old chord, 65 % of the way along it
    np.testing.assert_allclose(
        warm.positions[-1], state.positions[-2] + 0.65 * (state.positions[-1] - state.positions[-2])
    )


def test_smooth_resample_keeps_the_element_lengths_and_the_shape() -> None:
    """A quarter circle of 10 elements carried to 40 (graded): every new chord is the chord
    of an arc of its element's length (unstretched, tests/unit/test_resample.py), the nodes lie
    on the circle to the spline's accuracy, and each frame's first director lies on the new
    centre line's tangent."""
    from vortexfiber.rod.mesh import RodState, frames_along
    from vortexfiber.rod.resample import smooth_resample_state
    from vortexfiber.rod.rotations import quaternions_to_matrices

    radius = 1e-3
    arc_old = np.linspace(0.0, 0.5 * np.pi * radius, 11)
    x_old = radius * np.column_stack(
        [np.sin(arc_old / radius), 1.0 - np.cos(arc_old / radius), np.zeros_like(arc_old)]
    )
    old = RodState(x_old, frames_along(x_old, np.array([0.0, 0.0, 1.0])))
    arc_new = arc_old[-1] * (np.linspace(0.0, 1.0, 41) ** 1.3)
    new = smooth_resample_state(old, arc_old, arc_new)
    chords = np.linalg.norm(np.diff(new.positions, axis=0), axis=1)
    h = np.diff(arc_new)
    np.testing.assert_allclose(chords[1:-2], 2 * radius * np.sin(h[1:-2] / (2 * radius)), rtol=1e-5)
    off_circle = np.abs(np.linalg.norm(new.positions - [0.0, radius, 0.0], axis=1) - radius)
    assert np.max(off_circle[:-1]) < 1e-4 * radius
    # the last chord runs on past the spline's end along its last direction: off by (part of)
    # its sagitta only
    assert off_circle[-1] < 2e-3 * radius
    d1 = quaternions_to_matrices(new.quaternions)[:, :, 0]
    t = np.diff(new.positions, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    mid = t[:-1] + t[1:]
    mid /= np.linalg.norm(mid, axis=1, keepdims=True)
    np.testing.assert_allclose(np.sum(d1[1:-1] * mid, axis=1), 1.0, atol=1e-12)
    # the frame carried over: d2 (transported from +z) stays on +z for this planar curve
    d2 = quaternions_to_matrices(new.quaternions)[:, :, 1]
    np.testing.assert_allclose(d2[:, 2], 1.0, atol=1e-9)
