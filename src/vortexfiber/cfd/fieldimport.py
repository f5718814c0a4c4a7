"""``vortexfiber flow import``: read a CFD result, resample it once, write the grid field file.

:func:`import_field` chains :func:`~vortexfiber.cfd.importers.read_source`,
:func:`~vortexfiber.cfd.resample.resample` and
:func:`~vortexfiber.flow.grid.write_grid_field`, checks the written file against the source
(the interpolated grid field at the source points) and draws the field (``.png`` next to the
``.nc``). The :class:`ImportReport` it returns is what the command line prints.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vortexfiber.cfd.importers import PointCloud, SourceFrame, read_source
from vortexfiber.cfd.resample import default_grid, resample, wall_sides
from vortexfiber.errors import InputError
from vortexfiber.flow.base import AIR_DENSITY, AIR_VISCOSITY
from vortexfiber.flow.grid import GridFlow, write_grid_field
from vortexfiber.flow.wall import WallSurface

__all__ = ["MAX_SOLID_FRACTION", "ImportReport", "import_cloud", "import_field"]

#: An import whose grid is more solid than this is refused: the source does not lie round the
#: spindle axis as the options say (a judgement: real nozzle fields are 20-60 % solid).
MAX_SOLID_FRACTION = 0.99


@dataclass(frozen=True)
class ImportReport:
    """What an import read and wrote (SI units)."""

    source: str
    n_points: int
    kind: str
    bounds: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
    r_max: float
    speed_range: tuple[float, float]
    component_ranges: dict[str, tuple[float, float]]
    grid_shape: tuple[int, int, int]
    grid_r: tuple[float, float]
    grid_z: tuple[float, float]
    spacing: tuple[float, float]
    solid_fraction: float
    deviation_rms: float
    deviation_max: float
    checked_points: int
    wall: str
    file: Path
    picture: Path | None
    seconds: float
    wall_sides: tuple[str, ...] = ()

    def text(self) -> str:
        """The summary the command line prints."""
        (x0, x1), (y0, y1), (z0, z1) = self.bounds
        nr, nt, nz = self.grid_shape
        scale = max(self.speed_range[1], 1e-30)
        lines = [
            f"read {self.n_points} {self.kind} from {self.source}",
            f"  bounds: x [{x0 * 1e3:.4g}, {x1 * 1e3:.4g}] mm, y [{y0 * 1e3:.4g}, "
            f"{y1 * 1e3:.4g}] mm, z [{z0 * 1e3:.4g}, {z1 * 1e3:.4g}] mm; r up to "
            f"{self.r_max * 1e3:.4g} mm",
            f"  speed |u| from {self.speed_range[0]:.4g} to {self.speed_range[1]:.4g} m/s; "
            + ", ".join(
                f"{k} [{lo:.4g}, {hi:.4g}]" for k, (lo, hi) in self.component_ranges.items()
            )
            + " m/s",
            f"grid: cylindrical, {nr} r x {nt} theta"
            + (" (azimuthal mean)" if nt == 1 else "")
            + f" x {nz} z = {nr * nt * nz} nodes; r [{self.grid_r[0] * 1e3:.4g}, "
            f"{self.grid_r[1] * 1e3:.4g}] mm, z [{self.grid_z[0] * 1e3:.4g}, "
            f"{self.grid_z[1] * 1e3:.4g}] mm; spacing dr {self.spacing[0] * 1e3:.3g} mm, "
            f"dz {self.spacing[1] * 1e3:.3g} mm",
            f"  solid nodes: {100 * self.solid_fraction:.1f} % ({self.wall}; and outside the "
            "source's domain)"
            + (
                f"; walls of the source beyond the grid's {', '.join(self.wall_sides)} (a point "
                "past them gets zero velocity)"
                if self.wall_sides
                else ""
            ),
            f"  check at {self.checked_points} source points in the air: grid field minus "
            f"source rms {self.deviation_rms:.3g} m/s ({100 * self.deviation_rms / scale:.2g} % "
            f"of the largest speed), max {self.deviation_max:.3g} m/s"
            + (" (includes the azimuthal variation that the mean removes)" if nt == 1 else ""),
            f"wrote {self.file}"
            + (f" and {self.picture}" if self.picture else "")
            + f" ({self.seconds:.1f} s)",
        ]
        return "\n".join(lines)


def import_field(
    src: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    fmt: str = "auto",
    frame: SourceFrame | None = None,
    columns: Mapping[str, str] | None = None,
    vtk_data: str = "auto",
    velocity_name: str | None = None,
    time_name: str | None = None,
    air_density: float = AIR_DENSITY,
    air_viscosity: float = AIR_VISCOSITY,
    **grid_options: object,
) -> ImportReport:
    """Read ``src`` and write the grid field file ``out`` (options as :func:`import_cloud`).

    Returns
    -------
    ImportReport
        Also printed by ``vortexfiber flow import``.
    """
    t0 = time.perf_counter()
    cloud = read_source(
        src,
        fmt=fmt,
        frame=frame,
        columns=columns,
        vtk_data=vtk_data,
        velocity_name=velocity_name,
        time=time_name,
        air_density=air_density,
    )
    return import_cloud(
        cloud,
        out,
        air_density=air_density,
        air_viscosity=air_viscosity,
        t0=t0,
        **grid_options,  # type: ignore[arg-type]
    )


def import_cloud(
    cloud: PointCloud,
    out: str | os.PathLike[str],
    *,
    n_theta: int = 1,
    n_average: int = 24,
    r_max: float | None = None,
    z_range: tuple[float, float] | None = None,
    spacing: float | None = None,
    extend_to: tuple[float, float, float] | None = None,
    wall: WallSurface | None = None,
    wall_name: str = "no solid surface",
    air_density: float = AIR_DENSITY,
    air_viscosity: float = AIR_VISCOSITY,
    picture: bool = True,
    note: str = "",
    t0: float | None = None,
) -> ImportReport:
    """Resample a point cloud and write it (and its picture) as a grid field file.

    Parameters
    ----------
    cloud
        The source in vortexfiber's frame (:func:`~vortexfiber.cfd.importers.read_source`).
    out
        The ``.nc`` file; the picture is the same name with ``.png``.
    n_theta, n_average, r_max, z_range, spacing, extend_to
        The grid (:func:`~vortexfiber.cfd.resample.default_grid`; ``n_theta = 1`` stores the
        azimuthal mean over ``n_average`` angles; ``extend_to`` pads it with still air).
    wall, wall_name
        Solid surface whose inside is masked (the spindle) and its description.
    air_density, air_viscosity
        Stored in the file, kg/m^3 and Pa s.
    picture
        Also write the figure of :func:`vortexfiber.plotting.flowfield.plot_flow_field`.
    note
        Appended to the file's ``source`` attribute (e.g. the mesh size of a CFD run).
    """
    t0 = time.perf_counter() if t0 is None else t0
    path = Path(out)
    if path.suffix.lower() != ".nc":
        raise InputError(f"output file {path}: must end in .nc (a NetCDF grid field)")
    if not np.any(cloud.velocity):
        raise InputError(
            f"{cloud.source}: every velocity is zero, an unsolved case (run the solver first, "
            "e.g. vortexfiber cfd run CASE, or give --time of a solved time)"
        )
    spec = default_grid(
        cloud, n_theta=n_theta, r_max=r_max, z_range=z_range, spacing=spacing, extend_to=extend_to
    )
    ext = cloud.cells.points if cloud.cells is not None else cloud.points
    sides = wall_sides(
        cloud,
        float(np.hypot(ext[:, 0], ext[:, 1]).max()) if r_max is None else None,
        (float(ext[:, 2].min()), float(ext[:, 2].max())) if z_range is None else None,
    )
    pts, u = cloud.points, cloud.velocity
    r = np.hypot(pts[:, 0], pts[:, 1])
    on_axis = r == 0.0
    c = np.where(on_axis, 1.0, pts[:, 0] / np.where(on_axis, 1.0, r))
    s = np.where(on_axis, 0.0, pts[:, 1] / np.where(on_axis, 1.0, r))
    u_r = c * u[:, 0] + s * u[:, 1]
    u_t = -s * u[:, 0] + c * u[:, 1]
    speed = np.linalg.norm(u, axis=1)
    source = cloud.source + (f"; {note}" if note else "")
    source += (
        f"; resampled by vortexfiber (local linear least squares of the nearest source points, "
        f"{'azimuthal mean' if n_theta == 1 else f'{n_theta} angles'}); solid: {wall_name}"
    )
    ds = resample(
        cloud,
        spec,
        wall=wall,
        n_average=n_average,
        source=source,
        air_density=air_density,
        air_viscosity=air_viscosity,
    )
    solid_fraction = float(np.asarray(ds["solid"].values).mean())
    if solid_fraction > MAX_SOLID_FRACTION:
        raise InputError(
            f"{cloud.source}: {100 * solid_fraction:.2f} % of the grid nodes are solid or "
            "outside the source's domain (the source does not lie round the spindle axis); "
            "check --axis, --origin and --length-unit"
        )
    flow = GridFlow(ds)
    lo_r, hi_r = spec.axes[0][0], spec.axes[0][-1]
    lo_z, hi_z = spec.axes[2][0], spec.axes[2][-1]
    inside = (r >= lo_r) & (r <= hi_r) & (pts[:, 2] >= lo_z) & (pts[:, 2] <= hi_z)
    idx = np.flatnonzero(inside)
    if idx.size:
        air = flow.solid_fraction(pts[idx]) == 0.0
        idx = idx[air]
    if not idx.size:
        raise InputError(
            f"{cloud.source}: no source point lies in the air of the grid, so the field cannot "
            "be checked against it (a wrong axis or origin?); check --axis, --origin, "
            "--length-unit, --r-max and --z-range"
        )
    dev = np.linalg.norm(flow.velocity(pts[idx]) - u[idx], axis=1)
    rms, dmax = float(np.sqrt(np.mean(dev**2))), float(dev.max())
    path.parent.mkdir(parents=True, exist_ok=True)
    write_grid_field(path, ds)
    pic = None
    if picture:
        from vortexfiber.plotting.flowfield import plot_flow_field

        pic = path.with_suffix(".png")
        fig = plot_flow_field(ds)
        fig.savefig(pic, dpi=110)
    axes = spec.axes
    return ImportReport(
        source=cloud.source,
        n_points=int(pts.shape[0]),
        kind=cloud.kind,
        bounds=tuple((float(pts[:, i].min()), float(pts[:, i].max())) for i in range(3)),  # type: ignore[arg-type]
        r_max=float(r.max()),
        speed_range=(float(speed.min()), float(speed.max())),
        component_ranges={
            "u_r": (float(u_r.min()), float(u_r.max())),
            "u_theta": (float(u_t.min()), float(u_t.max())),
            "u_z": (float(u[:, 2].min()), float(u[:, 2].max())),
        },
        grid_shape=spec.shape,
        grid_r=(float(axes[0][0]), float(axes[0][-1])),
        grid_z=(float(axes[2][0]), float(axes[2][-1])),
        spacing=(float(np.diff(axes[0]).min()), float(np.diff(axes[2]).min())),
        solid_fraction=solid_fraction,
        deviation_rms=rms,
        deviation_max=dmax,
        checked_points=int(idx.size),
        wall=wall_name,
        file=path,
        picture=pic,
        seconds=time.perf_counter() - t0,
        wall_sides=sides,
    )
