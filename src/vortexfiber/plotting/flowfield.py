"""Figure of a gridded airflow field on a few planes, in the manner of the seed paper's Fig. 3.

Top row: the meridian plane (z along the axis, r across), coloured by the speed |u| with the
in-plane (u_z, u_r) streamlines, and by the tangential (swirl) velocity u_theta. Bottom row:
two cross-sections z = const, coloured by u_theta with the in-plane (u_r, u_theta) arrows.
Solid nodes (the spindle, outside the CFD domain) are grey. For a field with several angles
the meridian is the theta = theta_0 half plane; for an axisymmetric one it is the field itself.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from vortexfiber.errors import InputError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["plot_flow_field"]

_MM = 1e3


def _cylindrical_arrays(ds: xr.Dataset) -> dict[str, np.ndarray]:
    if ds.attrs.get("coordinate_system") != "cylindrical":
        raise InputError("plot_flow_field draws cylindrical grids (coordinate_system)")
    dims = ("r", "theta", "z")
    out = {k: np.asarray(ds[k].transpose(*dims).values, float) for k in ("u_r", "u_theta", "u_z")}
    solid = np.zeros_like(out["u_r"], dtype=bool)
    if "solid" in ds:
        solid = np.asarray(ds["solid"].transpose(*dims).values) > 0.5
    solid |= np.isnan(out["u_r"]) | np.isnan(out["u_theta"]) | np.isnan(out["u_z"])
    out["solid"] = solid
    return out


def plot_flow_field(
    ds: xr.Dataset,
    *,
    z_sections: tuple[float, float] | None = None,
    title: str | None = None,
) -> Figure:
    """Four panels of a cylindrical flow-field dataset (module docstring).

    Parameters
    ----------
    ds
        A dataset in the layout of docs/flow-field-format.md (cylindrical).
    z_sections
        Axial positions (m) of the two cross-sections; default the z of the largest swirl
        and the middle between it and the downstream end.
    title
        Figure title; default from the dataset's ``source`` attribute.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    a = _cylindrical_arrays(ds)
    r = np.asarray(ds["r"].values, float)
    th = np.asarray(ds["theta"].values, float)
    z = np.asarray(ds["z"].values, float)
    # crop to the air (a grid padded with still air round a CFD domain is mostly solid)
    air = ~a["solid"]
    if air.any():
        ir = np.flatnonzero(air.any(axis=(1, 2)))
        iz = np.flatnonzero(air.any(axis=(0, 1)))
        rs_ = slice(0, min(r.size, ir[-1] + 2))
        zs_ = slice(max(0, iz[0] - 1), min(z.size, iz[-1] + 2))
        a = {k: v[rs_, :, zs_] for k, v in a.items()}
        r, z = r[rs_], z[zs_]
    solid = a["solid"]
    ur, ut, uz = (np.where(solid, np.nan, a[k]) for k in ("u_r", "u_theta", "u_z"))
    speed = np.sqrt(ur**2 + ut**2 + uz**2)

    fig = Figure(figsize=(11.0, 8.0), layout="constrained")
    axs = fig.subplots(2, 2)
    zz, rr = np.meshgrid(z * _MM, r * _MM)

    ax = axs[0, 0]
    m = ax.pcolormesh(zz, rr, speed[:, 0, :], shading="gouraud", cmap="viridis")
    _grey(ax, zz, rr, solid[:, 0, :])
    fig.colorbar(m, ax=ax, label="|u| (m/s)")
    if r.size >= 2 and z.size >= 2 and np.isfinite(speed[:, 0, :]).any():
        # streamplot needs an evenly spaced grid
        zs = np.linspace(z[0], z[-1], min(z.size, 200))
        rs = np.linspace(r[0], r[-1], min(r.size, 80))
        uzi = _regrid(np.nan_to_num(uz[:, 0, :]), r, z, rs, zs)
        uri = _regrid(np.nan_to_num(ur[:, 0, :]), r, z, rs, zs)
        ax.streamplot(
            zs * _MM, rs * _MM, uzi, uri, color="w", linewidth=0.6, density=1.2, arrowsize=0.7
        )
    ax.set(xlabel="z (mm)", ylabel="r (mm)", title="meridian: speed and (u_z, u_r) streamlines")

    ax = axs[0, 1]
    # the colour range of the swirl: the 99th percentile, so that the jets' own speed at a few
    # nodes does not wash out the chamber
    lim = float(np.nanpercentile(np.abs(ut), 99)) if np.isfinite(ut).any() else 1.0
    lim = lim if lim > 0.0 else 1.0
    m = ax.pcolormesh(zz, rr, ut[:, 0, :], shading="gouraud", cmap="RdBu_r", vmin=-lim, vmax=lim)
    _grey(ax, zz, rr, solid[:, 0, :])
    fig.colorbar(m, ax=ax, label="u_theta (m/s), + counter-clockwise about +z")
    ax.set(xlabel="z (mm)", ylabel="r (mm)", title="meridian: tangential (swirl) velocity")

    if z_sections is None:
        swirl = np.nan_to_num(np.abs(ut)).max(axis=(0, 1))
        z1 = float(z[int(np.argmax(swirl))])
        z_sections = (z1, 0.5 * (z1 + float(z[-1])))
    n_th = th.size
    th_plot = np.linspace(0.0, 2.0 * np.pi, 73) if n_th == 1 else np.append(th, th[0] + 2 * np.pi)
    for ax, zc in zip(axs[1], z_sections, strict=True):
        k = int(np.argmin(np.abs(z - zc)))
        cols = np.zeros(th_plot.size, dtype=int) if n_th == 1 else np.append(np.arange(n_th), 0)
        u_t = ut[:, cols, k]
        u_r = ur[:, cols, k]
        R, T = np.meshgrid(r, th_plot, indexing="ij")
        X, Y = R * np.cos(T) * _MM, R * np.sin(T) * _MM
        m = ax.pcolormesh(X, Y, u_t, shading="gouraud", cmap="RdBu_r", vmin=-lim, vmax=lim)
        _grey(ax, X, Y, solid[:, cols, k])
        step_r = max(1, r.size // 10)
        step_t = max(1, th_plot.size // 24)
        sl = (slice(None, None, step_r), slice(None, None, step_t))
        c, s = np.cos(T[sl]), np.sin(T[sl])
        vx = c * u_r[sl] - s * u_t[sl]
        vy = s * u_r[sl] + c * u_t[sl]
        vmax = float(np.nanmax(np.hypot(vx, vy))) if np.isfinite(vx).any() else 0.0
        if vmax > 0.0:
            # the longest arrow a tenth of the section's radius
            ax.quiver(
                X[sl], Y[sl], np.nan_to_num(vx), np.nan_to_num(vy), color="k", width=0.003,
                angles="xy", scale_units="xy", scale=vmax / (0.1 * r[-1] * _MM),
            )  # fmt: skip
        fig.colorbar(m, ax=ax, label="u_theta (m/s)")
        ax.set_aspect("equal")
        ax.set(xlabel="x (mm)", ylabel="y (mm)", title=f"cross-section z = {z[k] * _MM:.2f} mm")
    src = title if title is not None else str(ds.attrs.get("source", ""))
    if len(src) > 160:
        src = src[:157] + "..."
    fig.suptitle(src, fontsize=8)
    return fig


def _grey(ax, x: np.ndarray, y: np.ndarray, solid: np.ndarray) -> None:
    """Shade the solid nodes grey (filled contour of the mask at 1/2)."""
    if solid.any() and not solid.all():
        ax.contourf(x, y, solid.astype(float), levels=[0.5, 1.5], colors="0.6")
    elif solid.all():
        ax.contourf(x, y, np.ones_like(x), levels=[0.5, 1.5], colors="0.6")


def _regrid(v: np.ndarray, r: np.ndarray, z: np.ndarray, rs: np.ndarray, zs: np.ndarray):
    """Bilinear resampling of v (len(r), len(z)) onto (rs, zs)."""
    tmp = np.array([np.interp(zs, z, row) for row in v])
    return np.array([np.interp(rs, r, col) for col in tmp.T]).T
