"""Configuration-dependent loads on the rod: penalty contact and air drag (tangents, balance)."""

from __future__ import annotations

import numpy as np
import pytest
from tests.conftest import dense_tangent, fd_tangent, perturbed

import vortexfiber as vf
from vortexfiber.flow.registry import make_flow
from vortexfiber.geometry import paper_spindle
from vortexfiber.loads.aero import AirDrag
from vortexfiber.loads.contact import PenaltyContact, penalty
from vortexfiber.loads.drag import drag_per_length

D = 10.56e-6  # viscose fibre diameter, m


class Cylinder:
    """Solid cylinder of radius R about the z axis (analytic signed distance)."""

    def __init__(self, radius: float) -> None:
        self.radius = radius

    def signed_distance(self, p: np.ndarray):
        r = np.hypot(p[:, 0], p[:, 1])
        er = np.column_stack([p[:, 0] / r, p[:, 1] / r, np.zeros(len(p))])
        et = np.column_stack([-p[:, 1] / r, p[:, 0] / r, np.zeros(len(p))])
        hess = et[:, :, None] * et[:, None, :] / r[:, None, None]
        return r - self.radius, er, hess


def test_penalty_is_c1() -> None:
    k, delta = 3.0, 0.2
    g = np.array([-1e-12, 1e-12, delta - 1e-12, delta + 1e-12])
    p, dp = penalty(g, k, delta)
    assert p[0] == pytest.approx(p[1], abs=1e-10)
    assert dp[0] == pytest.approx(dp[1], abs=1e-10)
    assert p[2] == pytest.approx(0.0, abs=1e-10) and p[3] == 0.0
    gs = np.linspace(-0.3, 0.3, 61)
    pp, dpp = penalty(gs, k, delta)
    np.testing.assert_allclose(np.gradient(pp, gs)[1:-1], dpp[1:-1], atol=0.05)


def test_rod_pressed_on_cylinder_carries_the_load() -> None:
    # a straight rod along z lying on a cylinder of radius 1 mm, pushed inward by a uniform
    # load q; both ends pinned at the surface: the contact force equals the total load and the
    # penetration stays within the bound
    radius, q, length = 1e-3, 0.2, 4e-3
    fraction = 0.1
    n = 40
    r0 = radius + D / 2
    nodes = np.column_stack([np.full(n + 1, r0), np.zeros(n + 1), np.linspace(0, length, n + 1)])
    section = vf.Section.circular(diameter=D, E=9.9e9)
    model = vf.Model(vf.Rod(nodes, section))
    model.fix(0, "x y z rz").fix(-1, "y z")
    model.add_distributed_force([-q, 0.0, 0.0])
    contact = PenaltyContact.from_allowed_penetration(
        Cylinder(radius), diameter=D, load_per_length=q, penetration_fraction=fraction
    )
    model.add_load(contact)
    sol = vf.solve_static(model, increments=4)
    x = sol.positions[-1]
    terms = contact.evaluate(model.rod, sol.state, 1.0, False)
    # away from the pinned ends (which take part of the load as reactions) the rod lies flat
    # and every node's contact force balances its share of the load
    mid = slice(10, 31)
    carried = -terms.force[mid, 0]
    applied = q * model.rod.segment_lengths()[mid]
    np.testing.assert_allclose(-carried, applied, rtol=1e-4)  # bending ripple from the ends
    pen = contact.last_info["max_penetration"]
    assert 0 < pen <= fraction * D
    gap = np.hypot(x[:, 0], x[:, 1]) - radius - D / 2
    assert np.min(gap) >= -fraction * D


def test_contact_and_drag_tangents_match_finite_differences() -> None:
    spindle = paper_spindle()
    flow = make_flow("swirl", wall=spindle)
    n = 8
    # a rod near the spindle tip, part of it within the contact range
    nodes = np.column_stack(
        [np.linspace(0.6e-3, 1.4e-3, n + 1), np.zeros(n + 1), np.linspace(-0.2e-3, 2.5e-3, n + 1)]
    )
    section = vf.Section.circular(diameter=D, E=9.9e9, G=0.075 * 9.9e9)
    model = vf.Model(vf.Rod(nodes, section)).clamp(0)
    model.add_load(AirDrag(flow, D))
    contact = PenaltyContact(spindle, radius=D / 2, stiffness=2e4, smoothing=2e-6)
    model.add_load(contact)
    rng = np.random.default_rng(3)
    state = perturbed(model.rod.reference_state(), 2e-5 * rng.normal(size=model.rod.n_dofs))
    # push two nodes into the contact zone
    g, nrm, _ = contact.gaps(state.positions)
    pos = state.positions.copy()
    for i in (3, 4):
        pos[i] -= (g[i] + 0.5e-6) * nrm[i]
    state = vf.RodState(pos, state.quaternions)
    contact.evaluate(model.rod, state, 1.0, False)
    assert contact.last_info["contact_nodes"] >= 2
    k = dense_tangent(model, state)
    kfd = fd_tangent(model, state, eps=1e-10)
    free = ~model.fixed_mask()
    err = np.max(np.abs(k - kfd)[np.ix_(free, free)]) / np.max(np.abs(k))
    assert err < 1e-6


def test_drag_load_integrates_the_law() -> None:
    # uniform cross flow on a straight fibre: total force = f_perp * L exactly
    u = np.array([0.0, 80.0, 0.0])
    flow = make_flow("uniform", velocity=u)
    length = 2e-3
    nodes = np.linspace([0, 0, 0], [length, 0, 0], 11)
    model = vf.Model(vf.Rod(nodes, vf.Section.circular(diameter=D, E=9.9e9)))
    drag = AirDrag(flow, D)
    terms = drag.evaluate(model.rod, model.rod.reference_state(), 1.0, False)
    f = drag_per_length(u[None, :], np.array([[1.0, 0, 0]]), D, flow.density, flow.viscosity)
    np.testing.assert_allclose(terms.force[:, :3].sum(axis=0), f[0] * length, rtol=1e-12)
    assert np.all(terms.force[:, 3:] == 0)
    # half the load factor, half the force
    half = drag.evaluate(model.rod, model.rod.reference_state(), 0.5, False)
    np.testing.assert_allclose(half.force, 0.5 * terms.force)
