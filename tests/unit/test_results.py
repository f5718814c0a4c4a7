"""Unit tests of result writing (dataset, netCDF, VTK) and the trajectory figure."""

from __future__ import annotations

import base64
import json
import math
import xml.etree.ElementTree as ET
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import vortexfiber
from vortexfiber.errors import InputError
from vortexfiber.plotting import outer_envelope, plot_trajectory
from vortexfiber.plotting.trajectory import _hidden
from vortexfiber.results import (
    TIME_UNITS,
    build_dataset,
    cylindrical,
    read_result,
    tangents_from_quaternions,
    write_netcdf,
    write_vtk_series,
)
from vortexfiber.results import netcdf as netcdf_mod
from vortexfiber.results import vtk as vtk_mod

SCENARIO = '[fibre]\nlength_mm = 30.0  # \u00b5m-scale fibre, 20 \u00b0 cone\nname = "viscose"\n'
S, N = 3, 5
SQ = math.sqrt(0.5)


def helix(n: int = N, turns: float = 1.0, r: float = 1e-3, pitch: float = 2e-3) -> np.ndarray:
    th = np.linspace(0.0, 2.0 * np.pi * turns, n)
    return np.column_stack([r * np.cos(th), r * np.sin(th), pitch * th / (2.0 * np.pi)])


def make_inputs(rng: np.random.Generator) -> dict:
    pos = np.stack([helix() * (1.0 + 0.1 * k) for k in range(S)])
    quat = rng.normal(size=(S, N, 4))
    return {
        "positions": pos,
        "quaternions": quat,
        "arc_length": np.linspace(0.0, 4e-3, N),
        "status": "converged",
        "message": "converged in 3 increments",
        "scenario_toml": SCENARIO,
        "load_factors": [0.25, 0.5, 1.0],
        "drag_force": rng.normal(size=(S, N, 3)) * 1e-6,
        "contact_force": rng.normal(size=(S, N, 3)) * 1e-6,
        "gap": rng.normal(size=(S, N)) * 1e-5,
        "history": {
            "load_factor": np.array([0.25, 0.5, 0.5, 1.0]),
            "iterations": np.array([3, 4, 12, 5]),
            "final_residual": np.array([1e-9, 2e-10, 3e-2, 5e-11]),
            "converged": np.array([True, True, False, True]),
        },
        "attrs": {"fibre": {"length_mm": 30.0}, "n_nodes": N, "seed": 7, "dynamic": False},
    }


@pytest.fixture
def inputs(rng: np.random.Generator) -> dict:
    return make_inputs(rng)


@pytest.fixture
def ds(inputs: dict) -> xr.Dataset:
    return build_dataset(**inputs)


# ---------------------------------------------------------------------------- dataset


def test_dataset_layout(ds: xr.Dataset) -> None:
    assert dict(ds.sizes) == {"step": S, "node": N, "xyz": 3, "quat": 4, "increment": 4}
    assert list(ds["component"].values) == ["x", "y", "z"]
    assert ds["component"].dims == ("xyz",) and "xyz" not in ds.indexes  # a CF label
    assert list(ds["quaternion_component"].values) == ["w", "x", "y", "z"]
    np.testing.assert_array_equal(ds["load_factor"].values, [0.25, 0.5, 1.0])
    assert ds["load_factor"].dims == ("step",)
    assert ds["arc_length"].dims == ("node",)
    assert ds["position"].dims == ("step", "node", "xyz")
    assert ds["quaternion"].dims == ("step", "node", "quat")
    for name in ("radius", "azimuth", "H", "gap"):
        assert ds[name].dims == ("step", "node")
    for name in ("tangent", "drag_force", "contact_force"):
        assert ds[name].dims == ("step", "node", "xyz")
    expected_units = {
        "position": "m",
        "quaternion": "1",
        "tangent": "1",
        "radius": "m",
        "azimuth": "rad",
        "H": "m",
        "drag_force": "N",
        "contact_force": "N",
        "gap": "m",
        "arc_length": "m",
        "load_factor": "1",
        "history_iterations": "1",
    }
    for name, units in expected_units.items():
        assert ds[name].attrs["units"] == units, name
    for name, var in ds.variables.items():
        assert var.attrs.get("long_name"), f"{name} has no long_name"
        if var.dtype.kind != "U":
            assert "units" in var.attrs, f"{name} has no units"
    np.testing.assert_array_equal(ds["history_iterations"].values, [3, 4, 12, 5])
    assert ds["history_iterations"].dims == ("increment",)
    np.testing.assert_array_equal(ds["history_converged"].values, [True, True, False, True])


def test_dataset_global_attrs(ds: xr.Dataset) -> None:
    a = ds.attrs
    assert a["Conventions"] == "CF-1.10"
    assert a["software"] == f"vortexfiber {vortexfiber.__version__}"
    assert a["status"] == "converged"
    assert a["message"] == "converged in 3 increments"
    assert a["scenario"] == SCENARIO
    assert a["title"]
    created = datetime.fromisoformat(a["created"])
    assert created.tzinfo is not None
    assert abs((datetime.now(created.tzinfo) - created).total_seconds()) < 60
    assert json.loads(a["fibre"]) == {"length_mm": 30.0}  # dicts are JSON text
    assert a["n_nodes"] == N and a["seed"] == 7
    assert a["dynamic"] == "false"  # bools as JSON text (netCDF has no boolean attribute)
    # CF 2.6.2 history: when, which software, which command (here the test runner's)
    assert a["history"].startswith(f"{a['created']} vortexfiber {vortexfiber.__version__}: ")
    assert "python" in a["history"]


def test_history_names_the_command(inputs: dict, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("sys.argv", ["/usr/bin/vortexfiber", "run", "-o", "my out"])
    assert build_dataset(**inputs).attrs["history"].endswith(": vortexfiber run -o 'my out'")
    explicit = build_dataset(**inputs, command="sweep s.toml").attrs["history"]
    with pytest.raises(InputError, match="'history'"):  # set by command=, not attrs
        build_dataset(**{**inputs, "attrs": {"history": "x"}})
    assert explicit.endswith(f"vortexfiber {vortexfiber.__version__}: sweep s.toml")


def test_dataset_time_axis(inputs: dict) -> None:
    inputs = dict(inputs, load_factors=None, times=[0.0, 1e-4, 2e-4], history=None)
    ds = build_dataset(**inputs)
    assert dict(ds.sizes) == {"time": S, "node": N, "xyz": 3, "quat": 4}
    # CF 4.4: a time coordinate has a reference time; t = 0 is the start of the run
    assert ds["time"].attrs["units"] == "s since 1970-01-01 00:00:00" == TIME_UNITS
    assert ds["time"].attrs["standard_name"] == "time"
    assert ds["position"].dims == ("time", "node", "xyz")
    assert "load_factor" not in ds.coords and "increment" not in ds.dims


def test_dataset_optional_fields_absent(inputs: dict) -> None:
    for key in ("drag_force", "contact_force", "gap", "history", "attrs"):
        inputs[key] = None
    ds = build_dataset(**inputs)
    assert set(ds.data_vars) == {"position", "quaternion", "tangent", "radius", "azimuth", "H"}


@pytest.mark.parametrize(
    ("change", "fragment"),
    [
        ({"times": [0.0, 1.0, 2.0]}, "exactly one"),
        ({"load_factors": None}, "exactly one"),
        ({"positions": np.zeros((S, N, 2))}, "positions"),
        ({"quaternions": np.zeros((S, N + 1, 4))}, "quaternions"),
        ({"arc_length": np.zeros(N - 1)}, "arc_length"),
        ({"load_factors": [0.5, 1.0]}, "load_factors"),
        ({"gap": np.zeros((S, N, 1))}, "gap"),
        ({"drag_force": np.zeros((S, N))}, "drag_force"),
        ({"status": 3}, "status"),
        ({"history": {"a": [1, 2], "b": [1, 2, 3]}}, "one length"),
        ({"history": {"a": [[1, 2]]}}, "1-D"),
        ({"attrs": {"software": "other"}}, "software"),
        ({"attrs": {"obj": object()}}, "obj"),
    ],
)
def test_dataset_rejects_bad_input(inputs: dict, change: dict, fragment: str) -> None:
    with pytest.raises(InputError, match=fragment):
        build_dataset(**{**inputs, **change})


def test_dataset_rejects_zero_quaternion(inputs: dict) -> None:
    q = inputs["quaternions"].copy()
    q[1, 2] = 0.0
    with pytest.raises(InputError, match="non-zero"):
        build_dataset(**{**inputs, "quaternions": q})


def test_tangent_hand_values() -> None:
    c = math.cos(math.pi / 8)
    s = math.sin(math.pi / 8)
    q = np.array(
        [
            [1.0, 0.0, 0.0, 0.0],  # identity: d1 = e_x
            [SQ, 0.0, 0.0, SQ],  # +90 deg about z: e_x -> e_y
            [SQ, 0.0, SQ, 0.0],  # +90 deg about y: e_x -> -e_z
            [0.0, 1.0, 0.0, 0.0],  # 180 deg about x: e_x stays
            [2.0, 0.0, 0.0, 0.0],  # not normalised: normalised first
            [c, 0.0, 0.0, s],  # +45 deg about z
        ]
    )
    expected = np.array(
        [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, -1.0],
            [1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [SQ, SQ, 0.0],
        ]
    )
    np.testing.assert_allclose(tangents_from_quaternions(q), expected, atol=1e-15)


def test_tangent_in_dataset_matches_quaternions(inputs: dict) -> None:
    q = np.array([SQ, 0.0, SQ, 0.0])  # d1 = -e_z everywhere
    inputs["quaternions"] = np.broadcast_to(q, (S, N, 4))
    ds = build_dataset(**inputs)
    np.testing.assert_allclose(
        ds["tangent"].values, np.broadcast_to([0.0, 0.0, -1.0], (S, N, 3)), atol=1e-15
    )


def test_cylindrical_hand_values() -> None:
    # One and a quarter turns counter-clockwise, radius 1 then 2; azimuth keeps counting.
    p = np.array(
        [
            [1.0, 0.0, -2.0],
            [0.0, 1.0, -1.0],
            [-1.0, 0.0, 0.0],
            [0.0, -1.0, 1.0],
            [2.0, 0.0, 2.0],
            [0.0, 2.0, 3.0],
        ]
    )
    r, theta, h = cylindrical(p)
    np.testing.assert_allclose(r, [1, 1, 1, 1, 2, 2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        theta, np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5]) * np.pi, rtol=0, atol=1e-15
    )
    np.testing.assert_array_equal(h, [-2, -1, 0, 1, 2, 3])


def test_dataset_cylindrical_fields(ds: xr.Dataset, inputs: dict) -> None:
    # helix(): five nodes over one full turn, radius 1 mm (times 1.1 at step 1).
    np.testing.assert_allclose(ds["radius"].values[1], np.full(N, 1.1e-3), rtol=1e-13)
    np.testing.assert_allclose(
        ds["azimuth"].values[1], np.linspace(0.0, 2 * np.pi, N), rtol=0, atol=1e-12
    )
    np.testing.assert_array_equal(ds["H"].values, inputs["positions"][..., 2])


# ---------------------------------------------------------------------------- netCDF


def test_netcdf_round_trip(ds: xr.Dataset, tmp_path: Path) -> None:
    path = tmp_path / "result.nc"
    assert write_netcdf(ds, path) == path
    back = read_result(path)
    xr.testing.assert_identical(back, ds)
    assert back.attrs == ds.attrs
    assert back.attrs["scenario"] == SCENARIO
    assert back["history_converged"].dtype == bool
    path.unlink()  # the loaded dataset does not hold the file open
    np.testing.assert_array_equal(back["position"].values, ds["position"].values)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_netcdf_time_round_trip(inputs: dict, tmp_path: Path) -> None:
    ds = build_dataset(**{**inputs, "load_factors": None, "times": [0.0, 5e-5, 1e-4]})
    write_netcdf(ds, tmp_path / "t.nc")
    back = read_result(tmp_path / "t.nc")
    xr.testing.assert_identical(back, ds)
    assert back["time"].dtype == np.float64  # not decoded into timedeltas


def test_netcdf_failed_encode_leaves_nothing(ds: xr.Dataset, tmp_path: Path) -> None:
    bad = ds.copy()
    bad.attrs["nested"] = {"a": 1}  # a dict attribute cannot be stored in netCDF
    with pytest.raises(TypeError):
        write_netcdf(bad, tmp_path / "bad.nc")
    assert list(tmp_path.iterdir()) == []


def test_netcdf_failure_keeps_previous_file(
    ds: xr.Dataset, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "result.nc"
    write_netcdf(ds, path)
    before = path.read_bytes()

    def half_write(self, target, *args, **kwargs):
        Path(target).write_bytes(b"CDF half written")
        raise OSError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", half_write)
    with pytest.raises(OSError, match="disk full"):
        write_netcdf(ds, path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["result.nc"]


def test_atomic_output_mode_is_not_private(tmp_path: Path) -> None:
    with netcdf_mod.atomic_output(tmp_path / "a.txt") as tmp:
        tmp.write_text("x")
    mode = (tmp_path / "a.txt").stat().st_mode & 0o777
    assert mode == 0o666 & ~netcdf_mod._umask()


def test_read_result_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        read_result(tmp_path / "missing.nc")
    (tmp_path / "junk.nc").write_text("not netcdf")
    with pytest.raises(InputError, match="cannot read"):
        read_result(tmp_path / "junk.nc")
    with pytest.raises(InputError, match="folder"):
        write_netcdf(xr.Dataset(), tmp_path / "no" / "such.nc")


# ---------------------------------------------------------------------------- VTK


def decode(da: ET.Element, dtype: str) -> np.ndarray:
    """Values of an inline binary DataArray: UInt64 byte count, then the raw data."""
    assert da.get("format") == "binary"
    raw = base64.b64decode(da.text or "")
    nbytes = int(np.frombuffer(raw[:8], "<u8")[0])
    assert nbytes == len(raw) - 8
    return np.frombuffer(raw[8:], dtype)


def vtk_inputs(rng: np.random.Generator) -> tuple[np.ndarray, dict, np.ndarray]:
    pos = np.stack([helix(7) + k * 1e-4 for k in range(4)])
    gap = rng.normal(size=(4, 7)) * 1e-5
    gap[2, 3] = np.nan  # binary arrays carry NaN unharmed
    data = {
        "gap_m": gap,
        "contact_force_N": rng.normal(size=(4, 7, 3)) * 1e-6,
        "in_contact": gap > 0,
        "node_id": np.broadcast_to(np.arange(7), (4, 7)),
    }
    return pos, data, np.array([0.0, 0.25, 0.5, 1.0])


def test_vtk_series_files(rng: np.random.Generator, tmp_path: Path) -> None:
    pos, data, times = vtk_inputs(rng)
    paths = write_vtk_series(tmp_path / "run.pvd", pos, data, times)
    assert [p.name for p in paths] == [f"run_000{i}.vtu" for i in range(4)] + ["run.pvd"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in paths)

    pvd = ET.parse(paths[-1]).getroot()
    assert pvd.get("type") == "Collection"
    sets = pvd.findall("./Collection/DataSet")
    assert [float(d.get("timestep", "nan")) for d in sets] == list(times)
    assert [d.get("file") for d in sets] == [p.name for p in paths[:-1]]

    for k, path in enumerate(paths[:-1]):
        root = ET.parse(path).getroot()
        assert root.get("type") == "UnstructuredGrid" and root.get("header_type") == "UInt64"
        piece = root.find("./UnstructuredGrid/Piece")
        assert piece is not None
        assert piece.get("NumberOfPoints") == "7" and piece.get("NumberOfCells") == "6"
        pts = piece.find("./Points/DataArray")
        assert pts is not None and pts.get("NumberOfComponents") == "3"
        np.testing.assert_array_equal(decode(pts, "<f8").reshape(-1, 3), pos[k])
        arrays = {d.get("Name"): d for d in piece.findall("./PointData/DataArray")}
        assert list(arrays) == ["gap_m", "contact_force_N", "in_contact", "node_id"]
        np.testing.assert_array_equal(decode(arrays["gap_m"], "<f8"), data["gap_m"][k])
        np.testing.assert_array_equal(
            decode(arrays["contact_force_N"], "<f8").reshape(-1, 3), data["contact_force_N"][k]
        )
        assert arrays["in_contact"].get("type") == "UInt8"
        np.testing.assert_array_equal(decode(arrays["in_contact"], "u1"), data["in_contact"][k])
        assert arrays["node_id"].get("type") == "Int64"
        np.testing.assert_array_equal(decode(arrays["node_id"], "<i8"), np.arange(7))
        cells = {d.get("Name"): d for d in piece.findall("./Cells/DataArray")}
        # six segments (i, i + 1), VTK_LINE = 3
        np.testing.assert_array_equal(
            decode(cells["connectivity"], "<i8"), np.repeat(np.arange(7), 2)[1:-1]
        )
        np.testing.assert_array_equal(decode(cells["offsets"], "<i8"), [2, 4, 6, 8, 10, 12])
        assert cells["types"].get("type") == "UInt8"
        np.testing.assert_array_equal(decode(cells["types"], "u1"), [3] * 6)
        tv = root.find("./UnstructuredGrid/FieldData/DataArray[@Name='TimeValue']")
        assert tv is not None
        assert decode(tv, "<f8")[0] == times[k]


def test_vtk_series_reads_back_with_meshio(rng: np.random.Generator, tmp_path: Path) -> None:
    meshio = pytest.importorskip("meshio")
    pos, data, times = vtk_inputs(rng)
    paths = write_vtk_series(tmp_path / "run.pvd", pos, data, times)
    for k, path in enumerate(paths[:-1]):
        back = meshio.read(path)
        np.testing.assert_array_equal(back.points, pos[k])
        assert [c.type for c in back.cells] == ["line"]
        np.testing.assert_array_equal(back.cells[0].data, np.column_stack([range(6), range(1, 7)]))
        np.testing.assert_array_equal(back.point_data["gap_m"], data["gap_m"][k])  # NaN too
        np.testing.assert_array_equal(
            back.point_data["contact_force_N"], data["contact_force_N"][k]
        )
        np.testing.assert_array_equal(back.point_data["node_id"], np.arange(7))
        assert back.field_data["TimeValue"][0] == times[k]


def test_vtk_points_encoding_matches_meshio(rng: np.random.Generator, tmp_path: Path) -> None:
    meshio = pytest.importorskip("meshio")
    # meshio's .vtu writer, uncompressed with UInt64 headers, must give the same Points text
    pos, _, _ = vtk_inputs(rng)
    paths = write_vtk_series(tmp_path / "run.pvd", pos[:1], None, [0.0])
    ours = ET.parse(paths[0]).getroot().find("./UnstructuredGrid/Piece/Points/DataArray")
    mesh = meshio.Mesh(pos[0], [("line", np.column_stack([np.arange(6), np.arange(1, 7)]))])
    meshio.write(tmp_path / "ref.vtu", mesh, binary=True, compression=None, header_type="UInt64")
    theirs = ET.parse(tmp_path / "ref.vtu").getroot().find(".//Points/DataArray")
    assert ours is not None and theirs is not None
    assert (ours.text or "").strip() == (theirs.text or "").strip()


def test_vtk_failure_leaves_nothing(
    rng: np.random.Generator, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pos, data, times = vtk_inputs(rng)
    real = vtk_mod._vtu_text
    calls = {"n": 0}

    def fail_on_third(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise RuntimeError("boom")
        return real(*args, **kwargs)

    monkeypatch.setattr(vtk_mod, "_vtu_text", fail_on_third)
    with pytest.raises(RuntimeError, match="boom"):
        write_vtk_series(tmp_path / "run.pvd", pos, data, times)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"path_pvd": "run.vtu"}, r"\.pvd"),
        ({"positions": np.zeros((4, 7, 2))}, "positions"),
        ({"times": [0.0, 1.0]}, "times"),
        ({"times": [0.0, 1.0, np.nan, 2.0]}, "finite"),
        ({"point_data": {"gap_m": np.zeros((4, 6))}}, "gap_m"),
        ({"point_data": {"Points": np.zeros((4, 7))}}, "reserved"),
        ({"point_data": {"label": np.full((4, 7), "a")}}, "numbers"),
    ],
)
def test_vtk_rejects_bad_input(
    rng: np.random.Generator, tmp_path: Path, kwargs: dict, fragment: str
) -> None:
    pos, data, times = vtk_inputs(rng)
    args = {"path_pvd": tmp_path / "run.pvd", "positions": pos, "point_data": data}
    args["times"] = times
    if "path_pvd" in kwargs:
        kwargs = {"path_pvd": tmp_path / kwargs["path_pvd"]}
    with pytest.raises(InputError, match=fragment):
        write_vtk_series(**{**args, **kwargs})
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------- figure


def wrapped_fibre() -> tuple[np.ndarray, np.ndarray]:
    """A conical helix on a 10 deg cone from the 0.55 mm tip, then straight to a nip."""
    zw = np.linspace(0.0, 5e-3, 40)
    rw = 0.56e-3 + zw * math.tan(math.radians(10.0))
    th = np.linspace(0.0, 3.0 * np.pi, 40)
    wrap = np.column_stack([rw * np.cos(th), rw * np.sin(th), zw])
    nip = np.array([1.5e-3, -1.0e-3, -20e-3])
    free = nip + np.linspace(0.0, 1.0, 10, endpoint=False)[:, None] * (wrap[0] - nip)
    profile = np.array([[0.0, 0.55e-3], [11e-3, 0.55e-3 + 11e-3 * math.tan(math.radians(10))]])
    return np.vstack([free, wrap]), profile


def test_plot_trajectory_figure_and_png(tmp_path: Path) -> None:
    from matplotlib.figure import Figure

    pos, profile = wrapped_fibre()
    path = tmp_path / "traj.png"
    fig = plot_trajectory(pos, profile, title="test", path=path, extra_text="status: ok")
    assert isinstance(fig, Figure)
    # 3D, side, meridian, end view, colour bar, key/text panel
    assert len(fig.axes) == 6
    assert fig.axes[0].name == "3d"
    assert [ax.get_xlabel() for ax in fig.axes[2:4]] == [
        "z = H (mm), spindle tip at 0, downstream to the right",
        "x (mm)",
    ]
    end = fig.axes[3]
    assert end.get_aspect() == 1.0  # the end view is to scale
    assert end.get_xlim()[1] == pytest.approx(1.1 * math.hypot(1.5, 1.0), rel=1e-12)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    width, height = np.frombuffer(data[16:24], ">u4")
    assert (int(width), int(height)) == (1950, 1380)  # 13 x 9.2 in at 150 dpi
    assert [p.name for p in tmp_path.iterdir()] == ["traj.png"]


def test_plot_trajectory_without_spindle_colour_by_h() -> None:
    pos, _ = wrapped_fibre()
    fig = plot_trajectory(pos, None, color_by="H")
    assert len(fig.axes) == 6
    cbar = fig.axes[4]
    assert cbar.get_xlabel() == "H = z (mm)"
    assert cbar.get_xlim() == pytest.approx((-20.0, 5.0))


@pytest.mark.parametrize(
    ("positions", "profile", "kwargs", "fragment"),
    [
        (np.zeros((1, 3)), None, {}, "positions"),
        (np.zeros((4, 2)), None, {}, "positions"),
        (np.full((4, 3), np.nan), None, {}, "finite"),
        (np.ones((4, 3)), np.zeros((3, 3)), {}, "spindle_profile"),
        (np.ones((4, 3)), np.array([[0.0, -1.0], [1.0, 1.0]]), {}, "r >= 0"),
        (np.ones((4, 3)), None, {"color_by": "gap"}, "color_by"),
    ],
)
def test_plot_trajectory_rejects_bad_input(positions, profile, kwargs, fragment) -> None:
    with pytest.raises(InputError, match=fragment):
        plot_trajectory(positions, profile, **kwargs)


def test_outer_envelope_hand_values() -> None:
    open_profile = np.array([[0.0, 1.0], [1.0, 2.0], [2.0, 2.0]])
    np.testing.assert_allclose(
        outer_envelope(open_profile, [0.0, 0.5, 1.5, 2.0]), [1.0, 1.5, 2.0, 2.0]
    )
    # a closed section (outer wall r = 2 and 3, bore r = 1) takes the outer wall
    section = np.array([[0.0, 1.0], [0.0, 2.0], [1.0, 3.0], [2.0, 3.0], [2.0, 1.0], [0.0, 1.0]])
    out = outer_envelope(section, [0.5, 1.5, 2.5])
    np.testing.assert_allclose(out[:2], [2.5, 3.0])
    assert np.isnan(out[2])


def test_hidden_behind_cylinder() -> None:
    zs = np.array([0.0, 10.0])
    rs = np.array([1.0, 1.0])
    p = np.array(
        [
            [0.0, -2.0, 5.0],  # behind the cylinder, seen from +y
            [0.0, 2.0, 5.0],  # in front
            [1.5, -2.0, 5.0],  # behind, but beside the silhouette
            [0.3, 0.0, 5.0],  # in the bore
            [0.0, -2.0, 12.0],  # behind the plane of the end face: nothing there
            [0.99, -0.5, 5.0],  # just inside the silhouette edge
        ]
    )
    got = _hidden(p, np.array([0.0, 1.0, 0.0]), zs, rs)
    np.testing.assert_array_equal(got, [True, False, False, True, False, True])
    assert not _hidden(p, np.array([0.0, 0.0, 1.0]), zs, rs).any()  # looking along the axis


def test_tangent_matches_rod_convention(rng: np.random.Generator) -> None:
    from vortexfiber.rod.rotations import as_quaternions, quaternions_to_matrices

    q = rng.normal(size=(4, 6, 4))
    d1 = quaternions_to_matrices(as_quaternions(q))[..., :, 0]
    np.testing.assert_allclose(tangents_from_quaternions(q), d1, rtol=0, atol=1e-15)


def test_plot_trajectory_turns_text_one_sign_convention() -> None:
    pos, profile = wrapped_fibre()
    fig = plot_trajectory(pos, profile, extra_text="status: ok", cone_turns=-0.75, helix_hand="S")
    (text,) = [t.get_text() for t in fig.axes[5].texts]
    # the whole fibre's turns, independently: unwrapped azimuth from head to tail
    phi = np.unwrap(np.arctan2(pos[:, 1], pos[:, 0]))
    whole = (phi[-1] - phi[0]) / (2.0 * np.pi)
    assert whole == pytest.approx(1.5 + math.atan2(1.0, 1.5) / (2.0 * np.pi), abs=1e-9)
    lines = text.splitlines()
    k = lines.index("turns about +z, head to tail")
    assert lines[k + 1] == "(+ counter-clockwise, - clockwise):"
    assert lines[k + 2] == " on the cone surface  -0.75  (S helix)"
    assert lines[k + 3] == f" whole fibre         {whole:+6.2f}"
    assert "wraps" not in text and "turns on the cone" not in text
    assert lines[-1] == "status: ok"


def test_plot_trajectory_titles_clear_of_axis_labels() -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    # The default run's shape: one turn on the cones from the tip out to r = 5.4 mm at
    # z = 11.2 mm, then along the casing; its 3D z label ran into the side view's title.
    zw = np.linspace(0.0, 11.2e-3, 60)
    rw = 0.6e-3 + zw * (4.8 / 11.2)
    th = np.linspace(0.0, -2.0 * np.pi, 60)
    wrap = np.column_stack([rw * np.cos(th), rw * np.sin(th), zw])
    tail = np.column_stack([np.full(8, rw[-1]), np.zeros(8), np.linspace(11.4e-3, 13.5e-3, 8)])
    profile = 1e-3 * np.array([[0.0, 0.55], [0.0, 0.6], [5.25, 1.5], [11.15, 4.9], [20.0, 4.9]])
    fig = plot_trajectory(np.vstack([wrap, tail]), profile, title="a title\nand a second line")
    FigureCanvasAgg(fig).draw()
    titles = [ax.title for ax in fig.axes] + [ax._left_title for ax in fig.axes]
    titles = [t for t in titles if t.get_text()]
    labels = [
        axis.label
        for ax in fig.axes
        for axis in (ax.xaxis, ax.yaxis, *((ax.zaxis,) if hasattr(ax, "zaxis") else ()))
        if axis.label.get_text()
    ]
    assert len(titles) == 4 and len(labels) >= 8
    for t in titles:
        for lab in labels:
            a, b = t.get_window_extent(), lab.get_window_extent()
            assert not a.overlaps(b), (t.get_text(), lab.get_text())


def test_plot_trajectory_draws_the_casing() -> None:
    pos, profile = wrapped_fibre()
    casing = np.array([[0.0, 1.5e-3], [2.55e-3, 1.5e-3], [5.25e-3, 1.98e-3]])
    fig = plot_trajectory(pos, profile, casing_profile=casing)
    mer = fig.axes[2]
    lines = [ln for ln in mer.get_lines() if ln.get_linestyle() == "-."]
    assert len(lines) == 1
    zc, rc = lines[0].get_data()
    # in mm, run on as cylinders to the view's ends
    np.testing.assert_allclose(rc[1:-1], casing[:, 1] * 1e3)
    assert rc[0] == rc[1] and rc[-1] == rc[-2]
    assert zc[0] <= mer.get_xlim()[0] and zc[-1] >= mer.get_xlim()[1]
    labels = [t.get_text() for t in fig.axes[5].get_legend().get_texts()]
    assert "nozzle casing (meridian view)" in labels
