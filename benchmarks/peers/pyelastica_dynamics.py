"""PyElastica 1.0 peer for the cantilever release benchmark (dynamics, ``bench_dynamics.py``).

A cantilever clamped at s = 0 is released from rest in a given planar bent shape (the static
equilibrium under a tip load, computed by vortexfiber and handed over as the tangent angle
theta(s)) and moves freely, without load or damping, for ``t_end``. The tip position is
recorded at fixed sample times. This module sets PyElastica up as favourably as it allows:

* Rod. ``CosseratRod.straight_rod`` in SI units with the given E, G, density and diameter
  (PyElastica's own shear correction 27/28 and its physical rotary inertia rho I per element;
  nothing scaled), then its node positions and element directors are overwritten with the bent
  shape before the simulator is built. No damping, no external force: the release.
* Clamp. ``OneEndFixedBC`` on node 0 and element 0, with the rod starting half an element
  behind the clamp (node 0 at s = -h/2, h = L / (n - 1/2)), so the clamped element's centre is
  the clamp point and the free length is exactly L (the second-order ``half_cell_clamp`` of
  ``pyelastica_cantilever.py``; with node 0 at the clamp the free length would be L - h/2).
* Initial shape. Element j (centre at s_j = j h) gets the director of the tangent angle
  theta(s_j) (d3 = tangent, d1 = in-plane normal, d2 = e_z) and the nodes follow by chaining
  element chords of exactly the rest length h from node 0: zero stretch and shear strain,
  the curvature of the given shape. theta(s) is a cubic spline through the given nodal values
  (theta = 0 behind the clamp). The bent state is not PyElastica's own static equilibrium
  under the load (damped relaxation to it at fibre slenderness takes hours, see
  ``pyelastica_cantilever.py``), but the same initial condition as vortexfiber's, to O(h^2).
* Time step. ``dt = dt_safety * dt_crit``, then shortened so that a whole number of steps fits
  one sample interval (the samples are then exact step times). dt_crit comes from
  ``pyelastica_cantilever.find_stable_dt`` (bisection on blow-up of undamped PositionVerlet)
  on the same rod in its scaled units (L = 1, EI = 1, rho A = 1 at the same L/d, G/E and
  element count), converted by the time scale sqrt(rho A L^4 / EI): the problem is the same
  in dimensionless form, so its stability limit is the same in units of that time scale. The
  limit is the element rotation-against-shear mode, dt_crit ~ d / (2 sqrt(alpha_c G / rho)).
  The run itself confirms stability (the largest shear/stretch strain is reported).
* Timing. ``wall_time_s`` covers only the PositionVerlet loop (tip sampling included).
  Imports, the numba JIT warm-up (``pyelastica_cantilever._warm_up``), the dt search and
  building/finalizing the simulator are excluded and reported separately.
"""

from __future__ import annotations

import math
import time
from typing import Any

import elastica as ea
import numpy as np
from scipy.interpolate import CubicSpline

from peers.pyelastica_cantilever import _ALPHA_C, _model, _warm_up, find_stable_dt


class _ReleaseSimulator(ea.BaseSystemCollection, ea.Constraints):
    pass


def stable_dt(
    *, length: float, diameter: float, density: float, E: float, G: float, n_elements: int
) -> dict[str, float]:
    """Largest stable undamped PositionVerlet step of the half-cell-clamped rod (seconds).

    Returns
    -------
    dict
        ``dt_crit`` (bisection, physical seconds), ``dt_shear_rotation`` (the formula
        d / (2 sqrt(alpha_c G / rho))), ``dt_stretch`` (h / sqrt(E / rho)) and
        ``time_scale`` sqrt(rho A L^4 / EI).
    """
    area = math.pi * diameter**2 / 4.0
    inertia = math.pi * diameter**4 / 64.0
    time_scale = math.sqrt(density * area * length**4 / (E * inertia))
    slenderness = length / diameter
    scaled = find_stable_dt(n_elements, slenderness, 2.0, True, G / E)
    p = _model(n_elements, slenderness, True, G / E)
    return {
        "dt_crit": scaled * time_scale,
        "dt_shear_rotation": diameter / (2.0 * math.sqrt(_ALPHA_C * G / density)),
        "dt_stretch": p["dt_stretch"] * time_scale,
        "time_scale": time_scale,
    }


def bent_rod_state(
    s_nodes: np.ndarray, theta_nodes: np.ndarray, length: float, n_elements: int
) -> tuple[np.ndarray, np.ndarray]:
    """Node positions (3, n + 1) and directors (3, 3, n) of the half-cell rod in the x-y plane
    shape given by the tangent angle ``theta_nodes`` at arc lengths ``s_nodes`` (from the
    clamp, theta(0) = 0)."""
    h = length / (n_elements - 0.5)
    spline = CubicSpline(s_nodes, theta_nodes)
    s_centres = h * np.arange(n_elements)
    theta = spline(s_centres)
    theta[0] = 0.0  # the clamped element, centred on the clamp
    c, s = np.cos(theta), np.sin(theta)
    directors = np.zeros((3, 3, n_elements))
    directors[0, 0], directors[0, 1] = -s, c  # d1: in-plane normal
    directors[1, 2] = 1.0  # d2 = e_z
    directors[2, 0], directors[2, 1] = c, s  # d3: tangent
    positions = np.zeros((3, n_elements + 1))
    positions[0, 0] = -0.5 * h
    positions[0, 1:] = positions[0, 0] + h * np.cumsum(c)
    positions[1, 1:] = h * np.cumsum(s)
    return positions, directors


def solve_pyelastica_release(
    s_nodes: np.ndarray,
    theta_nodes: np.ndarray,
    *,
    length: float,
    diameter: float,
    density: float,
    E: float,
    G: float,
    n_elements: int = 50,
    t_end: float = 2e-3,
    sample_interval: float = 1e-4,
    dt: float | None = None,
    dt_safety: float = 0.95,
) -> dict[str, Any]:
    """Release the clamped rod from the bent shape and integrate it with PositionVerlet.

    Parameters
    ----------
    s_nodes, theta_nodes : arrays
        The initial shape: tangent angle (rad, about e_z) at arc lengths from the clamp (m).
    length, diameter, density, E, G : float
        Free length (m), diameter (m), density (kg/m^3), Young's and shear moduli (Pa).
    n_elements : int
        PyElastica elements (one of them centred on the clamp, see the module doc).
    t_end, sample_interval : float
        Simulated time and tip sampling interval, seconds.
    dt : float or None
        Explicit time step (s); None: ``dt_safety`` times the measured limit.
    dt_safety : float
        Fraction of the measured stability limit.

    Returns
    -------
    dict
        times (k,), tip (k, 3) in m, steps, dt, dt_crit, dt_shear_rotation, dt_stretch,
        wall_time_s, us_per_step, setup_time_s, dt_search_time_s, max_strain (largest
        |shear/stretch strain| at the end), finite.
    """
    _warm_up()
    t_search = time.perf_counter()
    limits: dict[str, float] = {}
    if dt is None:
        limits = stable_dt(
            length=length, diameter=diameter, density=density, E=E, G=G, n_elements=n_elements
        )
        dt = dt_safety * limits["dt_crit"]
    dt_search_time = time.perf_counter() - t_search
    per_sample = math.ceil(sample_interval / dt * (1.0 - 1e-12))
    dt = sample_interval / per_sample
    n_samples = round(t_end / sample_interval)

    t_setup = time.perf_counter()
    h = length / (n_elements - 0.5)
    rod = ea.CosseratRod.straight_rod(
        n_elements,
        np.array([-0.5 * h, 0.0, 0.0]),
        np.array([1.0, 0.0, 0.0]),
        np.array([0.0, 1.0, 0.0]),
        n_elements * h,
        0.5 * diameter,
        density,
        youngs_modulus=E,
        shear_modulus=G,
    )
    positions, directors = bent_rod_state(s_nodes, theta_nodes, length, n_elements)
    rod.position_collection[...] = positions
    rod.director_collection[...] = directors
    sim = _ReleaseSimulator()
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    sim.finalize()
    stepper = ea.PositionVerlet()
    setup_time = time.perf_counter() - t_setup

    tips = [rod.position_collection[:, -1].copy()]
    sim_time = 0.0
    t0 = time.perf_counter()
    for _ in range(n_samples):
        for _ in range(per_sample):
            sim_time = stepper.step(sim, sim_time, dt)
        tips.append(rod.position_collection[:, -1].copy())
    wall = time.perf_counter() - t0
    steps = n_samples * per_sample
    tip = np.array(tips)
    return {
        "times": sample_interval * np.arange(n_samples + 1),
        "tip": tip,
        "steps": steps,
        "dt": dt,
        "dt_crit": limits.get("dt_crit"),
        "dt_shear_rotation": limits.get("dt_shear_rotation"),
        "dt_stretch": limits.get("dt_stretch"),
        "dt_safety": dt_safety if limits else None,
        "wall_time_s": wall,
        "us_per_step": 1e6 * wall / steps,
        "setup_time_s": setup_time,
        "dt_search_time_s": dt_search_time,
        "sim_time_s": float(sim_time),
        "max_strain": float(np.abs(rod.sigma).max()),
        "finite": bool(np.all(np.isfinite(tip))),
    }
