r"""Wrapper-fibre angle, handedness and yarn diameter of one yarn image (docs/measure.md).

Steps, each in its own module:

1. find the yarn: axis, edges, diameter (:mod:`.yarn`);
2. local fibre orientation and coherence by the structure tensor (:mod:`.orientation`);
3. the observed angle ``beta`` to the axis at distance ``x`` from it is corrected for the
   cylinder's projection, ``tan(alpha) = tan(beta) / sqrt(1 - (x/R)^2)`` (a helix at angle
   alpha on a cylinder of radius R, seen orthographically from the side); only the band
   ``|x| <= max_offset R`` is used, where that factor stays well away from zero;
4. core and wrapper fibres are told apart by a von Mises mixture on doubled angles, weighted by
   coherence (:mod:`.mixture`);
5. readings: the band is cut into tiles (``tile_length`` along the axis, the two halves across
   it); each tile's reading is the mode of its wrapper angles (mean shift with a von Mises
   kernel, :func:`.mixture.mode_seek`), weighted by coherence times the wrapper's posterior
   probability;
6. the wrapper angle is the weighted mean of the readings with a Student-t interval on Kish's
   effective number of readings; the sign of the wrapper angle gives the handedness (S > 0, Z <
   0 counter-clockwise from the axis, see :mod:`.synthetic`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import stats

from vortexfiber.errors import InputError

from .mixture import AxialMixture, fit_axial_mixture, mode_seek
from .orientation import structure_tensor_orientation
from .yarn import YarnGeometry, find_yarn

__all__ = [
    "ImageMeasurement",
    "Length",
    "MeasureSettings",
    "Reading",
    "correct_projection",
    "measure_image",
    "parse_length",
    "parse_yarn_axis",
]

FloatArray = npt.NDArray[np.float64]

_LENGTH = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(px|um|µm|μm)?\s*$")


@dataclass(frozen=True)
class Length:
    """A length in pixels or micrometres (the structure tensor's scales)."""

    value: float
    unit: str = "px"

    def __post_init__(self) -> None:
        if self.unit not in ("px", "um"):
            raise InputError(f"a length's unit must be px or um; got {self.unit!r}")
        if not (math.isfinite(self.value) and self.value > 0):
            raise InputError(f"a length must be > 0; got {self.value!r} {self.unit}")

    def pixels(self, pixel_size_um: float | None, name: str = "length") -> float:
        """The length in pixels."""
        if self.unit == "px":
            return self.value
        if pixel_size_um is None:
            raise InputError(
                f"{name} is given in um ({self.value:g} um); give the pixel size too "
                "(--pixel-size UM)"
            )
        return self.value / pixel_size_um

    def __str__(self) -> str:
        return f"{self.value:g} {self.unit}"


def parse_length(text: str | float | Length, name: str = "length") -> Length:
    """``"1.5"``, ``"1.5px"``, ``"3um"`` (or ``µm``) -> :class:`Length`."""
    if isinstance(text, Length):
        return text
    if isinstance(text, int | float):
        return Length(float(text))
    m = _LENGTH.match(str(text))
    if not m or float(m.group(1)) <= 0:
        raise InputError(
            f"{name} must be a positive length in px or um, e.g. 1.5, 1.5px or 2um; got {text!r}"
        )
    unit = m.group(2) or "px"
    return Length(float(m.group(1)), "px" if unit == "px" else "um")


def parse_yarn_axis(text: str | float | None) -> float | None:
    """``"auto"`` (or None) -> None; a number of degrees in [-180, 180] -> that angle."""
    if text is None:
        return None
    if isinstance(text, str) and text.strip().lower() == "auto":
        return None
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise InputError(
            f"--yarn-axis must be auto or an angle in deg (counter-clockwise from the image's "
            f"x axis, -180 to 180); got {text!r}"
        ) from None
    if not (math.isfinite(v) and -180.0 <= v <= 180.0):
        raise InputError(f"--yarn-axis must be auto or an angle in [-180, 180] deg; got {text!r}")
    return v


@dataclass(frozen=True)
class MeasureSettings:
    """Settings of a measurement (docs/measure.md).

    Attributes
    ----------
    sigma : Length
        Derivative scale of the structure tensor. Default 1 px.
    rho : Length
        Integration scale (window) of the structure tensor. Default 2 px.
    pixel_size_um : float or None
        Size of a pixel (um); without it lengths are in px.
    yarn_axis_deg : float or None
        Known axis direction (deg, counter-clockwise from the image's x axis); None: found.
    polarity : {"auto", "bright", "dark"}
        Yarn lighter or darker than the ground. Default "auto".
    max_offset : float
        Largest ``|x| / R`` used (the projection correction grows as 1 / sqrt(1 - (x/R)^2)).
        Default 0.7.
    min_coherence : float
        Pixels of lower coherence are left out. Default 0.1.
    tile_length : float
        Length of a tile along the axis, in yarn diameters. Default 1.
    min_tile_fraction : float
        A tile whose wrapper weight is below this fraction of the median tile's is no reading.
        Default 0.1.
    confidence : float
        Level of the interval of the wrapper angle. Default 0.95.
    """

    sigma: Length = field(default_factory=lambda: Length(1.0))
    rho: Length = field(default_factory=lambda: Length(2.0))
    pixel_size_um: float | None = None
    yarn_axis_deg: float | None = None
    polarity: str = "auto"
    max_offset: float = 0.7
    min_coherence: float = 0.1
    tile_length: float = 1.0
    min_tile_fraction: float = 0.1
    confidence: float = 0.95

    def __post_init__(self) -> None:
        object.__setattr__(self, "sigma", parse_length(self.sigma, "sigma"))
        object.__setattr__(self, "rho", parse_length(self.rho, "rho"))
        if self.pixel_size_um is not None:
            try:
                ps = float(self.pixel_size_um)
            except (TypeError, ValueError):
                ps = math.nan
            if not (math.isfinite(ps) and ps > 0):
                raise InputError(
                    f"--pixel-size must be a positive number of um per pixel; got "
                    f"{self.pixel_size_um!r}"
                )
            object.__setattr__(self, "pixel_size_um", ps)
        object.__setattr__(self, "yarn_axis_deg", parse_yarn_axis(self.yarn_axis_deg))
        if self.polarity not in ("auto", "bright", "dark"):
            raise InputError(f"polarity must be auto, bright or dark; got {self.polarity!r}")
        checks = (
            ("max_offset", 0.0 < self.max_offset < 1.0, "in (0, 1)"),
            ("min_coherence", 0.0 <= self.min_coherence < 1.0, "in [0, 1)"),
            ("tile_length", self.tile_length > 0.0, "> 0 (yarn diameters)"),
            ("min_tile_fraction", 0.0 <= self.min_tile_fraction < 1.0, "in [0, 1)"),
            ("confidence", 0.0 < self.confidence < 1.0, "in (0, 1)"),
        )
        for name, ok, allowed in checks:
            if not ok:
                raise InputError(f"{name} must be {allowed}; got {getattr(self, name)!r}")
        self.sigma.pixels(self.pixel_size_um, "sigma")
        self.rho.pixels(self.pixel_size_um, "rho")

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly dictionary."""
        return {
            "sigma": str(self.sigma),
            "rho": str(self.rho),
            "sigma_px": self.sigma.pixels(self.pixel_size_um),
            "rho_px": self.rho.pixels(self.pixel_size_um),
            "pixel_size_um": self.pixel_size_um,
            "yarn_axis_deg": "auto" if self.yarn_axis_deg is None else self.yarn_axis_deg,
            "polarity": self.polarity,
            "max_offset": self.max_offset,
            "min_coherence": self.min_coherence,
            "tile_length_diameters": self.tile_length,
            "min_tile_fraction": self.min_tile_fraction,
            "confidence": self.confidence,
        }


@dataclass(frozen=True)
class Reading:
    """One reading: the wrapper angle of one tile.

    Attributes
    ----------
    tile : int
        Number of the tile (1, 2, ...).
    angle_deg : float
        Acute wrapper angle to the yarn axis, corrected for the projection (deg).
    signed_angle_deg : float
        The same, signed (> 0: S, < 0: Z).
    weight : float
        Sum of coherence times wrapper probability over the tile's pixels.
    col_px, row_px : float
        Tile centre in the image (column, row).
    s_px : float
        Tile centre along the axis from the yarn's centre point (px).
    x_over_r : float
        Tile centre across the axis over the radius (-max_offset/2 or +max_offset/2).
    """

    tile: int
    angle_deg: float
    signed_angle_deg: float
    weight: float
    col_px: float
    row_px: float
    s_px: float
    x_over_r: float


@dataclass(frozen=True, eq=False)
class ImageMeasurement:
    """What :func:`measure_image` found in one image.

    Attributes
    ----------
    name : str
        Label of the image (its file name).
    shape : (int, int)
        Rows and columns.
    yarn : YarnGeometry
        Axis, edges and diameter.
    mixture : AxialMixture
        The fitted core / wrapper mixture.
    readings : tuple of Reading
        One per tile with wrapper fibres.
    wrapper_angle_deg : float
        Weighted mean of the readings (acute angle, deg).
    ci_low, ci_high : float
        Its interval at ``settings.confidence``.
    n_effective : float
        Kish's effective number of readings ``(sum w)^2 / sum w^2``.
    handedness : str
        ``"S"`` or ``"Z"`` (of the wrapper fibres).
    core_angle_deg : float
        Acute angle of the core fibres to the axis (deg).
    core_handedness : str
        ``"S"``, ``"Z"`` or ``""`` (core parallel to the axis within 0.05 deg).
    settings : MeasureSettings
    grid : dict
        Arrays for the overlay: ``col``, ``row``, ``angle`` (line orientation in the image,
        deg), ``alpha`` (corrected signed angle, deg), ``wrapper`` (posterior), ``coherence``
        on a sparse grid of spacing ``step`` (px).
    """

    name: str
    shape: tuple[int, int]
    yarn: YarnGeometry
    mixture: AxialMixture
    readings: tuple[Reading, ...]
    wrapper_angle_deg: float
    ci_low: float
    ci_high: float
    n_effective: float
    handedness: str
    core_angle_deg: float
    core_handedness: str
    settings: MeasureSettings
    grid: dict[str, FloatArray] = field(repr=False, default_factory=dict)

    @property
    def diameter_px(self) -> float:
        """Yarn diameter (px)."""
        return self.yarn.diameter_px

    @property
    def diameter_um(self) -> float | None:
        """Yarn diameter (um), None without a pixel size."""
        ps = self.settings.pixel_size_um
        return None if ps is None else self.yarn.diameter_px * ps

    def as_dict(self) -> dict[str, Any]:
        """The summary of this image (what summary.json holds per image)."""
        m = self.mixture
        y = self.yarn
        return {
            "image": self.name,
            "wrapper_angle_deg": self.wrapper_angle_deg,
            "wrapper_angle_ci_deg": [self.ci_low, self.ci_high],
            "confidence": self.settings.confidence,
            "handedness": self.handedness,
            "yarn_diameter_um": self.diameter_um,
            "yarn_diameter_px": self.diameter_px,
            "core_angle_deg": self.core_angle_deg,
            "core_handedness": self.core_handedness,
            "n_readings": len(self.readings),
            "n_effective_readings": self.n_effective,
            "mixture": {
                "wrapper_angle_deg": abs(m.wrap_angle_deg),
                "wrapper_spread_deg": m.wrap_spread_deg,
                "core_angle_deg": abs(m.core_angle_deg),
                "core_spread_deg": m.core_spread_deg,
                "weights": {
                    "core": m.weight_core,
                    "wrapper": m.weight_wrap,
                    "uniform": m.weight_uniform,
                },
                "em_iterations": m.iterations,
                "converged": m.converged,
            },
            "yarn": {
                "axis_angle_deg": y.axis_angle_deg,
                "centre_col_row_px": [y.centre[0], -y.centre[1]],
                "edge_rms_px": y.edge_rms_px,
                "polarity": y.polarity,
            },
            "image_size_px": [self.shape[1], self.shape[0]],
        }


def correct_projection(beta: npt.ArrayLike, x_over_r: npt.ArrayLike) -> FloatArray:
    """Helix angle alpha (rad) of a fibre seen at angle beta (rad) to the axis at offset x/R.

    ``tan(alpha) = tan(beta) / sqrt(1 - (x/R)^2)``, the inverse of the orthographic projection
    ``tan(beta) = tan(alpha) sqrt(1 - (x/R)^2)`` of a helix on a cylinder; computed with
    ``atan2`` so that beta = +-90 deg stays finite. Result in (-pi/2, pi/2], sign kept.
    """
    b = np.asarray(beta, dtype=np.float64)
    c = np.sqrt(1.0 - np.square(np.asarray(x_over_r, dtype=np.float64)))
    a = np.arctan2(np.sin(b), np.cos(b) * c)
    a = np.where(a > 0.5 * math.pi, a - math.pi, a)
    return np.where(a <= -0.5 * math.pi, a + math.pi, a)


def _kish_interval(
    x: FloatArray, w: FloatArray, confidence: float
) -> tuple[float, float, float, float]:
    """Weighted mean, interval and Kish's effective n of readings x with weights w."""
    sw = float(w.sum())
    mean = float(np.sum(w * x) / sw)
    n_eff = sw * sw / float(np.sum(w * w))
    if x.size < 2 or n_eff <= 1.0:
        return mean, math.nan, math.nan, n_eff
    var = float(np.sum(w * (x - mean) ** 2) / sw) * n_eff / (n_eff - 1.0)
    se = math.sqrt(var / n_eff)
    tq = float(stats.t.ppf(0.5 * (1.0 + confidence), n_eff - 1.0))
    return mean, mean - tq * se, mean + tq * se, n_eff


def measure_image(
    image: npt.ArrayLike,
    settings: MeasureSettings | None = None,
    *,
    name: str = "image",
) -> ImageMeasurement:
    """Measure the wrapper angle, handedness and diameter of the yarn in one image.

    Parameters
    ----------
    image : array_like, shape (rows, cols)
        Grey levels (e.g. from :func:`vortexfiber.measure.read_image`).
    settings : MeasureSettings, optional
        Default ``MeasureSettings()``.
    name : str, optional
        Label used in messages and in the result.

    Returns
    -------
    ImageMeasurement

    Raises
    ------
    InputError
        A blank image, no yarn, or too few wrapper fibres to read.
    """
    st = settings if settings is not None else MeasureSettings()
    img = np.asarray(image, dtype=np.float64)
    if img.ndim != 2:
        raise InputError(f"{name}: the image must be 2-D grey levels; got shape {img.shape}")
    if not np.all(np.isfinite(img)):
        raise InputError(f"{name}: the image has NaN or infinite pixels")
    if float(np.ptp(img)) <= 1e-6:
        raise InputError(f"{name}: the image is blank (one grey level everywhere): no yarn in it")
    try:
        yarn = find_yarn(img, axis_angle_deg=st.yarn_axis_deg, polarity=st.polarity)
    except InputError as exc:
        raise InputError(f"{name}: {exc}") from None
    sigma = st.sigma.pixels(st.pixel_size_um, "sigma")
    rho = st.rho.pixels(st.pixel_size_um, "rho")
    r = yarn.radius_px
    rows, cols = img.shape
    s, t = yarn.coordinates(img.shape)
    # the band and a margin for the filters: compute the tensor on its bounding box only
    margin = 3.0 * (sigma + rho)
    band = np.abs(t) <= st.max_offset * r + margin
    rr = np.flatnonzero(band.any(axis=1))
    cc = np.flatnonzero(band.any(axis=0))
    if rr.size == 0 or cc.size == 0:
        raise InputError(f"{name}: no yarn found: the yarn's band lies outside the image")
    r0, r1, c0, c1 = int(rr[0]), int(rr[-1]) + 1, int(cc[0]), int(cc[-1]) + 1
    fld = structure_tensor_orientation(img[r0:r1, c0:c1], sigma, rho)
    s, t = s[r0:r1, c0:c1], t[r0:r1, c0:c1]
    # pixels used: inside the band, a filter margin away from the image border
    ri = np.arange(r0, r1)[:, None]
    ci = np.arange(c0, c1)[None, :]
    edge = 2.0 * (sigma + rho)
    inner = (ri >= edge) & (ri < rows - edge) & (ci >= edge) & (ci < cols - edge)
    rel = t / np.float32(r)
    use = inner & (np.abs(rel) <= st.max_offset) & (fld.coherence >= st.min_coherence)
    if int(use.sum()) < 100:
        raise InputError(f"{name}: no yarn found: too few oriented pixels on the yarn")
    z = fld.doubled[use] * np.complex64(np.exp(-2j * math.radians(yarn.axis_angle_deg)))
    beta = 0.5 * np.angle(z)  # (-pi/2, pi/2]
    alpha = correct_projection(beta, rel[use])
    psi = 2.0 * alpha
    w = fld.coherence[use].astype(np.float64)
    mix = fit_axial_mixture(psi, w)
    _, resp_w = mix.responsibilities(psi)
    ww = w * resp_w
    # tiles: tile_length diameters along the axis, two halves across it
    su = s[use].astype(np.float64)
    tu = rel[use].astype(np.float64)
    tile_len = st.tile_length * 2.0 * r
    s_lo, s_hi = float(su.min()), float(su.max())
    n_along = max(1, (math.floor((s_hi - s_lo) / tile_len)))
    start = 0.5 * (s_lo + s_hi) - 0.5 * n_along * tile_len
    ia = np.floor((su - start) / tile_len).astype(np.int64)
    ib = (tu >= 0).astype(np.int64)
    ok = (ia >= 0) & (ia < n_along)
    key = ia[ok] * 2 + ib[ok]
    n_tiles = 2 * n_along
    wsum = np.bincount(key, weights=ww[ok], minlength=n_tiles)
    good = wsum > 0
    if not good.any():
        raise InputError(f"{name}: no wrapper fibres found on the yarn")
    cut = st.min_tile_fraction * float(np.median(wsum[good]))
    # the mode of the wrapper angles, globally, then per tile starting from it, on weighted
    # histograms of psi (0.05 deg bins of the fibre angle)
    nb = 3600
    centres = -math.pi + (np.arange(nb) + 0.5) * (2.0 * math.pi / nb)
    b_all = np.clip(((psi + math.pi) * (nb / (2.0 * math.pi))).astype(np.int64), 0, nb - 1)
    kappa = 4.0 * mix.kappa_wrap  # a kernel half as wide as the wrapper spread
    mu_all = mode_seek(centres, np.bincount(b_all, weights=ww, minlength=nb), mix.mu_wrap, kappa)
    sign = 1.0 if mu_all >= 0 else -1.0
    h_tiles = np.bincount(key * nb + b_all[ok], weights=ww[ok], minlength=n_tiles * nb)
    h_tiles = h_tiles.reshape(n_tiles, nb)
    readings: list[Reading] = []
    for k in range(n_tiles):
        if wsum[k] <= cut or wsum[k] <= 0:
            continue
        a_signed = 0.5 * math.degrees(mode_seek(centres, h_tiles[k], mu_all, kappa))
        s_c = start + (k // 2 + 0.5) * tile_len
        x_c = (0.5 if k % 2 else -0.5) * st.max_offset
        col, row = yarn.to_pixel(s_c, x_c * r)
        readings.append(
            Reading(
                tile=len(readings) + 1,
                angle_deg=abs(a_signed),
                signed_angle_deg=a_signed,
                weight=float(wsum[k]),
                col_px=float(col),
                row_px=float(row),
                s_px=float(s_c),
                x_over_r=float(x_c),
            )
        )
    if not readings:
        raise InputError(f"{name}: no wrapper fibres found on the yarn")
    x = np.array([sign * rd.signed_angle_deg for rd in readings])
    wt = np.array([rd.weight for rd in readings])
    mean, lo, hi, n_eff = _kish_interval(x, wt, st.confidence)
    hand = "S" if sign > 0 else "Z"
    core = mix.core_angle_deg
    core_hand = "" if abs(core) < 0.05 else ("S" if core > 0 else "Z")
    # a sparse grid for the overlay
    step = max(4, round(2.0 * r / 30.0))
    g = np.zeros(use.shape, dtype=bool)
    g[::step, ::step] = True
    gsel = g & use
    gi = np.flatnonzero(gsel[use])
    rows_g, cols_g = np.nonzero(gsel)
    grid = {
        "col": (cols_g + c0).astype(np.float64),
        "row": (rows_g + r0).astype(np.float64),
        "angle": np.degrees(0.5 * np.angle(fld.doubled[gsel])).astype(np.float64),
        "alpha": np.degrees(alpha[gi]),
        "wrapper": resp_w[gi],
        "coherence": w[gi],
        "step": np.array([float(step)]),
    }
    return ImageMeasurement(
        name=name,
        shape=(rows, cols),
        yarn=yarn,
        mixture=mix,
        readings=tuple(readings),
        wrapper_angle_deg=mean,
        ci_low=lo,
        ci_high=hi,
        n_effective=n_eff,
        handedness=hand,
        core_angle_deg=abs(core),
        core_handedness=core_hand,
        settings=st,
        grid=grid,
    )
