"""Bad input to the CFD commands: a clear message and exit code 2 (vortexfiber.errors)."""

from __future__ import annotations

import numpy as np
import pytest
from tests.cfd.conftest import swirl_velocity

from vortexfiber.cfd import openfoam as of_mod
from vortexfiber.cfd.openfoam import OpenFOAMMissingError, find_openfoam
from vortexfiber.flow import GridSpec, SwirlFlow, sample_to_grid, write_grid_field


def test_directory_that_is_not_an_openfoam_case(tmp_path, cli) -> None:
    (tmp_path / "notacase").mkdir()
    (tmp_path / "notacase" / "readme.txt").write_text("hello")
    rc, _, err = cli(["flow", "import", str(tmp_path / "notacase"), "-o", str(tmp_path / "f.nc")])
    assert rc == 2
    assert "is not an OpenFOAM case" in err and "system/controlDict" in err
    assert not (tmp_path / "f.nc").exists()


def test_csv_without_velocity_columns(tmp_path, cli) -> None:
    src = tmp_path / "p.csv"
    src.write_text("x,y,z,p\n0,0,0,1\n1,0,0,2\n0,1,0,3\n")
    rc, _, err = cli(["flow", "import", str(src), "-o", str(tmp_path / "f.nc")])
    assert rc == 2
    assert "no velocity columns" in err and "--columns" in err and "x, y, z, p" in err


def test_csv_with_renamed_columns(tmp_path, cli) -> None:
    pts = np.random.default_rng(1).uniform(-1e-3, 1e-3, (400, 3))
    u = swirl_velocity(pts)
    src = tmp_path / "q.csv"
    np.savetxt(src, np.column_stack([pts, u]), delimiter=";", header="a;b;c;d;e;f", comments="")
    rc, _, err = cli(["flow", "import", str(src), "-o", str(tmp_path / "q.nc"), "--no-picture"])
    assert rc == 2 and "no velocity columns" in err
    rc, out, err = cli(
        ["flow", "import", str(src), "-o", str(tmp_path / "q.nc"), "--no-picture",
         "--columns", "x=a,y=b,z=c,u=d,v=e,w=f"]
    )  # fmt: skip
    assert rc == 0, err
    assert "read 400 points" in out


def test_unknown_units_and_formats(tmp_path, cli) -> None:
    src = tmp_path / "p.csv"
    src.write_text("x,y,z,u,v,w\n0,0,0,1,1,1\n")
    rc, _, err = cli(
        ["flow", "import", str(src), "-o", str(tmp_path / "f.nc"), "--length-unit", "ft"]
    )
    assert rc == 2 and "--length-unit 'ft'" in err
    rc, _, err = cli(["flow", "import", str(tmp_path / "x.dat2"), "-o", str(tmp_path / "f.nc")])
    assert rc == 2 and "not found" in err
    other = tmp_path / "x.bin"
    other.write_bytes(b"\0\1")
    rc, _, err = cli(["flow", "import", str(other), "-o", str(tmp_path / "f.nc")])
    assert rc == 2 and "--format" in err


def test_field_that_does_not_cover_the_fibre_region(tmp_path, cli) -> None:
    """A field of the chamber only (r <= 1 mm, z in [-1, 2] mm): the fibre lies beyond it."""
    spec = GridSpec.cylindrical(r=np.linspace(0, 1e-3, 11), z=np.linspace(-1e-3, 2e-3, 31))
    small = write_grid_field(tmp_path / "small.nc", sample_to_grid(SwirlFlow(), spec))
    rc, _, err = cli(
        ["run", "-o", str(tmp_path / "out"), "--quiet", "--set", "airflow.model=grid",
         "--set", f"airflow.file={small}"]
    )  # fmt: skip
    assert rc == 2
    assert "outside the grid" in err and "small.nc" in err
    assert not (tmp_path / "out").exists()


def test_cfd_run_on_a_folder_that_is_no_case(tmp_path, cli) -> None:
    rc, _, err = cli(["cfd", "run", str(tmp_path)])
    assert rc == 2 and "cfd build" in err


def test_cfd_build_with_settings_that_make_no_nozzle(tmp_path, cli) -> None:
    out = str(tmp_path / "c")
    rc, _, err = cli(["cfd", "build", "-o", out, "--set", "nozzle.exhaust_gap=0.001"])
    assert rc == 2 and "nozzle.exhaust_gap" in err
    rc, _, err = cli(["cfd", "build", "-o", str(tmp_path / "c"), "--set", "cfd.outlet_z=0.05"])
    assert rc == 2 and "cfd.outlet_z" in err
    rc, _, err = cli(
        ["cfd", "build", "-o", str(tmp_path / "c"), "--set", "nozzle.jet_plane_z=0.004"]
    )
    assert rc == 2 and "nozzle.jet_plane_z" in err
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "keep.txt").write_text("x")
    rc, _, err = cli(["cfd", "build", "-o", str(tmp_path / "busy")])
    assert rc == 2 and "not empty" in err


def test_missing_openfoam_says_how_to_install(monkeypatch, tmp_path) -> None:
    monkeypatch.setenv("WM_PROJECT_DIR", str(tmp_path / "nowhere"))
    monkeypatch.setattr(of_mod, "DEBIAN_PROJECT_DIR", tmp_path / "absent")
    with pytest.raises(OpenFOAMMissingError, match="apt-get install -y --no-install-recommends"):
        find_openfoam()


def _cylinder_csv(path, zero: bool = False):
    """3000 points of the analytic swirl in a cylinder r <= 2 mm, z in [0, 10] mm."""
    rng = np.random.default_rng(2)
    n = 3000
    r = 2e-3 * np.sqrt(rng.uniform(0, 1, n))
    th = rng.uniform(0, 2 * np.pi, n)
    pts = np.column_stack([r * np.cos(th), r * np.sin(th), rng.uniform(0, 10e-3, n)])
    u = 0.0 * pts if zero else swirl_velocity(pts)
    np.savetxt(path, np.column_stack([pts, u]), delimiter=",", header="x,y,z,u,v,w", comments="")
    return path


@pytest.mark.parametrize(
    ("origin", "words"),
    [
        # the spindle axis put 2.6 mm off the source's axis: the grid is 99.9 % outside it
        ("0,0.0026,0", ["% of the grid nodes are solid", "--axis", "--origin"]),
        # 2.5 mm off: 98 % solid, and no source point in the grid's air (rms "nan" before)
        ("0,0.0025,0", ["no source point lies in the air of the grid", "--origin"]),
    ],
    ids=["solid", "no-check-points"],
)
def test_import_that_misses_the_axis_exits_2(tmp_path, cli, origin, words) -> None:
    src = _cylinder_csv(tmp_path / "cyl.csv")
    out = tmp_path / "f.nc"
    rc, stdout, err = cli(
        ["flow", "import", str(src), "-o", str(out), "--no-spindle", "--origin", origin]
    )
    assert rc == 2 and stdout == ""
    assert err.count("\n") == 1
    for w in words:
        assert w in err
    assert not out.exists() and not out.with_suffix(".png").exists()


def test_import_of_an_unsolved_all_zero_field_exits_2(tmp_path, cli) -> None:
    src = _cylinder_csv(tmp_path / "zero.csv", zero=True)
    out = tmp_path / "f.nc"
    rc, _, err = cli(["flow", "import", str(src), "-o", str(out), "--no-spindle"])
    assert rc == 2 and err.count("\n") == 1
    assert "every velocity is zero, an unsolved case" in err
    assert not out.exists()


def test_corrupt_field_file_is_named_without_engine_advice(tmp_path, cli) -> None:
    bad = tmp_path / "broken.nc"
    bad.write_bytes(b"\x89HDF\r\n not really" + bytes(200))
    rc, _, err = cli(
        ["run", "-o", str(tmp_path / "out"), "--set", "airflow.model=grid",
         "--set", f"airflow.file={bad}"]
    )  # fmt: skip
    assert rc == 2 and err.count("\n") == 1
    assert f"flow field file {bad} is not a readable NetCDF file (" in err
    assert "engine" not in err and "xarray" not in err
    assert not (tmp_path / "out").exists()
