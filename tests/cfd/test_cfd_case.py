"""The CI-sized OpenFOAM case of the default nozzle, end to end (run once per session by the
``nozzle_run`` fixture): build, mesh, checkMesh, 500 simpleFoam iterations, import, and a
fibre run on the imported field.

References: the jets' own velocity (vortexfiber.flow.nozzle.jet_speed and the jet angle; the case
prescribes it, so the chamber swirl must have its sense and cannot exceed it), the incompressible
continuity (the patch flows must sum to zero), the facts of docs/cfd.md, "OpenFOAM on Debian" (a
case of about 12k cells; flows settle within 0.5 % by 500 iterations; swirl about 140 m/s near the
wall upstream of the spindle tip) and the analytic model's 150 m/s peak swirl at 0.55 MPa and 70 deg
(vortexfiber.flow.nozzle.swirl_from_nozzle).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from vortexfiber import load_preset
from vortexfiber.cfd.case import build_case
from vortexfiber.config import apply_overrides
from vortexfiber.flow import GridFlow
from vortexfiber.flow.nozzle import jet_speed, swirl_from_nozzle

pytestmark = pytest.mark.slow


def test_case_is_ci_sized_and_passes_checkmesh(nozzle_run) -> None:
    rep = nozzle_run["report"]
    mesh = rep["mesh"]
    assert mesh["ok"] and mesh["failed_checks"] == 0
    assert mesh["cells"] == nozzle_run["info"]["cells"]  # the builder's own count
    assert 10_000 <= mesh["cells"] <= 20_000  # the early CI case: 11.8k cells
    assert mesh["max_non_orthogonality"] < 70.0  # OpenFOAM's own limit
    assert "checkMesh OK" in nozzle_run["run"]


def test_flows_settle_and_mass_balance_closes(nozzle_run) -> None:
    rep = nozzle_run["report"]
    assert nozzle_run["rc"] == 0 and rep["converged"], nozzle_run["run"]
    assert max(rep["settle"].values()) < 0.005  # docs/cfd.md: within 0.5 % by 300-500 iterations
    assert abs(rep["mass_balance"]) < 0.01  # the patch flows sum to zero within 1 %
    q = nozzle_run["info"]["jet_flow"]
    # the jets carry the flow of jet_count bores at the jet speed, as prescribed
    assert rep["flows"]["jets"] == pytest.approx(-q, rel=1e-3)
    assert q == pytest.approx(4 * math.pi / 4 * 0.4e-3**2 * jet_speed(0.55e6), rel=1e-9)
    # the injector effect: the nozzle sucks air in through the fibre inlet
    assert rep["flows"]["inlet"] < 0.0
    assert rep["flows"]["exhaust"] > 0.0


def test_swirl_has_the_jets_sense_and_magnitude(nozzle_run, field_file) -> None:
    info = nozzle_run["info"]
    v_t = info["jet_tangential_velocity"]  # +463 m/s at 0.55 MPa, 70 deg, ccw
    scenario = load_preset()
    assert np.sign(v_t) == scenario.airflow.swirl.swirl_direction == 1
    ds = xr.open_dataset(field_file)
    ut = ds["u_theta"].isel(theta=0)
    chamber = ut.sel(z=slice(info["z_in"], 0.0), r=slice(0.0, info["chamber_radius"]))
    peak = float(chamber.max()) if v_t > 0 else float(chamber.min())
    # the air swirls the jets' way, and no faster than the jets enter
    assert np.sign(peak) == np.sign(v_t)
    assert 0.3 * abs(v_t) < abs(peak) <= 1.05 * abs(v_t)
    assert float(np.sign(v_t) * chamber.min()) > -0.05 * abs(v_t)  # no counter-swirl
    # at the spindle tip the swirl is of the order the analytic model assumes (150 m/s)
    tip = ut.sel(z=0.0, method="nearest").sel(r=slice(0.0, info["chamber_radius"]))
    model_peak, _ = swirl_from_nozzle(0.55, 70.0)
    tip_peak = float(np.sign(v_t) * tip.max())
    print(f"swirl: jets {v_t:.0f} m/s, chamber peak {peak:.0f}, tip plane {tip_peak:.0f}, "
          f"analytic model {model_peak:.0f} m/s")  # fmt: skip
    assert 0.3 * model_peak < tip_peak < 3.0 * model_peak
    ds.close()


def test_field_file_names_its_mesh_and_masks_the_spindle(nozzle_run, field_file) -> None:
    flow = GridFlow(field_file)
    cells = nozzle_run["report"]["mesh"]["cells"]
    assert f"{cells} cells" in flow.source  # docs/cfd.md: report the mesh with every field
    assert "k-omega SST" in flow.source and "converged" in flow.source
    # inside the spindle wall (r = 0.7 mm between the bore, 0.55 mm, and the cone, 0.9 mm, at
    # z = 2 mm) and inside the bore
    assert flow.solid_fraction(np.array([[0.7e-3, 0.0, 2e-3]]))[0] == pytest.approx(1.0)
    assert flow.solid_fraction(np.array([[0.0, 0.0, 2e-3]]))[0] == 0.0
    # the grid holds every point the free fibre can reach (still air beyond the casing)
    r1 = flow.bounds["r"][1]
    z0, z1 = flow.bounds["z"]
    assert r1 >= 0.0205 - 1e-12 and z0 <= -0.02 + 1e-12 and z1 >= 0.021 - 1e-12
    png = nozzle_run["case"] / "field.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fibre_run_on_the_imported_field_converges(nozzle_run, field_file, cli, tmp_path) -> None:
    """The default preset on the CFD field: a steady whirl in the sense of the air's swirl,
    slower than the air turns (a fibre dragged by the air cannot outrun it)."""
    out = tmp_path / "fibre"
    rc, text, err = cli(
        ["run", "-o", str(out), "--quiet", "--set", "airflow.model=grid",
         "--set", f"airflow.file={field_file}", "--set", "mesh.elements=100"]
    )  # fmt: skip
    assert rc == 0, err
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["status"] == "converged"
    assert summary["penetration_within_bound"]
    omega = summary["whirl_rate_rad_s"]
    ds = xr.open_dataset(field_file)
    ut = ds["u_theta"].isel(theta=0)
    r = ds["r"]
    air_rate = float((ut / r.where(r > 0)).max())  # the air's largest angular velocity, rad/s
    ds.close()
    assert 0.0 < omega < air_rate  # the jets' sense (swirl_direction = +1)
    # bookkeeping: how much of the fibre lies in the computed air (the rest on the walls and in
    # the still air that pads the grid; docs/cfd.md)
    res = xr.open_dataset(out / "result.nc")
    x = res["position"].isel({res["position"].dims[0]: -1}).values
    res.close()
    inside = GridFlow(field_file).solid_fraction(x) < 0.5
    seg = np.linalg.norm(np.diff(x, axis=0), axis=1)
    frac = float(np.sum(seg * (inside[1:] & inside[:-1])) / seg.sum())
    print(
        text,
        f"whirl {omega:.4g} rad/s (air up to {air_rate:.3g} rad/s); wrap angles "
        f"{summary['wrap_angle_deg']} deg (paper 53.5, 59.3); fibre length in the computed "
        f"air: {100 * frac:.0f} %",
    )


def test_import_without_padding_marks_the_casing_as_a_wall(nozzle_run, cli, tmp_path) -> None:
    """`flow import` of the solved case without --pad-to-fibre: the casing (wall patches at the
    mesh's outer radius) gets a solid layer beyond the grid's edge, so a fibre pressed into it
    meets zero air velocity and no error; past the exhaust end (an open patch) the error names
    the point and the options. The case is only read."""
    from vortexfiber.errors import InputError

    case = nozzle_run["case"]
    before = {
        str(p.relative_to(case)): (p.stat().st_mtime_ns, p.stat().st_size)
        for p in [case, *case.rglob("*")]
    }
    nc = tmp_path / "nopad.nc"
    rc, out, err = cli(["flow", "import", str(case), "-o", str(nc), "--no-picture"])
    assert rc == 0, err
    assert "walls of the source beyond the grid's r_max" in out
    after = {
        str(p.relative_to(case)): (p.stat().st_mtime_ns, p.stat().st_size)
        for p in [case, *case.rglob("*")]
    }
    assert after == before  # no cell-centre files, no logs in the case
    flow = GridFlow(nc)
    r1 = flow.bounds["r"][1]
    z0, z1 = flow.bounds["z"]
    # the outermost radial nodes are solid; points 1 um and 1 mm past them: zero, no error
    assert flow.solid_fraction(np.array([[r1, 0.0, 0.5 * (z0 + z1)]]))[0] == 1.0
    x = np.array([[r1 + 1e-6, 0.0, 0.5 * (z0 + z1)], [0.0, r1 + 1e-3, z1 - 1e-4]])
    u, g = flow.velocity_and_gradient(x)
    np.testing.assert_array_equal(u, 0.0)
    np.testing.assert_array_equal(g, 0.0)
    # 1 mm past the exhaust, in its annulus (air at the grid's last z): an open boundary
    ds = xr.open_dataset(nc)
    last = ds["solid"].isel(theta=0).transpose("r", "z").values[:, -1]
    r_air = ds["r"].values[(last == 0) & (ds["r"].values > 2e-3)]
    ds.close()
    with pytest.raises(InputError) as info:
        flow.velocity(np.array([[float(r_air[len(r_air) // 2]), 0.0, z1 + 1e-3]]))
    msg = str(info.value)
    assert "past a boundary in the air" in msg and "--pad-to-fibre" in msg
    assert "airflow.grid_out_of_bounds" in msg


def test_jets_follow_the_swirl_direction(tmp_path) -> None:
    """The jets' sense is airflow.swirl.swirl_direction (built only, not run)."""
    s = apply_overrides(load_preset(), ["airflow.swirl.swirl_direction=-1"])
    info = build_case(s, tmp_path / "cw")
    assert info.swirl_direction == -1 and info.rpm < 0 and info.jet_tangential_velocity < 0
    text = (tmp_path / "cw" / "0.orig" / "U").read_text()
    assert f"rpm constant {info.rpm:.9g};" in text
    # cylindricalInletVelocity: omega x d gives u_theta = rpm pi / 30 * d at the face centres
    face_r = info.chamber_radius * math.cos(0.25 * math.pi / info.resolution["n_t"])
    assert info.rpm * math.pi / 30.0 * face_r == pytest.approx(info.jet_tangential_velocity)


@pytest.mark.parametrize(("size", "lo", "hi"), [("coarse", 10e3, 16e3), ("medium", 35e3, 70e3)])
def test_mesh_sizes(tmp_path, size, lo, hi) -> None:
    info = build_case(load_preset(), tmp_path / size, mesh_size=size)
    assert lo <= info.cells <= hi
    near = build_case(load_preset(), tmp_path / "n", cells=30_000)
    assert near.cells == pytest.approx(30_000, rel=0.25)
