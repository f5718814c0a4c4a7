"""Resample a CFD point cloud once onto the regular grid of the ``grid`` flow model.

:func:`resample` evaluates a local linear least-squares fit of the k nearest source points (a
KD-tree; weights ``(1 - (d / d_k)^2)^2``) at every grid node, once. The fit reproduces linear
fields exactly, so its error falls as h^2 with the source spacing h, as does the trilinear
interpolation of the grid afterwards: a smooth field is reproduced within about
``(h_src^2 + h_grid^2) max|D^2 u|`` (tests/cfd checks this bound). Cartesian components are
fitted (they are smooth through the axis) and projected on the node's cylindrical basis. With
``n_theta = 1`` the file stores the azimuthal mean over ``n_average`` angles: the axisymmetric
field that a steady whirl of the fibre assumes. Source points that all lie in one plane through
the axis (an axisymmetric export) are fitted in (r, z) instead.

Nodes are solid (zero velocity; ``solid = 1`` in the file) where the wall's signed distance is
negative (the spindle) or where the nearest source point is farther than the local source
spacing (its distance to its 8th neighbour): outside the CFD domain, e.g. beyond the casing.
A node less than that beyond a wall of the source's domain takes the fit's extrapolation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr
from scipy.spatial import cKDTree

from vortexfiber.cfd.cells import SourceCells
from vortexfiber.cfd.importers import PointCloud
from vortexfiber.errors import InputError
from vortexfiber.flow.base import AIR_DENSITY, AIR_VISCOSITY, FloatArray
from vortexfiber.flow.grid import GridSpec, make_grid_dataset
from vortexfiber.flow.wall import WallSurface

__all__ = [
    "NEIGHBOURS_2D",
    "NEIGHBOURS_3D",
    "OUTSIDE_FACTOR",
    "SIDE_TOLERANCE",
    "default_grid",
    "resample",
    "wall_sides",
]

#: Neighbours of the least-squares fit in 3D and in the meridian plane.
NEIGHBOURS_3D = 16
NEIGHBOURS_2D = 8
#: A node is outside the source data beyond this many local spacings from its nearest point.
OUTSIDE_FACTOR = 1.0
_CHUNK = 40_000


def _is_meridian(points: FloatArray) -> bool:
    """True if all points lie in one plane through the z axis (an axisymmetric export)."""
    r = np.hypot(points[:, 0], points[:, 1])
    off = r > 1e-9 * max(float(r.max()), 1e-30)
    if off.sum() < 3:
        return False
    e = np.exp(2j * np.arctan2(points[off, 1], points[off, 0]))
    return bool(abs(e.mean()) > 1.0 - 1e-10)


def _weighted_linear_fit(dx: FloatArray, w: FloatArray, vals: FloatArray) -> FloatArray:
    """Value at the origin of the weighted linear least-squares fit, batched.

    ``dx`` (m, k, dim) offsets of the stencil from the node (scaled), ``w`` (m, k) weights
    (0 for unused slots), ``vals`` (m, k, c). A small Tikhonov term on the slopes makes a
    (nearly) coplanar stencil fall back to a weighted mean along the missing direction.
    """
    basis = np.concatenate([np.ones((*dx.shape[:2], 1)), dx], axis=2)
    a_mat = np.einsum("mk,mki,mkj->mij", w, basis, basis)
    rhs = np.einsum("mk,mki,mkc->mic", w, basis, vals)
    reg = 1e-8 * np.trace(a_mat, axis1=1, axis2=2) + 1e-300
    eye = np.eye(basis.shape[2])
    eye[0, 0] = 0.0
    coef = np.linalg.solve(a_mat + reg[:, None, None] * eye, rhs)
    return coef[:, 0, :]


@dataclass
class _KnnFit:
    """The fit on the k nearest source points (a bare point cloud)."""

    coords: FloatArray  # (n, dim): Cartesian, or (r, z) for a meridian source
    values: FloatArray  # (n, c)
    k: int
    tree: Any = field(init=False)
    spacing: FloatArray = field(init=False)
    _bound: float = field(init=False)

    def __post_init__(self) -> None:
        self.tree = cKDTree(self.coords)
        kk = min(9, self.coords.shape[0])
        d, _ = self.tree.query(self.coords, k=kk)
        self.spacing = d[:, -1] if kk > 1 else np.full(self.coords.shape[0], np.inf)
        self.k = min(self.k, self.coords.shape[0])
        # beyond this no point can be inside (OUTSIDE_FACTOR times the largest spacing), but
        # the fit's neighbours of a point inside may lie up to a few spacings away
        self._bound = 4.0 * OUTSIDE_FACTOR * float(self.spacing.max()) + 1e-300

    def __call__(self, q: FloatArray) -> tuple[FloatArray, np.ndarray]:
        """Fitted values (m, c) at q (m, dim) and the 'outside the data' flags (m,)."""
        out = np.empty((q.shape[0], self.values.shape[1]))
        outside = np.empty(q.shape[0], dtype=bool)
        for a in range(0, q.shape[0], _CHUNK):
            b = min(a + _CHUNK, q.shape[0])
            # points farther than any local spacing from the data are outside: the bound ends
            # their queries early
            d, idx = self.tree.query(q[a:b], k=self.k, distance_upper_bound=self._bound, workers=-1)
            if self.k == 1:
                d, idx = d[:, None], idx[:, None]
            missing = idx >= self.coords.shape[0]
            idx = np.where(missing, 0, idx)
            d = np.where(missing, 0.0, d)
            outside[a:b] = missing[:, 0] | (d[:, 0] > OUTSIDE_FACTOR * self.spacing[idx[:, 0]])
            h = d.max(axis=1, keepdims=True) * 1.0001
            # a node with no source point within the bound (all slots missing, flagged outside)
            # gets a unit scale, so that its offsets stay finite
            h = np.where(h > 0.0, h, 1.0)
            w = np.where(missing, 0.0, (1.0 - (d / h) ** 2) ** 2)
            w[:, 0] = np.where(missing[:, 0], 1.0, w[:, 0])
            dx = (self.coords[idx] - q[a:b, None, :]) / h[:, :, None]
            out[a:b] = _weighted_linear_fit(dx, w, self.values[idx])
        return out, outside


@dataclass
class _CellFit:
    """The fit on the stencil of the source cell that holds the node (a mesh source)."""

    cells: SourceCells
    coords: FloatArray  # (n, 3) where the values lie
    values: FloatArray  # (n, c)

    def __call__(self, q: FloatArray) -> tuple[FloatArray, np.ndarray]:
        """Fitted values (m, c) at q (m, 3) and the 'outside every cell' flags (m,)."""
        cell = self.cells.locate(q)
        outside = cell < 0
        out = np.zeros((q.shape[0], self.values.shape[1]))
        for a in range(0, q.shape[0], _CHUNK):
            b = min(a + _CHUNK, q.shape[0])
            inside = ~outside[a:b]
            if not inside.any():
                continue
            st = self.cells.stencil[cell[a:b][inside]]
            valid = st >= 0
            idx = np.where(valid, st, 0)
            dx = self.coords[idx] - q[a:b][inside][:, None, :]
            d2 = np.einsum("mki,mki->mk", dx, dx)
            h2 = np.max(np.where(valid, d2, 0.0), axis=1, keepdims=True) + 1e-300
            w = np.where(valid, 1.0 / (d2 / h2 + 0.01), 0.0)  # inverse-square, bounded
            block = out[a:b]
            block[inside] = _weighted_linear_fit(dx / np.sqrt(h2)[:, :, None], w, self.values[idx])
            out[a:b] = block
        return out, outside


def default_grid(
    cloud: PointCloud,
    *,
    n_theta: int = 1,
    r_max: float | None = None,
    z_range: tuple[float, float] | None = None,
    spacing: float | None = None,
    max_nodes: int = 2_000_000,
    extend_to: tuple[float, float, float] | None = None,
) -> GridSpec:
    """A cylindrical grid around the spindle axis over the source's extent.

    r from 0 to the largest source radius (or ``r_max``), z over the source's range (or
    ``z_range``; a mesh source's range is that of its mesh points), spacing (m) default
    0.75 x the median nearest-neighbour distance of the
    source points (their smallest cell size), widened to stay within ``max_nodes``.
    Where the source's boundary at the grid's outer radius or at a z end is a wall (every
    boundary face there is on a wall patch: :func:`wall_sides`; an OpenFOAM case's casing), one
    more node one spacing beyond marks the wall: it is outside the source, so solid, and a point
    past that side of the grid gets the wall's zero velocity (:class:`~vortexfiber.flow.grid.
    GridFlow`). ``extend_to = (r, z_min, z_max)`` (m) adds nodes with doubling spacings out to
    that extent: beyond the source they are solid (still air), so that a fibre whose tail
    leaves the CFD domain stays in the grid.
    """
    pts = cloud.points
    # a mesh source extends to its cells' outer faces, a point cloud to its points
    ext = cloud.cells.points if cloud.cells is not None else pts
    r = np.hypot(ext[:, 0], ext[:, 1])
    rmax = float(r.max()) if r_max is None else float(r_max)
    z0, z1 = (float(ext[:, 2].min()), float(ext[:, 2].max())) if z_range is None else z_range
    if not (rmax > 0.0 and z1 > z0):
        raise InputError(
            f"the grid needs an outer radius > 0 and z_max > z_min; got r_max = {rmax:g} m, z in "
            f"[{z0:g}, {z1:g}] m (are all source points on the axis or in one z plane? check "
            "--axis, --origin and --length-unit, or give --r-max and --z-range)"
        )
    if spacing is None:
        d, _ = cKDTree(pts).query(pts, k=2)
        nn = d[:, 1][d[:, 1] > 0]
        if nn.size == 0:
            raise InputError(f"{cloud.source}: all points coincide")
        spacing = 0.75 * float(np.median(nn))
    if not spacing > 0.0:
        raise InputError(f"--spacing {spacing!r}: the grid spacing must be > 0")
    nr = math.ceil(rmax / spacing) + 1
    nz = math.ceil((z1 - z0) / spacing) + 1
    shrink = math.sqrt(max(1.0, nr * nz * n_theta / max_nodes))
    nr = max(3, min(400, math.ceil(nr / shrink)))
    nz = max(3, min(1600, math.ceil(nz / shrink)))
    r_axis = np.linspace(0.0, rmax, nr)
    z_axis = np.linspace(z0, z1, nz)
    dr, dz = r_axis[1] - r_axis[0], z_axis[1] - z_axis[0]
    walls = wall_sides(
        cloud, rmax if r_max is None else None, (z0, z1) if z_range is None else None
    )
    if "r_max" in walls:
        r_axis = np.append(r_axis, rmax + dr)
    if "z_min" in walls:
        z_axis = np.insert(z_axis, 0, z0 - dz)
    if "z_max" in walls:
        z_axis = np.append(z_axis, z1 + dz)
    if extend_to is not None:
        re, ze0, ze1 = (float(v) for v in extend_to)
        r_axis = np.concatenate([r_axis, _growing(float(r_axis[-1]), re, dr)])
        lo, hi = float(z_axis[0]), float(z_axis[-1])
        z_axis = np.concatenate([-_growing(-lo, -ze0, dz)[::-1], z_axis, _growing(hi, ze1, dz)])
    return GridSpec.cylindrical(r_axis, z_axis, n_theta)


#: Boundary faces that face a grid side (outward normal within about 45 deg of the side's) and
#: lie within this fraction of the source's extent of it belong to that side.
SIDE_TOLERANCE = 0.05


def wall_sides(
    cloud: PointCloud, r_edge: float | None, z_edges: tuple[float, float] | None
) -> tuple[str, ...]:
    """The grid sides ("r_max", "z_min", "z_max") at the source's extent where every boundary
    face of the source that faces that side (outward normal within about 45 deg of the
    side's) and lies within ``SIDE_TOLERANCE`` of the extent is on a wall patch (the sides
    given as None are the user's, not the source's extent, and are never walls). Empty for a
    source that does not know its patches (VTK, CSV)."""
    if cloud.boundary is None:
        return ()
    wall, open_ = cloud.boundary
    ext = cloud.cells.points if cloud.cells is not None else cloud.points
    size = float(np.ptp(ext, axis=0).max())
    tol = SIDE_TOLERANCE * size
    sides = []
    checks: list[tuple[str, Any]] = []

    def radial(c: FloatArray) -> FloatArray:
        r = np.hypot(c[:, 0], c[:, 1])
        return np.asarray((c[:, 0] * c[:, 3] + c[:, 1] * c[:, 4]) / np.where(r > 0, r, 1.0))

    if r_edge is not None:
        edge = r_edge
        checks.append(
            ("r_max", lambda c: (np.hypot(c[:, 0], c[:, 1]) >= edge - tol) & (radial(c) > 0.7))
        )
    if z_edges is not None:
        z_lo, z_hi = z_edges
        checks.append(("z_min", lambda c: (c[:, 2] <= z_lo + tol) & (c[:, 5] < -0.7)))
        checks.append(("z_max", lambda c: (c[:, 2] >= z_hi - tol) & (c[:, 5] > 0.7)))
    for name, near in checks:
        if np.any(near(wall)) and not np.any(near(open_)):
            sides.append(name)
    return tuple(sides)


def _growing(start: float, end: float, h: float) -> FloatArray:
    """Nodes beyond ``start`` up to ``end`` with spacings h, 2h, 4h, ... (empty if end <= start)."""
    out = []
    x, step = start, h
    while x + 1e-12 * abs(h) < end:
        x = min(x + step, end)
        out.append(x)
        step *= 2.0
    return np.array(out)


def resample(
    cloud: PointCloud,
    spec: GridSpec,
    *,
    wall: WallSurface | None = None,
    n_average: int = 24,
    source: str | None = None,
    air_density: float = AIR_DENSITY,
    air_viscosity: float = AIR_VISCOSITY,
) -> xr.Dataset:
    """Resample a point cloud once onto a grid (module docstring) and return the dataset.

    Parameters
    ----------
    cloud
        The source, in vortexfiber's frame.
    spec
        A cylindrical grid (``n_theta = 1``: the azimuthal mean over ``n_average`` angles) or
        a Cartesian one.
    wall
        Solid surface (the spindle): nodes with ``signed_distance < 0`` are solid.
    source, air_density, air_viscosity
        Attributes of the file (``source`` default: the cloud's description).

    Returns
    -------
    xarray.Dataset
        In the layout of docs/flow-field-format.md, built by
        :func:`vortexfiber.flow.make_grid_dataset` (so validated).
    """
    if n_average < 1:
        raise InputError(f"--average {n_average}: must be >= 1 (angles of the azimuthal mean)")
    values = [cloud.velocity]
    has_p, has_rho = cloud.pressure is not None, cloud.density is not None
    cyl = spec.coordinate_system == "cylindrical"
    meridian = cyl and _is_meridian(cloud.points)
    if meridian:
        # fit cylindrical components in (r, z); they are smooth in the meridian plane
        r = np.hypot(cloud.points[:, 0], cloud.points[:, 1])
        th = np.arctan2(cloud.points[:, 1], cloud.points[:, 0])
        c, s = np.cos(th), np.sin(th)
        u = cloud.velocity
        values = [np.column_stack([c * u[:, 0] + s * u[:, 1], -s * u[:, 0] + c * u[:, 1], u[:, 2]])]
        coords = np.column_stack([r, cloud.points[:, 2]])
        k = NEIGHBOURS_2D
    else:
        coords = cloud.points
        k = NEIGHBOURS_3D
    if has_p:
        values.append(np.asarray(cloud.pressure)[:, None])
    if has_rho:
        values.append(np.asarray(cloud.density)[:, None])
    table = np.concatenate(values, axis=1)
    fit: _KnnFit | _CellFit
    if cloud.cells is not None and not meridian:
        fit = _CellFit(cloud.cells, cloud.points, table)
    else:
        fit = _KnnFit(coords, table, k)

    shape = spec.shape
    nodes = spec.node_points()
    if meridian:
        rr = np.hypot(nodes[:, 0], nodes[:, 1])
        val, outside = fit(np.column_stack([rr, nodes[:, 2]]))
        comps = val[:, :3]
        out_frac = outside.astype(float)
        extra = val[:, 3:]
    elif cyl and shape[1] == 1:
        ra, _, za = np.meshgrid(spec.axes[0], spec.axes[1], spec.axes[2], indexing="ij")
        r_nodes, z_nodes = ra.ravel(), za.ravel()
        n_av = n_average
        acc = np.zeros((r_nodes.shape[0], 3 + int(has_p) + int(has_rho)))
        count = np.zeros(r_nodes.shape[0])
        out_frac = np.zeros(r_nodes.shape[0])
        for j in range(n_av):
            ang = 2.0 * math.pi * (j + 0.5) / n_av
            ca, sa = math.cos(ang), math.sin(ang)
            val, outside = fit(np.column_stack([r_nodes * ca, r_nodes * sa, z_nodes]))
            cylv = np.column_stack(
                [ca * val[:, 0] + sa * val[:, 1], -sa * val[:, 0] + ca * val[:, 1], val[:, 2:]]
            )
            inside = ~outside
            acc[inside] += cylv[inside]
            count += inside
            out_frac += outside / n_av
        mean = acc / np.maximum(count, 1)[:, None]
        comps, extra = mean[:, :3], mean[:, 3:]
    else:
        val, outside = fit(nodes)
        out_frac = outside.astype(float)
        u = val[:, :3]
        if cyl:
            th = np.arctan2(nodes[:, 1], nodes[:, 0])
            c, s = np.cos(th), np.sin(th)
            comps = np.column_stack(
                [c * u[:, 0] + s * u[:, 1], -s * u[:, 0] + c * u[:, 1], u[:, 2]]
            )
        else:
            comps = u
        extra = val[:, 3:]
    solid = out_frac > 0.5
    if wall is not None:
        d, _, _ = wall.signed_distance(nodes)
        solid |= np.asarray(d) < 0.0
    comps = np.where(solid[:, None], 0.0, comps)
    if cyl and spec.axes[0][0] == 0.0:
        n_axis = shape[1] * shape[2]
        comps[:n_axis, :2] = 0.0  # the format: no transverse velocity on the axis
    grids = [comps[:, i].reshape(shape) for i in range(3)]
    pressure = density = None
    col = 0
    if has_p:
        pressure = np.where(solid, np.nan, extra[:, col]).reshape(shape)
        col += 1
    if has_rho:
        density = np.where(solid, np.nan, extra[:, col]).reshape(shape)
    return make_grid_dataset(
        spec,
        (grids[0], grids[1], grids[2]),
        pressure=pressure,
        density=density,
        solid=solid.reshape(shape).astype(np.int8),
        source=cloud.source if source is None else source,
        air_density=air_density,
        air_viscosity=air_viscosity,
    )
