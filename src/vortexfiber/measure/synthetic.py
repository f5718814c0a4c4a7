r"""Synthetic yarn micrographs with known wrapper angle, handedness and diameter.

:func:`render_yarn` draws what a microscope in reflected light shows of a vortex-spun yarn: a
cylinder of diameter ``D`` whose front surface carries core fibres at a small twist angle and,
over them, ribbons of wrapper fibres at the wrap angle ``alpha`` to the yarn axis, with the
chosen handedness; the cylinder is shaded, the light is uneven, hairy fibres stick out of the
edges, and the image is blurred and noisy. The yarn can lie at any angle in the image. Every
number that defines the image is a field of :class:`YarnSpec`, so the image is a test case with
a known answer (docs/measure.md, "Synthetic yarns").

Geometry (orthographic side view)
---------------------------------
Image coordinates: ``x`` to the right, ``y`` up (row index down), so an angle is counted
counter-clockwise on the screen. The yarn axis passes through the centre (plus ``offset_px``)
at ``axis_angle_deg`` to the x axis; ``s`` runs along the axis and ``t`` across it (the axis
turned by +90 deg). A point of the front surface at azimuth ``phi`` lies at ``t = R sin(phi)``;
unrolled, the surface has the coordinates ``(s, w = R phi)``, and a helical fibre at helix
angle ``alpha`` is a straight line of slope ``dw/ds = -tan(alpha)`` for a Z (right-handed)
helix and ``+tan(alpha)`` for an S (left-handed) helix. Projected, it appears at
``tan(beta) = tan(alpha) cos(phi) = tan(alpha) sqrt(1 - (t/R)^2)``.

Handedness: Z is the right-handed helix, the convention of :mod:`vortexfiber.analysis` (the
azimuth about the axis grows as one advances along it). Seen from the front with the yarn
vertical, Z fibres run like the middle stroke of the letter Z, from lower left to upper right;
S fibres like that of an S (ISO 2 / ASTM D123 twist direction). In the signed angle from the
axis to the fibre (counter-clockwise positive) Z is negative and S positive, whichever way the
yarn lies in the image.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from vortexfiber.errors import InputError

__all__ = ["YarnSpec", "hand_sign", "render_yarn"]

FloatArray = npt.NDArray[np.float64]
Handedness = Literal["S", "Z"]


def hand_sign(handedness: str) -> int:
    """+1 for S, -1 for Z: the sign of the fibre's angle to the axis (counter-clockwise)."""
    h = str(handedness).upper()
    if h not in ("S", "Z"):
        raise InputError(f"handedness must be 'S' or 'Z'; got {handedness!r}")
    return 1 if h == "S" else -1


@dataclass(frozen=True)
class YarnSpec:
    """Everything that defines a synthetic yarn image (lengths in pixels, angles in deg).

    Attributes
    ----------
    shape : (int, int)
        Image size (rows, columns). Default (600, 800).
    diameter_px : float
        Yarn diameter D. Default 300.
    axis_angle_deg : float
        Angle of the yarn axis to the image's x axis, counter-clockwise. Default 0 (horizontal).
    offset_px : float
        Shift of the axis from the image centre, along its normal. Default 0.
    wrap_angle_deg : float
        Helix angle of the wrapper fibres to the yarn axis, in (0, 90). Default 55.
    handedness : "S" or "Z"
        Of the wrapper helix. Default "Z".
    core_angle_deg : float
        Twist angle of the core fibres, in [0, 90). Default 4.
    core_handedness : "S" or "Z"
        Of the core fibres. Default "Z".
    fibre_width_px : float
        Width of one fibre. Default 6.
    wrapper_coverage : float
        Fraction of the surface under wrapper ribbons, in [0, 1]. Default 0.6.
    shading : float
        Strength k of the cylinder's shading, brightness ``1 - k + k cos(phi)``. Default 0.5.
    light_gradient : float
        Relative change of the illumination across the image (linear ramp). Default 0.3.
    background : float
        Grey level of the background, in [0, 1). Default 0.1.
    hairs : int
        Number of hairy fibres sticking out of the edges. Default 12.
    blur_px : float
        Standard deviation of the Gaussian blur (the optics' point spread). Default 1.5.
    noise : float
        Standard deviation of the additive Gaussian noise (grey levels 0-1). Default 0.05.
    seed : int
        Seed of the random fibre layout, hairs and noise. Default 0.
    """

    shape: tuple[int, int] = (600, 800)
    diameter_px: float = 300.0
    axis_angle_deg: float = 0.0
    offset_px: float = 0.0
    wrap_angle_deg: float = 55.0
    handedness: Handedness = "Z"
    core_angle_deg: float = 4.0
    core_handedness: Handedness = "Z"
    fibre_width_px: float = 6.0
    wrapper_coverage: float = 0.6
    shading: float = 0.5
    light_gradient: float = 0.3
    background: float = 0.1
    hairs: int = 12
    blur_px: float = 1.5
    noise: float = 0.05
    seed: int = 0

    def __post_init__(self) -> None:
        rows, cols = (int(v) for v in self.shape)
        if rows < 32 or cols < 32:
            raise InputError(f"shape must be at least (32, 32) pixels; got {self.shape!r}")
        object.__setattr__(self, "shape", (rows, cols))
        checks = (
            ("diameter_px", 4.0 <= self.diameter_px, "at least 4"),
            ("wrap_angle_deg", 0.0 < self.wrap_angle_deg < 90.0, "in (0, 90)"),
            ("core_angle_deg", 0.0 <= self.core_angle_deg < 90.0, "in [0, 90)"),
            ("fibre_width_px", 1.0 <= self.fibre_width_px, "at least 1"),
            ("wrapper_coverage", 0.0 <= self.wrapper_coverage <= 1.0, "in [0, 1]"),
            ("shading", 0.0 <= self.shading <= 1.0, "in [0, 1]"),
            ("light_gradient", 0.0 <= self.light_gradient < 2.0, "in [0, 2)"),
            ("background", 0.0 <= self.background < 1.0, "in [0, 1)"),
            ("hairs", self.hairs >= 0, ">= 0"),
            ("seed", self.seed >= 0, "an integer >= 0"),
            ("blur_px", self.blur_px >= 0.0, ">= 0"),
            ("noise", self.noise >= 0.0, ">= 0"),
        )
        for name, ok, allowed in checks:
            if not (ok and math.isfinite(float(getattr(self, name)))):
                raise InputError(f"YarnSpec.{name} must be {allowed}; got {getattr(self, name)!r}")
        hand_sign(self.handedness)
        hand_sign(self.core_handedness)

    @property
    def radius_px(self) -> float:
        """Yarn radius R = D / 2 (px)."""
        return 0.5 * self.diameter_px

    def with_(self, **changes: Any) -> YarnSpec:
        """A copy with some fields changed."""
        known = {f.name for f in fields(self)}
        bad = sorted(set(changes) - known)
        if bad:
            raise InputError(f"unknown YarnSpec field(s) {', '.join(bad)}")
        return replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly dictionary."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["shape"] = list(self.shape)
        return d


def _fibre_texture(
    q: FloatArray, width: float, rng: np.random.Generator, gap_level: float = 0.25
) -> FloatArray:
    """Parallel fibres across the coordinate q: bright cos^2 bumps of ``width`` with gaps."""
    lo, hi = float(q.min()) - 2 * width, float(q.max()) + 2 * width
    n = int((hi - lo) / (0.85 * width)) + 2
    centres = lo + np.cumsum(width * rng.uniform(0.85, 1.25, n))
    bright = rng.uniform(0.75, 1.0, n)
    k = np.clip(np.searchsorted(centres, q), 1, n - 1)
    left = (q - centres[k - 1]) < (centres[k] - q)
    idx = np.where(left, k - 1, k)
    d = np.abs(q - centres[idx])
    bump = np.where(d < 0.5 * width, np.cos(np.pi * d / width) ** 2, 0.0)
    return gap_level + (bright[idx] - gap_level) * bump


def _ribbons(q: FloatArray, width: float, coverage: float, rng: np.random.Generator) -> FloatArray:
    """1 under a wrapper ribbon (a band of 3 to 8 fibres along the helix), 0 in between."""
    if coverage >= 1.0:
        return np.ones_like(q)
    if coverage <= 0.0:
        return np.zeros_like(q)
    lo, hi = float(q.min()), float(q.max())
    on_mean = 5.5 * width
    off_mean = on_mean * (1.0 - coverage) / coverage
    edges = [lo - rng.uniform(0.0, on_mean + off_mean)]
    while edges[-1] < hi:
        edges.append(edges[-1] + on_mean * rng.uniform(0.6, 1.4))  # end of a ribbon
        edges.append(edges[-1] + off_mean * rng.uniform(0.6, 1.4))  # end of a gap
    e = np.asarray(edges)
    return (np.searchsorted(e, q, side="right") % 2 == 1).astype(np.float64)


def _hairs(spec: YarnSpec, rng: np.random.Generator, s_range: tuple[float, float]) -> FloatArray:
    """Hairy fibres: curved lines from the edges outwards, as an intensity image in [0, 1]."""
    rows, cols = spec.shape
    out = np.zeros((rows, cols))
    if spec.hairs == 0:
        return out
    th = math.radians(spec.axis_angle_deg)
    a = np.array([math.cos(th), math.sin(th)])
    nrm = np.array([-math.sin(th), math.cos(th)])
    cx, cy = 0.5 * (cols - 1), 0.5 * (rows - 1)
    centre = np.array([cx, cy]) + spec.offset_px * nrm
    r = spec.radius_px
    step = 0.5
    for _ in range(spec.hairs):
        side = rng.choice([-1.0, 1.0])
        s0 = rng.uniform(*s_range)
        gamma = math.radians(rng.uniform(15.0, 75.0)) * rng.choice([-1.0, 1.0])
        bend = rng.uniform(-0.6, 0.6)
        length = rng.uniform(0.3, 1.0) * r
        u = np.arange(0.0, length, step)
        ang = gamma + bend * u / length
        ds = np.cos(ang) * step
        dt = side * np.abs(np.sin(ang)) * step
        s = s0 + np.cumsum(ds)
        t = side * 0.95 * r + np.cumsum(dt)
        p = centre[None, :] + s[:, None] * a[None, :] + t[:, None] * nrm[None, :]
        col = np.rint(p[:, 0]).astype(int)
        row = np.rint(cy - (p[:, 1] - cy)).astype(int)
        ok = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        np.add.at(out, (row[ok], col[ok]), 1.0)
    sigma = 0.3 * spec.fibre_width_px
    out = ndimage.gaussian_filter(out, sigma)
    peak = (1.0 / step) / (math.sqrt(2.0 * math.pi) * sigma)
    return np.clip(out / peak, 0.0, 1.0)


def render_yarn(spec: YarnSpec | None = None, **changes: Any) -> FloatArray:
    """Render a synthetic yarn micrograph (module docstring).

    Parameters
    ----------
    spec : YarnSpec, optional
        The yarn and the imaging (default ``YarnSpec()``).
    **changes
        Fields of ``spec`` to change, e.g. ``wrap_angle_deg=40, handedness="S"``.

    Returns
    -------
    ndarray, shape (rows, cols)
        Grey levels in [0, 1] (float64); the bright yarn on a dark background.
    """
    sp = spec if spec is not None else YarnSpec()
    if changes:
        sp = sp.with_(**changes)
    rng = np.random.default_rng(sp.seed)
    rows, cols = sp.shape
    th = math.radians(sp.axis_angle_deg)
    cx, cy = 0.5 * (cols - 1), 0.5 * (rows - 1)
    x = np.arange(cols, dtype=np.float64)[None, :] - cx
    y = cy - np.arange(rows, dtype=np.float64)[:, None]
    s = x * math.cos(th) + y * math.sin(th)
    t = -x * math.sin(th) + y * math.cos(th) - sp.offset_px
    r = sp.radius_px
    on = np.abs(t) < r
    rel = np.clip(t / r, -1.0, 1.0)
    phi = np.arcsin(rel)
    w = r * phi
    cosphi = np.sqrt(1.0 - rel**2)

    def across(angle_deg: float, hand: str) -> FloatArray:
        al = math.radians(angle_deg) * hand_sign(hand)
        # the distance perpendicular to fibres of slope dw/ds = tan(al) on the unrolled surface
        return (w * math.cos(al) - s * math.sin(al))[on]

    q_core = across(sp.core_angle_deg, sp.core_handedness)
    q_wrap = across(sp.wrap_angle_deg, sp.handedness)
    core = _fibre_texture(q_core, sp.fibre_width_px, rng) * 0.85
    wrap = _fibre_texture(q_wrap, sp.fibre_width_px, rng)
    ribbon = _ribbons(q_wrap, sp.fibre_width_px, sp.wrapper_coverage, rng)
    surface = np.where(ribbon > 0.5, wrap, core)
    img = np.full((rows, cols), sp.background)
    img[on] = surface * (1.0 - sp.shading + sp.shading * cosphi[on])
    s_on = s[on]
    hair = _hairs(sp, rng, (float(s_on.min()), float(s_on.max())) if s_on.size else (0.0, 1.0))
    img = np.maximum(img, 0.7 * hair)
    psi = rng.uniform(0.0, 2.0 * math.pi)
    diag = math.hypot(rows, cols)
    light = 1.0 + sp.light_gradient * (x * math.cos(psi) + y * math.sin(psi)) / diag
    img = img * light
    if sp.blur_px > 0.0:
        img = ndimage.gaussian_filter(img, sp.blur_px)
    if sp.noise > 0.0:
        img = img + rng.normal(0.0, sp.noise, img.shape)
    return np.clip(img, 0.0, 1.0)
