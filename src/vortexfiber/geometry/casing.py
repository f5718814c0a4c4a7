"""The nozzle casing: the wall round the air, a surface of revolution with the air inside it.

The twisting chamber is a cylinder of radius ``R_c`` round the spindle tip; downstream the
casing follows the spindle's cone at the exhaust gap ``g`` (the annular exhaust passage), so
its radius is

    R_w(z) = R_c                         upstream of the tip (z <= 0),
    R_w(z) = max(R_c, r_s(z) + g)        along the spindle,

with ``r_s`` the spindle's outer profile (the CFD case, :mod:`vortexfiber.cfd.geometry`, builds
the same wall). Upstream of the first and downstream of the last profile point the wall runs on
as a cylinder. The solid is ``r > R_w(z)``; the air is ``r < R_w(z)``.

Signed distance: exact, by the meridian kernel of :mod:`vortexfiber.geometry.revolution`
applied to the chain of the wall's straight segments (run from downstream to upstream, so that
the solid lies on the left and the normal points to the axis) and their corners. The corners are
sharp; where ``R_w`` bends outwards (the casing leaving the chamber radius, a steeper cone) they
are convex corners of the solid, whose distance field is smooth in the air. A concave corner of
the solid (a profile that gets less steep downstream) has its medial axis, the bisector, in the
air: there the normal jumps, as at any sharp concave corner.
"""

from __future__ import annotations

import itertools

import numpy as np
import numpy.typing as npt

from vortexfiber.errors import InputError

from ._kernels import FloatArray, revolution_kernel
from .revolution import AXIS_FLOOR

__all__ = ["Casing", "casing_profile"]

#: How far (m) the end segments of the chain run on beyond the first and last profile point:
#: far enough that no fibre point is nearer the chain's ends than to the wall it sees.
_RUN_ON = 1.0


def casing_profile(spindle_profile: npt.ArrayLike, chamber_radius: float, gap: float) -> FloatArray:
    """(z, R_w) points (m) of the casing that follows ``spindle_profile`` ((z, r_s) points)
    at ``gap`` and is never narrower than ``chamber_radius``: the breakpoints of
    ``max(R_c, r_s + gap)`` (every profile point and every crossing of R_c, points inside
    a straight run dropped), the first at the tip (z = spindle_profile[0, 0])."""
    p = np.asarray(spindle_profile, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise InputError("spindle_profile must be (z, r) points in m, shape (m, 2), m >= 2")
    for name, v in (("chamber_radius", chamber_radius), ("gap", gap)):
        if not np.isfinite(v) or v <= 0:
            raise InputError(f"{name} must be > 0 (m); got {v!r}")
    target = chamber_radius - gap
    zs = list(p[:, 0])
    for (z0, r0), (z1, r1) in itertools.pairwise(p):
        if (r0 - target) * (r1 - target) < 0.0:
            zs.append(z0 + (target - r0) * (z1 - z0) / (r1 - r0))
    z = np.unique(np.array(zs))
    r = np.maximum(chamber_radius, np.interp(z, p[:, 0], p[:, 1]) + gap)
    # drop points inside straight runs (the chamber cylinder, one cone)
    keep = np.ones(z.size, dtype=bool)
    for i in range(1, z.size - 1):
        a = np.array([z[i] - z[i - 1], r[i] - r[i - 1]])
        b = np.array([z[i + 1] - z[i], r[i + 1] - r[i]])
        if abs(a[0] * b[1] - a[1] * b[0]) <= 1e-12 * np.hypot(*a) * np.hypot(*b):
            keep[i] = False
    return np.column_stack([z[keep], r[keep]])


class Casing:
    """The casing wall of radius ``R_w(z)`` (piecewise linear ``profile`` of (z, R_w) points),
    the air inside it; ``signed_distance`` as for the spindle (d > 0 in the air).

    ``fillet_radius`` (m, >= 0) rounds every corner of the wall with a tangent arc (as the
    spindle's corners are rounded), so that a fibre sliding along the wall at speed is turned
    over the arc's length rather than kicked at a sharp edge; a corner whose arc would not fit
    gets the largest radius that takes at most half of each adjacent segment.
    """

    def __init__(self, profile: npt.ArrayLike, fillet_radius: float = 0.0) -> None:
        t = np.asarray(profile, dtype=float)
        if t.ndim != 2 or t.shape[1] != 2 or t.shape[0] < 1:
            raise InputError("casing profile must be (z, r) points in m, shape (m, 2)")
        if not np.all(np.isfinite(t)) or np.any(t[:, 1] <= 0):
            raise InputError("casing profile must hold finite (z, r) points with r > 0 (m)")
        if np.any(np.diff(t[:, 0]) <= 0):
            raise InputError("casing profile z must increase strictly")
        if not np.isfinite(fillet_radius) or fillet_radius < 0:
            raise InputError(f"casing fillet_radius must be >= 0 (m); got {fillet_radius!r}")
        self._profile = t
        self._fillet = float(fillet_radius)
        # chain in (r, z) from downstream to upstream: the solid (r > R_w) on the left
        pts = np.vstack(
            [[t[-1, 1], t[-1, 0] + _RUN_ON], t[::-1, ::-1], [t[0, 1], t[0, 0] - _RUN_ON]]
        )
        self._args = _open_chain(pts, self._fillet)

    @property
    def profile(self) -> FloatArray:
        """The (z, R_w) points (m), before rounding."""
        return self._profile

    @property
    def fillet_radius(self) -> float:
        """The corner radius asked for (m)."""
        return self._fillet

    def radius(self, z: npt.ArrayLike) -> FloatArray:
        """R_w(z) (m) of the sharp-cornered profile, constant beyond its first and last point."""
        return np.interp(np.asarray(z, dtype=float), self._profile[:, 0], self._profile[:, 1])

    def signed_distance(self, points: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(d (n,), normal (n, 3), hessian (n, 3, 3)) for Cartesian points (n, 3) in m: d > 0
        inside the casing (in the air), the normal pointing into the air (towards the axis)."""
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3 or not np.all(np.isfinite(p)):
            raise InputError("points must be finite (x, y, z) values in m, shape (n, 3)")
        return revolution_kernel(np.ascontiguousarray(p), AXIS_FLOOR, *self._args)

    def __repr__(self) -> str:
        r0, z0 = self._profile[0, 1] * 1e3, self._profile[0, 0] * 1e3
        return f"Casing({self._profile.shape[0]} points, R_w {r0:.4g} mm at z = {z0:.4g} mm)"


def _open_chain(pts: FloatArray, radius: float) -> tuple[FloatArray, ...]:
    """Kernel arrays of an open polyline (r, z) with rounded inner corners: the construction
    of :class:`~vortexfiber.geometry.SolidOfRevolution` (solid on the left of travel, normal
    to the right, arc centre in the solid at a convex corner and in the air at a concave one),
    for a chain with two free ends."""
    vec = np.diff(pts, axis=0)
    length = np.hypot(vec[:, 0], vec[:, 1])
    e = vec / length[:, None]
    n = np.column_stack([e[:, 1], -e[:, 0]])
    m = len(e)  # segments; corners 1..m-1 between segment i-1 and i
    turn = np.zeros(m + 1)
    cross = e[:-1, 0] * e[1:, 1] - e[:-1, 1] * e[1:, 0]
    turn[1:m] = np.arctan2(cross, np.sum(e[:-1] * e[1:], axis=1))
    half = np.tan(0.5 * np.abs(turn))
    rho = np.zeros(m + 1)
    for i in range(1, m):
        if abs(turn[i]) > 1e-12 and radius > 0:
            rho[i] = min(radius, 0.5 * min(length[i - 1], length[i]) / half[i])
    tan_len = rho * half
    seg_a, seg_e, seg_n, seg_len = [], [], [], []
    arc_c, arc_r, arc_sig, arc_u0, arc_u1 = [], [], [], [], []
    vtx_p, vtx_n = [], []
    for i in range(m):
        a = pts[i] + tan_len[i] * e[i]
        b = pts[i + 1] - tan_len[i + 1] * e[i]
        seg_a.append(a)
        seg_e.append(e[i])
        seg_n.append(n[i])
        seg_len.append(float(np.dot(b - a, e[i])))
    for i in range(1, m):
        if rho[i] > 0:
            sgn = 1.0 if turn[i] > 0 else -1.0
            t1 = pts[i] - tan_len[i] * e[i - 1]
            t2 = pts[i] + tan_len[i] * e[i]
            c = t1 - sgn * rho[i] * n[i - 1]
            arc_c.append(c)
            arc_r.append(rho[i])
            arc_sig.append(sgn)
            arc_u0.append((t1 - c) / rho[i])
            arc_u1.append((t2 - c) / rho[i])
            vtx_p += [t1, t2]
            vtx_n += [n[i - 1], n[i]]
        elif abs(turn[i]) > 1e-12:
            bis = n[i - 1] + n[i]
            vtx_p.append(pts[i])
            vtx_n.append(bis / np.hypot(bis[0], bis[1]))

    def arr(x: list, cols: int = 2) -> FloatArray:
        return np.ascontiguousarray(np.array(x, dtype=np.float64).reshape(-1, cols))

    return (
        arr(seg_a),
        arr(seg_e),
        arr(seg_n),
        np.array(seg_len, dtype=np.float64),
        arr(arc_c),
        np.array(arc_r, dtype=np.float64),
        np.array(arc_sig, dtype=np.float64),
        arr(arc_u0),
        arr(arc_u1),
        arr(vtx_p),
        arr(vtx_n),
    )
