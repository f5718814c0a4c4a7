"""The overlay figure: each image with the yarn axis, its edges and the local orientations."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .pipeline import ImageMeasurement

__all__ = ["overlay_figure"]


def overlay_figure(
    images: Sequence[npt.ArrayLike], results: Sequence[ImageMeasurement], *, width_in: float = 9.0
) -> Figure:
    """One panel per image: the grey image, the axis (dashed), the edges (solid), the band used
    (dotted), the readings' tiles (numbered) and orientation sticks coloured by the corrected
    signed angle to the axis (S > 0, Z < 0)."""
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    n = len(results)
    aspect = max(r.shape[0] / r.shape[1] for r in results)
    fig = Figure(figsize=(width_in, n * width_in * aspect * 0.92 + 0.4), layout="constrained")
    axes = fig.subplots(n, 1, squeeze=False)[:, 0]
    norm = Normalize(-90.0, 90.0)
    cmap = "coolwarm"
    mappable = None
    for ax, img, res in zip(axes, images, results, strict=True):
        g = np.asarray(img, dtype=np.float64)
        rows, cols = g.shape
        step = max(1, (math.ceil(max(rows, cols) / 1200)))
        ax.imshow(
            g[::step, ::step],
            cmap="gray",
            vmin=0.0,
            vmax=1.0,
            extent=(-0.5, cols - 0.5, rows - 0.5, -0.5),
            interpolation="antialiased",
        )
        y = res.yarn
        s_lo, s_hi = y.s_range
        for frac, style, lw in (
            (0.0, "--", 1.2),
            (1.0, "-", 1.2),
            (-1.0, "-", 1.2),
            (res.settings.max_offset, ":", 0.8),
            (-res.settings.max_offset, ":", 0.8),
        ):
            c, r = y.to_pixel([s_lo, s_hi], [frac * y.radius_px] * 2)
            ax.plot(c, r, style, color="#ffd400", lw=lw)
        gd = res.grid
        if gd and gd["col"].size:
            keep = gd["coherence"] >= 0.3
            if keep.sum() > 1500:
                idx = np.flatnonzero(keep)
                keep = np.zeros_like(keep)
                keep[idx[:: (math.ceil(idx.size / 1500))]] = True
            spacing = float(gd["step"][0]) if "step" in gd else 8.0
            half = 0.45 * max(spacing, 4.0)
            th = np.radians(gd["angle"][keep])
            dx, dy = half * np.cos(th), -half * np.sin(th)
            cx, cy = gd["col"][keep], gd["row"][keep]
            segs = np.stack(
                [np.column_stack([cx - dx, cy - dy]), np.column_stack([cx + dx, cy + dy])], axis=1
            )
            lc = LineCollection(list(segs), cmap=cmap, norm=norm, linewidths=1.6)
            lc.set_array(gd["alpha"][keep])
            ax.add_collection(lc)
            mappable = lc
        for rd in res.readings:
            ax.annotate(
                f"{rd.tile}: {rd.angle_deg:.1f}",
                (rd.col_px, rd.row_px),
                color="white",
                fontsize=7,
                ha="center",
                va="center",
                bbox={"boxstyle": "round,pad=0.15", "fc": "black", "alpha": 0.5},
            )
        d_txt = (
            f"{res.diameter_um:.1f} um"
            if res.diameter_um is not None
            else f"{res.diameter_px:.1f} px"
        )
        ax.set_title(
            f"{res.name}: wrapper {res.wrapper_angle_deg:.1f} deg ({res.handedness}), core "
            f"{res.core_angle_deg:.1f} deg, diameter {d_txt}, {len(res.readings)} readings",
            loc="left",
            fontsize=9,
        )
        ax.set_xlim(-0.5, cols - 0.5)
        ax.set_ylim(rows - 0.5, -0.5)
        ax.set_xticks([])
        ax.set_yticks([])
    if mappable is not None:
        cb = fig.colorbar(mappable, ax=list(axes), shrink=0.8, pad=0.01)
        cb.set_label("fibre angle to the yarn axis, corrected (deg; S > 0, Z < 0)")
    return fig
