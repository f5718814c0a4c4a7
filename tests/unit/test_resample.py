"""A state carried to a finer mesh (smooth_resample_state) leaves no element stretched as the
two-node element measures it; chords at the reference length would stretch each element of
an arc turning by theta by theta^2 / 24."""

from __future__ import annotations

import numpy as np
import pytest

from vortexfiber.rod.element import element_strains
from vortexfiber.rod.mesh import RodState, frames_along
from vortexfiber.rod.resample import place_chords, smooth_resample_state


def _arc(radius: float, arc: np.ndarray) -> np.ndarray:
    phi = arc / radius
    return np.column_stack([radius * np.sin(phi), radius * (1 - np.cos(phi)), np.zeros_like(phi)])


def _stretches(state: RodState, arc: np.ndarray) -> np.ndarray:
    x, q, h = state.positions, state.quaternions, np.diff(arc)
    return np.array(
        [element_strains(x[i], x[i + 1], q[i], q[i + 1], h[i])[2][0] for i in range(len(h))]
    )


def test_a_resampled_arc_is_unstretched_and_its_chords_are_the_arcs() -> None:
    radius, length = 1e-3, 2e-3  # two radians of a 1 mm circle
    coarse = np.linspace(0.0, length, 21)
    x = _arc(radius, coarse)
    old = RodState(x, frames_along(x, np.array([0.0, 0.0, 1.0])))
    fine = length * np.linspace(0.0, 1.0, 61) ** 1.3  # graded, as the scenario meshes are
    new = smooth_resample_state(old, coarse, fine)
    assert np.max(np.abs(_stretches(new, fine))) < 1e-12
    # the chord of an arc of length h on the circle, 2 R sin(h / 2R), where both node tangents
    # are the bisectors of their chords (at the two ends the tangent is the chord itself, and
    # the tail's last chord runs past the spline's end, see below)
    h = np.diff(fine)
    chords = np.linalg.norm(np.diff(new.positions, axis=0), axis=1)
    exact = 2 * radius * np.sin(h / (2 * radius))
    np.testing.assert_allclose(chords[1:-2], exact[1:-2], rtol=1e-6)
    np.testing.assert_allclose(chords[0], exact[0], rtol=1e-4)
    # the nodes stay on the circle (to the spline's error) and the head is where it was; the
    # last chord, its tail frame on the chord itself, runs past the spline's end along the
    # last direction: off by a part of its sagitta
    centre = np.array([0.0, radius, 0.0])
    off = np.linalg.norm(new.positions - centre, axis=1) / radius - 1
    assert np.max(np.abs(off[:-1])) < 1e-5 and abs(off[-1]) < 2e-3
    np.testing.assert_array_equal(new.positions[0], x[0])
    # chords at the reference length instead (a uniform mesh, whose bisectors are the circle's
    # tangents): each element stretched by theta^2 / 24
    uniform = np.linspace(0.0, length, 41)
    hu = np.diff(uniform)
    xs = place_chords(_arc(radius, np.linspace(0.0, 1.05 * length, 20001)), hu)
    naive = RodState(xs, frames_along(xs, np.array([0.0, 0.0, 1.0])))
    inner = slice(1, -1)  # the end nodes' tangents are their chords, not the bisectors
    theta = hu / radius
    np.testing.assert_allclose(_stretches(naive, uniform)[inner], theta[inner] ** 2 / 24, rtol=1e-3)


def test_a_longer_target_mesh_is_refused() -> None:
    arc = np.linspace(0.0, 1e-3, 5)
    x = _arc(1e-3, arc)
    state = RodState(x, frames_along(x, np.array([0.0, 0.0, 1.0])))
    with pytest.raises(Exception, match="longer"):
        smooth_resample_state(state, arc, np.linspace(0.0, 1.1e-3, 9))
