"""Import round trip: an analytic swirl field written as VTK (meshio), CSV and an OpenFOAM case
(foamlib, on a blockMesh mesh), imported back with ``flow import``, against the field itself.

The bound. Both steps of the import are linear interpolations that reproduce linear fields
exactly: the local least-squares fit on the source's stencil (spacing ``h_src``) and the
trilinear interpolation of the written grid (spacing ``h_grid``). Each leaves a Taylor
remainder of at most about ``(h^2 / 2) max|D^2 u|`` (the fit's stencil reaches about one
spacing; the trilinear part alone is ``h^2 / 8`` per direction), so the imported field must
satisfy

    max |u_imported - u_exact| <= (h_src^2 + h_grid^2) * M2 / 2,    M2 = max |d^2 u_i / ds^2|

over the interior, with M2 taken from the analytic field. The test also checks that the error
falls like h^2 (by more than 3x when both spacings halve), i.e. that it is the interpolation
error and nothing else.
"""

from __future__ import annotations

import math
from pathlib import Path

import meshio
import numpy as np
import pytest
from foamlib import FoamFieldFile
from tests.cfd.conftest import second_derivative_bound, swirl_velocity

from vortexfiber.cfd.fieldimport import import_field
from vortexfiber.cfd.importers import SourceFrame, read_source
from vortexfiber.flow import GridFlow

LO = np.array([-2e-3, -2e-3, -1e-3])
HI = np.array([2e-3, 2e-3, 5e-3])
R_GRID = 2e-3  # the inscribed radius: every grid node lies in the box


@pytest.fixture(scope="module")
def m2() -> float:
    return second_derivative_bound(LO, HI)


def test_points() -> np.ndarray:
    """Random interior points where the imported field is compared (r < 1.9 mm)."""
    rng = np.random.default_rng(7)
    r = 1.9e-3 * np.sqrt(rng.uniform(0, 1, 3000))
    th = rng.uniform(0, 2 * math.pi, 3000)
    z = rng.uniform(LO[2] + 1e-4, HI[2] - 1e-4, 3000)
    return np.column_stack([r * np.cos(th), r * np.sin(th), z])


test_points.__test__ = False  # type: ignore[attr-defined]


def box_mesh(n: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Hexahedral mesh of the box, n x n x 1.5 n cells: points, VTK hexahedra, spacing."""
    counts = (n, n, int(1.5 * n))
    axes = [np.linspace(a, b, c + 1) for a, b, c in zip(LO, HI, counts, strict=True)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    ny, nz = counts[1] + 1, counts[2] + 1

    def pid(i, j, k):
        return (i * ny + j) * nz + k

    i, j, k = (a.ravel() for a in np.meshgrid(*[np.arange(c) for c in counts], indexing="ij"))
    hexa = np.stack(
        [pid(i, j, k), pid(i + 1, j, k), pid(i + 1, j + 1, k), pid(i, j + 1, k),
         pid(i, j, k + 1), pid(i + 1, j, k + 1), pid(i + 1, j + 1, k + 1), pid(i, j + 1, k + 1)],
        axis=1,
    )  # fmt: skip
    return pts, hexa, float((HI[0] - LO[0]) / n)


def roundtrip_error(nc: Path) -> float:
    flow = GridFlow(nc)
    q = test_points()
    return float(np.max(np.linalg.norm(flow.velocity(q) - swirl_velocity(q), axis=1)))


def grid_spacing(nc: Path) -> float:
    flow = GridFlow(nc)
    return max(float(np.diff(flow.axes[0]).max()), float(np.diff(flow.axes[2]).max()))


@pytest.mark.parametrize("data", ["point", "cell"])
def test_vtk_roundtrip_within_interpolation_error(tmp_path, m2, data) -> None:
    errors, bounds = [], []
    for n in (12, 24):
        pts, hexa, h = box_mesh(n)
        mesh = meshio.Mesh(pts, [("hexahedron", hexa)])
        if data == "point":
            mesh.point_data["U"] = swirl_velocity(pts)
        else:
            mesh.cell_data["U"] = [swirl_velocity(pts[hexa].mean(axis=1))]
        src = tmp_path / f"swirl_{data}_{n}.vtu"
        meshio.write(src, mesh)
        nc = tmp_path / f"swirl_{data}_{n}.nc"
        rep = import_field(
            src, nc, vtk_data=data, r_max=R_GRID, z_range=(LO[2], HI[2]), spacing=h,
            picture=n == 12,
        )  # fmt: skip
        assert rep.n_points == (pts.shape[0] if data == "point" else hexa.shape[0])
        assert rep.solid_fraction == 0.0  # no wall, and every node lies in the box
        err = roundtrip_error(nc)
        bound = (h**2 + grid_spacing(nc) ** 2) * m2 / 2
        print(f"VTK {data} data, h = {h * 1e3:.3f} mm: max error {err:.3g} m/s, bound {bound:.3g}")
        assert err <= bound
        errors.append(err)
        bounds.append(bound)
    assert errors[0] / errors[1] > 3.0  # second order: 4x in theory
    assert errors[1] < 0.02 * 150.0  # within 2 % of the peak swirl on the finer mesh


def test_csv_roundtrip_mm_axis_x_and_units(tmp_path, m2, cli) -> None:
    """A jittered point cloud exported in mm, with x as the spindle axis, through the CLI."""
    rng = np.random.default_rng(3)
    n_side = 22
    pts, _, h = box_mesh(n_side)
    pts = pts + rng.uniform(-0.25, 0.25, pts.shape) * h
    pts = np.clip(pts, LO, HI)
    u = swirl_velocity(pts)
    p_pa = 1000.0 * pts[:, 2] / HI[2]  # a linear pressure, Pa
    # vortexfiber (x, y, z) -> data (z, x, y): the data's x axis is the spindle axis
    data_pts = pts[:, [2, 0, 1]] * 1e3
    data_u = u[:, [2, 0, 1]]
    src = tmp_path / "export.csv"
    header = (
        "X [mm],Y [mm],Z [mm],Velocity[i] (m/s),Velocity[j] (m/s),Velocity[k] (m/s),Pressure (kPa)"
    )
    np.savetxt(
        src, np.column_stack([data_pts, data_u, p_pa / 1e3]), delimiter=",", header=header,
        comments="",
    )  # fmt: skip
    nc = tmp_path / "export.nc"
    rc, out, err = cli(
        ["flow", "import", str(src), "-o", str(nc), "--length-unit", "mm", "--axis", "x",
         "--pressure-unit", "kPa", "--no-spindle", "--r-max", "2", "--z-range=-1,5",
         "--spacing", f"{h * 1e3 / 1.5:.6f}"]
    )  # fmt: skip
    assert rc == 0, err
    assert f"read {pts.shape[0]} points" in out
    assert nc.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    e = roundtrip_error(nc)
    bound = (h**2 + grid_spacing(nc) ** 2) * m2 / 2
    print(out)
    print(f"CSV, h = {h * 1e3:.3f} mm (jittered): max error {e:.3g} m/s, bound {bound:.3g}")
    assert e <= bound
    flow = GridFlow(nc)
    q = test_points()
    assert np.allclose(flow.scalar("p", q), 1000.0 * q[:, 2] / HI[2], atol=1e-6 * 1000)


def _foam_case(case: Path, openfoam, n: int) -> tuple[np.ndarray, float]:
    """A blockMesh box case with U and a kinematic p of the analytic field written by foamlib."""
    (case / "system").mkdir(parents=True)
    (case / "constant").mkdir()
    (case / "0").mkdir()
    head = "FoamFile {{ version 2.0; format ascii; class dictionary; object {}; }}\n"
    counts = (n, n, int(1.5 * n))
    (case / "system" / "controlDict").write_text(
        head.format("controlDict") + "application simpleFoam; startFrom latestTime; "
        "startTime 0; stopAt endTime; endTime 1; deltaT 1; writeControl timeStep; "
        "writeInterval 1;\n"
    )  # fmt: skip
    (case / "system" / "fvSchemes").write_text(
        head.format("fvSchemes") + "ddtSchemes { default steadyState; } gradSchemes { default "
        "Gauss linear; } divSchemes { default none; } laplacianSchemes { default Gauss linear "
        "corrected; } interpolationSchemes { default linear; } snGradSchemes { default "
        "corrected; }\n"
    )  # fmt: skip
    (case / "system" / "fvSolution").write_text(head.format("fvSolution") + "solvers {}\n")
    v = [(LO[0], LO[1], LO[2]), (HI[0], LO[1], LO[2]), (HI[0], HI[1], LO[2]),
         (LO[0], HI[1], LO[2]), (LO[0], LO[1], HI[2]), (HI[0], LO[1], HI[2]),
         (HI[0], HI[1], HI[2]), (LO[0], HI[1], HI[2])]  # fmt: skip
    (case / "system" / "blockMeshDict").write_text(
        head.format("blockMeshDict")
        + "scale 1;\nvertices ("
        + " ".join(f"({a:.9g} {b:.9g} {c:.9g})" for a, b, c in v)
        + f");\nblocks (hex (0 1 2 3 4 5 6 7) ({counts[0]} {counts[1]} {counts[2]}) "
        "simpleGrading (1 1 1));\nedges ();\nboundary ();\n"
        "defaultPatch { name walls; type wall; }\n"
    )
    openfoam.run(["blockMesh"], case, case / "log.blockMesh")
    # blockMesh numbers the cells x fastest, then y, then z
    h = (HI - LO) / np.array(counts)
    k, j, i = np.meshgrid(*[np.arange(c) for c in counts[::-1]], indexing="ij")
    centres = np.column_stack([(LO[d] + (a.ravel() + 0.5) * h[d]) for d, a in enumerate((i, j, k))])
    u = FoamFieldFile(case / "0" / "U")
    u["FoamFile"] = {"version": 2.0, "format": "ascii", "class": "volVectorField", "object": "U"}
    u["dimensions"] = FoamFieldFile.DimensionSet(length=1, time=-1)
    u["internalField"] = swirl_velocity(centres)
    u["boundaryField"] = {"walls": {"type": "zeroGradient"}}
    p = FoamFieldFile(case / "0" / "p")
    p["FoamFile"] = {"version": 2.0, "format": "ascii", "class": "volScalarField", "object": "p"}
    p["dimensions"] = FoamFieldFile.DimensionSet(length=2, time=-2)  # kinematic, p / rho
    p["internalField"] = 100.0 * centres[:, 2] / HI[2]
    p["boundaryField"] = {"walls": {"type": "zeroGradient"}}
    return centres, float(h.max())


def _listing(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file and folder under ``folder``: (mtime in ns, size)."""
    return {
        str(p.relative_to(folder)): (p.stat().st_mtime_ns, p.stat().st_size)
        for p in [folder, *folder.rglob("*")]
    }


def test_openfoam_roundtrip_writes_nothing_into_a_read_only_case(
    tmp_path, m2, openfoam, cli
) -> None:
    case = tmp_path / "box"
    centres, h = _foam_case(case, openfoam, 16)
    nc = tmp_path / "box.nc"
    before = _listing(case)
    # read-only for everyone; the tests run as root, whom chmod does not stop, so the
    # listing and the times are compared as well
    modes = {p: p.stat().st_mode for p in [case, *case.rglob("*")]}
    for p in modes:
        p.chmod(modes[p] & ~0o222)
    try:
        rc, out, err = cli(
            ["flow", "import", str(case), "-o", str(nc), "--no-spindle", "--r-max", "0.002",
             "--z-range=-0.001,0.005", "--no-picture"]
        )  # fmt: skip
    finally:
        for p, mode in modes.items():
            p.chmod(mode)
    assert rc == 0, err
    assert _listing(case) == before  # no C, Cx, Cy, Cz, no log in the user's case
    cloud = read_source(case)
    assert np.allclose(cloud.points, centres, atol=1e-12)  # OpenFOAM's centres, exactly
    assert f"{centres.shape[0]} cells" in out
    e = roundtrip_error(nc)
    bound = (h**2 + grid_spacing(nc) ** 2) * m2 / 2
    print(f"OpenFOAM, h = {h * 1e3:.3f} mm: max error {e:.3g} m/s, bound {bound:.3g}")
    assert e <= bound
    flow = GridFlow(nc)
    q = test_points()
    # the kinematic pressure times the air density of the default preset, 1.2 kg/m^3
    assert np.allclose(flow.scalar("p", q), 1.2 * 100.0 * q[:, 2] / HI[2], rtol=1e-6, atol=1e-9)


def test_cell_centres_are_openfoams(tmp_path, openfoam) -> None:
    """The cell centres computed from the mesh equal OpenFOAM's writeCellCentres on a skewed,
    graded hex mesh (where the vertex mean is not the centroid)."""
    import shutil

    from vortexfiber.cfd.importers import _poly_mesh, openfoam_cell_centres

    case = tmp_path / "skew"
    _foam_case(case, openfoam, 4)
    v = [(0, 0, 0), (3, 0.4, 0), (2.6, 2.2, 0.5), (-0.3, 1.8, 0), (0.2, -0.1, 4),
         (2.2, 0.3, 3.6), (3.1, 2.9, 4.4), (0.1, 2.1, 3.9)]  # fmt: skip
    (case / "system" / "blockMeshDict").write_text(
        "FoamFile { version 2.0; format ascii; class dictionary; object blockMeshDict; }\n"
        "scale 0.001;\nvertices (" + " ".join(f"({a} {b} {c})" for a, b, c in v) + ");\n"
        "blocks (hex (0 1 2 3 4 5 6 7) (5 4 6) simpleGrading (3 0.5 2));\nedges ();\n"
        "boundary ();\ndefaultPatch { name walls; type wall; }\n"
    )
    openfoam.run(["blockMesh"], case, tmp_path / "log.blockMesh")
    ours = openfoam_cell_centres(*_poly_mesh(case))
    ref = tmp_path / "ref"
    shutil.copytree(case, ref)
    for name in ("U", "p"):
        (ref / "0" / name).unlink()
    ctrl = ref / "system" / "controlDict"
    ctrl.write_text(ctrl.read_text() + "writePrecision 17;\n")
    openfoam.run(["postProcess", "-func", "writeCellCentres", "-time", "0"], ref, ref / "log")
    theirs = np.asarray(FoamFieldFile(ref / "0" / "C").internal_field, dtype=float)
    assert ours.shape == theirs.shape == (120, 3)
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-15)


def test_axis_map_is_a_proper_rotation() -> None:
    for axis in ("x", "y", "z", "-x", "-y", "-z"):
        rot = SourceFrame(axis=axis).rotation()
        assert np.allclose(rot @ rot.T, np.eye(3))
        assert np.isclose(np.linalg.det(rot), 1.0)  # keeps the sense of the swirl
        sign = -1.0 if axis.startswith("-") else 1.0
        assert np.allclose(rot[2], sign * np.eye(3)["xyz".index(axis[-1])])


def test_meridian_export_is_fitted_in_r_z(tmp_path, m2) -> None:
    """An axisymmetric export (points in one plane through the axis) is fitted in (r, z)."""
    r = np.linspace(0.0, 2e-3, 41)
    z = np.linspace(-1e-3, 5e-3, 121)
    rr, zz = (a.ravel() for a in np.meshgrid(r, z, indexing="ij"))
    pts = np.column_stack([rr, np.zeros_like(rr), zz])
    u = swirl_velocity(pts)
    src = tmp_path / "meridian.csv"
    np.savetxt(src, np.column_stack([pts, u]), delimiter=",", header="x,y,z,u,v,w", comments="")
    nc = tmp_path / "meridian.nc"
    import_field(src, nc, picture=False)
    e = roundtrip_error(nc)
    h = float(r[1] - r[0])
    assert e <= (h**2 + grid_spacing(nc) ** 2) * m2 / 2


def test_legacy_vtk_with_velocity_named_velocity(tmp_path) -> None:
    """A legacy .vtk file whose point array is called "velocity" (found by its usual name)."""
    pts, hexa, _ = box_mesh(6)
    mesh = meshio.Mesh(pts, [("hexahedron", hexa)], point_data={"velocity": swirl_velocity(pts)})
    meshio.write(tmp_path / "a.vtk", mesh)
    rep = import_field(tmp_path / "a.vtk", tmp_path / "a.nc", picture=False)
    assert rep.n_points == pts.shape[0] and "point data 'velocity'" in rep.source
    assert rep.component_ranges["u_theta"][1] == pytest.approx(150.0, rel=0.05)
