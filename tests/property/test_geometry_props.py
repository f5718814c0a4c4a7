"""Property tests of the signed distance of solids of revolution (Hypothesis).

Reference: brute force distance to a dense sampling of the rounded meridian (``profile_polyline``
with many points per arc) and a crossing-number inside test on that polygon.
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from vortexfiber.errors import InputError
from vortexfiber.geometry import SPINDLE_READINGS, SolidOfRevolution, paper_spindle

MM = 1e-3
ARC_POINTS = 400


def brute_force(line_zr: np.ndarray, rz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unsigned distance from points (n, 2) to a closed polyline, and inside flags."""
    a = line_zr[:-1, ::-1]
    b = line_zr[1:, ::-1]
    ab = b - a
    w = rz[:, None, :] - a[None]
    t = np.clip(np.sum(w * ab, axis=2) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    foot = a[None] + t[:, :, None] * ab[None]
    dist = np.min(np.linalg.norm(rz[:, None, :] - foot, axis=2), axis=1)
    # Crossing number along +r.
    qr, qz = rz[:, 0:1], rz[:, 1:2]
    straddle = (a[:, 1] > qz) != (b[:, 1] > qz)
    with np.errstate(divide="ignore", invalid="ignore"):
        r_cross = a[:, 0] + (qz - a[:, 1]) * ab[:, 0] / ab[:, 1]
    inside = np.count_nonzero(straddle & (r_cross > qr), axis=1) % 2 == 1
    return dist, inside


def sagitta(solid: SolidOfRevolution) -> float:
    radii = [solid.tip_edge_radius, solid.end_edge_radius, *solid.fillet_radii]
    return max(radii) * (1.0 - np.cos(np.pi / 2 / (ARC_POINTS - 1))) + 1e-15


@st.composite
def solids(draw: st.DrawFn) -> SolidOfRevolution:
    m = draw(st.integers(2, 6))
    dz = draw(st.lists(st.floats(0.5, 5.0), min_size=m - 1, max_size=m - 1))
    z = np.concatenate([[0.0], np.cumsum(dz)]) * MM
    rb = draw(st.floats(0.3, 1.0)) * MM
    r = rb + np.array(draw(st.lists(st.floats(0.2, 4.0), min_size=m, max_size=m))) * MM
    tip = draw(st.floats(0.01, 0.5)) * MM
    fillets = draw(st.lists(st.floats(0.0, 1.0), min_size=m - 2, max_size=m - 2))
    end = draw(st.floats(0.0, 0.5)) * MM
    try:
        return SolidOfRevolution(np.column_stack([z, r]), rb, tip, [f * MM for f in fillets], end)
    except InputError:
        assume(False)
        raise


@settings(max_examples=60, deadline=None)
@given(solid=solids(), seed=st.integers(0, 2**32 - 1))
def test_distance_matches_brute_force(solid: SolidOfRevolution, seed: int) -> None:
    rng = np.random.default_rng(seed)
    z0, z1 = solid.z_range
    rmax = float(np.max(solid.profile[:, 1]))
    rz = np.column_stack(
        [rng.uniform(0.0, rmax + 1 * MM, 200), rng.uniform(z0 - 1 * MM, z1 + 1 * MM, 200)]
    )
    d, normal, hess = solid.meridian_signed_distance(rz)
    dist, inside = brute_force(solid.profile_polyline(ARC_POINTS), rz)
    tol = sagitta(solid) + 1e-12
    np.testing.assert_allclose(np.abs(d), dist, atol=tol)
    clear = np.abs(d) > 2 * tol
    np.testing.assert_array_equal((d < 0)[clear], inside[clear])
    np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-12)
    # Foot point q - d n lies on the surface.
    d_foot, _, _ = solid.meridian_signed_distance(rz - d[:, None] * normal)
    assert np.max(np.abs(d_foot)) < 1e-12
    np.testing.assert_allclose(hess, np.transpose(hess, (0, 2, 1)))


@settings(max_examples=30, deadline=None)
@given(
    reading=st.sampled_from(SPINDLE_READINGS),
    theta=st.floats(-np.pi, np.pi),
    seed=st.integers(0, 2**32 - 1),
)
def test_rotation_invariance(reading: str, theta: float, seed: int) -> None:
    spindle = paper_spindle(reading)
    rng = np.random.default_rng(seed)
    p = rng.uniform([-8 * MM, -8 * MM, -1 * MM], [8 * MM, 8 * MM, 21 * MM], (100, 3))
    c, s = np.cos(theta), np.sin(theta)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    d, n, h = spindle.signed_distance(p)
    d_r, n_r, h_r = spindle.signed_distance(p @ rot.T)
    np.testing.assert_allclose(d_r, d, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(n_r, n @ rot.T, atol=1e-12)
    scale = np.abs(h).max()
    np.testing.assert_allclose(h_r, rot @ h @ rot.T, atol=1e-10 * scale)
