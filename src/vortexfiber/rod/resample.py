"""A fibre's state carried over to another mesh of the same fibre.

Nodes are placed by arc length: :func:`resample_state` interpolates along the old shape (exact
at shared nodes; for a mesh that keeps the old nodes, as the take-up's shortened fibre does),
:func:`smooth_resample_state` through a cubic spline of it with no new element stretched
(for a finer mesh: a coarse solution as the start of a fine solve,
without the stretch that chords of the old polyline would put into the new elements).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.interpolate import CubicSpline

from vortexfiber.errors import SolverError
from vortexfiber.rod.mesh import RodState, _node_tangents, strain_field
from vortexfiber.rod.rotations import (
    as_quaternions,
    quaternion_from_matrix,
    quaternions_to_matrices,
)

__all__ = [
    "place_chords",
    "place_unstretched",
    "resample_state",
    "slerp",
    "smooth_resample_state",
]


def place_chords(path: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Walk a dense polyline placing nodes whose chords have the given lengths."""
    nodes = [path[0]]
    j = 0
    for h in lengths:
        x0 = nodes[-1]
        while j < len(path) - 1 and np.linalg.norm(path[j + 1] - x0) < h:
            j += 1
        if j >= len(path) - 1:
            step = path[-1] - path[-2]
            nodes.append(x0 + h * step / np.linalg.norm(step))
            continue
        # the chord crosses the segment path[j] -> path[j + 1]: solve |a + t b - x0| = h
        a, b = path[j] - x0, path[j + 1] - path[j]
        qa, qb, qc = b @ b, 2 * a @ b, a @ a - h * h
        tt = (-qb + np.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa)
        nodes.append(path[j] + min(max(tt, 0.0), 1.0) * b)
    return np.array(nodes)


def place_unstretched(
    path: np.ndarray,
    lengths: np.ndarray,
    frames_of: Callable[[np.ndarray], np.ndarray],
    sweeps: int = 4,
) -> tuple[np.ndarray, np.ndarray]:
    """Nodes along a dense polyline, and their frames ``frames_of(nodes)`` (quaternions), such
    that no element is stretched as the rod element measures it.

    The two-node element measures its strain against the arc of constant strain through its
    nodes' frames, ``Gamma = J_l^{-1}(psi) R_a^T (x_b - x_a) / h - e_1``
    (:func:`vortexfiber.rod.element.element_strains`), so a chord of the reference length
    ``h`` on a curve is stretched: by ``theta^2 / 24`` for an arc turning by ``theta``. On an
    inextensible fibre, whose penalty stiffness grows as ``1 / h^2``, that made the paper-han
    preset's fine start (400 elements from the 100-element solution) 460 times the load out
    of balance next to the head, where the first elements are 8 um long. ``Gamma`` is linear
    in the chord for given frames, so each pass scales every chord by ``1 / (1 + Gamma_1)``;
    the frames follow the nodes, hence ``sweeps`` passes (on the default and paper-han fine starts
    the largest stretch falls from 6e-4 at the reference chords to 1e-14 after four)."""
    lengths = np.asarray(lengths, dtype=float)
    chords = lengths.copy()
    for sweep in range(sweeps + 1):
        x = place_chords(path, chords)
        q = frames_of(x)
        if sweep == sweeps:
            break
        stretch = strain_field(x, q, lengths)[0][:, 0]
        chords = chords / (1.0 + stretch)
    return x, q


def slerp(qa: np.ndarray, qb: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Rotations between ``qa`` and ``qb`` (m, 4) at fractions ``w`` (m,), on the geodesic."""
    ra, rb = quaternions_to_matrices(qa), quaternions_to_matrices(qb)
    rel = np.einsum("mji,mjk->mik", ra, rb)  # R_a^T R_b
    # rotation vector of rel (angle < pi between neighbouring nodes)
    c = np.clip(0.5 * (np.trace(rel, axis1=1, axis2=2) - 1.0), -1.0, 1.0)
    ang = np.arccos(c)
    axis = np.stack(
        [rel[:, 2, 1] - rel[:, 1, 2], rel[:, 0, 2] - rel[:, 2, 0], rel[:, 1, 0] - rel[:, 0, 1]],
        axis=1,
    )
    s = np.sin(ang)
    k = np.where(s > 1e-12, ang / np.maximum(2.0 * s, 1e-300), 0.5)[:, None] * axis
    theta = k * w[:, None]
    out = np.empty_like(ra)
    for i in range(len(w)):
        t = theta[i]
        a = float(np.linalg.norm(t))
        kx = np.array([[0.0, -t[2], t[1]], [t[2], 0.0, -t[0]], [-t[1], t[0], 0.0]])
        if a < 1e-12:
            rot = np.eye(3) + kx
        else:
            rot = np.eye(3) + np.sin(a) / a * kx + (1.0 - np.cos(a)) / a**2 * (kx @ kx)
        out[i] = ra[i] @ rot
    return as_quaternions(np.array([quaternion_from_matrix(m) for m in out]))


def resample_state(state: RodState, arc_old: np.ndarray, arc_new: np.ndarray) -> RodState:
    """The state at the (material) arc lengths ``arc_new`` from the head, interpolated along
    the old shape (positions linearly, frames on the geodesic between neighbouring nodes):
    exact at the nodes the two share."""
    if arc_new[-1] > arc_old[-1] * (1 + 1e-12):
        raise SolverError("resample_state: the new fibre is longer than the old one")
    x = np.column_stack([np.interp(arc_new, arc_old, state.positions[:, k]) for k in range(3)])
    j = np.clip(np.searchsorted(arc_old, arc_new, side="right") - 1, 0, len(arc_old) - 2)
    w = np.clip((arc_new - arc_old[j]) / (arc_old[j + 1] - arc_old[j]), 0.0, 1.0)
    q = slerp(state.quaternions[j], state.quaternions[j + 1], w)
    same = np.isclose(w, 0.0, rtol=0.0, atol=1e-12)
    q[same] = state.quaternions[j[same]]
    return RodState(x, q)


def smooth_resample_state(state: RodState, arc_old: np.ndarray, arc_new: np.ndarray) -> RodState:
    """The state on the mesh of node arc lengths ``arc_new`` (same head, same length or
    shorter): nodes on a cubic spline through the old nodes (by arc length) with no element
    stretched (:func:`place_unstretched`), frames interpolated on the geodesic
    (:func:`resample_state`) and then turned, each by its smallest rotation, so that their
    first director lies on the new centre line's tangent (no shear at the nodes).

    Measured as the start of the steady whirl's fine solve from the 100-element solution
    (2026-12-25; Newton iterations of the fine solve, chords at the reference length ->
    unstretched): paper-han 254 -> 192 (114 -> 64 in failed steps), on 150 / 200 / 800 elements
    281 / 196 / 309 -> 143 / 258 / 209; the default with the paper's assumption 3 (inextensible,
    torsion-free) 3203 (its fine solve failed and the fine mesh marched from the laid-back
    start) -> 357; the default 134 -> 138, on 150 / 200 / 800 elements 119 / 129 / 128 -> 129 /
    108 / 128; torsion-free alone 236 -> 577; 14.5 tex 132 -> 136; over these 13 cases 5770 ->
    3028 iterations, 975 -> 730 of them in failed steps. The equilibria are the same to the
    printed digits (wrap angles to 1e-4 deg, whirl rates to 7 digits). The laid-back start
    (:func:`vortexfiber.scenario_problem.laid_back_shape`) keeps its chords at the reference
    length: unstretched, the default's march took 1919 instead of 1685 iterations."""
    if arc_new[-1] > arc_old[-1] * (1 + 1e-12):
        raise SolverError("smooth_resample_state: the new fibre is longer than the old one")
    spline = CubicSpline(arc_old, state.positions, axis=0)
    dense = spline(np.linspace(0.0, arc_old[-1], 40 * len(arc_new) + 400))
    frames = quaternions_to_matrices(resample_state(state, arc_old, arc_new).quaternions)

    def turned(x: np.ndarray) -> np.ndarray:
        t = _node_tangents(x)
        a = frames[:, :, 0]
        v = np.cross(a, t)
        c = np.sum(a * t, axis=1)
        vx = np.zeros((len(x), 3, 3))
        vx[:, 0, 1], vx[:, 0, 2], vx[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
        vx[:, 1, 0], vx[:, 2, 0], vx[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
        # Rodrigues' rotation taking a onto t: I + [v] + [v]^2 / (1 + a.t); a.t > -1 for
        # neighbouring meshes of one smooth shape
        turn = np.eye(3) + vx + np.einsum("nij,njk->nik", vx, vx) / (1.0 + c)[:, None, None]
        return as_quaternions(quaternion_from_matrix(turn @ frames))

    x, q = place_unstretched(dense, np.diff(arc_new), turned)
    return RodState(x, q)
