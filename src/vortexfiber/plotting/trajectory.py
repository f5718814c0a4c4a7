"""Figure of one fibre configuration on the spindle: 3D view, side view, meridian and end view.

A plain function of arrays (positions and the spindle's meridian profile); matplotlib is
imported inside the function and the figure is built on :class:`matplotlib.figure.Figure`
directly, so no pyplot state or interactive backend is involved.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
import numpy.typing as npt

from vortexfiber.errors import InputError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["COLOR_BY", "outer_envelope", "plot_trajectory"]

COLOR_BY: tuple[str, ...] = ("arc_length", "H")

_MM = 1e3  # m -> mm for the axes
_SPINDLE_FACE = "0.55"
_SPINDLE_EDGE = "0.35"


def outer_envelope(profile: npt.ArrayLike, z: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Largest radius of a meridian polyline at axial positions z.

    Parameters
    ----------
    profile : array_like, shape (k, 2)
        (z, r) points (any length unit), an open outer profile or a closed section polyline
        (e.g. ``SolidOfRevolution.profile_polyline()``, which also runs along the bore).
    z : array_like, shape (m,)
        Axial positions, same unit.

    Returns
    -------
    ndarray, shape (m,)
        Largest r where the polyline crosses each z; NaN where it does not.
    """
    p = np.asarray(profile, dtype=np.float64)
    zz = np.asarray(z, dtype=np.float64).reshape(-1)
    za, ra = p[:-1, 0][None, :], p[:-1, 1][None, :]
    zb, rb = p[1:, 0][None, :], p[1:, 1][None, :]
    lo, hi = np.minimum(za, zb), np.maximum(za, zb)
    q = zz[:, None]
    inside = (q >= lo) & (q <= hi)
    dz = zb - za
    flat = np.abs(dz) < 1e-300
    t = np.where(flat, 0.0, (q - za) / np.where(flat, 1.0, dz))
    r = np.where(flat, np.maximum(ra, rb), ra + t * (rb - ra))
    r = np.where(inside, r, -np.inf)
    out = r.max(axis=1)
    return np.where(np.isfinite(out), out, np.nan)


def _check_inputs(
    positions: npt.ArrayLike, spindle_profile: npt.ArrayLike | None
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64] | None]:
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3 or pos.shape[0] < 2:
        raise InputError(f"positions must have shape (n, 3) with n >= 2; got shape {pos.shape}")
    if not np.all(np.isfinite(pos)):
        raise InputError("positions must be finite")
    if spindle_profile is None:
        return pos, None
    prof = np.asarray(spindle_profile, dtype=np.float64)
    if prof.ndim != 2 or prof.shape[1] != 2 or prof.shape[0] < 2:
        raise InputError(
            f"spindle_profile must have shape (k, 2) of (z, r) with k >= 2; got {prof.shape}"
        )
    if not np.all(np.isfinite(prof)) or np.any(prof[:, 1] < 0.0):
        raise InputError("spindle_profile must be finite with r >= 0")
    return pos, prof


def _segments(points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """(n-1, 2, d) line segments between consecutive points (n, d)."""
    return np.stack([points[:-1], points[1:]], axis=1)


def plot_trajectory(
    positions: npt.ArrayLike,
    spindle_profile: npt.ArrayLike | None = None,
    *,
    title: str = "",
    path: str | os.PathLike[str] | None = None,
    extra_text: str | None = None,
    color_by: Literal["arc_length", "H"] = "arc_length",
    dpi: int = 150,
) -> Figure:
    """Draw a fibre configuration on the spindle.

    Four panels, all in mm: a 3D view with the spindle as a translucent surface of revolution;
    a side view (z across, x up, seen from +y) with the spindle silhouette, the part of the
    fibre behind the spindle drawn faded; the meridian view r(z) with the spindle section; and
    an end view (x across, y up, seen from downstream, +z, so positive azimuth turns
    counter-clockwise) with the spindle outline at a few z. The fibre is coloured by arc
    length from node 0 (or by H = z) with one shared colour bar; node 0 (head) is a circle,
    the last node (tail) a square.

    Parameters
    ----------
    positions : array_like, shape (n, 3)
        Node positions (m), n >= 2.
    spindle_profile : array_like, shape (k, 2), optional
        Spindle meridian (z, r) in m: the outer profile, or a closed section polyline such as
        ``Spindle.profile_polyline()`` (then the meridian view shows the hollow wall). None
        draws the fibre alone.
    title : str, optional
        Figure title.
    path : path-like, optional
        If given, the figure is saved there as PNG (written atomically).
    extra_text : str, optional
        Free text (e.g. the scenario's key numbers) printed in a box under the end view.
    color_by : {"arc_length", "H"}, optional
        Colour the fibre by arc length along the deformed fibre or by H = z.
    dpi : int, optional
        Resolution of the saved PNG. Default 150.

    Returns
    -------
    matplotlib.figure.Figure
        With five axes: 3D, side, meridian, end view and the colour bar.

    Raises
    ------
    InputError
        For positions or a profile of the wrong shape, non-finite values or an unknown
        ``color_by``.
    """
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Patch
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    if color_by not in COLOR_BY:
        raise InputError(f"color_by must be one of {', '.join(COLOR_BY)}; got {color_by!r}")
    pos_m, prof_m = _check_inputs(positions, spindle_profile)
    p = pos_m * _MM
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    r = np.hypot(x, y)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    if color_by == "arc_length":
        cval, clabel = s, "arc length from node 0, s (mm)"
    else:
        cval, clabel = z, "H = z (mm)"
    cseg = 0.5 * (cval[:-1] + cval[1:])
    cmap = "viridis"
    norm = Normalize(float(cval.min()), float(cval.max()) if np.ptp(cval) > 0 else 1.0)

    # z window: the fibre plus a margin; the spindle is cut off beyond it.
    zspan = max(float(np.ptp(z)), 1.0)
    z_lo, z_hi = float(z.min()) - 0.06 * zspan, float(z.max()) + 0.06 * zspan
    prof = None if prof_m is None else prof_m * _MM
    closed = prof is not None and bool(np.allclose(prof[0], prof[-1]))
    zs = rs = None
    if prof is not None:
        zp0, zp1 = float(prof[:, 0].min()), float(prof[:, 0].max())
        a, b = max(z_lo, zp0), min(z_hi, zp1)
        if b > a:
            zs = np.unique(np.concatenate([np.linspace(a, b, 160), prof[:, 0]]))
            zs = zs[(zs >= a) & (zs <= b)]
            rs = outer_envelope(prof, zs)
            keep = np.isfinite(rs)
            zs, rs = zs[keep], rs[keep]
            if zs.size < 2:
                zs = rs = None
    r_top = max(float(r.max()), float(rs.max()) if rs is not None else 0.0)

    fig = Figure(figsize=(13.0, 9.2), layout="constrained")
    gs = fig.add_gridspec(
        3, 3, width_ratios=[1.0, 1.0, 0.9], height_ratios=[1.35, 1.0, 1.0]
    )
    ax3 = fig.add_subplot(gs[0, 0:2], projection="3d")
    ax_side = fig.add_subplot(gs[1, 0:2])
    ax_mer = fig.add_subplot(gs[2, 0:2], sharex=ax_side)
    ax_end = fig.add_subplot(gs[0, 2])
    side_grid = gs[1:, 2].subgridspec(2, 1, height_ratios=[0.12, 1.0])
    cax = fig.add_subplot(side_grid[0])
    info_ax = side_grid[1]

    head_kw = {"marker": "o", "s": 46, "color": "white", "edgecolor": "black", "zorder": 6}
    tail_kw = {"marker": "s", "s": 42, "color": "black", "edgecolor": "black", "zorder": 6}
    line_kw = {"cmap": cmap, "norm": norm, "linewidths": 2.2, "capstyle": "round"}

    # ---------------------------------------------------------------- 3D view
    elev, azim = 22.0, -58.0
    ax3.view_init(elev=elev, azim=azim, vertical_axis="x")
    ax3.computed_zorder = False
    # Unit vector towards the eye in data axes: mplot3d rolls (x, y, z) so that x is vertical.
    e = np.radians([elev, azim])
    eye_std = np.array([np.cos(e[0]) * np.cos(e[1]), np.cos(e[0]) * np.sin(e[1]), np.sin(e[0])])
    eye = np.roll(eye_std, -2)
    near = (x * eye[0] + y * eye[1]) >= 0.0  # fibre nodes on the viewer's side of the axis
    near_seg = near[:-1] & near[1:]
    seg3 = _segments(p)
    if zs is not None and rs is not None:
        th = np.linspace(0.0, 2.0 * np.pi, 73)
        zz, tt = np.meshgrid(zs, th, indexing="ij")
        rr = np.broadcast_to(rs[:, None], zz.shape)
        ax3.plot_surface(
            rr * np.cos(tt), rr * np.sin(tt), zz, color=_SPINDLE_FACE, alpha=0.22,
            linewidth=0, antialiased=True, shade=True, zorder=2,
        )  # fmt: skip
        for zk in np.linspace(zs[0], zs[-1], 6):
            rk = float(np.interp(zk, zs, rs))
            ax3.plot(rk * np.cos(th), rk * np.sin(th), np.full_like(th, zk),
                     color=_SPINDLE_EDGE, lw=0.5, alpha=0.6, zorder=2)  # fmt: skip
        for tk in np.linspace(0.0, 2.0 * np.pi, 9)[:-1]:
            ax3.plot(rs * np.cos(tk), rs * np.sin(tk), zs, color=_SPINDLE_EDGE, lw=0.4,
                     alpha=0.45, zorder=2)  # fmt: skip
    far3 = Line3DCollection(seg3[~near_seg], alpha=0.45, zorder=1, **line_kw)
    far3.set_array(cseg[~near_seg])
    near3 = Line3DCollection(seg3[near_seg], zorder=4, **line_kw)
    near3.set_array(cseg[near_seg])
    ax3.add_collection3d(far3)
    ax3.add_collection3d(near3)
    ax3.scatter([x[0]], [y[0]], [z[0]], depthshade=False, **head_kw)
    ax3.scatter([x[-1]], [y[-1]], [z[-1]], depthshade=False, **tail_kw)
    half = 1.08 * r_top
    ax3.set_xlim(-half, half)
    ax3.set_ylim(-half, half)
    ax3.set_zlim(z_lo, z_hi)
    ax3.set_box_aspect((2 * half, 2 * half, z_hi - z_lo), zoom=1.0)
    ax3.set_xlabel("x (mm)", labelpad=2)
    ax3.set_ylabel("y (mm)", labelpad=2)
    ax3.set_zlabel("z = H (mm)", labelpad=8)
    ax3.set_title("3D view", loc="left", fontsize=10)
    ax3.tick_params(labelsize=7, pad=1)

    # ---------------------------------------------------------------- side view (x-z)
    front = y >= 0.0  # seen from +y: z to the right and x up put +y towards the viewer
    front_seg = front[:-1] & front[1:]
    xz = np.column_stack([z, x])
    seg_xz = _segments(xz)
    if zs is not None and rs is not None:
        ax_side.fill_between(zs, -rs, rs, color=_SPINDLE_FACE, alpha=0.35, lw=0, zorder=2)
        ax_side.plot(zs, rs, color=_SPINDLE_EDGE, lw=0.8, zorder=2)
        ax_side.plot(zs, -rs, color=_SPINDLE_EDGE, lw=0.8, zorder=2)
    ax_side.axhline(0.0, color="0.5", lw=0.6, ls=(0, (6, 3, 1, 3)), zorder=0)
    back = LineCollection(seg_xz[~front_seg], alpha=0.4, zorder=1, **line_kw)
    back.set_array(cseg[~front_seg])
    fore = LineCollection(seg_xz[front_seg], zorder=4, **line_kw)
    fore.set_array(cseg[front_seg])
    ax_side.add_collection(back)
    ax_side.add_collection(fore)
    ax_side.scatter([z[0]], [x[0]], **head_kw)
    ax_side.scatter([z[-1]], [x[-1]], **tail_kw)
    ax_side.set_ylim(-1.12 * r_top, 1.12 * r_top)
    ax_side.set_ylabel("x (mm)")
    ax_side.set_title(
        "side view from +y (faded: fibre behind the spindle)", loc="left", fontsize=10
    )
    ax_side.tick_params(labelbottom=False)

    # ---------------------------------------------------------------- meridian (r-z)
    if prof is not None:
        if closed:
            ax_mer.fill(prof[:, 0], prof[:, 1], color=_SPINDLE_FACE, alpha=0.35, lw=0, zorder=2)
            ax_mer.plot(prof[:, 0], prof[:, 1], color=_SPINDLE_EDGE, lw=0.8, zorder=2)
        elif zs is not None and rs is not None:
            ax_mer.fill_between(zs, 0.0, rs, color=_SPINDLE_FACE, alpha=0.35, lw=0, zorder=2)
            ax_mer.plot(zs, rs, color=_SPINDLE_EDGE, lw=0.8, zorder=2)
    mer = LineCollection(_segments(np.column_stack([z, r])), zorder=4, **line_kw)
    mer.set_array(cseg)
    ax_mer.add_collection(mer)
    ax_mer.scatter([z[0]], [r[0]], **head_kw)
    ax_mer.scatter([z[-1]], [r[-1]], **tail_kw)
    ax_mer.set_xlim(z_lo, z_hi)
    ax_mer.set_ylim(0.0, 1.12 * r_top)
    ax_mer.set_xlabel("z = H (mm), spindle tip at 0, downstream to the right")
    ax_mer.set_ylabel("r (mm)")
    ax_mer.set_title("meridian view: distance from the axis", loc="left", fontsize=10)

    # ---------------------------------------------------------------- end view (x-y)
    if zs is not None and rs is not None:
        k_max = int(np.argmax(rs))
        ax_end.add_patch(Circle((0.0, 0.0), float(rs[k_max]), color=_SPINDLE_FACE,
                                alpha=0.25, lw=0, zorder=1))  # fmt: skip
        levels = np.unique(np.round(np.linspace(zs[0], zs[-1], 4), 6))
        for zk in levels:
            rk = float(np.interp(zk, zs, rs))
            ax_end.add_patch(Circle((0.0, 0.0), rk, fill=False, color=_SPINDLE_EDGE,
                                    lw=0.7, ls="--", zorder=2))  # fmt: skip
            ang = np.radians(58.0)
            ax_end.annotate(
                f"z = {zk:.3g}", (rk * np.cos(ang), rk * np.sin(ang)), fontsize=7,
                color="0.25", xytext=(2, 2), textcoords="offset points", zorder=3,
            )  # fmt: skip
        if closed:
            r_bore = float(np.min(prof[:, 1])) if prof is not None else 0.0
            ax_end.add_patch(Circle((0.0, 0.0), r_bore, fill=False, color=_SPINDLE_EDGE,
                                    lw=0.7, zorder=2))  # fmt: skip
    end = LineCollection(_segments(np.column_stack([x, y])), zorder=4, **line_kw)
    end.set_array(cseg)
    ax_end.add_collection(end)
    ax_end.scatter([x[0]], [y[0]], **head_kw)
    ax_end.scatter([x[-1]], [y[-1]], **tail_kw)
    ax_end.plot([0.0], [0.0], marker="+", color="0.3", ms=8, zorder=3)
    lim = 1.1 * r_top
    ax_end.set_xlim(-lim, lim)
    ax_end.set_ylim(-lim, lim)
    ax_end.set_aspect("equal", adjustable="box")
    ax_end.set_xlabel("x (mm)")
    ax_end.set_ylabel("y (mm)")
    ax_end.set_title("end view from downstream (+z)", loc="left", fontsize=10)

    for ax in (ax_side, ax_mer, ax_end):
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.set_axisbelow(True)

    # ---------------------------------------------------------------- colour bar, key, text
    fig.colorbar(fore, cax=cax, orientation="horizontal", label=clabel)
    handles: list[Line2D | Patch] = [
        Line2D([], [], marker="o", ls="", mfc="white", mec="black", ms=7, label="head (node 0)"),
        Line2D([], [], marker="s", ls="", mfc="black", mec="black", ms=6,
               label=f"tail (node {p.shape[0] - 1})"),
    ]  # fmt: skip
    if prof is not None:
        handles.append(Patch(color=_SPINDLE_FACE, alpha=0.45, label="spindle"))
    info = fig.add_subplot(info_ax)
    info.axis("off")
    info.legend(handles=handles, loc="upper left", frameon=False, fontsize=9)
    summary = (
        f"nodes {p.shape[0]}, length {s[-1]:.3g} mm\n"
        f"H from {z.min():.3g} to {z.max():.3g} mm\n"
        f"wraps {_turns(x, y):+.2f} turns about +z"
    )
    if extra_text:
        summary += "\n\n" + extra_text
    info.text(0.0, 0.62, summary, va="top", ha="left", fontsize=8.5, family="monospace",
              transform=info.transAxes)  # fmt: skip
    if title:
        fig.suptitle(title, fontsize=13)

    if path is not None:
        from vortexfiber.results.netcdf import atomic_output

        final = Path(path)
        with atomic_output(final) as tmp:
            fig.savefig(tmp, format="png", dpi=dpi)
    return fig


def _turns(x: npt.NDArray[np.float64], y: npt.NDArray[np.float64]) -> float:
    """Net turns of the fibre about +z (unwrapped azimuth change / 2 pi)."""
    theta = np.unwrap(np.arctan2(y, x))
    return float((theta[-1] - theta[0]) / (2.0 * np.pi))
