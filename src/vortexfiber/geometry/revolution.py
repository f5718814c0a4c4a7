"""Solid surfaces of revolution about the z axis, with exact signed distance.

The solid is described by its meridian section in the (r, z) half plane (r >= 0, z downstream):
the region between the bore radius ``r_bore`` and a piecewise-linear outer profile ``r_out(z)``,
from the upstream tip face at ``z0`` to the downstream end face at ``z_end``. Before any rounding
the meridian is the closed polygon (listed counter-clockwise in (r, z), solid on the left)::

    A = (r_bore, z0) -> B = (r_out(z0), z0) -> profile points ... -> E = (r_out(z_end), z_end)
      -> F = (r_bore, z_end) -> back to A

``A -> B`` is the annular tip face, ``E -> F`` the downstream end face (a truncation of the model;
put ``z_end`` far from the fibres) and ``F -> A`` the bore wall. Every corner can be replaced by a
tangent circular arc (a fillet): the two tip corners A and B by the *tip edge radius* (so a tip
face of width ``2 * tip_edge_radius`` followed by an axial profile segment gives a semicircular
nose), the inner profile corners by ``fillet_radius`` and E, F by ``end_edge_radius``. The
meridian is then a closed chain of line segments and arcs.

Signed distance (exact)
-----------------------
For a point at cylindrical (r, theta, z) the nearest point of a solid of revolution lies in the
same meridian half plane (the squared distance ``r**2 + r'**2 - 2 r r' cos(dtheta) + dz**2`` is
least at dtheta = 0), so the 3D signed distance is the 2D signed distance of (r, z) to the
meridian chain: the least of the distances to every segment (where the foot of the perpendicular
falls inside it), every arc (where the ray from its centre falls inside its sector) and every
joint point (segment or arc ends and sharp corners). Signs come from the outward normal of the
nearest segment or arc, or, at a joint point, from the bisector of the two adjoining normals (the
2D form of the angle-weighted pseudo-normal of Baerentzen & Aanaes, IEEE TVCG 11, 2005).

Derivatives, with n2 = (n_r, n_z) the unit outward meridian normal and e_r, e_theta, e_z the
cylindrical unit vectors at the point:

- gradient: ``grad d = n_r e_r + n_z e_z`` (unit, points from the solid into the air);
- hessian: ``H = H2_rr e_r e_r + H2_rz (e_r e_z + e_z e_r) + H2_zz e_z e_z + (n_r / r) e_t e_t``,
  the last term from the turning of e_r with theta (d e_r / d theta = e_theta). The meridian
  hessian ``H2`` is 0 next to a segment, ``sigma (I - u u) / |q - c|`` next to an arc of centre c
  (u the unit vector from c, sigma = +1 for a convex edge whose centre lies in the solid, -1 for
  a concave fillet whose centre lies in the air) and ``(I - n n) / d`` next to a sharp corner.

The field is smooth (and the hessian exact) everywhere except on the medial axis, where two parts
of the chain are equally near (a ridge inside the wall, the bisector in the air outside a sharp
concave corner, the z axis inside the bore). Fillets push that set a fillet radius away from the
surface, which is why penalty contact wants them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from vortexfiber.errors import InputError

from ._kernels import FloatArray, revolution_kernel

__all__ = ["SolidOfRevolution"]

# Turning angles below this (rad) count as a straight joint: no arc, no corner.
_STRAIGHT_TURN = 1e-12
# Chain pieces shorter than this fraction of the solid's size are dropped (fillets that meet).
_REL_LENGTH_TOL = 1e-12
# On the z axis the azimuthal curvature n_r / r of the distance is infinite (the axis is the
# medial axis of the bore); r is floored at this value (m) there so the hessian stays finite.
AXIS_FLOOR = 1e-12


def _as_float(name: str, value: object) -> float:
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number in m; got {value!r}") from None
    if not np.isfinite(out):
        raise InputError(f"{name} must be a finite number in m; got {value!r}")
    return out


def _positive(name: str, value: object) -> float:
    out = _as_float(name, value)
    if out <= 0.0:
        raise InputError(f"{name} must be > 0 (m); got {out!r}")
    return out


def _non_negative(name: str, value: object) -> float:
    out = _as_float(name, value)
    if out < 0.0:
        raise InputError(f"{name} must be >= 0 (m, 0 = sharp corner); got {out!r}")
    return out


def _mm(x: float) -> str:
    return f"{x * 1e3:.4g} mm"


class SolidOfRevolution:
    """Solid (hollow) body of revolution about the z axis with exact signed distance.

    Parameters
    ----------
    profile : array_like, shape (m, 2), m >= 2
        Outer profile table of (z, r) points in m, piecewise linear between them; z strictly
        increasing, every r > ``bore_radius``. ``profile[0, 0]`` is the upstream tip face,
        ``profile[-1, 0]`` the downstream end face.
    bore_radius : float
        Radius of the bore (m), > 0. Air fills r < bore_radius (hollow spindle).
    tip_edge_radius : float
        Radius (m, > 0) of the two rounded tip edges: the inner one joining the bore to the tip
        face and the outer one joining the tip face to the outer profile. The tip face
        (width ``profile[0, 1] - bore_radius``) must hold both roundings.
    fillet_radius : float or sequence of float, optional
        Fillet radius (m, >= 0, 0 = sharp) at the inner profile points ``profile[1:-1]``: one value
        for all, or one per point (m - 2 values). Default 0.
    end_edge_radius : float, optional
        Radius (m, >= 0) of the two edges of the downstream end face. Default 0 (sharp).

    Raises
    ------
    InputError
        For a malformed or non-increasing profile, r <= bore radius, non-positive radii, or
        roundings that do not fit on the segments they join.

    Notes
    -----
    See the module docstring for the construction and the distance formulas. All lengths in m.
    """

    def __init__(
        self,
        profile: npt.ArrayLike,
        bore_radius: float,
        tip_edge_radius: float,
        fillet_radius: float | Sequence[float] = 0.0,
        end_edge_radius: float = 0.0,
    ) -> None:
        try:
            table = np.array(profile, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError(
                "profile must be a table of (z, r) points in m, shape (m, 2)"
            ) from None
        if table.ndim != 2 or table.shape[1] != 2 or table.shape[0] < 2:
            raise InputError(
                f"profile must be a table of (z, r) points in m with shape (m, 2), m >= 2; "
                f"got shape {table.shape}"
            )
        if not np.all(np.isfinite(table)):
            raise InputError("profile must hold finite (z, r) values in m")
        rb = _positive("bore_radius", bore_radius)
        dz = np.diff(table[:, 0])
        if np.any(dz <= 0.0):
            i = int(np.argmax(dz <= 0.0))
            raise InputError(
                f"profile z must be strictly increasing; point {i + 1} (z = {table[i + 1, 0]!r} m) "
                f"does not follow point {i} (z = {table[i, 0]!r} m)"
            )
        if np.any(table[:, 1] <= rb):
            i = int(np.argmax(table[:, 1] <= rb))
            raise InputError(
                f"profile r must exceed bore_radius = {rb!r} m everywhere (the wall needs a "
                f"thickness); point {i} has r = {table[i, 1]!r} m"
            )
        rho_tip = _positive("tip_edge_radius", tip_edge_radius)
        m = table.shape[0]
        if np.ndim(fillet_radius) == 0:
            fil = [_non_negative("fillet_radius", fillet_radius)] * (m - 2)
        else:
            seq = list(fillet_radius)  # type: ignore[arg-type]
            if len(seq) != m - 2:
                raise InputError(
                    f"fillet_radius must be one number or one per inner profile point "
                    f"({m - 2} values); got {len(seq)}"
                )
            fil = [_non_negative(f"fillet_radius[{i}]", v) for i, v in enumerate(seq)]
        rho_end = _non_negative("end_edge_radius", end_edge_radius)

        table.setflags(write=False)
        self._profile = table
        self._bore_radius = rb
        self._tip_edge_radius = rho_tip
        self._fillet_radii = tuple(fil)
        self._end_edge_radius = rho_end
        self._build_chain()

    # ------------------------------------------------------------------ construction
    def _corner_name(self, i: int) -> str:
        m = self._profile.shape[0]
        if i in (0, 1):
            side = "inner" if i == 0 else "outer"
            return f"{side} tip edge (tip_edge_radius)"
        if i in (m, m + 1):
            side = "outer" if i == m else "inner"
            return f"{side} downstream end edge (end_edge_radius)"
        return f"profile point {i - 1} at z = {_mm(self._profile[i - 1, 0])} (fillet_radius)"

    def _edge_name(self, i: int) -> str:
        m = self._profile.shape[0]
        if i == 0:
            return "tip face (from the bore to profile[0])"
        if i == m:
            return "downstream end face"
        if i == m + 1:
            return "bore wall"
        return f"profile segment {i - 1}-{i}"

    def _build_chain(self) -> None:
        rb = self._bore_radius
        zr = self._profile
        m = zr.shape[0]
        z0, z1 = float(zr[0, 0]), float(zr[-1, 0])
        # Polygon in (r, z), counter-clockwise: solid on the left of every edge.
        poly = np.vstack([[rb, z0], zr[:, ::-1], [rb, z1]])
        radii = np.array(
            [self._tip_edge_radius] * 2 + list(self._fillet_radii) + [self._end_edge_radius] * 2
        )
        npts = poly.shape[0]
        vec = np.roll(poly, -1, axis=0) - poly  # edge i: poly[i] -> poly[i+1]
        length = np.hypot(vec[:, 0], vec[:, 1])
        e_out = vec / length[:, None]
        e_in = np.roll(e_out, 1, axis=0)
        # Outward normal = right-hand normal of the direction of travel (n = (e_z, -e_r)).
        n_out = np.column_stack([e_out[:, 1], -e_out[:, 0]])
        n_in = np.roll(n_out, 1, axis=0)
        cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
        dot = np.sum(e_in * e_out, axis=1)
        turn = np.arctan2(cross, dot)  # > 0: convex corner of the solid, < 0: concave
        rounded = (radii > 0.0) & (np.abs(turn) > _STRAIGHT_TURN)
        tangent = np.where(rounded, radii * np.tan(np.abs(turn) / 2.0), 0.0)
        scale = max(z1 - z0, float(np.max(zr[:, 1])))
        tol = _REL_LENGTH_TOL * scale
        for i in range(npts):
            j = (i + 1) % npts
            need = tangent[i] + tangent[j]
            if need > length[i] + tol:
                raise InputError(
                    f"the roundings do not fit on the {self._edge_name(i)} "
                    f"({_mm(length[i])} long): the {self._corner_name(i)} uses "
                    f"{_mm(tangent[i])} of it and the {self._corner_name(j)} uses "
                    f"{_mm(tangent[j])}; make those radii smaller"
                )

        seg_a: list[FloatArray] = []
        seg_b: list[FloatArray] = []
        seg_e: list[FloatArray] = []
        seg_n: list[FloatArray] = []
        arc_c: list[FloatArray] = []
        arc_r: list[float] = []
        arc_sig: list[float] = []
        arc_u0: list[FloatArray] = []
        arc_u1: list[FloatArray] = []
        vtx_p: list[FloatArray] = []
        vtx_n: list[FloatArray] = []
        # Outer chain (for outer_radius): pieces from the outer tip edge to the outer end edge,
        # stored as (kind, index) with kind 0 = segment, 1 = arc.
        outer: list[tuple[int, int]] = []
        # Ordered pieces for plotting: (kind, index).
        order: list[tuple[int, int]] = []
        for i in range(npts):
            on_outer = 1 <= i <= m
            if rounded[i]:
                sgn = 1.0 if turn[i] > 0.0 else -1.0
                t1 = poly[i] - tangent[i] * e_in[i]
                t2 = poly[i] + tangent[i] * e_out[i]
                # Centre on the left of travel (inside the solid) for a convex corner, on the
                # right (in the air) for a concave one.
                c = t1 - sgn * radii[i] * n_in[i]
                arc_c.append(c)
                arc_r.append(float(radii[i]))
                arc_sig.append(sgn)
                arc_u0.append((t1 - c) / radii[i])
                arc_u1.append((t2 - c) / radii[i])
                vtx_p += [t1, t2]
                vtx_n += [n_in[i], n_out[i]]
                order.append((1, len(arc_r) - 1))
                if on_outer:
                    outer.append((1, len(arc_r) - 1))
            else:
                vtx_p.append(poly[i].copy())
                bis = n_in[i] + n_out[i]
                vtx_n.append(bis / np.hypot(bis[0], bis[1]))
            j = (i + 1) % npts
            a = poly[i] + tangent[i] * e_out[i]
            b = poly[j] - tangent[j] * e_out[i]
            if length[i] - tangent[i] - tangent[j] > tol:
                seg_a.append(a)
                seg_b.append(b)
                seg_e.append(e_out[i])
                seg_n.append(n_out[i])
                order.append((0, len(seg_a) - 1))
                if 1 <= i < m:
                    outer.append((0, len(seg_a) - 1))

        def arr(x: list[FloatArray], cols: int = 2) -> FloatArray:
            return np.array(x, dtype=np.float64).reshape(-1, cols)

        self._seg_a = arr(seg_a)
        self._seg_b = arr(seg_b)
        self._seg_e = arr(seg_e)
        self._seg_n = arr(seg_n)
        self._seg_len = np.sum((self._seg_b - self._seg_a) * self._seg_e, axis=1)
        self._arc_c = arr(arc_c)
        self._arc_r = np.array(arc_r, dtype=np.float64)
        self._arc_sig = np.array(arc_sig, dtype=np.float64)
        self._arc_u0 = arr(arc_u0)
        self._arc_u1 = arr(arc_u1)
        self._vtx_p = arr(vtx_p)
        self._vtx_n = arr(vtx_n)
        self._order = order
        self._n_seg = self._seg_a.shape[0]
        self._n_arc = self._arc_r.shape[0]

        # Outer chain as z-intervals (z increases monotonically along it, see _outer_* use).
        kinds, zlo, zhi = [], [], []
        p_a, p_b, p_c, p_r, p_s = [], [], [], [], []
        for kind, k in outer:
            if kind == 0:
                a, b = self._seg_a[k], self._seg_b[k]
                kinds.append(0)
                zlo.append(a[1])
                zhi.append(b[1])
                p_a.append(a)
                p_b.append(b)
                p_c.append(np.zeros(2))
                p_r.append(0.0)
                p_s.append(0.0)
            else:
                c, rr = self._arc_c[k], self._arc_r[k]
                s0 = c + rr * self._arc_u0[k]
                s1 = c + rr * self._arc_u1[k]
                kinds.append(1)
                zlo.append(s0[1])
                zhi.append(s1[1])
                p_a.append(s0)
                p_b.append(s1)
                p_c.append(c)
                p_r.append(rr)
                # Convex arc: the surface lies at larger r than the centre; concave: smaller.
                p_s.append(self._arc_sig[k])
        self._out_kind = np.array(kinds)
        self._out_zhi = np.maximum.accumulate(np.array(zhi, dtype=np.float64))
        self._out_a = arr(p_a)
        self._out_b = arr(p_b)
        self._out_c = arr(p_c)
        self._out_r = np.array(p_r, dtype=np.float64)
        self._out_s = np.array(p_s, dtype=np.float64)

    # ------------------------------------------------------------------ properties
    @property
    def profile(self) -> FloatArray:
        """Outer profile table (m, 2) of (z, r) in m, as given (read-only, before rounding)."""
        return self._profile

    @property
    def bore_radius(self) -> float:
        """Bore radius (m)."""
        return self._bore_radius

    @property
    def tip_edge_radius(self) -> float:
        """Radius of the rounded tip edges (m)."""
        return self._tip_edge_radius

    @property
    def fillet_radii(self) -> tuple[float, ...]:
        """Fillet radius at each inner profile point (m), m - 2 values."""
        return self._fillet_radii

    @property
    def end_edge_radius(self) -> float:
        """Radius of the downstream end edges (m)."""
        return self._end_edge_radius

    @property
    def z_range(self) -> tuple[float, float]:
        """(z_tip, z_end) in m: the axial extent of the solid."""
        return float(self._profile[0, 0]), float(self._profile[-1, 0])

    @property
    def n_segments(self) -> int:
        """Number of line segments in the meridian chain."""
        return self._n_seg

    @property
    def n_arcs(self) -> int:
        """Number of circular arcs in the meridian chain."""
        return self._n_arc

    def __repr__(self) -> str:
        z0, z1 = self.z_range
        r = self._profile[:, 1]
        return (
            f"{type(self).__name__}(z = {z0 * 1e3:.4g} .. {z1 * 1e3:.4g} mm, "
            f"bore radius {_mm(self._bore_radius)}, outer profile r = {r.min() * 1e3:.4g} .. "
            f"{r.max() * 1e3:.4g} mm at {r.size} points, tip edge radius "
            f"{_mm(self._tip_edge_radius)}, meridian of {self._n_seg} segments and "
            f"{self._n_arc} arcs)"
        )

    # ------------------------------------------------------------------ queries
    def meridian_signed_distance(
        self, rz: npt.ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Signed distance to the meridian chain in the (r, z) half plane.

        Parameters
        ----------
        rz : array_like, shape (n, 2)
            Points (r, z) in m with r >= 0.

        Returns
        -------
        d : ndarray, shape (n,)
            Signed distance (m), > 0 in the air, < 0 in the solid.
        normal : ndarray, shape (n, 2)
            Unit gradient (dd/dr, dd/dz), pointing out of the solid.
        hessian : ndarray, shape (n, 2, 2)
            Second derivatives in (r, z) (1/m); without the azimuthal 1/r term of 3D.
        """
        q = np.asarray(rz, dtype=np.float64)
        if q.ndim != 2 or q.shape[1] != 2:
            raise InputError(f"rz must have shape (n, 2) of (r, z) in m; got shape {q.shape}")
        if not np.all(np.isfinite(q)) or np.any(q[:, 0] < 0.0):
            raise InputError("rz must hold finite (r, z) values in m with r >= 0")
        # One compiled kernel serves both queries: the point (r, 0, z) has e_r = e_x, so the
        # (x, z) block of its 3D derivatives is the meridian one.
        p = np.zeros((q.shape[0], 3))
        p[:, 0] = q[:, 0]
        p[:, 2] = q[:, 1]
        d, n3, h3 = revolution_kernel(p, AXIS_FLOOR, *self._kernel_args())
        return d, n3[:, ::2].copy(), h3[:, ::2, ::2].copy()

    def _kernel_args(self) -> tuple[FloatArray, ...]:
        return (
            self._seg_a,
            self._seg_e,
            self._seg_n,
            self._seg_len,
            self._arc_c,
            self._arc_r,
            self._arc_sig,
            self._arc_u0,
            self._arc_u1,
            self._vtx_p,
            self._vtx_n,
        )

    def _meridian_numpy(self, q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        n = q.shape[0]
        qr = q[:, 0:1]
        qz = q[:, 1:2]
        inf = np.inf
        # Segments: perpendicular distance where the foot falls on the segment.
        wr = qr - self._seg_a[:, 0]
        wz = qz - self._seg_a[:, 1]
        t = wr * self._seg_e[:, 0] + wz * self._seg_e[:, 1]
        s_seg = wr * self._seg_n[:, 0] + wz * self._seg_n[:, 1]
        a_seg = np.where((t >= 0.0) & (t <= self._seg_len), np.abs(s_seg), inf)
        # Arcs: radial distance where the ray from the centre falls in the arc's sector.
        wr = qr - self._arc_c[:, 0]
        wz = qz - self._arc_c[:, 1]
        rho = np.hypot(wr, wz)
        sig = self._arc_sig
        in0 = sig * (self._arc_u0[:, 0] * wz - self._arc_u0[:, 1] * wr) >= 0.0
        in1 = sig * (wr * self._arc_u1[:, 1] - wz * self._arc_u1[:, 0]) >= 0.0
        s_arc = sig * (rho - self._arc_r)
        a_arc = np.where(in0 & in1 & (rho > 0.0), np.abs(s_arc), inf)
        # Joint points and sharp corners, signed with the (pseudo-)normal.
        wr = qr - self._vtx_p[:, 0]
        wz = qz - self._vtx_p[:, 1]
        dv = np.hypot(wr, wz)
        s_vtx = np.where(wr * self._vtx_n[:, 0] + wz * self._vtx_n[:, 1] < 0.0, -dv, dv)

        dist = np.concatenate([a_seg, a_arc, dv], axis=1)
        signed = np.concatenate([s_seg, s_arc, s_vtx], axis=1)
        k = np.argmin(dist, axis=1)
        rows = np.arange(n)
        d = signed[rows, k]

        normal = np.empty((n, 2))
        hess = np.zeros((n, 2, 2))
        ns, na = self._n_seg, self._n_arc
        m_seg = k < ns
        normal[m_seg] = self._seg_n[k[m_seg]]

        m_arc = (k >= ns) & (k < ns + na)
        if np.any(m_arc):
            j = k[m_arc] - ns
            w = q[m_arc] - self._arc_c[j]
            r_w = np.hypot(w[:, 0], w[:, 1])
            u = w / r_w[:, None]
            sg = self._arc_sig[j]
            normal[m_arc] = sg[:, None] * u
            proj = np.eye(2) - u[:, :, None] * u[:, None, :]
            hess[m_arc] = (sg / r_w)[:, None, None] * proj

        m_vtx = k >= ns + na
        if np.any(m_vtx):
            j = k[m_vtx] - ns - na
            w = q[m_vtx] - self._vtx_p[j]
            dd = d[m_vtx]
            away = dd != 0.0
            nv = np.where(away[:, None], w / np.where(away, dd, 1.0)[:, None], self._vtx_n[j])
            normal[m_vtx] = nv
            proj = np.eye(2) - nv[:, :, None] * nv[:, None, :]
            hv = np.where(away, 1.0 / np.where(away, dd, 1.0), 0.0)
            hess[m_vtx] = hv[:, None, None] * proj
        return d, normal, hess

    def signed_distance(self, points: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Signed distance from points to the spindle surface, with gradient and hessian.

        Parameters
        ----------
        points : array_like, shape (n, 3)
            Cartesian points (x, y, z) in m.

        Returns
        -------
        d : ndarray, shape (n,)
            Signed distance (m): > 0 in the air, < 0 inside the solid.
        normal : ndarray, shape (n, 3)
            ``grad d``: unit vector pointing out of the solid (towards the air).
        hessian : ndarray, shape (n, 3, 3)
            Second derivative of d (1/m), symmetric, including the azimuthal curvature term
            ``(n_r / r) e_theta e_theta`` (see the module docstring). On the z axis, where d is
            not differentiable, e_r = e_x is taken and r is floored at ``AXIS_FLOOR``.

        Raises
        ------
        InputError
            If points is not a finite (n, 3) array.
        """
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            raise InputError(f"points must have shape (n, 3) of (x, y, z) in m; got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise InputError("points must be finite (x, y, z) values in m")
        return revolution_kernel(np.ascontiguousarray(p), AXIS_FLOOR, *self._kernel_args())

    def _signed_distance_numpy(self, p: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        # Pure numpy reference of signed_distance (the tests compare the compiled kernel to it).
        x, y, z = p[:, 0], p[:, 1], p[:, 2]
        r = np.hypot(x, y)
        on_axis = r <= 0.0
        r_safe = np.where(on_axis, 1.0, r)
        cx = np.where(on_axis, 1.0, x / r_safe)
        sx = np.where(on_axis, 0.0, y / r_safe)
        d, n2, h2 = self._meridian_numpy(np.column_stack([r, z]))
        nr, nz = n2[:, 0], n2[:, 1]
        normal = np.column_stack([nr * cx, nr * sx, nz])
        # Azimuthal curvature: d(e_r)/dtheta = e_theta, so grad(n_r e_r) gains (n_r/r) e_t e_t.
        kt = nr / np.maximum(r, AXIS_FLOOR)
        hrr, hrz, hzz = h2[:, 0, 0], h2[:, 0, 1], h2[:, 1, 1]
        hess = np.empty((p.shape[0], 3, 3))
        hess[:, 0, 0] = hrr * cx * cx + kt * sx * sx
        hess[:, 1, 1] = hrr * sx * sx + kt * cx * cx
        hess[:, 0, 1] = hess[:, 1, 0] = (hrr - kt) * cx * sx
        hess[:, 0, 2] = hess[:, 2, 0] = hrz * cx
        hess[:, 1, 2] = hess[:, 2, 1] = hrz * sx
        hess[:, 2, 2] = hzz
        return d, normal, hess

    def outer_radius(self, z: npt.ArrayLike) -> FloatArray:
        """Radius of the outer surface (largest r of the solid) at axial positions z.

        Parameters
        ----------
        z : array_like, any shape
            Axial positions (m).

        Returns
        -------
        ndarray, same shape as z
            Outer radius (m), including the rounded tip edge and the fillets; NaN outside
            ``z_range``. At the tip plane it is the r of the foremost point of the rounding.
        """
        zz = np.asarray(z, dtype=np.float64)
        flat = zz.ravel()
        z0, z1 = self.z_range
        k = np.clip(np.searchsorted(self._out_zhi, flat, side="left"), 0, self._out_zhi.size - 1)
        a, b = self._out_a[k], self._out_b[k]
        dzs = b[:, 1] - a[:, 1]
        frac = np.where(dzs > 0.0, (flat - a[:, 1]) / np.where(dzs > 0.0, dzs, 1.0), 0.0)
        r_seg = a[:, 0] + frac * (b[:, 0] - a[:, 0])
        c = self._out_c[k]
        rad2 = np.maximum(self._out_r[k] ** 2 - (flat - c[:, 1]) ** 2, 0.0)
        r_arc = c[:, 0] + self._out_s[k] * np.sqrt(rad2)
        out = np.where(self._out_kind[k] == 0, r_seg, r_arc)
        out = np.where((flat >= z0) & (flat <= z1), out, np.nan)
        return out.reshape(zz.shape)

    def profile_polyline(self, points_per_arc: int = 16) -> FloatArray:
        """Points of the rounded meridian section, for plotting.

        Parameters
        ----------
        points_per_arc : int, optional
            Points sampled along each arc (>= 2). Default 16.

        Returns
        -------
        ndarray, shape (k, 2)
            Closed polyline of (z, r) points in m (the first point repeated at the end),
            counter-clockwise in the (r, z) plane: tip face, outer surface, end face, bore.
        """
        if int(points_per_arc) != points_per_arc or points_per_arc < 2:
            raise InputError(f"points_per_arc must be an integer >= 2; got {points_per_arc!r}")
        npa = int(points_per_arc)
        pts: list[FloatArray] = []
        for kind, k in self._order:
            if kind == 0:
                pts.append(self._seg_a[k][None, :])
                pts.append(self._seg_b[k][None, :])
            else:
                u0, u1 = self._arc_u0[k], self._arc_u1[k]
                a0 = np.arctan2(u0[1], u0[0])
                sweep = np.arctan2(u0[0] * u1[1] - u0[1] * u1[0], float(np.dot(u0, u1)))
                ang = a0 + sweep * np.linspace(0.0, 1.0, npa)
                pts.append(
                    self._arc_c[k] + self._arc_r[k] * np.column_stack([np.cos(ang), np.sin(ang)])
                )
        rz = np.vstack(pts)
        keep = np.ones(rz.shape[0], dtype=bool)
        keep[1:] = np.any(np.abs(np.diff(rz, axis=0)) > 0.0, axis=1)
        rz = rz[keep]
        rz = np.vstack([rz, rz[:1]])
        return np.ascontiguousarray(rz[:, ::-1])
