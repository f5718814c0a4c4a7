"""Read CFD results: OpenFOAM cases, VTK/VTU files and CSV point exports.

Reading gives a :class:`PointCloud`: scattered points with velocities (and optionally static
pressure and density) in SI units and in vortexfiber's frame (z along the spindle axis,
downstream, spindle tip at the origin), after the unit and axis options of
:class:`SourceFrame`. :func:`vortexfiber.cfd.resample.resample` puts it on a grid.
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vortexfiber.cfd.cells import VTK_FACES, SourceCells, openfoam_cells, vtk_cells
from vortexfiber.errors import InputError, VortexfiberError
from vortexfiber.flow.base import AIR_DENSITY, FloatArray

__all__ = [
    "FORMATS",
    "LENGTH_UNITS",
    "PRESSURE_UNITS",
    "VELOCITY_UNITS",
    "PointCloud",
    "SourceFrame",
    "openfoam_cell_centres",
    "read_csv",
    "read_openfoam",
    "read_source",
    "read_vtk",
]

FORMATS = ("auto", "openfoam", "vtk", "csv")
LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "in": 0.0254}
VELOCITY_UNITS = {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3, "km/h": 1.0 / 3.6, "ft/s": 0.3048}
PRESSURE_UNITS = {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "bar": 1e5, "psi": 6894.757293168}
AXES = ("x", "y", "z", "-x", "-y", "-z")
VTK_SUFFIXES = (".vtk", ".vtu", ".vtp", ".vts", ".vtr", ".vti")


@dataclass(frozen=True)
class PointCloud:
    """Scattered CFD values in SI units and vortexfiber's frame.

    Attributes
    ----------
    points
        (n, 3) m.
    velocity
        (n, 3) m/s, Cartesian components.
    pressure, density
        (n,) Pa and kg/m^3, or None.
    source
        What was read (file, format, time, mesh size), for the file's ``source`` attribute.
    kind
        "cell centres" or "points".
    cells
        The source mesh's cells, if it has convex volume cells (where the values lie is then
        known exactly, :mod:`vortexfiber.cfd.cells`); None for a bare point cloud.
    boundary
        The mesh's boundary faces on walls and on open patches (inlets, outlets), each (n, 6):
        face centre (m) and outward unit normal, where the source knows them (an OpenFOAM
        case); None otherwise.
    """

    points: FloatArray
    velocity: FloatArray
    pressure: FloatArray | None = None
    density: FloatArray | None = None
    source: str = ""
    kind: str = "points"
    cells: SourceCells | None = None
    boundary: tuple[FloatArray, FloatArray] | None = None

    def __post_init__(self) -> None:
        n = self.points.shape[0]
        if self.points.ndim != 2 or self.points.shape[1] != 3 or n == 0:
            raise InputError(f"{self.source or 'CFD data'}: no points read")
        if self.velocity.shape != (n, 3):
            raise InputError(f"{self.source}: {self.velocity.shape[0]} velocities for {n} points")
        for name, arr in (("points", self.points), ("velocity", self.velocity)):
            if not np.isfinite(arr).all():
                bad = int((~np.isfinite(arr)).any(axis=1).sum())
                raise InputError(f"{self.source}: {bad} of {n} rows hold NaN or infinite {name}")


@dataclass(frozen=True)
class SourceFrame:
    """Units and orientation of a source, and how it maps to vortexfiber's frame.

    Attributes
    ----------
    length_unit
        Unit of the source coordinates (and of ``origin``): one of ``LENGTH_UNITS``. OpenFOAM
        cases are always read in m.
    velocity_unit, pressure_unit
        Units of the source's velocity and pressure (``VELOCITY_UNITS``, ``PRESSURE_UNITS``).
    axis
        The source axis that is the spindle axis, pointing downstream: "x", "y", "z", "-x",
        "-y" or "-z". The map is a proper rotation, so the sense of the swirl is kept.
    origin
        Position of the spindle tip in source coordinates (source length unit).
    """

    length_unit: str = "m"
    velocity_unit: str = "m/s"
    pressure_unit: str = "Pa"
    axis: str = "z"
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name, value, allowed in (
            ("length unit", self.length_unit, LENGTH_UNITS),
            ("velocity unit", self.velocity_unit, VELOCITY_UNITS),
            ("pressure unit", self.pressure_unit, PRESSURE_UNITS),
            ("axis", self.axis, AXES),
        ):
            if value not in allowed:
                raise InputError(f"{name} {value!r}: allowed {', '.join(repr(a) for a in allowed)}")
        if len(self.origin) != 3 or not all(math.isfinite(float(x)) for x in self.origin):
            raise InputError(f"origin must be 3 finite numbers, got {self.origin!r}")

    def rotation(self) -> FloatArray:
        """Rows: vortexfiber's e_x, e_y, e_z in source coordinates (a proper rotation)."""
        sign = -1.0 if self.axis.startswith("-") else 1.0
        i = "xyz".index(self.axis[-1])
        ez = np.zeros(3)
        ez[i] = sign
        ex = np.zeros(3)
        ex[(i + 1) % 3] = 1.0
        return np.array([ex, np.cross(ez, ex), ez])

    def apply(self, cloud: PointCloud, *, si_lengths: bool = False) -> PointCloud:
        """The cloud in vortexfiber's frame and SI units (lengths already in m if si_lengths)."""
        scale = 1.0 if si_lengths else LENGTH_UNITS[self.length_unit]
        rot = self.rotation()
        origin = np.asarray(self.origin, dtype=float) * LENGTH_UNITS[self.length_unit]
        pts = (cloud.points * scale - origin) @ rot.T
        vel = cloud.velocity @ rot.T
        if not si_lengths:
            vel = vel * VELOCITY_UNITS[self.velocity_unit]
        p = cloud.pressure
        if p is not None and not si_lengths:
            p = p * PRESSURE_UNITS[self.pressure_unit]
        cells = None if cloud.cells is None else cloud.cells.transformed(rot, scale, origin)
        boundary = None
        if cloud.boundary is not None:
            wall, open_ = (
                np.column_stack([(b[:, :3] * scale - origin) @ rot.T, b[:, 3:] @ rot.T])
                for b in cloud.boundary
            )
            boundary = (wall, open_)
        return PointCloud(pts, vel, p, cloud.density, cloud.source, cloud.kind, cells, boundary)


def _require(module: str, what: str) -> Any:
    """Import an optional reader; a clear error if it is not installed."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise VortexfiberError(
            f"reading {what} needs the Python package {module}: pip install 'vortexfiber[cfd]'"
        ) from None


# -- OpenFOAM ------------------------------------------------------------------------------


def _is_time_name(name: str) -> bool:
    try:
        float(name)
    except ValueError:
        return False
    return True


def read_openfoam(
    path: str | os.PathLike[str],
    *,
    time: str | None = None,
    air_density: float = AIR_DENSITY,
) -> PointCloud:
    """Read a (reconstructed) OpenFOAM case: cell centres and U, p, rho of one time.

    Parameters
    ----------
    path
        The case directory.
    time
        Time directory name; default the latest one that holds ``U``.
    air_density
        kg/m^3: a kinematic pressure (incompressible solvers, dimensions m^2/s^2) is
        multiplied by it to give Pa.

    Notes
    -----
    Nothing is written into the case (it may be read-only). Cell centres are computed from the
    mesh (:func:`openfoam_cell_centres`, OpenFOAM's own construction), or taken from the
    time's ``C`` file where one is present.
    """
    foamlib = _require("foamlib", "OpenFOAM cases")
    FoamFieldFile = foamlib.FoamFieldFile

    case = Path(path)
    if not case.is_dir():
        raise InputError(f"OpenFOAM case {case}: not a directory")
    if not (case / "system" / "controlDict").is_file():
        raise InputError(
            f"{case} is not an OpenFOAM case: it has no system/controlDict (give the case "
            "directory, or a .vtk/.vtu/.csv file)"
        )
    times = sorted(
        (p for p in case.iterdir() if p.is_dir() and _is_time_name(p.name)),
        key=lambda p: float(p.name),
    )
    with_u = [p for p in times if (p / "U").is_file()]
    if time is not None:
        chosen = [p for p in with_u if p.name == time]
        if not chosen:
            raise InputError(
                f"OpenFOAM case {case}: no time '{time}' with a U field; times with U: "
                + (", ".join(p.name for p in with_u) or "none")
            )
        tdir = chosen[0]
    elif with_u:
        tdir = with_u[-1]
    elif any(case.glob("processor*")):
        raise InputError(
            f"OpenFOAM case {case} is decomposed and has no reconstructed U; run "
            "'reconstructPar -latestTime' in it first"
        )
    else:
        raise InputError(f"OpenFOAM case {case}: no time directory holds a U field")
    if (
        not (case / "constant" / "polyMesh" / "faces").exists()
        and not (case / "constant" / "polyMesh" / "faces.gz").exists()
    ):
        raise InputError(f"OpenFOAM case {case}: no mesh (constant/polyMesh); run blockMesh")

    def load(name: str) -> Any:
        try:
            return FoamFieldFile(tdir / name)
        except Exception as exc:  # foamlib raises its own parse errors
            raise InputError(
                f"OpenFOAM case {case}: cannot read {tdir.name}/{name}: {exc}"
            ) from None

    mesh_parts = _poly_mesh(case)
    if (tdir / "C").is_file():
        centres = np.asarray(load("C").internal_field, dtype=float)
    else:
        centres = openfoam_cell_centres(*mesh_parts)
    n = centres.shape[0] if centres.ndim == 2 else 0
    if n == 0:
        raise InputError(f"OpenFOAM case {case}: no cells in its mesh")

    def cell_values(name: str, width: int) -> FloatArray:
        arr = np.asarray(load(name).internal_field, dtype=float)
        if arr.ndim == (1 if width == 3 else 0):
            arr = np.broadcast_to(arr, (n, 3) if width == 3 else (n,)).copy()
        if arr.shape[0] != n:
            raise InputError(
                f"OpenFOAM case {case}: {tdir.name}/{name} has {arr.shape[0]} values for {n} cells"
            )
        return arr

    velocity = cell_values("U", 3)
    pressure = None
    if (tdir / "p").is_file():
        pressure = cell_values("p", 1)
        dims = load("p").dimensions
        if getattr(dims, "mass", 0) == 0 and getattr(dims, "length", 0) == 2:
            pressure = pressure * air_density  # kinematic p / rho
    density = cell_values("rho", 1) if (tdir / "rho").is_file() else None
    return PointCloud(
        centres,
        velocity,
        pressure,
        density,
        source=f"OpenFOAM case {case.resolve()}, time {tdir.name}, {n} cells",
        kind="cell centres",
        cells=_poly_mesh_cells(case, centres, mesh_parts),
        boundary=_boundary_faces(case, mesh_parts),
    )


def _boundary_faces(case: Path, parts: _MeshParts) -> tuple[FloatArray, FloatArray] | None:
    """Centres and outward unit normals (n, 6) of the boundary faces on patches of type wall,
    and on the other patches (None if constant/polyMesh/boundary cannot be read: then no grid
    side is taken as a wall)."""
    FoamFile = _require("foamlib", "OpenFOAM cases").FoamFile

    try:
        patches = FoamFile(case / "constant" / "polyMesh" / "boundary")[None]
        spans = [
            (str(d.get("type", "patch")), int(d["startFace"]), int(d["nFaces"]))
            for _, d in patches  # type: ignore[misc]
        ]
    except Exception:  # foamlib's parse errors, an odd layout: no walls known
        return None
    points, faces, _, _ = parts
    wall_ids = [np.arange(a, a + n) for t, a, n in spans if t == "wall" and n > 0]
    open_ids = [np.arange(a, a + n) for t, a, n in spans if t not in ("wall", "empty") and n > 0]
    ids = np.concatenate([*wall_ids, *open_ids]) if wall_ids or open_ids else np.zeros(0, int)
    table = np.zeros((0, 6))
    if ids.size:
        centres, areas = _face_centres_and_areas(points, [faces[i] for i in ids])
        norm = np.linalg.norm(areas, axis=1)
        table = np.column_stack([centres, areas / np.where(norm > 0, norm, 1.0)[:, None]])
    n_wall = sum(len(w) for w in wall_ids)
    return table[:n_wall], table[n_wall:]


_MeshParts = tuple[FloatArray, list[np.ndarray], np.ndarray, np.ndarray]


def _poly_mesh(case: Path) -> _MeshParts:
    """(points, faces, owner, neighbour) of a case's constant/polyMesh (read, never written)."""
    FoamFile = _require("foamlib", "OpenFOAM cases").FoamFile

    mesh = case / "constant" / "polyMesh"
    parts = {}
    for name in ("points", "faces", "owner", "neighbour"):
        try:
            parts[name] = FoamFile(mesh / name)[None]
        except Exception as exc:  # foamlib's parse errors
            raise InputError(f"OpenFOAM case {case}: cannot read polyMesh/{name}: {exc}") from None
    return (
        np.asarray(parts["points"], dtype=float).reshape(-1, 3),
        [np.asarray(f, dtype=np.int64) for f in parts["faces"]],
        np.asarray(parts["owner"], dtype=np.int64),
        np.asarray(parts["neighbour"], dtype=np.int64),
    )


def _poly_mesh_cells(case: Path, centres: FloatArray, parts: _MeshParts) -> SourceCells:
    points, faces, owner, neighbour = parts
    n_cells = int(owner.max()) + 1 if owner.size else 0
    if n_cells != centres.shape[0]:
        raise InputError(
            f"OpenFOAM case {case}: the mesh has {n_cells} cells but the fields {centres.shape[0]}"
            " values (a moved or changed mesh? the time's own polyMesh is not read)"
        )
    return openfoam_cells(points, faces, owner, neighbour, centres)


def _face_centres_and_areas(
    points: FloatArray, faces: list[np.ndarray]
) -> tuple[FloatArray, FloatArray]:
    """Face centres and area vectors as OpenFOAM computes them (primitiveMeshFaceCentresAndAreas):
    a triangle has its centroid; a polygon is split into triangles about its vertex mean, and its
    centre is their area-weighted centroid, its area vector half the sum of their normals."""
    n_f = len(faces)
    centre = np.empty((n_f, 3))
    area = np.empty((n_f, 3))
    sizes = np.array([len(f) for f in faces])
    for size in np.unique(sizes):
        ids = np.flatnonzero(sizes == size)
        xyz = points[np.array([faces[i] for i in ids])]  # (m, size, 3)
        if size == 3:
            centre[ids] = xyz.mean(axis=1)
            area[ids] = 0.5 * np.cross(xyz[:, 1] - xyz[:, 0], xyz[:, 2] - xyz[:, 0])
            continue
        mean = xyz.mean(axis=1)
        nxt = np.roll(xyz, -1, axis=1)
        c = xyz + nxt + mean[:, None, :]
        n = np.cross(nxt - xyz, mean[:, None, :] - xyz)
        a = np.linalg.norm(n, axis=2)
        sum_a = a.sum(axis=1)
        sum_ac = (a[..., None] * c).sum(axis=1)
        ok = sum_a > 1e-300
        centre[ids] = np.where(
            ok[:, None], sum_ac / (3.0 * np.where(ok, sum_a, 1.0))[:, None], mean
        )
        area[ids] = 0.5 * n.sum(axis=1)
    return centre, area


def openfoam_cell_centres(
    points: FloatArray, faces: list[np.ndarray], owner: np.ndarray, neighbour: np.ndarray
) -> FloatArray:
    """Cell centres (n_c, 3) of a polyMesh as OpenFOAM computes them (the volume-weighted
    centroids of the face pyramids about the mean of the cell's face centres,
    primitiveMeshCellCentresAndVols): what ``postProcess -func writeCellCentres`` writes, without
    writing anything into the case."""
    fc, fa = _face_centres_and_areas(points, faces)
    n_c = int(owner.max()) + 1 if owner.size else 0
    n_int = neighbour.shape[0]
    cells = np.concatenate([owner, neighbour])
    face_of = np.concatenate([np.arange(owner.shape[0]), np.arange(n_int)])
    count = np.bincount(cells, minlength=n_c).astype(float)
    est = np.zeros((n_c, 3))
    np.add.at(est, cells, fc[face_of])
    est /= np.maximum(count, 1.0)[:, None]
    # 3 x pyramid volume (positive for a face pointing out of its cell) and pyramid centroid
    sign = np.concatenate([np.ones(owner.shape[0]), -np.ones(n_int)])
    vol3 = sign * np.einsum("fi,fi->f", fa[face_of], fc[face_of] - est[cells])
    pc = 0.75 * fc[face_of] + 0.25 * est[cells]
    acc = np.zeros((n_c, 3))
    np.add.at(acc, cells, vol3[:, None] * pc)
    vol = np.zeros(n_c)
    np.add.at(vol, cells, vol3)
    ok = np.abs(vol) > 1e-300
    return np.where(ok[:, None], acc / np.where(ok, vol, 1.0)[:, None], est)


# -- VTK -----------------------------------------------------------------------------------

_VTK_VELOCITY = ("U", "velocity", "Velocity", "VELOCITY", "u", "vel", "V", "v")
_VTK_PRESSURE = ("p", "pressure", "Pressure", "P")
_VTK_DENSITY = ("rho", "density", "Density")
_VOLUME_CELLS = ("tetra", "hexahedron", "wedge", "pyramid", "voxel", "tetra10", "hexahedron20")


def read_vtk(
    path: str | os.PathLike[str],
    *,
    data: str = "auto",
    velocity: str | None = None,
    pressure: str | None = None,
    density: str | None = None,
) -> PointCloud:
    """Read a VTK/VTU (or other meshio) file: point data, or cell data at cell centroids.

    Parameters
    ----------
    path
        The file.
    data
        "point", "cell" or "auto" (point data if it holds the velocity, else cell data).
    velocity, pressure, density
        Array names; default the first of the usual names (U, velocity, ...; p, pressure;
        rho, density) that the file holds.
    """
    meshio = _require("meshio", "VTK files")

    f = Path(path)
    if not f.is_file():
        raise InputError(f"VTK file {f}: not found")
    if data not in ("auto", "point", "cell"):
        raise InputError(f"data {data!r}: allowed 'auto', 'point', 'cell'")
    said = io.StringIO()
    try:
        # meshio prints its reader's error and calls sys.exit on a file it cannot read: keep
        # its words for the one-line message instead
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            mesh = meshio.read(f)
    except (Exception, SystemExit) as exc:  # meshio raises many kinds of errors for bad files
        words = " ".join(line.strip() for line in said.getvalue().splitlines() if line.strip())
        why = words or f"{type(exc).__name__}: {exc}"
        raise InputError(f"VTK file {f}: cannot read it ({why})") from None

    def find(table: Mapping[str, Any], wanted: str | None, names: tuple[str, ...], width: int):
        if wanted is not None:
            return wanted if wanted in table else None
        for n in names:
            if n in table:
                arr = table[n]
                arr0 = arr[0] if isinstance(arr, list) else arr
                if (np.ndim(arr0) == 2 and np.shape(arr0)[1] == width) or (
                    width == 1 and np.ndim(arr0) == 1
                ):
                    return n
        return None

    point_name = find(mesh.point_data, velocity, _VTK_VELOCITY, 3)
    cell_name = find(mesh.cell_data, velocity, _VTK_VELOCITY, 3)
    use = data
    if data == "auto":
        use = "point" if point_name is not None else "cell"
    name = point_name if use == "point" else cell_name
    if name is None:
        have = sorted(set(mesh.point_data) | set(mesh.cell_data))
        raise InputError(
            f"VTK file {f}: no velocity array in its {use} data (looked for "
            f"{velocity or ', '.join(_VTK_VELOCITY)}); arrays present: {', '.join(have) or 'none'}"
            "; name it with --velocity-name"
        )
    if use == "point":
        pts = np.asarray(mesh.points, dtype=float)
        if pts.shape[1] == 2:
            pts = np.column_stack([pts, np.zeros(pts.shape[0])])
        vel = np.asarray(mesh.point_data[name], dtype=float)
        pn = find(mesh.point_data, pressure, _VTK_PRESSURE, 1)
        dn = find(mesh.point_data, density, _VTK_DENSITY, 1)
        p = np.asarray(mesh.point_data[pn], dtype=float).ravel() if pn else None
        rho = np.asarray(mesh.point_data[dn], dtype=float).ravel() if dn else None
        kind = "points"
        linear = [(c.type, c.data) for c in mesh.cells if c.type in VTK_FACES]
        found = vtk_cells(pts, linear, point_values=True) if linear else None
        cells = found[0] if found is not None else None
    else:
        blocks = list(range(len(mesh.cells)))
        volume = [i for i in blocks if mesh.cells[i].type in _VOLUME_CELLS]
        keep = volume or blocks
        pts = np.concatenate([_centroids(mesh.points, mesh.cells[i].data) for i in keep])
        vel = np.concatenate([np.asarray(mesh.cell_data[name][i], float) for i in keep])
        pn = find(mesh.cell_data, pressure, _VTK_PRESSURE, 1)
        dn = find(mesh.cell_data, density, _VTK_DENSITY, 1)
        p = (
            np.concatenate([np.asarray(mesh.cell_data[pn][i], float).ravel() for i in keep])
            if pn
            else None
        )
        rho = (
            np.concatenate([np.asarray(mesh.cell_data[dn][i], float).ravel() for i in keep])
            if dn
            else None
        )
        kind = "cell centres"
        cells = None
        if all(mesh.cells[i].type in VTK_FACES for i in keep):
            found = vtk_cells(
                np.asarray(mesh.points, dtype=float)
                if mesh.points.shape[1] == 3
                else np.column_stack([mesh.points, np.zeros(len(mesh.points))]),
                [(mesh.cells[i].type, mesh.cells[i].data) for i in keep],
                point_values=False,
            )
            cells = found[0] if found is not None else None
    if vel.ndim != 2 or vel.shape[1] != 3:
        raise InputError(f"VTK file {f}: array '{name}' is not a 3-component vector")
    return PointCloud(
        pts,
        vel,
        p,
        rho,
        source=f"VTK file {f.resolve()} ({use} data '{name}', {pts.shape[0]} {kind})",
        kind=kind,
        cells=cells,
    )


def _centroids(points: np.ndarray, cells: Any) -> FloatArray:
    pts = np.asarray(points, dtype=float)
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros(pts.shape[0])])
    try:
        conn = np.asarray(cells, dtype=np.int64)
        if conn.ndim == 2:
            return pts[conn].mean(axis=1)
    except (TypeError, ValueError):
        pass
    return np.array([pts[np.unique(np.concatenate([np.ravel(f) for f in c]))].mean(axis=0)
                     for c in cells])  # fmt: skip


# -- CSV -----------------------------------------------------------------------------------

ROLES = ("x", "y", "z", "u", "v", "w", "p", "rho")
_ALIASES: dict[str, tuple[str, ...]] = {
    "x": ("x", "points:0", "points_0", "point:0", "coordinates:0", "x-coordinate",
          "xcoordinate", "position[x]", "position:0", "cellcenters:0", "cc:0", "centroid:0",
          "cx", "ccx", "xm"),
    "y": ("y", "points:1", "points_1", "point:1", "coordinates:1", "y-coordinate",
          "ycoordinate", "position[y]", "position:1", "cellcenters:1", "cc:1", "centroid:1",
          "cy", "ccy", "ym"),
    "z": ("z", "points:2", "points_2", "point:2", "coordinates:2", "z-coordinate",
          "zcoordinate", "position[z]", "position:2", "cellcenters:2", "cc:2", "centroid:2",
          "cz", "ccz", "zm"),
    "u": ("u", "ux", "u:0", "u_0", "u_x", "velocity:0", "velocity_0", "velocityx",
          "velocity[i]", "velocity_x", "x-velocity", "xvelocity", "vx", "velx", "vel:0",
          "velocity:x", "velocity[x]"),
    "v": ("v", "uy", "u:1", "u_1", "u_y", "velocity:1", "velocity_1", "velocityy",
          "velocity[j]", "velocity_y", "y-velocity", "yvelocity", "vy", "vely", "vel:1",
          "velocity:y", "velocity[y]"),
    "w": ("w", "uz", "u:2", "u_2", "u_z", "velocity:2", "velocity_2", "velocityz",
          "velocity[k]", "velocity_z", "z-velocity", "zvelocity", "vz", "velz", "vel:2",
          "velocity:z", "velocity[z]"),
    "p": ("p", "pressure", "staticpressure", "static-pressure", "pstat"),
    "rho": ("rho", "density"),
}  # fmt: skip


def _normal_name(name: str) -> list[str]:
    """Forms of a column name to match against the aliases: lower case, no spaces, and the
    same with a trailing unit such as ``(m/s)`` or ``[m]`` removed."""
    s = re.sub(r"\s+", "", name.strip().strip('"').strip("'").lower())
    forms = [s]
    t = re.sub(r"\([^()]*\)$", "", s)
    t = re.sub(r"\[(?![ijkxyz012]\])[^\[\]]*\]$", "", t)
    if t != s:
        forms.append(t)
    return forms


def _sniff(text: str) -> str | None:
    """The delimiter of a CSV sample: one of , ; tab, or None for whitespace."""
    first = next((ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#")), "")
    for d in (",", ";", "\t"):
        if d in first:
            return d
    return None


def read_csv(
    path: str | os.PathLike[str],
    *,
    columns: Mapping[str, str] | None = None,
) -> PointCloud:
    """Read a CSV (or whitespace-separated) point export with a header row.

    Parameters
    ----------
    path
        The file; lines starting with ``#`` before the header are skipped.
    columns
        Role -> column name for any of x, y, z, u, v, w, p, rho; the others are recognised by
        their usual names (x, Points:0, x-coordinate, X (m); u, U:0, Velocity[i] (m/s),
        x-velocity; p, pressure; rho, density), case and units ignored.

    Returns
    -------
    PointCloud
        In the source's units (apply a :class:`SourceFrame` for SI and the axis map).
    """
    f = Path(path)
    if not f.is_file():
        raise InputError(f"CSV file {f}: not found")
    cols = dict(columns or {})
    bad_roles = sorted(set(cols) - set(ROLES))
    if bad_roles:
        raise InputError(
            f"--columns: unknown role(s) {', '.join(bad_roles)}; allowed {', '.join(ROLES)}"
        )
    with f.open(encoding="utf-8", errors="replace") as fh:
        sample = fh.read(65536)
    delim = _sniff(sample)
    lines = sample.splitlines()
    skip = 0
    while skip < len(lines) and (not lines[skip].strip() or lines[skip].startswith("#")):
        skip += 1
    if skip >= len(lines):
        raise InputError(f"CSV file {f}: empty")
    header_line = lines[skip]
    if delim is None:
        header = header_line.split()
    else:
        header = next(csv.reader(io.StringIO(header_line), delimiter=delim))
    header = [h.strip() for h in header]
    index: dict[str, int] = {}
    for role in ROLES:
        if role in cols:
            want = cols[role]
            hits = [i for i, h in enumerate(header) if h == want or h.strip('"') == want]
            if not hits:
                raise InputError(
                    f"CSV file {f}: no column named {want!r} (for {role}); columns: "
                    + ", ".join(header)
                )
            index[role] = hits[0]
            continue
        for i, h in enumerate(header):
            if i in index.values():
                continue
            if any(form in _ALIASES[role] for form in _normal_name(h)):
                index[role] = i
                break
    missing_pos = [r for r in ("x", "y", "z") if r not in index]
    missing_vel = [r for r in ("u", "v", "w") if r not in index]
    hint = (
        "; name them with --columns, e.g. --columns x=X,y=Y,z=Z,u=Ux,v=Uy,w=Uz (found "
        "columns: " + ", ".join(header) + ")"
    )
    if missing_vel:
        raise InputError(
            f"CSV file {f}: no velocity columns for {', '.join(missing_vel)} (u, v, w: the "
            "velocity along x, y, z)" + hint
        )
    if missing_pos:
        raise InputError(f"CSV file {f}: no coordinate columns for {', '.join(missing_pos)}" + hint)
    use = sorted(set(index.values()))
    try:
        table = np.loadtxt(
            f,
            delimiter=delim,
            skiprows=skip + 1,
            usecols=use,
            comments="#",
            ndmin=2,
            converters=None,
        )
    except ValueError as exc:
        raise InputError(f"CSV file {f}: a row is not numbers ({exc})") from None
    if table.shape[0] == 0:
        raise InputError(f"CSV file {f}: no data rows")
    col = {role: table[:, use.index(i)] for role, i in index.items()}
    pts = np.column_stack([col["x"], col["y"], col["z"]])
    vel = np.column_stack([col["u"], col["v"], col["w"]])
    names = ", ".join(f"{r}={header[i]}" for r, i in index.items())
    return PointCloud(
        pts,
        vel,
        col.get("p"),
        col.get("rho"),
        source=f"CSV file {f.resolve()} ({table.shape[0]} points; columns {names})",
    )


def read_source(
    path: str | os.PathLike[str],
    *,
    fmt: str = "auto",
    frame: SourceFrame | None = None,
    columns: Mapping[str, str] | None = None,
    vtk_data: str = "auto",
    velocity_name: str | None = None,
    time: str | None = None,
    air_density: float = AIR_DENSITY,
) -> PointCloud:
    """Read any supported source and bring it into vortexfiber's frame and SI units.

    ``fmt`` "auto" takes a directory as an OpenFOAM case, ``.csv``/``.txt``/``.dat`` as CSV
    and the VTK suffixes (``.vtk``, ``.vtu``, ...) as VTK.
    """
    src = Path(path)
    frame = frame or SourceFrame()
    if fmt not in FORMATS:
        raise InputError(f"format {fmt!r}: allowed {', '.join(repr(x) for x in FORMATS)}")
    if not src.exists():
        raise InputError(f"CFD source {src}: not found")
    if fmt == "auto":
        if src.is_dir():
            fmt = "openfoam"
        elif src.suffix.lower() in (".csv", ".txt", ".dat"):
            fmt = "csv"
        elif src.suffix.lower() in VTK_SUFFIXES:
            fmt = "vtk"
        elif src.name.endswith(".foam") and src.parent.joinpath("system").is_dir():
            fmt, src = "openfoam", src.parent
        else:
            raise InputError(
                f"CFD source {src}: cannot tell its format from the name; give --format "
                "openfoam, vtk or csv"
            )
    if fmt == "openfoam":
        return frame.apply(read_openfoam(src, time=time, air_density=air_density), si_lengths=True)
    if fmt == "vtk":
        return frame.apply(read_vtk(src, data=vtk_data, velocity=velocity_name))
    return frame.apply(read_csv(src, columns=columns))
