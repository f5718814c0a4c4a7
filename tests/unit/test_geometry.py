"""Unit tests of the spindle geometry: exact signed distance, derivatives, presets, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vortexfiber.errors import InputError
from vortexfiber.geometry import (
    AXIS_FLOOR,
    SPINDLE_READINGS,
    SolidOfRevolution,
    Spindle,
    paper_spindle,
)

MM = 1e-3
R0 = 0.55 * MM  # paper: bore diameter 1.1 mm
RHO = 0.1 * MM  # default tip edge radius


@pytest.fixture(scope="module")
def spindle() -> Spindle:
    return paper_spindle()


def cyl(r: np.ndarray, theta: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Cartesian points (n, 3) from cylindrical coordinates."""
    return np.column_stack([r * np.cos(theta), r * np.sin(theta), z])


def azimuthal_hessian(theta: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """coef * e_theta e_theta, shape (n, 3, 3)."""
    et = np.column_stack([-np.sin(theta), np.cos(theta), np.zeros_like(theta)])
    return coef[:, None, None] * et[:, :, None] * et[:, None, :]


def meridian_hessian_3d(theta: np.ndarray, h2: np.ndarray) -> np.ndarray:
    """Lift a (n, 2, 2) (r, z) hessian into 3D at azimuth theta (no azimuthal term)."""
    er = np.column_stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)])
    ez = np.tile([0.0, 0.0, 1.0], (theta.size, 1))
    basis = np.stack([er, ez], axis=1)  # (n, 2, 3)
    return np.einsum("nai,nab,nbj->nij", basis, h2, basis)


def fd_normal_and_hessian(
    geom: SolidOfRevolution, p: np.ndarray, h: float = 1e-8
) -> tuple[np.ndarray, np.ndarray]:
    """Central differences of d (-> normal) and of the normal (-> hessian)."""
    n_fd = np.empty_like(p)
    h_fd = np.empty((p.shape[0], 3, 3))
    for j in range(3):
        dp = np.zeros(3)
        dp[j] = h
        dpl, npl, _ = geom.signed_distance(p + dp)
        dmi, nmi, _ = geom.signed_distance(p - dp)
        n_fd[:, j] = (dpl - dmi) / (2 * h)
        h_fd[:, :, j] = (npl - nmi) / (2 * h)
    return n_fd, h_fd


# ----------------------------------------------------------------- analytic surfaces


@pytest.mark.parametrize(
    ("z_foot", "half_angle_deg"),
    [(3.0 * MM, 10.0), (8.0 * MM, 30.0)],
)
@pytest.mark.parametrize("offset", [0.05 * MM, 0.4 * MM, -0.05 * MM])
def test_cone_gap_normal_hessian(
    spindle: Spindle, z_foot: float, half_angle_deg: float, offset: float
) -> None:
    a = math.radians(half_angle_deg)
    # Full-angle reading: r = r0 + H tan(10 deg), then r1 + (H - 5.25 mm) tan(30 deg).
    r1 = R0 + 5.25 * MM * math.tan(math.radians(10.0))
    r_foot = (
        R0 + z_foot * math.tan(a) if z_foot < 5.25 * MM else r1 + (z_foot - 5.25 * MM) * math.tan(a)
    )
    theta = np.array([0.0, 0.7, 2.5, -1.9])
    r = np.full(4, r_foot + offset * math.cos(a))
    z = np.full(4, z_foot - offset * math.sin(a))
    d, normal, hess = spindle.signed_distance(cyl(r, theta, z))
    np.testing.assert_allclose(d, offset, rtol=1e-12, atol=1e-18)
    expected_n = np.column_stack(
        [math.cos(a) * np.cos(theta), math.cos(a) * np.sin(theta), np.full(4, -math.sin(a))]
    )
    np.testing.assert_allclose(normal, expected_n, atol=1e-14)
    # Flat in the meridian: only the azimuthal curvature cos(a) / r remains.
    np.testing.assert_allclose(
        hess, azimuthal_hessian(theta, math.cos(a) / r), rtol=1e-12, atol=1e-9
    )


def test_cylinder_part(spindle: Spindle) -> None:
    r2 = spindle.section_radii[2]
    theta = np.array([0.3, 3.0])
    for offset in (0.02 * MM, 1.0 * MM, -0.3 * MM):
        r = np.full(2, r2 + offset)
        d, normal, hess = spindle.signed_distance(cyl(r, theta, np.full(2, 15.0 * MM)))
        np.testing.assert_allclose(d, offset, rtol=1e-12)
        np.testing.assert_allclose(
            normal, np.column_stack([np.cos(theta), np.sin(theta), np.zeros(2)]), atol=1e-15
        )
        np.testing.assert_allclose(hess, azimuthal_hessian(theta, 1.0 / r), rtol=1e-12, atol=1e-9)


def test_points_in_the_bore(spindle: Spindle) -> None:
    theta = np.array([0.0, 1.0, 4.0])
    r = np.array([0.1, 0.3, 0.54]) * MM
    z = np.array([2.0, 8.0, 14.0]) * MM
    d, normal, hess = spindle.signed_distance(cyl(r, theta, z))
    np.testing.assert_allclose(d, R0 - r, rtol=1e-12)
    np.testing.assert_allclose(
        normal, -np.column_stack([np.cos(theta), np.sin(theta), np.zeros(3)]), atol=1e-15
    )
    # n_r = -1: the bore is concave around the axis, curvature -1/r.
    np.testing.assert_allclose(hess, azimuthal_hessian(theta, -1.0 / r), rtol=1e-12, atol=1e-9)


def test_point_on_axis_is_finite(spindle: Spindle) -> None:
    d, normal, hess = spindle.signed_distance(np.array([[0.0, 0.0, 5.0 * MM]]))
    assert d[0] == pytest.approx(R0, rel=1e-14)
    np.testing.assert_allclose(normal[0], [-1.0, 0.0, 0.0])
    assert hess[0, 1, 1] == pytest.approx(-1.0 / AXIS_FLOOR)
    assert np.all(np.isfinite(hess))


@pytest.mark.parametrize("beta_deg", [185.0, 220.0, 270.0, 300.0, 355.0])
@pytest.mark.parametrize("radius", [0.03 * MM, 0.13 * MM, 0.3 * MM])
def test_rounded_tip_against_circle(spindle: Spindle, beta_deg: float, radius: float) -> None:
    # Default nose: tip wall 2 * rho, semicircle of radius rho about (r0 + rho, rho).
    c_r, c_z = R0 + RHO, RHO
    beta = math.radians(beta_deg)
    u = np.array([math.cos(beta), math.sin(beta)])
    theta = np.array([0.4, 2.2])
    r = np.full(2, c_r + radius * u[0])
    z = np.full(2, c_z + radius * u[1])
    d, normal, hess = spindle.signed_distance(cyl(r, theta, z))
    np.testing.assert_allclose(d, radius - RHO, rtol=1e-12, atol=1e-19)
    np.testing.assert_allclose(normal[:, 2], u[1], atol=1e-13)
    np.testing.assert_allclose(np.hypot(normal[:, 0], normal[:, 1]), abs(u[0]), atol=1e-13)
    h2 = np.tile((np.eye(2) - np.outer(u, u)) / radius, (2, 1, 1))
    expected = meridian_hessian_3d(theta, h2) + azimuthal_hessian(theta, u[0] / r)
    np.testing.assert_allclose(hess, expected, rtol=1e-11, atol=1e-6)


def test_foremost_tip_point(spindle: Spindle) -> None:
    # Upstream on the line r = r0 + rho the nearest point is the nose front at z = 0.
    p = cyl(np.array([R0 + RHO]), np.array([0.0]), np.array([-0.5 * MM]))
    d, normal, _ = spindle.signed_distance(p)
    assert d[0] == pytest.approx(0.5 * MM, rel=1e-12)
    np.testing.assert_allclose(normal[0], [0.0, 0.0, -1.0], atol=1e-14)


def test_sharp_corner_branch() -> None:
    # Tube with sharp end edges: near the outer end corner the nearest point is the corner.
    solid = SolidOfRevolution(
        [(0.0, 1.0 * MM), (10.0 * MM, 1.0 * MM)], bore_radius=0.5 * MM, tip_edge_radius=0.2 * MM
    )
    a, b = 0.3 * MM, 0.4 * MM
    theta = np.array([1.0])
    p = cyl(np.array([1.0 * MM + a]), theta, np.array([10.0 * MM + b]))
    d, normal, hess = solid.signed_distance(p)
    assert d[0] == pytest.approx(0.5 * MM, rel=1e-12)
    u = np.array([a, b]) / (0.5 * MM)
    np.testing.assert_allclose(normal[0], [u[0] * math.cos(1.0), u[0] * math.sin(1.0), u[1]])
    h2 = ((np.eye(2) - np.outer(u, u)) / (0.5 * MM))[None]
    r = np.array([1.0 * MM + a])
    expected = meridian_hessian_3d(theta, h2) + azimuthal_hessian(theta, u[0] / r)
    np.testing.assert_allclose(hess, expected, rtol=1e-12, atol=1e-9)
    # Inside the wall near that (convex) corner the distance is to the nearer face.
    d_in, _, _ = solid.signed_distance(cyl(np.array([0.9 * MM]), theta, np.array([9.95 * MM])))
    assert d_in[0] == pytest.approx(-0.05 * MM, rel=1e-12)


# ----------------------------------------------------------------- derivatives


def near_surface_points() -> np.ndarray:
    """Points (n, 3) within a fillet radius of every kind of piece, off the medial axis."""
    rz = np.array(
        [
            [0.62, -0.02],  # nose, inner edge arc (air)
            [0.66, 0.05],  # inside the nose
            [0.80, 0.08],  # nose, outer edge arc (air)
            [0.78, 0.6],  # lip cylinder
            [0.77, 1.134],  # concave lip-cone fillet (air)
            [1.00, 2.5],  # first cone
            [1.50, 5.24],  # concave cone-break fillet (air)
            [1.40, 5.26],  # inside the wall at the break
            [3.00, 8.0],  # second cone
            [4.911, 11.142],  # convex cone-cylinder fillet (air)
            [4.834, 11.163],  # inside, under that fillet
            [4.95, 20.05],  # outer end edge arc
            [2.00, 20.2],  # end face
            [0.45, 20.05],  # inner end edge (air, in the bore beyond the end)
            [0.40, 10.0],  # bore
        ]
    )
    theta = np.linspace(0.1, 5.9, rz.shape[0])
    return cyl(rz[:, 0] * MM, theta, rz[:, 1] * MM)


def sharp_cone() -> tuple[SolidOfRevolution, np.ndarray]:
    """A cone with sharp corners everywhere but the tip, and air points near the corners."""
    solid = SolidOfRevolution(
        [(0.0, 1.0 * MM), (2.0 * MM, 1.2 * MM), (4.0 * MM, 2.0 * MM), (6.0 * MM, 2.0 * MM)],
        bore_radius=0.5 * MM,
        tip_edge_radius=0.2 * MM,
    )
    n1 = np.array([1.0, -0.1]) / math.hypot(1.0, 0.1)  # outward (r, z) normals at z = 2 mm
    n2 = np.array([1.0, -0.4]) / math.hypot(1.0, 0.4)
    bis = (n1 + n2) / np.linalg.norm(n1 + n2)
    ang = math.radians(-7.0)  # between the normals (1, 0) and (0.970, -0.243) at z = 4 mm
    rz = np.array(
        [
            [2.0 + 0.3 * math.cos(ang), 4.0 + 0.3 * math.sin(ang)],  # convex corner, air
            [2.1, 6.2],  # outer end corner, air
            [0.4, 6.1],  # inner end corner, air (in the bore beyond the end)
            [1.2 - 0.2 * bis[0], 2.0 - 0.2 * bis[1]],  # concave corner, inside the wall
        ]
    )
    theta = np.array([0.5, 1.5, 2.5, 3.5])
    return solid, cyl(rz[:, 0] * MM, theta, rz[:, 1] * MM)


CASES = ["paper", "sharp"]


def case(name: str) -> tuple[SolidOfRevolution, np.ndarray]:
    if name == "paper":
        return paper_spindle(), near_surface_points()
    return sharp_cone()


@pytest.mark.parametrize("name", CASES)
def test_normal_is_gradient_of_distance(name: str) -> None:
    geom, p = case(name)
    _, normal, _ = geom.signed_distance(p)
    n_fd, _ = fd_normal_and_hessian(geom, p)
    np.testing.assert_allclose(normal, n_fd, atol=1e-7)
    np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-14)


@pytest.mark.parametrize("name", CASES)
def test_hessian_is_gradient_of_normal(name: str) -> None:
    geom, p = case(name)
    _, normal, hess = geom.signed_distance(p)
    _, h_fd = fd_normal_and_hessian(geom, p)
    scale = np.max(np.abs(hess), axis=(1, 2))
    err = np.max(np.abs(hess - h_fd), axis=(1, 2))
    assert np.all(err <= 1e-6 * scale + 1e-3), err / scale
    np.testing.assert_allclose(hess, np.transpose(hess, (0, 2, 1)), atol=0.0)
    # grad d is a unit field: H n = 0.
    np.testing.assert_allclose(np.einsum("nij,nj->ni", hess, normal), 0.0, atol=1e-9 * scale.max())
    # The meridian curvature is really exercised (arcs and corners), not only the 1/r term.
    _, _, h2 = geom.meridian_signed_distance(np.column_stack([np.hypot(p[:, 0], p[:, 1]), p[:, 2]]))
    assert np.count_nonzero(np.abs(h2).max(axis=(1, 2)) > 1e3) >= 4


def test_compiled_kernel_matches_numpy_reference(spindle: Spindle) -> None:
    rng = np.random.default_rng(7)
    p = rng.uniform([-6e-3, -6e-3, -1e-3], [6e-3, 6e-3, 21e-3], (2000, 3))
    fast = spindle.signed_distance(p)
    ref = spindle._signed_distance_numpy(p)
    for a, b in zip(fast, ref, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    rz = np.column_stack([np.hypot(p[:, 0], p[:, 1]), p[:, 2]])
    d2, n2, h2 = spindle.meridian_signed_distance(rz)
    np.testing.assert_allclose(d2, ref[0], rtol=1e-14)
    assert n2.shape == (2000, 2) and h2.shape == (2000, 2, 2)


def test_sign_convention(spindle: Spindle) -> None:
    rz = np.array(
        [
            [0.0, -1.0],  # upstream of the tip on the axis: air
            [0.3, 5.0],  # bore: air
            [0.9, 3.0],  # wall (cone radius 1.08 mm there): solid
            [1.2, 3.0],  # outside the first cone: air
            [4.0, 15.0],  # inside the cylinder part: solid
            [6.0, 15.0],  # outside: air
            [2.0, 21.0],  # downstream of the end face: air
        ]
    )
    d, _, _ = spindle.signed_distance(cyl(rz[:, 0] * MM, np.zeros(7), rz[:, 1] * MM))
    np.testing.assert_array_equal(np.sign(d), [1, 1, -1, 1, -1, 1, 1])
    # The meridian polyline lies on the surface.
    line = spindle.profile_polyline(points_per_arc=9)
    np.testing.assert_array_equal(line[0], line[-1])
    d_line, _, _ = spindle.meridian_signed_distance(line[:, ::-1])
    assert np.max(np.abs(d_line)) < 1e-15


# ----------------------------------------------------------------- presets


def test_full_angle_preset_radii(spindle: Spindle) -> None:
    assert SPINDLE_READINGS == ("full-angle", "literal")
    assert spindle.reading == "full-angle"
    assert spindle.section_breaks == (0.0, 5.25e-3, 11.15e-3)
    np.testing.assert_allclose(np.degrees(spindle.half_angles), [10.0, 30.0], rtol=1e-14)
    d0, d1, d2 = (2 * r / MM for r in spindle.section_radii)
    assert d0 == pytest.approx(1.1, rel=1e-14)
    assert d1 == pytest.approx(1.1 + 10.5 * math.tan(math.radians(10)), rel=1e-14)
    assert round(d1, 2) == 2.95
    assert round(d2, 1) == 9.8  # 9.764 mm
    assert spindle.bore_radius == pytest.approx(R0, rel=1e-15)
    # The real surface: exactly the cone away from the corners, within 5 um at them.
    z = np.array([2.0, 4.0, 7.0, 10.0, 15.0]) * MM
    np.testing.assert_allclose(spindle.outer_radius(z), spindle.nominal_radius(z), rtol=1e-14)
    at_breaks = spindle.outer_radius(np.array([5.25, 11.15]) * MM)
    np.testing.assert_allclose(at_breaks, spindle.section_radii[1:], atol=5e-6)
    assert at_breaks[0] > spindle.section_radii[1]  # concave fillet adds material
    assert at_breaks[1] < spindle.section_radii[2]  # convex fillet removes it


def test_tip_lip_placement(spindle: Spindle) -> None:
    assert spindle.tip_wall_thickness == pytest.approx(2 * RHO)
    assert spindle.lip_end == pytest.approx(2 * RHO / math.tan(math.radians(10)), rel=1e-14)
    z = np.array([0.0, RHO, 0.5 * MM, -0.1 * MM, 20.5 * MM])
    out = spindle.outer_radius(z)
    np.testing.assert_allclose(out[:3], [R0 + RHO, R0 + 2 * RHO, R0 + 2 * RHO], rtol=1e-13)
    assert np.isnan(out[3]) and np.isnan(out[4])
    # Half-way round the outer tip edge (45 deg) the radius is on the circle of radius rho.
    z45 = RHO - RHO * math.sin(math.radians(45))
    assert spindle.outer_radius(z45) == pytest.approx(R0 + RHO + RHO * math.cos(math.radians(45)))
    assert spindle.z_range == (0.0, 20e-3)
    np.testing.assert_array_equal(
        spindle.section_index(np.array([-1.0, 1.0, 5.25, 6.0, 11.15, 15.0]) * MM),
        [-1, 0, 0, 1, 1, 2],
    )


def test_literal_preset_radii() -> None:
    s = paper_spindle("literal")
    r1 = R0 + 5.25 * MM * math.sin(math.radians(20))
    r2 = r1 + 5.9 * MM * math.sin(math.radians(60))
    np.testing.assert_allclose(s.section_radii, (R0, r1, r2), rtol=1e-14)
    assert 2 * r1 / MM == pytest.approx(4.6913, abs=1e-4)
    assert 2 * r2 / MM == pytest.approx(14.9103, abs=1e-4)
    np.testing.assert_allclose(np.degrees(s.half_angles), [18.8817, 40.8934], atol=1e-4)
    assert s.outer_radius(3.0 * MM) == pytest.approx(R0 + 3.0 * MM * math.sin(math.radians(20)))
    assert s.lip_end == pytest.approx(2 * RHO / math.sin(math.radians(20)), rel=1e-14)


def test_preset_options() -> None:
    s = paper_spindle(
        bore_diameter=1.2e-3, tip_edge_radius=0.05e-3, tip_wall_thickness=0.3e-3, length=30e-3
    )
    assert s.bore_radius == pytest.approx(0.6e-3)
    assert s.outer_radius(0.5e-3) == pytest.approx(0.9e-3, rel=1e-13)  # lip r0 + t
    assert s.z_range == (0.0, 30e-3)
    assert s.outer_radius(3e-3) == pytest.approx(0.6e-3 + 3e-3 * math.tan(math.radians(10)))


def test_repr_is_readable(spindle: Spindle) -> None:
    text = repr(spindle)
    for part in ("full-angle", "1.1 mm", "10/30 deg", "2.951/9.764 mm", "tip edge radius 0.1 mm"):
        assert part in text
    solid = SolidOfRevolution([(0.0, 1e-3), (5e-3, 2e-3)], 0.5e-3, 0.2e-3)
    assert repr(solid).startswith("SolidOfRevolution(z = 0 .. 5 mm, bore radius 0.5 mm")
    assert (solid.n_segments, solid.n_arcs) == (4, 2)


# ----------------------------------------------------------------- errors


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"reading": "half-angle"}, "reading must be one of 'full-angle', 'literal'"),
        ({"bore_diameter": 0.0}, "bore_diameter must be > 0"),
        ({"tip_edge_radius": -1e-4}, "tip_edge_radius must be > 0"),
        ({"fillet_radius": -1e-4}, "fillet_radius must be >= 0"),
        ({"length": 10e-3}, "length must exceed the last section end 11.15 mm"),
        ({"tip_wall_thickness": 1.0e-3}, "tip_wall_thickness = 1 mm is too thick"),
        ({"tip_wall_thickness": 0.15e-3}, "roundings do not fit on the tip face"),
        ({"fillet_radius": 30e-3}, "roundings do not fit"),
        ({"cone_angles_deg": (20.0, 190.0)}, r"cone_angles_deg\[1\] must lie in \(0, 180\)"),
        ({"section_ends": (6e-3, 5e-3)}, "section_ends must increase"),
        ({"bore_diameter": "wide"}, "bore_diameter must be a number"),
    ],
)
def test_preset_errors(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(InputError, match=match):
        paper_spindle(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (([(0.0, 1e-3), (0.0, 2e-3)], 0.5e-3, 0.1e-3), "z must be strictly increasing"),
        (([(0.0, 1e-3), (2e-3, 0.4e-3)], 0.5e-3, 0.1e-3), "must exceed bore_radius"),
        (([(0.0, 1e-3)], 0.5e-3, 0.1e-3), r"shape \(m, 2\), m >= 2"),
        (([(0.0, 1e-3), (1e-3, np.nan)], 0.5e-3, 0.1e-3), "finite"),
        (([(0.0, 1e-3), (1e-3, 1e-3)], -0.5e-3, 0.1e-3), "bore_radius must be > 0"),
        (([(0.0, 1e-3), (1e-3, 1e-3)], 0.5e-3, 0.0), "tip_edge_radius must be > 0"),
        (([(0.0, 1e-3), (1e-3, 1e-3), (2e-3, 1e-3)], 0.5e-3, 0.1e-3, [1e-4, 1e-4]), "one per"),
    ],
)
def test_solid_errors(args: tuple[object, ...], match: str) -> None:
    with pytest.raises(InputError, match=match):
        SolidOfRevolution(*args)  # type: ignore[arg-type]


def test_query_errors(spindle: Spindle) -> None:
    with pytest.raises(InputError, match=r"points must have shape \(n, 3\)"):
        spindle.signed_distance(np.zeros((4, 2)))
    with pytest.raises(InputError, match="finite"):
        spindle.signed_distance(np.array([[0.0, np.inf, 0.0]]))
    with pytest.raises(InputError, match=r"rz must have shape \(n, 2\)"):
        spindle.meridian_signed_distance(np.zeros(3))
    with pytest.raises(InputError, match="points_per_arc"):
        spindle.profile_polyline(points_per_arc=1)
