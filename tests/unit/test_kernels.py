"""The compiled load kernels against independent numpy formulas and finite differences."""

from __future__ import annotations

import numpy as np
import pytest

import vortexfiber as vf
from vortexfiber.loads.drag import NORMAL_DRAG_LAWS, TANGENTIAL_DRAG_LAWS
from vortexfiber.scenario import build_problem


@pytest.fixture(scope="module")
def problem():
    sc = vf.apply_overrides(vf.load_preset("mvs-viscose-19.4tex"), ["mesh.elements=40"])
    p = build_problem(sc)
    p.drag.frame_rotation = 1.4e4
    return p


@pytest.mark.parametrize("name", [*NORMAL_DRAG_LAWS, *TANGENTIAL_DRAG_LAWS])
def test_reduced_pair_equals_the_public_law(name: str) -> None:
    law = (NORMAL_DRAG_LAWS | TANGENTIAL_DRAG_LAWS)[name]
    rng = np.random.default_rng(5)
    for re in (
        10.0 ** rng.uniform(-6.0, 5.0, 300),  # every branch at once
        rng.uniform(20.0, 200.0, 50),  # one branch only
        rng.uniform(1e-4, 0.05, 50),
        np.array([0.7, 0.8, 0.9, 0.1, 10.0]),  # branch points
    ):
        g, dg = law.reduced_pair(re)
        np.testing.assert_allclose(g, law.re_times_coefficient(re), rtol=1e-15, atol=0.0)
        np.testing.assert_allclose(
            dg, law.re_times_coefficient_derivative(re), rtol=1e-15, atol=0.0
        )
        g2, dg2 = law.reduced_pair(re, derivative=False)
        np.testing.assert_array_equal(g2, g)
        assert not np.any(dg2)


def test_omega_derivative_reused_and_exact(problem) -> None:
    """d force / d Omega: the value kept by the tangent evaluation, a fresh one, and central
    differences in the whirl rate agree."""
    p = problem
    rod, drag = p.model.rod, p.drag
    rng = np.random.default_rng(2)
    state = p.model.impose(p.initial, 1.0)
    state = vf.RodState(state.positions + 1e-6 * rng.normal(size=state.positions.shape),
                        state.quaternions)  # fmt: skip
    drag.evaluate(rod, state, 0.8, True)
    kept = drag.omega_derivative(rod, state, 0.8)
    other = vf.RodState(state.positions.copy(), state.quaternions)
    other.positions[3, 0] += 1e-9  # another state: the kept value must not be used
    fresh_other = drag.omega_derivative(rod, other, 0.8)
    assert np.max(np.abs(fresh_other - kept)) > 0.0
    drag._omega_cache = None
    fresh = drag.omega_derivative(rod, state, 0.8)
    np.testing.assert_allclose(kept, fresh, rtol=0.0, atol=1e-15 * np.max(np.abs(fresh)))
    om = drag.frame_rotation
    h = 1e-4 * om
    try:
        drag.frame_rotation = om + h
        fp = drag.evaluate(rod, state, 0.8, False).force
        drag.frame_rotation = om - h
        fm = drag.evaluate(rod, state, 0.8, False).force
    finally:
        drag.frame_rotation = om
    fd = (fp - fm) / (2 * h)
    assert np.max(np.abs(fd - fresh)) <= 1e-6 * np.max(np.abs(fresh))


def test_contact_kernel_against_the_penalty_formula(problem) -> None:
    p = problem
    rod, contact = p.model.rod, p.contact
    x = p.initial.positions.copy()
    # push every other node into the spindle and the rest into the smoothing layer
    d, n, _ = p.spindle.signed_distance(x)
    gap = np.where(np.arange(len(x)) % 2 == 0, -0.3, 0.4) * contact.smoothing
    x += ((gap + contact.radius) - d)[:, None] * n
    state = vf.RodState(x, p.initial.quaternions)
    terms = contact.evaluate(rod, state, 1.0, True)
    d, n, hess = p.spindle.signed_distance(x)
    g = d - contact.radius
    k, delta = contact.stiffness, contact.smoothing
    pr = np.where(
        g < 0, k * (0.5 * delta - g), np.where(g < delta, k * (delta - g) ** 2 / (2 * delta), 0)
    )
    dp = np.where(g < 0, -k, np.where(g < delta, -k * (delta - g) / delta, 0.0))
    ell = rod.segment_lengths()
    ref_f = (ell * pr)[:, None] * n
    ref_j = ell[:, None, None] * (
        dp[:, None, None] * n[:, :, None] * n[:, None, :] + pr[:, None, None] * hess
    )
    scale_f = np.max(np.abs(ref_f))
    np.testing.assert_allclose(terms.force[:, :3], ref_f, rtol=0, atol=1e-14 * scale_f)
    assert not np.any(terms.force[:, 3:])
    np.testing.assert_allclose(
        terms.node_jacobian[:, :3, :3], ref_j, rtol=0, atol=1e-14 * np.max(np.abs(ref_j))
    )
    assert not np.any(terms.node_jacobian[:, 3:, :]) and not np.any(terms.node_jacobian[:, :, 3:])
    assert terms.info["contact_nodes"] == int(np.count_nonzero(pr > 0)) > 0
    assert terms.info["max_penetration"] == pytest.approx(max(0.0, float(-g.min())), rel=1e-12)
