r"""Find the yarn in an image: its axis, its edges and its diameter.

Two stages (docs/measure.md, "Finding the yarn"):

1. **Segmentation** on a copy reduced to at most 512 px: Gaussian smoothing, Otsu's threshold
   (Otsu 1979), the class with more fine texture (fibres) is the yarn, so a bright yarn on a dark
   ground and a dark yarn on a bright ground both work; morphological opening and closing, the
   largest connected component; its principal axis (second moments) gives a first axis.
2. **Edges** at full resolution: profiles across that axis, the median of 11 parallel lines
   over a strip along it (a hair crossing a few of them does not count), at stations along
   the yarn; on each side the edge is the extremum of the profile's
   Gaussian derivative next to the mask's boundary (sub-pixel by a parabola), i.e. the largest
   grey-level step, which a threshold would miss inward on a shaded cylinder. A straight line is
   fitted to each edge by least squares with outliers (hairs, gaps) cut at 3 scaled median
   absolute deviations, twice; the axis is the mid-line, the diameter the distance between the
   lines. The axis direction is refined from the edges' slopes and the step repeated.

A result is refused (no yarn) when the two classes hardly differ, when the band is not at least
half as long as the image is across along it, or when its edges are not two nearly parallel
lines inside the image.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from vortexfiber.errors import InputError

from ._deps import require_skimage

__all__ = ["YarnGeometry", "find_yarn"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class YarnGeometry:
    """Where the yarn lies in the image (px; angles counter-clockwise from x, y up).

    Attributes
    ----------
    centre : (float, float)
        A point of the axis, (x, y) in image coordinates with ``x = col``, ``y = -row``.
    axis_angle_deg : float
        Direction of the axis, in (-90, 90].
    radius_px : float
        Half the distance between the two edge lines.
    edge_rms_px : float
        RMS distance of the accepted edge points from their lines (irregularity, hairs).
    polarity : str
        ``"bright"`` (yarn lighter than the ground) or ``"dark"``.
    s_range : (float, float)
        Extent of the yarn along the axis inside the image (px from ``centre``).
    edge_points : ndarray, shape (m, 3)
        Accepted edge points: s, t (px along and across the axis from ``centre``) and the side
        (-1, +1).
    """

    centre: tuple[float, float]
    axis_angle_deg: float
    radius_px: float
    edge_rms_px: float
    polarity: str
    s_range: tuple[float, float]
    edge_points: FloatArray

    @property
    def diameter_px(self) -> float:
        """Yarn diameter (px)."""
        return 2.0 * self.radius_px

    @property
    def axis(self) -> FloatArray:
        """Unit vector along the axis (x, y up)."""
        th = math.radians(self.axis_angle_deg)
        return np.array([math.cos(th), math.sin(th)])

    @property
    def normal(self) -> FloatArray:
        """Unit vector across the axis, the axis turned by +90 deg."""
        th = math.radians(self.axis_angle_deg)
        return np.array([-math.sin(th), math.cos(th)])

    def coordinates(self, shape: tuple[int, int]) -> tuple[FloatArray, FloatArray]:
        """(s, t) of every pixel: along and across the axis from ``centre`` (px)."""
        rows, cols = shape
        x = np.arange(cols, dtype=np.float32)[None, :] - np.float32(self.centre[0])
        y = -np.arange(rows, dtype=np.float32)[:, None] - np.float32(self.centre[1])
        a, n = self.axis.astype(np.float32), self.normal.astype(np.float32)
        return x * a[0] + y * a[1], x * n[0] + y * n[1]

    def to_pixel(self, s: npt.ArrayLike, t: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(col, row) of points given by (s, t)."""
        s_, t_ = np.asarray(s, dtype=np.float64), np.asarray(t, dtype=np.float64)
        a, n = self.axis, self.normal
        x = self.centre[0] + s_ * a[0] + t_ * n[0]
        y = self.centre[1] + s_ * a[1] + t_ * n[1]
        return x, -y


def _fold_deg(a: float) -> float:
    """An axial angle folded into (-90, 90]."""
    a = math.fmod(a, 180.0)
    if a <= -90.0:
        a += 180.0
    elif a > 90.0:
        a -= 180.0
    return a


def _robust_line(s: FloatArray, t: FloatArray) -> tuple[float, float, npt.NDArray[np.bool_]]:
    """Line t = c0 + c1 s: Siegel's repeated medians, then least squares on the points within
    3 scaled MADs (at least 1 px) of it; (c0, c1, inlier mask)."""
    from scipy.stats import siegelslopes

    res0 = siegelslopes(t, s)
    c1, c0 = float(res0.slope), float(res0.intercept)
    res = t - (c0 + c1 * s)
    mad = 1.4826 * float(np.median(np.abs(res - np.median(res))))
    keep = np.abs(res) <= max(3.0 * mad, 1.0)
    if keep.sum() >= 3:
        c1, c0 = (float(v) for v in np.polyfit(s[keep], t[keep], 1))
    return c0, c1, keep


def _segment(img: FloatArray, polarity: str) -> tuple[FloatArray, str, float, float, float]:
    """Mask of the yarn on a reduced image; (mask, polarity, scale factor, separation,
    contrast between the two classes' means)."""
    require_skimage()
    from skimage import filters, measure, morphology, transform

    rows, cols = img.shape
    f = max(1.0, max(rows, cols) / 512.0)
    small = transform.rescale(img, 1.0 / f, anti_aliasing=True) if f > 1.0 else img
    sm = ndimage.gaussian_filter(small, 2.0)
    if float(sm.max() - sm.min()) <= 1e-6:
        raise InputError("no yarn found: the image has no contrast")
    thr = float(filters.threshold_otsu(sm))
    bright = sm > thr
    # Otsu's separability: between-class over total variance (1: two flat classes)
    total = float(sm.var())
    m1, m0 = float(sm[bright].mean()), float(sm[~bright].mean())
    w1 = float(bright.mean())
    separation = w1 * (1 - w1) * (m1 - m0) ** 2 / total if total > 0 else 0.0
    if polarity == "auto":
        hp = small - ndimage.gaussian_filter(small, 1.5)
        energy = ndimage.gaussian_filter(hp * hp, 3.0)
        e1 = float(energy[bright].mean()) if bright.any() else 0.0
        e0 = float(energy[~bright].mean()) if (~bright).any() else 0.0
        polarity = "bright" if e1 >= e0 else "dark"
    mask = bright if polarity == "bright" else ~bright
    disk = morphology.disk(2)
    mask = ndimage.binary_opening(mask, structure=disk)
    mask = ndimage.binary_closing(mask, structure=disk)
    lab = measure.label(mask, connectivity=2)
    if lab.max() == 0:
        raise InputError("no yarn found: no region stands out from the background")
    sizes = np.bincount(lab.ravel())
    sizes[0] = 0
    mask = ndimage.binary_fill_holes(lab == int(np.argmax(sizes)))
    return mask.astype(np.float64), polarity, f, separation, abs(m1 - m0)


def _edges(
    img: FloatArray,
    centre: FloatArray,
    theta: float,
    radius: float,
    deriv_sigma: float,
    sign: float,
    min_step: float,
) -> tuple[FloatArray, tuple[float, float]]:
    """Sub-pixel edge points (s, t, side) along profiles across the axis; a point needs a grey
    step of at least ``min_step`` (the derivative's peak times sqrt(2 pi) deriv_sigma)."""
    rows, cols = img.shape
    a = np.array([math.cos(theta), math.sin(theta)])
    n = np.array([-math.sin(theta), math.cos(theta)])
    # extent of the axis line inside the image
    corners = np.array([[0, 0], [cols - 1, 0], [0, -(rows - 1)], [cols - 1, -(rows - 1)]], float)
    s_corner = (corners - centre) @ a
    s_lo, s_hi = float(s_corner.min()), float(s_corner.max())
    strip = max(4.0, 0.15 * radius)
    n_st = int(np.clip((s_hi - s_lo) / (2 * strip), 8, 60))
    stations = np.linspace(s_lo + strip, s_hi - strip, n_st)
    dt = float(np.clip(radius / 300.0, 0.5, 1.0))
    pad = 4.0 * deriv_sigma
    ds = np.linspace(-strip, strip, 11)
    guard = math.ceil(3.0 * deriv_sigma / dt)
    pts: list[FloatArray] = []
    for side in (-1.0, 1.0):
        # profiles outward across the expected edge, all stations at once: (station, line, t)
        t = side * np.arange(0.6 * radius - pad, 1.4 * radius + pad + dt, dt)
        ss = stations[:, None, None] + ds[None, :, None]
        x = centre[0] + ss * a[0] + t[None, None, :] * n[0]
        y = centre[1] + ss * a[1] + t[None, None, :] * n[1]
        col, row = x, -y
        inside = (col >= 0) & (col <= cols - 1) & (row >= 0) & (row <= rows - 1)
        vals = ndimage.map_coordinates(img, [row.ravel(), col.ravel()], order=1, mode="nearest")
        vals = vals.reshape(row.shape)
        # the median over the strip ignores a hair that crosses a few of its lines
        prof = np.median(vals, axis=1)
        ok = ndimage.binary_erosion(
            inside.all(axis=1), structure=np.ones((1, 2 * guard + 1), dtype=bool)
        )
        # grey level falling outward (for a bright yarn) is a positive score
        score = -ndimage.gaussian_filter1d(prof, deriv_sigma / dt, axis=1, order=1) * sign
        win = (np.abs(np.abs(t) - radius) < 0.35 * radius)[None, :] & ok
        masked = np.where(win, score, -np.inf)
        k = np.argmax(masked, axis=1)
        st_i = np.arange(n_st)
        peak = masked[st_i, k]
        good = np.isfinite(peak) & (peak / dt * math.sqrt(2.0 * math.pi) * deriv_sigma >= min_step)
        good &= (k > 0) & (k < t.size - 1)
        kk = np.clip(k, 1, t.size - 2)
        good &= ok[st_i, kk - 1] & ok[st_i, kk + 1]
        y0, y1, y2 = score[st_i, kk - 1], score[st_i, kk], score[st_i, kk + 1]
        den = y0 - 2 * y1 + y2
        with np.errstate(invalid="ignore", divide="ignore"):
            off = np.where(den < 0, 0.5 * (y0 - y2) / np.where(den < 0, den, 1.0), 0.0)
        # t runs outward (t = side * u): the parabola's offset is along u
        t_edge = t[kk] + side * off * dt
        pts.append(np.column_stack([stations, t_edge, np.full(n_st, side)])[good])
    return np.vstack(pts).reshape(-1, 3), (s_lo, s_hi)


def find_yarn(
    image: npt.ArrayLike,
    *,
    axis_angle_deg: float | None = None,
    polarity: str = "auto",
    edge_sigma: float = 2.0,
) -> YarnGeometry:
    """Find the yarn's axis, edges and diameter (module docstring).

    Parameters
    ----------
    image : array_like, shape (rows, cols)
        Grey levels.
    axis_angle_deg : float, optional
        The axis direction (deg, counter-clockwise from the image's x axis) when known; the
        edges are then found across it and the direction is not refined. Default: found.
    polarity : {"auto", "bright", "dark"}, optional
        Whether the yarn is lighter or darker than the ground. Default "auto" (the class with
        more fine texture).
    edge_sigma : float, optional
        Scale (px) of the derivative that locates the edges. Default 2.

    Returns
    -------
    YarnGeometry

    Raises
    ------
    InputError
        No yarn in the image.
    """
    img = np.asarray(image, dtype=np.float64)
    if polarity not in ("auto", "bright", "dark"):
        raise InputError(f"polarity must be auto, bright or dark; got {polarity!r}")
    rows, cols = img.shape
    mask, pol, f, separation, contrast = _segment(img, polarity)
    if separation < 0.5:
        raise InputError(
            f"no yarn found: yarn and background are not two distinct grey levels (Otsu "
            f"separability {separation:.2f} < 0.5)"
        )
    rr, cc = np.nonzero(mask)
    xs = (cc + 0.5) * f - 0.5
    ys = -((rr + 0.5) * f - 0.5)
    centre = np.array([xs.mean(), ys.mean()])
    if axis_angle_deg is None:
        cov = np.cov(np.vstack([xs - centre[0], ys - centre[1]]))
        _, evecs = np.linalg.eigh(cov)
        v = evecs[:, 1]
        theta = math.atan2(v[1], v[0])
    else:
        theta = math.radians(float(axis_angle_deg))
    a = np.array([math.cos(theta), math.sin(theta)])
    n = np.array([-math.sin(theta), math.cos(theta)])
    tt = (xs - centre[0]) * n[0] + (ys - centre[1]) * n[1]
    radius = 0.5 * (float(np.percentile(tt, 98)) - float(np.percentile(tt, 2)))
    centre = centre + 0.5 * (float(np.percentile(tt, 98)) + float(np.percentile(tt, 2))) * n
    if radius < 3.0:
        raise InputError("no yarn found: the only region that stands out is a few pixels wide")
    sign = 1.0 if pol == "bright" else -1.0
    passes = 3 if axis_angle_deg is None else 2
    rms = 0.0
    pts = np.zeros((0, 3))
    s_range = (0.0, 0.0)
    for _ in range(passes):
        pts, s_range = _edges(img, centre, theta, radius, edge_sigma, sign, 0.25 * contrast)
        lines = []
        kept = []
        for side in (-1.0, 1.0):
            sel = pts[:, 2] == side
            if sel.sum() < 5:
                raise InputError(
                    "no yarn found: the region that stands out has no straight edge on one side"
                )
            c0, c1, keep = _robust_line(pts[sel, 0], pts[sel, 1])
            if keep.sum() < max(5, 0.4 * sel.sum()):
                raise InputError("no yarn found: the region's edges are not straight lines")
            lines.append((c0, c1))
            kept.append(
                np.column_stack(
                    [pts[sel][keep], np.abs(pts[sel, 1][keep] - (c0 + c1 * pts[sel, 0][keep]))]
                )
            )
        (c0m, c1m), (c0p, c1p) = lines
        if abs(math.atan(c1p) - math.atan(c1m)) > math.radians(5.0):
            raise InputError(
                "no yarn found: the two edges of the region are not parallel (they differ by "
                f"{abs(math.degrees(math.atan(c1p) - math.atan(c1m))):.0f} deg)"
            )
        slope = 0.5 * (c1m + c1p)
        width = (c0p - c0m) / math.sqrt(1.0 + slope * slope)
        if width <= 0:
            raise InputError("no yarn found: the edges cross")
        centre = centre + 0.5 * (c0p + c0m) * n
        if axis_angle_deg is None:
            theta += math.atan(slope)
        a = np.array([math.cos(theta), math.sin(theta)])
        n = np.array([-math.sin(theta), math.cos(theta)])
        radius = 0.5 * width
        allk = np.vstack(kept)
        rms = float(np.sqrt(np.mean(allk[:, 3] ** 2)))
        pts = allk[:, :3]
    # a yarn crosses the image: its length in the image at least half the image along it
    s_len = s_range[1] - s_range[0]
    cover = np.ptp(pts[:, 0]) if pts.size else 0.0
    if cover < 0.5 * s_len:
        raise InputError(
            "no yarn found: the region that stands out does not run across the image (its "
            f"straight edges cover {cover:.0f} of {s_len:.0f} px along it)"
        )
    # keep the centre point near the middle of the image
    mid = np.array([0.5 * (cols - 1), -0.5 * (rows - 1)])
    shift = float((mid - centre) @ a)
    centre = centre + shift * a
    pts = pts.copy()
    pts[:, 0] -= shift
    s_range = (s_range[0] - shift, s_range[1] - shift)
    deg = math.degrees(theta)
    folded = _fold_deg(deg)
    if folded != deg and abs(folded - deg) > 1.0:  # the axis turned by 180 deg: s flips
        pts[:, 0] *= -1.0
        pts[:, 1] *= -1.0
        pts[:, 2] *= -1.0
        s_range = (-s_range[1], -s_range[0])
    return YarnGeometry(
        centre=(float(centre[0]), float(centre[1])),
        axis_angle_deg=folded,
        radius_px=float(radius),
        edge_rms_px=rms,
        polarity=pol,
        s_range=s_range,
        edge_points=pts,
    )
