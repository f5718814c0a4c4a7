"""Figure of one fibre configuration on the spindle: 3D view, side view, meridian and end view.

A plain function of arrays (positions and the spindle's meridian profile); matplotlib is
imported inside the function and the figure is built on :class:`matplotlib.figure.Figure`
directly, so no pyplot state or interactive backend is involved.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import numpy.typing as npt

from vortexfiber.errors import InputError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["COLOR_BY", "outer_envelope", "plot_trajectory", "title_clashes", "turns_text"]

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


def _segments(points: npt.NDArray[np.float64]) -> Any:
    """(n-1, 2, d) line segments between consecutive points (n, d).

    Typed ``Any``: matplotlib's stubs ask collections for sequences, which an array is.
    """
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
    casing_profile: npt.ArrayLike | None = None,
    cone_turns: float | None = None,
    helix_hand: str = "",
) -> Figure:
    """Draw a fibre configuration on the spindle.

    Four panels, all in mm: a 3D view (spindle axis across, x up) with the spindle as a
    translucent surface of revolution, cut to the spindle region when the fibre reaches far
    upstream; a side view to true scale (z across, x up, seen from +y) with the spindle
    silhouette; the meridian view r(z) with the spindle section; and an end view to true
    scale (x across, y up, seen from downstream, +z, so positive azimuth turns
    counter-clockwise) with the spindle outline at the tip and a few z. In the 3D and side
    views the parts of the fibre hidden by the spindle are drawn faded. The fibre is coloured by arc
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
    casing_profile : array_like, shape (k, 2), optional
        The nozzle casing's (z, R_w) points in m (``Casing.profile``), drawn in the meridian
        view as a dash-dot line, continued as cylinders beyond its ends.
    cone_turns : float, optional
        Turns about +z of the part of the fibre on the cone surface (signed like the whole
        fibre's, e.g. ``sum(WrapMetrics.section_turns)``), listed under the whole fibre's.
    helix_hand : str, optional
        ``"S"`` or ``"Z"``: the hand of the helix on the cone, printed after ``cone_turns``.

    Returns
    -------
    matplotlib.figure.Figure
        With six axes, in this order: 3D view, side view, meridian view, end view, colour bar,
        and a frameless panel with the key (head, tail, spindle) and the summary text
        (nodes, length, H range, the turns about +z of the whole fibre and, with
        ``cone_turns``, of its part on the cone, with one sign convention, then
        ``extra_text``).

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
    from matplotlib.ticker import MaxNLocator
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
    c0, c1 = float(cval.min()), float(cval.max())
    norm = Normalize(c0, c1) if c1 > c0 else Normalize(c0 - 0.5, c0 + 0.5)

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
    # Radial extent of the panels; never zero (a fibre on the axis with no spindle).
    r_top = max(float(r.max()), float(rs.max()) if rs is not None else 0.0, 0.02 * zspan)

    fig = Figure(figsize=(13.0, 9.2), layout="constrained")
    gs = fig.add_gridspec(3, 3, width_ratios=[1.0, 1.0, 0.9], height_ratios=[1.35, 1.0, 1.0])
    ax3 = fig.add_subplot(gs[0, 0:2], projection="3d")
    ax_side = fig.add_subplot(gs[1, 0:2])
    ax_mer = fig.add_subplot(gs[2, 0:2], sharex=ax_side)
    ax_end = fig.add_subplot(gs[0, 2])
    side_grid = gs[1:, 2].subgridspec(2, 1, height_ratios=[0.07, 1.0])
    cax = fig.add_subplot(side_grid[0])
    info_ax = side_grid[1]

    head_kw: dict[str, Any] = {
        "marker": "o",
        "s": 46,
        "color": "white",
        "edgecolor": "black",
        "zorder": 6,
    }
    tail_kw: dict[str, Any] = {
        "marker": "s",
        "s": 42,
        "color": "black",
        "edgecolor": "black",
        "zorder": 6,
    }
    line_kw: dict[str, Any] = {"cmap": cmap, "norm": norm, "linewidths": 2.2, "capstyle": "round"}

    # ---------------------------------------------------------------- 3D view
    # Spindle axis across the view, x up; seen from +y, a little upstream and above.
    elev, azim = 24.0, -28.0
    ax3.view_init(elev=elev, azim=azim, vertical_axis="x")
    ax3.computed_zorder = False
    # Unit vector towards the eye in data axes: mplot3d rolls (x, y, z) so that x is vertical.
    e = np.radians([elev, azim])
    eye = np.roll([np.cos(e[0]) * np.cos(e[1]), np.cos(e[0]) * np.sin(e[1]), np.sin(e[0])], -2)
    # The 3D view concentrates on the spindle: a long free part upstream is cut off (it is
    # whole in the side and meridian views).
    z3_lo = z_lo
    if zs is not None:
        z3_lo = max(z_lo, float(zs[0]) - max(1.0, 0.8 * (z_hi - float(zs[0]))))
    seg3, keep3 = _clip_segments_z(_segments(p), z3_lo)
    hidden3 = _hidden(p, eye, zs, rs)
    hid3 = (hidden3[:-1] & hidden3[1:])[keep3]
    c3 = cseg[keep3]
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
    far3 = Line3DCollection(seg3[hid3], alpha=0.3, zorder=3, **line_kw)
    far3.set_array(c3[hid3])
    near3 = Line3DCollection(seg3[~hid3], zorder=4, **line_kw)
    near3.set_array(c3[~hid3])
    for col, mask in ((far3, hid3), (near3, ~hid3)):
        if np.any(mask):  # mplot3d cannot add an empty collection
            ax3.add_collection3d(col)
    for k, kw in ((0, head_kw), (-1, tail_kw)):
        if z[k] >= z3_lo:
            ax3.scatter([x[k]], [y[k]], [z[k]], depthshade=False, **kw)
    half = 1.08 * r_top
    ax3.set_xlim(-half, half)
    ax3.set_ylim(-half, half)
    ax3.set_zlim(z3_lo, z_hi)
    # True scale, unless the fibre is so long that the 3D box would be a thin rod.
    z_box = min(z_hi - z3_lo, 5.0 * 2 * half)
    # Enlarge the box into the axes' margins, less for long boxes, whose ends would otherwise
    # be clipped at the axes' edges.
    zoom = float(np.interp(z_box / (2 * half), [3.0, 5.0], [1.3, 1.0]))
    ax3.set_box_aspect((2 * half, 2 * half, z_box), zoom=zoom)
    for axis in (ax3.xaxis, ax3.yaxis):
        axis.set_major_locator(MaxNLocator(nbins=4))
    ax3.set_xlabel("x (mm)", labelpad=0)
    ax3.set_ylabel("y (mm)", labelpad=0)
    ax3.set_zlabel("z = H (mm)", labelpad=4)
    notes = []
    if zs is not None:
        notes.append("faded: behind the spindle")
    if z3_lo > z_lo:
        notes.append(f"z \u2265 {z3_lo:.3g} mm")
    if z_box < z_hi - z3_lo:
        notes.append("z not to scale")
    ax3.set_title("3D view" + (f" ({', '.join(notes)})" if notes else ""), loc="left",
                  fontsize=10)  # fmt: skip
    ax3.tick_params(labelsize=7, pad=0)

    # ---------------------------------------------------------------- side view (x-z)
    # Seen from +y: z to the right and x up put +y towards the viewer.
    hidden_side = _hidden(p, np.array([0.0, 1.0, 0.0]), zs, rs)
    hid_side = hidden_side[:-1] & hidden_side[1:]
    seg_xz = _segments(np.column_stack([z, x]))
    if zs is not None and rs is not None:
        ax_side.fill_between(zs, -rs, rs, color=_SPINDLE_FACE, alpha=0.35, lw=0, zorder=2)
        ax_side.plot(zs, rs, color=_SPINDLE_EDGE, lw=0.8, zorder=2)
        ax_side.plot(zs, -rs, color=_SPINDLE_EDGE, lw=0.8, zorder=2)
    ax_side.axhline(0.0, color="0.5", lw=0.6, ls=(0, (6, 3, 1, 3)), zorder=0)
    back = LineCollection(seg_xz[hid_side], alpha=0.4, zorder=1, **line_kw)
    back.set_array(cseg[hid_side])
    fore = LineCollection(seg_xz[~hid_side], zorder=4, **line_kw)
    fore.set_array(cseg[~hid_side])
    ax_side.add_collection(back)
    ax_side.add_collection(fore)
    ax_side.scatter([z[0]], [x[0]], **head_kw)
    ax_side.scatter([z[-1]], [x[-1]], **tail_kw)
    # True scale (the wrap angles read right): the x range (vertical) is left free for
    # matplotlib to widen until it fits the panel; fixed limits would be overridden.
    # When the fibre reaches further from the axis than a true-scale panel shows, the panel
    # keeps the whole fibre and says that x is not to scale.
    box = ax_side.get_position()
    fw, fh = fig.get_size_inches()
    allowed = 0.5 * (z_hi - z_lo) * (box.height * fh) / max(box.width * fw, 1e-9)
    x_reach = max(float(np.max(np.abs(x))), 1.12 * r_top)
    true_scale = x_reach <= allowed
    if true_scale:
        ax_side.update_datalim([(z_lo, -1.12 * r_top), (z_hi, 1.12 * r_top)])
        ax_side.set_ymargin(0.0)
        ax_side.autoscale(enable=True, axis="y", tight=True)
        ax_side.set_aspect("equal", adjustable="datalim")
    else:
        ax_side.set_ylim(-1.06 * x_reach, 1.06 * x_reach)
    ax_side.set_ylabel("x (mm)")
    ax_side.set_title(
        ("side view from +y, true scale" if true_scale else "side view from +y, x not to scale")
        + (" (faded: fibre behind the spindle)" if zs is not None else ""),
        loc="left",
        fontsize=10,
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
    if casing_profile is not None:
        cp = np.asarray(casing_profile, dtype=float).reshape(-1, 2) * _MM
        zc = np.concatenate([[min(z_lo, cp[0, 0])], cp[:, 0], [max(z_hi, cp[-1, 0])]])
        rc = np.concatenate([[cp[0, 1]], cp[:, 1], [cp[-1, 1]]])
        ax_mer.plot(zc, rc, color=_SPINDLE_EDGE, lw=1.0, ls="-.", zorder=3)
        r_top = max(r_top, float(np.max(np.interp([z_lo, z_hi], zc, rc))))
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
    lim = 1.1 * r_top
    if zs is not None and rs is not None:
        # Outlines at the tip and at round z up to the downstream end of the fibre; the disk
        # is the spindle silhouette up to there.
        z_end = min(float(zs[-1]), max(float(z.max()), float(zs[0])))
        levels = [float(zs[0])]
        ticks = MaxNLocator(nbins=3, steps=[1, 2, 2.5, 5, 10]).tick_values(zs[0], z_end)
        levels += [float(v) for v in ticks if zs[0] + 0.05 * (z_end - zs[0]) < v <= z_end]
        if z_end > levels[-1] + 0.05 * (z_end - zs[0]):
            levels.append(z_end)
        levels = levels[::-1]  # outermost first, so that its label wins when two crowd
        sel = zs <= max(levels)
        ax_end.add_patch(Circle((0.0, 0.0), float(rs[sel].max()), color=_SPINDLE_FACE,
                                alpha=0.3, lw=0, zorder=1))  # fmt: skip
        last_label = -np.inf
        for i, zk in enumerate(levels):
            rk = float(np.interp(zk, zs, rs))
            ax_end.add_patch(Circle((0.0, 0.0), rk, fill=False, color=_SPINDLE_EDGE,
                                    lw=0.7, ls="--", zorder=2))  # fmt: skip
            if abs(rk - last_label) < 0.075 * lim:
                continue  # too close to the previous circle for a readable label
            last_label = rk
            text = "tip" if i == len(levels) - 1 else f"z = {zk:.3g} mm"
            # Labels stacked below the axis, one per circle, on the circle line.
            ax_end.annotate(
                text, (0.0, -rk), fontsize=7, color="0.15", ha="center", va="center",
                zorder=5,
                bbox={"boxstyle": "round,pad=0.12", "fc": "white", "ec": "none", "alpha": 0.8},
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
        handles.append(Line2D([], [], color=_SPINDLE_EDGE, lw=0.7, ls="--",
                              label="spindle outline at z (end view)"))  # fmt: skip
        if closed:
            handles.append(Line2D([], [], color=_SPINDLE_EDGE, lw=0.7, label="bore (end view)"))
    if casing_profile is not None:
        handles.append(Line2D([], [], color=_SPINDLE_EDGE, lw=1.0, ls="-.",
                              label="nozzle casing (meridian view)"))  # fmt: skip
    info = fig.add_subplot(info_ax)
    info.axis("off")
    info.legend(handles=handles, loc="upper left", frameon=False, fontsize=9)
    summary = (
        f"nodes {p.shape[0]}, length {s[-1]:.3g} mm\n"
        f"H from {z.min():.3g} to {z.max():.3g} mm\n\n"
        + turns_text(_turns(x, y), cone_turns, helix_hand)
    )
    if extra_text:
        summary += "\n\n" + extra_text
    info.text(0.0, 0.62, summary, va="top", ha="left", fontsize=8.5, family="monospace",
              transform=info.transAxes)  # fmt: skip
    if title:
        fig.suptitle(title, fontsize=13)
    _clear_titles(fig, ax3, (2 * half, 2 * half, z_box), zoom)

    if path is not None:
        from vortexfiber.results.netcdf import atomic_output

        final = Path(path)
        with atomic_output(final) as tmp:
            fig.savefig(tmp, format="png", dpi=dpi)
    return fig


def title_clashes(fig: Figure) -> list[tuple[str, str]]:
    """(title, axis label) pairs of a figure whose boxes overlap, as drawn (needs a layout
    pass, e.g. ``fig.draw_without_rendering()``)."""
    titles = [
        t
        for ax in fig.axes
        for t in (ax.title, getattr(ax, "_left_title", None), getattr(ax, "_right_title", None))
        if t is not None and t.get_text()
    ]
    labels = [
        axis.label
        for ax in fig.axes
        for axis in (ax.xaxis, ax.yaxis, getattr(ax, "zaxis", None))
        if axis is not None and axis.label.get_text() and axis.label.get_visible()
    ]
    return [
        (t.get_text(), lab.get_text())
        for t in titles
        for lab in labels
        if t.get_window_extent().overlaps(lab.get_window_extent())
    ]


def _clear_titles(fig: Figure, ax3: Any, aspect: tuple[float, float, float], zoom: float) -> None:
    """Shrink the 3D box until no panel title overlaps an axis label.

    The 3D box is enlarged into the axes' margins (``zoom``), so its axis labels can reach out
    of the axes, where constrained layout does not see them: the z label then runs into the
    title of the side view below. Each pass lays the figure out and shrinks the box by 8 %.
    """
    for _ in range(10):
        fig.draw_without_rendering()
        if not title_clashes(fig):
            return
        zoom *= 0.92
        ax3.set_box_aspect(aspect, zoom=zoom)


def _clip_segments_z(
    seg: npt.NDArray[np.float64], z_min: float
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    """Segments (m, 2, 3) cut to z >= z_min; returns the kept ones and the mask of kept ones."""
    za, zb = seg[:, 0, 2], seg[:, 1, 2]
    keep = (za >= z_min) | (zb >= z_min)
    out = seg.copy()
    for end, other in ((0, 1), (1, 0)):
        cut = keep & (out[:, end, 2] < z_min)
        if np.any(cut):
            a, b = out[cut, end], out[cut, other]
            f = (z_min - a[:, 2]) / (b[:, 2] - a[:, 2])
            out[cut, end] = a + f[:, None] * (b - a)
    return out[keep], keep


def _hidden(
    p: npt.NDArray[np.float64],
    eye: npt.NDArray[np.float64],
    zs: npt.NDArray[np.float64] | None,
    rs: npt.NDArray[np.float64] | None,
) -> npt.NDArray[np.bool_]:
    """Nodes whose line of sight towards ``eye`` (unit vector) passes through the spindle.

    The spindle is taken as the cylinder of the local radius r(z) of the node (the ray's drift
    in z over a few radii is neglected); nodes inside that radius (in the bore) are hidden,
    nodes outside the spindle's z range never.
    """
    n = p.shape[0]
    if zs is None or rs is None:
        return np.zeros(n, dtype=bool)
    radius = np.interp(p[:, 2], zs, rs, left=np.nan, right=np.nan)
    ex, ey = float(eye[0]), float(eye[1])
    a = ex * ex + ey * ey
    if a < 1e-12:  # looking along the axis: nothing is hidden behind the side of the spindle
        return np.zeros(n, dtype=bool)
    b = 2.0 * (p[:, 0] * ex + p[:, 1] * ey)
    c = p[:, 0] ** 2 + p[:, 1] ** 2 - radius**2
    with np.errstate(invalid="ignore"):
        inside = c < 0.0  # within the solid's outer radius: in the wall or the bore
        behind = (b < 0.0) & (b * b - 4.0 * a * c >= 0.0)
        return np.asarray(np.isfinite(radius) & (inside | behind))


def turns_text(whole: float, cone: float | None = None, hand: str = "") -> str:
    """The turns block of the figure's text: one heading that states the sign convention, then
    the whole fibre's turns and, when given, those on the cone surface (and the helix hand).

    Both counts are signed the same way (+ counter-clockwise about +z, seen from downstream,
    from head to tail), so that the printed summary's "0.75 turns on the cone, clockwise"
    reads here as -0.75.
    """
    lines = ["turns about +z, head to tail", "(+ counter-clockwise, - clockwise):"]
    if cone is not None:
        helix = f"  ({hand} helix)" if hand else ""
        lines.append(f" on the cone surface {cone:+6.2f}{helix}")
    lines.append(f" whole fibre         {whole:+6.2f}")
    return "\n".join(lines)


def _turns(x: npt.NDArray[np.float64], y: npt.NDArray[np.float64]) -> float:
    """Net turns of the fibre about +z: the sum of the azimuth steps between consecutive
    nodes, skipping nodes on the axis (where the azimuth is undefined); the same count as
    :func:`vortexfiber.analysis.wrap_metrics`."""
    r = np.hypot(x, y)
    scale = float(np.max(r)) if len(r) else 0.0
    keep = r > 1e-9 * max(scale, 1e-300)
    xs, ys = x[keep], y[keep]
    if len(xs) < 2:
        return 0.0
    cross = xs[:-1] * ys[1:] - ys[:-1] * xs[1:]
    dot = xs[:-1] * xs[1:] + ys[:-1] * ys[1:]
    return float(np.sum(np.arctan2(cross, dot)) / (2.0 * np.pi))
