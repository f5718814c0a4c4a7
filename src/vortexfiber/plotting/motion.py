"""Figures of a fibre in motion: velocities against H (the paper's Fig. 5) and an animation.

matplotlib is imported lazily with the object-oriented API (no pyplot state), as in
:mod:`vortexfiber.plotting.trajectory`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from vortexfiber.errors import InputError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["animate_fibre", "plot_velocity"]

_COMPONENTS = ("tangential", "radial", "axial")


def plot_velocity(
    positions: npt.ArrayLike,
    velocities: npt.ArrayLike,
    *,
    times: npt.ArrayLike | None = None,
    title: str = "",
    path: str | os.PathLike[str] | None = None,
    paper: bool = True,
    dpi: int = 150,
) -> Figure:
    """Tangential, radial and axial fibre velocity against H, one panel each (m/s against mm).

    Parameters
    ----------
    positions, velocities : array_like, shape (s, n, 3) or (n, 3)
        Node positions (m) and velocities (m/s) at s stored times (or one).
    times : array_like, shape (s,), optional
        The times (s), for the colour of the points (later: darker).
    paper : bool
        Draw the paper's eqs. 5-7 (continuous reading, docs/physics.md sec. 4) for comparison.
    path : path-like, optional
        Save the figure there (PNG).
    """
    from matplotlib.figure import Figure

    from vortexfiber.analysis.velocity import cylindrical_components, paper_velocity

    x = np.asarray(positions, dtype=float)
    v = np.asarray(velocities, dtype=float)
    if x.ndim == 2:
        x, v = x[None], v[None]
    if x.ndim != 3 or x.shape[-1] != 3 or v.shape != x.shape:
        raise InputError(
            f"positions and velocities must have shape (s, n, 3); got {x.shape}, {v.shape}"
        )
    s = x.shape[0]
    t = np.arange(s, dtype=float) if times is None else np.asarray(times, dtype=float)
    comps = [cylindrical_components(x[k], v[k]) for k in range(s)]
    fig = Figure(figsize=(11, 3.8), constrained_layout=True)
    axes = fig.subplots(1, 3, sharex=True)
    h_mm = 1e3 * x[..., 2]
    span = np.linspace(0.0, 11.15, 300)
    for j, (ax, name) in enumerate(zip(axes, _COMPONENTS, strict=True)):
        idx = {"radial": 0, "tangential": 1, "axial": 2}[name]
        vals = np.array([c[idx] for c in comps])
        sc = ax.scatter(
            h_mm.reshape(-1),
            vals.reshape(-1),
            c=np.repeat(1e3 * t, x.shape[1]),
            s=4,
            cmap="viridis",
            label="fibre nodes",
        )
        if paper:
            ax.plot(span, paper_velocity(span, name), "k--", lw=1.2, label="paper eqs. 5-7")
        ax.axvline(5.25, color="0.6", lw=0.8, ls=":")
        ax.set_xlabel("H (mm)")
        ax.set_ylabel(f"{name} velocity (m/s)")
        ax.set_title(f"{name}")
        if j == 0:
            ax.legend(loc="best", fontsize=8)
    if s > 1:
        fig.colorbar(sc, ax=axes, label="time (ms)", shrink=0.8)
    if title:
        fig.suptitle(title)
    if path is not None:
        fig.savefig(Path(path), dpi=dpi)
    return fig


def animate_fibre(
    times: npt.ArrayLike,
    positions: npt.ArrayLike,
    spindle_profile: npt.ArrayLike | None,
    path: str | os.PathLike[str],
    *,
    title: str = "",
    frames: int = 60,
    fps: int = 12,
) -> Path:
    """A GIF of the fibre on the spindle: side view (z across, x up) and end view (x, y).

    At most ``frames`` of the stored states, evenly chosen; needs only matplotlib and Pillow
    (a matplotlib dependency).
    """
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    t = np.asarray(times, dtype=float)
    x = 1e3 * np.asarray(positions, dtype=float)
    if x.ndim != 3 or x.shape[0] != t.shape[0] or x.shape[-1] != 3:
        raise InputError(f"positions must have shape (s, n, 3) with s = len(times); {x.shape}")
    keep = np.unique(np.round(np.linspace(0, len(t) - 1, min(frames, len(t)))).astype(int))
    fig = Figure(figsize=(9, 4), constrained_layout=True)
    side, end = fig.subplots(1, 2, gridspec_kw={"width_ratios": [2, 1]})
    lim = float(np.max(np.abs(x[..., :2]))) * 1.05 + 0.5
    if spindle_profile is not None:
        prof = 1e3 * np.asarray(spindle_profile, dtype=float)
        side.fill_between(prof[:, 0], -prof[:, 1], prof[:, 1], color="0.85", lw=0)
        rmax = float(np.max(prof[:, 1]))
        ring = np.linspace(0, 2 * np.pi, 100)
        end.plot(rmax * np.cos(ring), rmax * np.sin(ring), color="0.7", lw=1)
    side.set_xlim(float(x[..., 2].min()) - 0.5, float(x[..., 2].max()) + 0.5)
    side.set_ylim(-lim, lim)
    side.set_xlabel("z = H (mm)")
    side.set_ylabel("x (mm)")
    side.set_aspect("equal", adjustable="box")
    end.set_xlim(-lim, lim)
    end.set_ylim(-lim, lim)
    end.set_aspect("equal")
    end.set_xlabel("x (mm)")
    end.set_ylabel("y (mm)")
    (line_s,) = side.plot([], [], "C0-", lw=1.2)
    (line_e,) = end.plot([], [], "C0-", lw=1.2)
    (tail_s,) = side.plot([], [], "C3s", ms=4)
    label = side.set_title("")
    if title:
        fig.suptitle(title)

    def draw(k: int):
        p = x[k]
        line_s.set_data(p[:, 2], p[:, 0])
        line_e.set_data(p[:, 0], p[:, 1])
        tail_s.set_data([p[-1, 2]], [p[-1, 0]])
        label.set_text(f"t = {1e3 * t[k]:.3f} ms")
        return line_s, line_e, tail_s, label

    anim = FuncAnimation(fig, draw, frames=list(keep), blit=False)
    out = Path(path)
    anim.save(out, writer=PillowWriter(fps=fps))
    return out
