"""The rod: reference geometry, node frames, element data and lumped rigid-segment inertia.

The paper (sec. 2.1) divides the fibre into rigid micro-segments, each carrying a node at its
centroid with a body frame ``O'-uvw`` (u along the rod). Here node ``i`` carries a position and a
unit quaternion whose first director is the rod tangent; the micro-segment of node ``i`` spans
half of each adjacent element, and its mass and rotary inertia are lumped at the node (the
paper's eq. 1-2 mass matrix ``[m^b]``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vortexfiber.errors import InputError
from vortexfiber.rod.element import element_strains
from vortexfiber.rod.rotations import quaternion_from_matrix, quaternions_to_matrices
from vortexfiber.rod.section import Section

__all__ = ["Rod", "RodState", "arc_nodes", "frames_along", "strain_field"]


@dataclass(frozen=True)
class RodState:
    """Configuration of a rod: node positions (n, 3) in m and unit quaternions (n, 4)."""

    positions: np.ndarray
    quaternions: np.ndarray

    def copy(self) -> RodState:
        return RodState(self.positions.copy(), self.quaternions.copy())

    @property
    def rotations(self) -> np.ndarray:
        """Rotation matrices (n, 3, 3); columns are the directors d1 (axis), d2, d3."""
        return quaternions_to_matrices(self.quaternions)

    @property
    def tangents(self) -> np.ndarray:
        """Director d1 at each node (n, 3)."""
        return self.rotations[:, :, 0]


def _node_tangents(x: np.ndarray) -> np.ndarray:
    seg = np.diff(x, axis=0)
    seg /= np.linalg.norm(seg, axis=1, keepdims=True)
    t = np.empty_like(x)
    t[0] = seg[0]
    t[-1] = seg[-1]
    # the bisector of adjacent chords is the exact tangent for nodes on a circular arc
    mid = seg[:-1] + seg[1:]
    nrm = np.linalg.norm(mid, axis=1, keepdims=True)
    if np.any(nrm < 1e-12):
        i = int(np.argmin(nrm[:, 0])) + 1
        raise InputError(f"rod folds back on itself at node {i} (adjacent segments opposite)")
    t[1:-1] = mid / nrm
    return t


def _transport(t_prev: np.ndarray, t_new: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Parallel transport of ``v`` by the minimal rotation taking t_prev to t_new."""
    axis = np.cross(t_prev, t_new)
    s = np.linalg.norm(axis)
    c = float(np.dot(t_prev, t_new))
    if s < 1e-15:
        return v
    k = axis / s
    return v * c + np.cross(k, v) * s + k * np.dot(k, v) * (1 - c)


def frames_along(x: np.ndarray, normal: np.ndarray | None) -> np.ndarray:
    """Unit quaternions (n, 4) of node frames along a polyline: d1 on the tangent (bisector of
    the adjacent chords), d2 parallel-transported from ``normal`` at the first node."""
    t = _node_tangents(x)
    if normal is None:
        # any vector not parallel to the first tangent
        trial = np.eye(3)[int(np.argmin(np.abs(t[0])))]
        normal = trial
    n0 = np.asarray(normal, dtype=float)
    d2 = n0 - np.dot(n0, t[0]) * t[0]
    if float(np.linalg.norm(d2)) < 1e-9 * max(float(np.linalg.norm(n0)), 1e-300):
        raise InputError("Rod: 'normal' must not be parallel to the rod's first segment")
    d2 /= np.linalg.norm(d2)
    frames = np.empty((len(x), 3, 3))
    for i in range(len(x)):
        if i > 0:
            d2 = _transport(t[i - 1], t[i], d2)
            d2 -= np.dot(d2, t[i]) * t[i]
            d2 /= np.linalg.norm(d2)
        frames[i, :, 0] = t[i]
        frames[i, :, 1] = d2
        frames[i, :, 2] = np.cross(t[i], d2)
    return quaternion_from_matrix(frames)


@dataclass(frozen=True, eq=False)
class Rod:
    """An elastic thin rod discretised by nodes and two-node geometrically exact elements.

    Parameters
    ----------
    nodes : (n, 3) reference node positions in m, n >= 2, along any polyline (straight,
        an arc, a helix...). Node frames are built with d1 along the local tangent (bisector of
        the adjacent chords) and d2 parallel-transported from ``normal``.
    section : the cross-section (stiffness and inertia), see :class:`Section`.
    normal : (3,) direction of the section axis d2 at the first node (default: any vector
        perpendicular to the first chord).
    frames : optional (n, 4) reference quaternions overriding the automatic frames.

    The reference configuration is stress free: the reference strains of each element are
    subtracted in the energy.
    """

    nodes: np.ndarray
    section: Section
    normal: np.ndarray | None = None
    frames: np.ndarray | None = None
    # derived
    reference_quaternions: np.ndarray = field(init=False, repr=False)
    lengths: np.ndarray = field(init=False, repr=False)
    gamma0: np.ndarray = field(init=False, repr=False)
    kappa0: np.ndarray = field(init=False, repr=False)
    cg: np.ndarray = field(init=False, repr=False)
    ck: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        x = np.array(self.nodes, dtype=float)
        if x.ndim != 2 or x.shape[1] != 3 or x.shape[0] < 2:
            raise InputError(f"Rod: nodes must be an (n, 3) array with n >= 2, got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise InputError("Rod: node coordinates contain NaN or infinity")
        seg = np.linalg.norm(np.diff(x, axis=0), axis=1)
        scale = max(float(np.max(np.abs(x))), float(np.max(seg)))
        bad = np.flatnonzero(seg <= 1e-12 * scale)
        if bad.size:
            raise InputError(
                f"Rod: nodes {bad[0]} and {bad[0] + 1} coincide (element length 0); "
                "every element needs a positive length"
            )
        if not isinstance(self.section, Section):
            raise InputError("Rod: section must be a vortexfiber.Section")
        x.setflags(write=False)
        object.__setattr__(self, "nodes", x)
        if self.frames is not None:
            q = np.array(self.frames, dtype=float)
            if q.shape != (len(x), 4):
                raise InputError(f"Rod: frames must have shape ({len(x)}, 4), got {q.shape}")
            q /= np.linalg.norm(q, axis=1, keepdims=True)
        else:
            q = frames_along(x, self.normal)
        q.setflags(write=False)
        object.__setattr__(self, "reference_quaternions", q)
        ne = len(x) - 1
        h = np.empty(ne)
        g0 = np.empty((ne, 3))
        k0 = np.empty((ne, 3))
        for e in range(ne):
            # with h = 1 the strain routine returns J^{-1} c - e1; the element's own length is
            # the helicoid's arc length, the axial component of J^{-1} c
            _, _, g, _, _, _ = element_strains(x[e], x[e + 1], q[e], q[e + 1], 1.0)
            h[e] = g[0] + 1.0
            if h[e] <= 0:
                raise InputError(
                    f"Rod: element {e} points against its node frames (check 'frames')"
                )
            _, _, g0[e], k0[e], _, _ = element_strains(x[e], x[e + 1], q[e], q[e + 1], h[e])
        cg, ck = self.section.stiffness_arrays(h)
        for name, val in (("lengths", h), ("gamma0", g0), ("kappa0", k0), ("cg", cg), ("ck", ck)):
            val.setflags(write=False)
            object.__setattr__(self, name, val)

    # ------------------------------------------------------------------ properties
    @property
    def n_nodes(self) -> int:
        return int(self.nodes.shape[0])

    @property
    def n_elements(self) -> int:
        return self.n_nodes - 1

    @property
    def n_dofs(self) -> int:
        return 6 * self.n_nodes

    @property
    def length(self) -> float:
        """Total reference length (m)."""
        return float(self.lengths.sum())

    @property
    def element_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(lengths, gamma0, kappa0, cg, ck)``: what the element kernels take per element."""
        return self.lengths, self.gamma0, self.kappa0, self.cg, self.ck

    @property
    def arc_length(self) -> np.ndarray:
        """Reference arc-length coordinate of each node (n,), m."""
        return np.concatenate([[0.0], np.cumsum(self.lengths)])

    def reference_state(self) -> RodState:
        return RodState(np.array(self.nodes), np.array(self.reference_quaternions))

    def segment_lengths(self) -> np.ndarray:
        """Length of the rigid micro-segment of each node (n,): half of each adjacent element.

        Computed once (the rod's reference never changes); each call returns a fresh copy.
        """
        cached = self.__dict__.get("_segment_lengths")
        if cached is None:
            half = 0.5 * self.lengths
            cached = np.zeros(self.n_nodes)
            cached[:-1] += half
            cached[1:] += half
            object.__setattr__(self, "_segment_lengths", cached)
        return cached.copy()

    def lumped_inertia(self) -> tuple[np.ndarray, np.ndarray]:
        """Mass (n,) in kg and rotary inertia about the node (n, 3) in kg m^2 (material axes).

        Each micro-segment is a rigid cylinder of length l: rotary inertia per length times l,
        plus ``m l^2 / 12`` about the two section axes (paper eq. 1-2 mass terms). Computed
        once; each call returns fresh copies.
        """
        cached = self.__dict__.get("_lumped_inertia")
        if cached is None:
            mu, rot = self.section.inertia_per_length()
            seg = self.segment_lengths()
            mass = mu * seg
            inertia = seg[:, None] * rot[None, :]
            inertia[:, 1:] += (mass * seg**2 / 12.0)[:, None]
            cached = (mass, inertia)
            object.__setattr__(self, "_lumped_inertia", cached)
        return cached[0].copy(), cached[1].copy()

    def strains(self, state: RodState) -> tuple[np.ndarray, np.ndarray]:
        """Force strains Gamma (ne, 3) and curvatures kappa (ne, 3, 1/m) of a state."""
        return strain_field(state.positions, state.quaternions, self.lengths)

    def __repr__(self) -> str:
        return f"Rod(n_nodes={self.n_nodes}, length={self.length:.6g} m, section={self.section})"


def strain_field(
    x: np.ndarray, q: np.ndarray, lengths: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Force strains Gamma (ne, 3) and curvatures kappa (ne, 3, 1/m) of the elements between
    nodes ``x`` (n, 3) with frames ``q`` (n, 4), of reference lengths ``lengths`` (n - 1,)."""
    ne = len(lengths)
    g = np.empty((ne, 3))
    k = np.empty((ne, 3))
    for e in range(ne):
        _, _, g[e], k[e], _, _ = element_strains(x[e], x[e + 1], q[e], q[e + 1], lengths[e])
    return g, k


def arc_nodes(radius: float, angle: float, n_elements: int) -> np.ndarray:
    """Nodes (n, 3) on a circular arc of ``radius`` (m) and ``angle`` (rad) in the x-y plane,
    starting at the origin tangent to +x and curving towards +y."""
    if not radius > 0 or n_elements < 1:
        raise InputError("arc_nodes: radius must be > 0 and n_elements >= 1")
    s = np.linspace(0.0, angle, n_elements + 1)
    return np.column_stack([radius * np.sin(s), radius * (1 - np.cos(s)), np.zeros_like(s)])
