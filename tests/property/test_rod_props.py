"""Property-based invariants of the rod element and assembly (Hypothesis)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from tests.conftest import dense_tangent, fd_tangent, perturbed

import vortexfiber as vf
from vortexfiber.rod.rotations import (
    quat_exp,
    quat_log,
    quat_mul,
    quat_to_matrix,
    quaternion_from_matrix,
    rotation_vectors,
)

vec = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).map(np.array)


def _random_rod(seed: int, kind: str) -> vf.Rod:
    rng = np.random.default_rng(seed)
    n = 5
    if kind == "straight":
        nodes = np.linspace([0, 0, 0], [1.0, 0.2, -0.1], n)
    elif kind == "arc":
        nodes = vf.arc_nodes(0.4, 2.0, n - 1)
    else:  # helix
        s = np.linspace(0, 3.0, n)
        nodes = np.column_stack([0.3 * np.cos(s), 0.3 * np.sin(s), 0.2 * s])
    ea, ga, gj = rng.uniform(5, 50, 3)
    ei = tuple(rng.uniform(0.5, 3.0, 2))
    return vf.Rod(nodes, vf.Section(EA=ea, GA=ga, EI=ei, GJ=gj), normal=rng.normal(size=3))


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    kind=st.sampled_from(["straight", "arc", "helix"]),
    amp=st.floats(0.01, 0.6),
)
def test_tangent_matches_finite_differences(seed: int, kind: str, amp: float) -> None:
    rod = _random_rod(seed, kind)
    model = vf.Model(rod).clamp(0).add_force(-1, [0.1, 0.3, -0.2])
    rng = np.random.default_rng(seed + 1)
    state = perturbed(rod.reference_state(), amp * rng.normal(size=rod.n_dofs))
    k = dense_tangent(model, state)
    kfd = fd_tangent(model, state)
    free = ~model.fixed_mask()
    a, b = k[np.ix_(free, free)], kfd[np.ix_(free, free)]
    assert np.max(np.abs(a - b)) <= 1e-6 * np.max(np.abs(a))


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    kind=st.sampled_from(["straight", "arc", "helix"]),
    shift=vec,
    rotvec=vec,
)
def test_rigid_motion_gives_zero_residual(seed: int, kind: str, shift, rotvec) -> None:
    rod = _random_rod(seed, kind)
    model = vf.Model(rod)  # unconstrained: the residual itself is checked
    rot = quat_exp(3.0 * rotvec)
    r = quat_to_matrix(rot)
    x = rod.nodes @ r.T + shift
    q = np.array([quat_mul(rot, qi) for qi in rod.reference_quaternions])
    res, _, _ = model.residual(vf.RodState(x, q), 1.0, False)
    scale = float(np.max(rod.ck)) / rod.length
    assert np.max(np.abs(res)) <= 1e-10 * scale
    assert model.energy(vf.RodState(x, q)) <= 1e-20 * scale


@settings(max_examples=100, deadline=None)
@given(v=vec, scale=st.floats(0.0, 3.1))
def test_rotation_round_trips(v, scale: float) -> None:
    n = np.linalg.norm(v)
    theta = v / n * scale if n > 1e-6 else np.zeros(3)
    q = quat_exp(theta)
    assert abs(np.linalg.norm(q) - 1) < 1e-14
    np.testing.assert_allclose(quat_log(q), theta, atol=1e-12)
    np.testing.assert_allclose(rotation_vectors(q[None])[0], theta, atol=1e-12)
    np.testing.assert_allclose(
        quaternion_from_matrix(quat_to_matrix(q)[None])[0] * np.sign(q[0] or 1),
        q * np.sign(q[0] or 1),
        atol=1e-12,
    )
    # composition: exp(a) exp(-a) = identity
    ident = quat_mul(q, quat_exp(-theta))
    np.testing.assert_allclose(ident, [1, 0, 0, 0], atol=1e-14)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_stress_free_reference(seed: int) -> None:
    for kind in ("straight", "arc", "helix"):
        rod = _random_rod(seed, kind)
        res, _, _ = vf.Model(rod).residual(rod.reference_state(), 0.0, False)
        assert np.max(np.abs(res)) < 1e-11 * float(np.max(rod.ck)) / rod.length
