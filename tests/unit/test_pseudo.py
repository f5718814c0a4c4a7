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


def test_quaternion_products_equal_the_scalar_kernel() -> None:
    from vortexfiber.rod.rotations import as_quaternions, quat_mul, quaternion_products

    rng = np.random.default_rng(3)
    p = as_quaternions(rng.normal(size=(5, 4)))
    q = as_quaternions(rng.normal(size=(5, 4)))
    ref = np.array([quat_mul(a, b) for a, b in zip(p, q, strict=True)])
    np.testing.assert_allclose(quaternion_products(p, q), ref, rtol=0, atol=1e-15)


def test_secant_predictor_continues_a_rigid_rotation_to_second_order() -> None:
    """Two states of a rod turned rigidly by 0 and a about its clamped end: the predictor for
    a step of the same pseudo-time gives the rod turned by 2a up to O(a^2) (it applies the
    change as a Newton increment), the rotations exactly, the scalar linearly; a longer step
    goes at most twice the last change; after a reset it starts from the last state."""
    from vortexfiber.rod.mesh import RodState
    from vortexfiber.rod.rotations import quat_exp, quaternion_products
    from vortexfiber.solvers.pseudo import SecantPredictor

    model = cantilever(8)
    ref = model.rod.reference_state()
    length = model.rod.length

    def turned(angle: float) -> RodState:
        qz = quat_exp(np.array([0.0, 0.0, angle]))
        c, s = np.cos(angle), np.sin(angle)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        x = ref.positions @ rot.T
        q = quaternion_products(np.broadcast_to(qz, ref.quaternions.shape), ref.quaternions)
        return RodState(x, q)

    errors = []
    for a in (0.02, 0.01):
        pred = SecantPredictor(anchor=0)
        pred.record(turned(0.0), 10.0)
        pred.record(turned(a), 12.0, dt=0.5)
        start, scalar = pred.start(turned(a), 12.0, 0.5)
        assert np.allclose(np.abs(np.sum(start.quaternions * turned(2 * a).quaternions, 1)), 1)
        assert scalar == pytest.approx(14.0)
        errors.append(np.max(np.abs(start.positions - turned(2 * a).positions)) / length)
        far, scalar = pred.start(turned(a), 12.0, 50.0)  # capped at twice the last change
        assert np.allclose(np.abs(np.sum(far.quaternions * turned(3 * a).quaternions, 1)), 1)
        assert scalar == pytest.approx(16.0)
    assert errors[0] < 0.02**2
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.05)  # second order in a
    pred.reset()
    same, _ = pred.start(turned(0.01), 12.0, 0.5)
    np.testing.assert_array_equal(same.positions, turned(0.01).positions)


def test_no_progress_ends_a_wandering_solve_and_spares_a_converging_one() -> None:
    """Residual histories measured on the default scenario (2026-12-25): a regularised step
    that jumped with a contact and wandered at 1e2 is ended 8 iterations after its best; the
    unregularised solve that climbed 1e5 times is ended at its 9th iteration; one that rose
    5000 times before converging in 14 iterations is not ended."""
    from vortexfiber.solvers.status import no_progress

    def first_stop(history: list[float], patience: int = 8) -> int | None:
        for k in range(1, len(history) + 1):
            if no_progress(history[:k], patience):
                return k - 1
        return None

    wander = [7e2, 2e2, 9e0, 9e1, 1e0, 8e1, 8e1, 6e1, 8e1, 1e2, 3e1, 8e1, 2e1, 5e1, 8e1]
    assert first_stop(wander) == 12  # best 1e0 at iteration 4
    climb = [7e-4, 2e-1, 6e1, 1e2, 8e1, 7e1, 9e1, 6e1, 4e1, 4e1, 3e1, 3e1, 5e1]
    assert first_stop(climb) == 9  # best 2e-1 at iteration 1
    converging = [4e-5, 2e-2, 2e-2, 2e-1, 2e-2, 5e-3, 1e-3, 4e-3, 3e-4, 4e-3, 8e-5, 5e-4, 3e-6,
                  2e-6, 8e-11]  # fmt: skip
    assert first_stop(converging) is None
    assert first_stop(wander, patience=0) is None
    with pytest.raises(vf.InputError, match="patience"):
        PseudoTransientSettings(patience=-1)


def test_a_solve_that_left_its_best_is_ended_after_three_iterations() -> None:
    """The residual histories of test_no_progress...: the wandering step (best 1e0 at its 4th
    iteration, then 8e1, 8e1, 6e1) is ended at its 7th iteration, the climbing unregularised
    solve at its 4th; the converging one, whose excursions above 10x its best last at most
    two iterations, is not ended."""
    from vortexfiber.solvers.status import left_its_best

    def first_stop(history: list[float]) -> int | None:
        for k in range(1, len(history) + 1):
            if left_its_best(history[:k]):
                return k - 1
        return None

    assert first_stop([7e2, 2e2, 9e0, 9e1, 1e0, 8e1, 8e1, 6e1, 8e1, 1e2]) == 7
    assert first_stop([7e-4, 2e-1, 6e1, 1e2, 8e1, 7e1, 9e1]) == 4
    converging = [4e-5, 2e-2, 2e-2, 2e-1, 2e-2, 5e-3, 1e-3, 4e-3, 3e-4, 4e-3, 8e-5, 5e-4, 3e-6,
                  2e-6, 8e-11]  # fmt: skip
    assert first_stop(converging) is None
    assert not left_its_best([1.0, 1.0, 100.0, 100.0, 100.0], count=0)


def test_rotational_damping_jacobian_matches_finite_differences() -> None:
    """The damper's moment -c l^3/12 log(q q_prev^-1) and its node Jacobian (the compiled
    kernel) against central differences under the solvers' own rotation update."""
    from vortexfiber.rod.assembly import update_state
    from vortexfiber.rod.mesh import RodState
    from vortexfiber.solvers.pseudo import _Damper

    rng = np.random.default_rng(7)
    n = 6
    seg = rng.uniform(1e-4, 3e-4, n)
    damper = _Damper(seg, rotational=True)
    damper.c = 2.5e3
    x = rng.normal(size=(n, 3)) * 1e-3
    q_prev = rng.normal(size=(n, 4))
    q_prev /= np.linalg.norm(q_prev, axis=1)[:, None]
    damper.set_previous(RodState(x, q_prev))
    # rotations since the last step of 0.3 to 2.5 rad (both branches of J_l^-1's coefficient)
    theta = rng.normal(size=(n, 3))
    theta *= (np.linspace(0.3, 2.5, n) / np.linalg.norm(theta, axis=1))[:, None]
    d = np.zeros((n, 6))
    d[:, 3:] = theta
    xq, qq = np.empty_like(x), np.empty_like(q_prev)
    update_state(x, q_prev, d.reshape(-1), 1.0, xq, qq)
    terms = damper.terms(RodState(xq, qq))
    cr = damper.c * seg**3 / 12.0
    # the moment is -c_r times the rotation vector since the last step
    np.testing.assert_allclose(terms.force[:, 3:], -cr[:, None] * theta, rtol=1e-10)
    h = 1e-6
    for k in range(3):
        dk = np.zeros((n, 6))
        dk[:, 3 + k] = h
        out = []
        for sign in (1.0, -1.0):
            xs, qs = np.empty_like(x), np.empty_like(qq)
            update_state(xq, qq, sign * dk.reshape(-1), 1.0, xs, qs)
            out.append(damper.terms(RodState(xs, qs)).force[:, 3:])
        fd = (out[0] - out[1]) / (2 * h)
        np.testing.assert_allclose(
            terms.node_jacobian[:, 3:, 3 + k], fd, rtol=1e-6, atol=1e-9 * float(cr.max())
        )


def test_a_failed_plain_retry_doubles_the_wait_up_to_64_steps() -> None:
    """After a failed unregularised solve the march retries it once the residual has fallen
    to plain_retry_fraction of it, or after 8 steps; a retry after the wait that fails again
    (the residual had not fallen) doubles the wait, up to 64 steps."""
    from vortexfiber.solvers.pseudo import DampingController

    ctl = DampingController(1.0, PseudoTransientSettings())
    res = 1e-6  # below switch_residual: the plain solve is due whenever the wait allows
    assert ctl.plain_due(res)
    ctl.plain_failed(res)

    def steps_until_due(residual: float) -> int:
        k = 1
        while not ctl.plain_due(residual):
            k += 1
        return k

    waits = []
    for _ in range(5):
        waits.append(steps_until_due(res))  # the residual stays where it failed
        ctl.plain_failed(res)
    assert waits == [9, 17, 33, 65, 65]
    # a residual that falls tenfold brings the retry forward, and its failure keeps the wait
    assert steps_until_due(0.1 * res) == 1
    ctl.plain_failed(0.1 * res)
    assert steps_until_due(0.1 * res) == 65
