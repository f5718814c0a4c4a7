"""The report's figures: velocity against H (the paper's Fig. 5), helix fit, measured angles.

Plain functions returning :class:`matplotlib.figure.Figure` objects built without pyplot (no
global state, no interactive backend); :func:`figure_data_uri` turns one into an embeddable PNG.
Axes are in mm and m/s, like the paper's. The wrapped fibre (Fig. 4) is
:func:`vortexfiber.plotting.plot_trajectory`.
"""

from __future__ import annotations

import base64
import io
import itertools
from typing import TYPE_CHECKING, Any

import numpy as np

from vortexfiber.analysis import PAPER_FITS, PAPER_SECTION_BREAKS_MM

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .data import ReportAnalysis

__all__ = ["figure_data_uri", "helix_figure", "measured_figure", "velocity_figure"]

_SECTION_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
_TITLES = {
    "tangential": "tangential velocity v_T (eq. 5)",
    "radial": "radial velocity v_R (eq. 6)",
    "axial": "axial velocity v_A (eq. 7)",
}


def figure_data_uri(fig: Figure, dpi: int = 100) -> str:
    """The figure as a ``data:image/png;base64,...`` URI (self-contained, no file)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _colour(k: int) -> str:
    return _SECTION_COLOURS[k % len(_SECTION_COLOURS)]


def velocity_figure(an: ReportAnalysis) -> Figure:
    """Fibre velocity components against H with the fits and the paper's eqs. 5-7 (Fig. 5)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13.0, 4.4), layout="constrained")
    axes = fig.subplots(1, 3)
    h_paper = np.linspace(PAPER_SECTION_BREAKS_MM[0], PAPER_SECTION_BREAKS_MM[-1], 600)
    vel = an.velocity
    nodes = an.velocity_nodes
    for ax, comp in zip(axes, ("tangential", "radial", "axial"), strict=True):
        # The paper's laws switch at 5.25 mm: each branch on its own, no line joining them.
        for k, (lo, hi) in enumerate(itertools.pairwise(PAPER_SECTION_BREAKS_MM)):
            hs = h_paper[(h_paper >= lo) & (h_paper <= hi)]
            ax.plot(hs, PAPER_FITS[(comp, k)](hs), color="black", ls="--", lw=1.3,
                    label="paper, eqs. 5-7" if k == 0 else None)  # fmt: skip
        if vel is not None and np.any(nodes):
            values = {"radial": vel.radial, "tangential": vel.tangential, "axial": vel.axial}
            ax.plot(1e3 * vel.H[nodes], values[comp][nodes], ls="", marker="o", ms=3.0,
                    color="0.35", alpha=0.8, label="simulated fibre nodes")  # fmt: skip
        if an.fits is not None:
            for f in an.fits.fits:
                if f.component != comp or f.fit is None:
                    continue
                lo, hi = f.h_range_mm
                hs = np.linspace(lo, hi, 200)
                ax.plot(hs, f.fit(hs), color=_colour(f.section), lw=2.0,
                        label=f"fit, cone {f.section + 1} ({f.model})")  # fmt: skip
        breaks = an.fits.section_breaks_mm if an.fits is not None else PAPER_SECTION_BREAKS_MM
        for b in breaks[1:-1]:
            ax.axvline(b, color="0.5", lw=0.8, ls=":")
        ax.set_xlabel("H (mm), downstream of the spindle tip")
        ax.set_ylabel("velocity (m/s)")
        ax.set_title(_TITLES[comp], loc="left", fontsize=10)
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.legend(fontsize=7.5, loc="best")
    return fig


def helix_figure(an: ReportAnalysis, spindle: Any) -> Figure:
    """Radius and azimuth against H with the fitted helices; wrapping angle along the fibre."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13.0, 8.0), layout="constrained")
    (ax_r, ax_phi), (ax_a, ax_h) = fig.subplots(2, 2)
    h_all: list[float] = []
    for s in an.helix.sections:
        c = _colour(s.section)
        name = f"cone {s.section + 1}"
        f = s.fit
        if f is not None:
            hs = np.linspace(f.h_min, f.h_max, 200)
            h_all += [f.h_min, f.h_max]
            ax_r.plot(1e3 * f.H, 1e3 * f.radius, ls="", marker="o", ms=3, color=c,
                      label=f"{name}: fibre nodes")  # fmt: skip
            ax_r.plot(1e3 * hs, 1e3 * f.radius_at(hs), color="black", lw=1.0)
            ax_phi.plot(1e3 * f.H, np.degrees(f.azimuth), ls="", marker="o", ms=3, color=c,
                        label=f"{name}: fibre nodes")  # fmt: skip
            ax_phi.plot(1e3 * hs, np.degrees(f.azimuth_at(hs)), color="black", lw=1.0)
        if s.segment_h.size:
            ax_a.plot(1e3 * s.segment_h, s.segment_angle_deg, ls="", marker=".", ms=4, color=c,
                      label=f"{name}: segments")  # fmt: skip
            dens, edges = s.histogram(np.arange(0.0, 91.0, 2.5))
            ax_h.stairs(1e3 * dens, edges, color=c, lw=1.6, label=f"{name}: simulated")
        if f is not None:
            ax_a.hlines(f.angle_deg, 1e3 * f.h_min, 1e3 * f.h_max, color=c, lw=2.0,
                        label=f"{name}: helix fit {f.angle_deg:.1f} deg")  # fmt: skip
        if s.paper_angle_deg is not None:
            lo, hi = an.helix.wrap.section_breaks[s.section : s.section + 2]
            ax_a.hlines(s.paper_angle_deg, 1e3 * lo, 1e3 * hi, color=c, lw=1.2, ls="--",
                        label=f"{name}: paper {s.paper_angle_deg:.1f} deg")  # fmt: skip
            ax_h.axvline(s.paper_angle_deg, color=c, lw=1.2, ls="--",
                         label=f"{name}: paper {s.paper_angle_deg:.1f} deg")  # fmt: skip
    if h_all and hasattr(spindle, "outer_radius"):
        zs = np.linspace(min(h_all), max(h_all), 200)
        ax_r.plot(1e3 * zs, 1e3 * np.asarray(spindle.outer_radius(zs)), color="0.5", lw=0.8,
                  ls=":", label="spindle surface")  # fmt: skip
    for b in an.helix.wrap.section_breaks[1:-1]:
        for ax in (ax_r, ax_phi, ax_a):
            ax.axvline(1e3 * b, color="0.5", lw=0.8, ls=":")
    ax_r.set_ylabel("r (mm)")
    ax_r.set_title("radius against H: a cone per section (eqs. 8-9); line: fit", loc="left",
                   fontsize=10)  # fmt: skip
    ax_phi.set_ylabel("azimuth (deg, unwrapped)")
    ax_phi.set_title("azimuth against H; line: isogonal helix fit", loc="left", fontsize=10)
    ax_a.set_ylabel("wrap angle to the generatrix (deg)")
    ax_a.set_title("wrapping angle along the fibre (segments on the surface)", loc="left",
                   fontsize=10)  # fmt: skip
    ax_h.set_xlabel("wrap angle to the generatrix (deg)")
    ax_h.set_ylabel("fibre length per degree (mm/deg)")
    ax_h.set_title("distribution of the wrapping angle (length-weighted)", loc="left",
                   fontsize=10)  # fmt: skip
    ax_h.set_xlim(0.0, 90.0)
    for ax in (ax_r, ax_phi, ax_a):
        ax.set_xlabel("H (mm)")
    for ax in (ax_r, ax_phi, ax_a, ax_h):
        ax.grid(True, lw=0.4, alpha=0.5)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7.5, loc="best")
        else:
            ax.text(0.5, 0.5, "no fibre on the cone surface", ha="center", va="center",
                    transform=ax.transAxes, color="0.4")  # fmt: skip
    return fig


def measured_figure(an: ReportAnalysis) -> Figure:
    """Measured angles per bobbin with means and intervals, against the simulated angles."""
    from matplotlib.figure import Figure

    m = an.measured
    assert m is not None
    fig = Figure(figsize=(11.0, 4.6), layout="constrained")
    ax = fig.subplots()
    lab = np.array(m.bobbin, dtype=object)
    rng = np.random.default_rng(0)  # fixed jitter: the page is the same on every run
    summaries = m.bobbin_summaries()
    for i, (b, s) in enumerate(zip(m.bobbins, summaries, strict=True)):
        vals = m.angle_deg[lab == b]
        jitter = rng.uniform(-0.12, 0.12, vals.size)
        ax.plot(i + jitter, vals, ls="", marker="o", ms=4, color="0.45", alpha=0.8,
                label="readings" if i == 0 else None)  # fmt: skip
        err = s.half_width if np.isfinite(s.half_width) else 0.0
        ax.errorbar(i + 0.3, s.mean, yerr=err, fmt="s", color="black", ms=5, capsize=3,
                    label="bobbin mean, 95 % CI" if i == 0 else None)  # fmt: skip
    total = m.summary()
    if np.isfinite(total.ci_low):
        ax.axhspan(total.ci_low, total.ci_high, color="tab:green", alpha=0.15,
                   label=f"all readings: mean {total.mean:.1f}, 95 % CI")  # fmt: skip
    ax.axhline(total.mean, color="tab:green", lw=1.2)
    for sec in an.helix.sections:
        c = _colour(sec.section)
        if np.isfinite(sec.wrap_angle_deg):
            ax.axhline(sec.wrap_angle_deg, color=c, lw=1.6,
                       label=f"simulated wrap angle, cone {sec.section + 1}")  # fmt: skip
        if np.isfinite(sec.helix_angle_deg):
            ax.axhline(sec.helix_angle_deg, color=c, lw=1.2, ls=":",
                       label=f"simulated angle to the axis, cone {sec.section + 1}")  # fmt: skip
        if sec.paper_angle_deg is not None:
            ax.axhline(sec.paper_angle_deg, color=c, lw=1.0, ls="--",
                       label=f"paper, cone {sec.section + 1}")  # fmt: skip
    ax.set_xticks(range(len(m.bobbins)), list(m.bobbins))
    ax.set_xlabel("bobbin")
    ax.set_ylabel("angle (deg)")
    ax.set_title(f"measured wrapping angles ({m.n} readings from {m.source})", loc="left",
                 fontsize=10)  # fmt: skip
    ax.grid(True, axis="y", lw=0.4, alpha=0.5)
    ax.legend(fontsize=7.5, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return fig
