"""PyElastica 1.0 peer for the cantilever release benchmark (dynamics, ``bench_dynamics.py``).

A cantilever clamped at s = 0 is released from rest in a given planar bent shape (the static
equilibrium under a tip load, computed by vortexfiber and handed over as the tangent angle
theta(s)) and moves freely, without load or damping, for ``t_end``. The tip position is
recorded at fixed sample times. This module sets PyElastica up as favourably as it allows:

* Rod. ``CosseratRod.straight_rod`` with the given E, G, density and diameter (PyElastica's own
  shear correction 27/28 and its physical rotary inertia rho I per element; nothing scaled
  away), built directly in the bent shape through its ``position`` and ``directors``
  arguments (rest state straight: zero rest curvature). No damping, no external force: the
  release. Units: PyElastica 1.0 refuses the fibre's SI values (``allocate`` asserts every
  bend-matrix entry (EI, EI, GJ) above ``Tolerance.atol()`` = 2.2e-12, and the fibre's
  GJ = 9e-13 N m^2 is below it), so the rod is built in the consistent scaled units of
  ``pyelastica_cantilever._model`` (L = 1, EI = 1, rho A = 1 at the same L/d and G/E; time
  unit sqrt(rho A L^4 / EI)). The dimensionless problem is identical, and results are
  converted back to metres and seconds.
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
  on the same scaled rod. The limit is the element rotation-against-shear mode,
  dt_crit ~ d / (2 sqrt(alpha_c G / rho)) (the bisection agrees to ~0.1 %), not the
  stretching wave h / sqrt(E / rho). The run itself confirms stability (the largest
  shear/stretch strain at the end is reported).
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

from peers.pyelastica_cantilever import _model, _warm_up, find_stable_dt


class _ReleaseSimulator(ea.BaseSystemCollection, ea.Constraints):
    pass


def time_scale(*, length: float, diameter: float, density: float, E: float) -> float:
    """sqrt(rho A L^4 / EI) in seconds: the time unit of the scaled model."""
    area = math.pi * diameter**2 / 4.0
    inertia = math.pi * diameter**4 / 64.0
    return math.sqrt(density * area * length**4 / (E * inertia))


def stable_dt(
    *, length: float, diameter: float, density: float, E: float, G: float, n_elements: int
) -> dict[str, float]:
    """Largest stable undamped PositionVerlet step of the half-cell-clamped rod.

    Returns
    -------
    dict
        In seconds: ``dt_crit`` (bisection), ``dt_shear_rotation`` (the formula
        d / (2 sqrt(alpha_c G / rho))), ``dt_stretch`` (h / sqrt(E / rho)) and ``time_scale``.
    """
    unit = time_scale(length=length, diameter=diameter, density=density, E=E)
    slenderness = length / diameter
    # the load only shapes the 4000-step test window; stability is the linearised limit
    scaled = find_stable_dt(n_elements, slenderness, 2.0, True, G / E)
    p = _model(n_elements, slenderness, True, G / E)
    return {
        "dt_crit": scaled * unit,
        "dt_shear_rotation": p["dt_shear_rotation"] * unit,
        "dt_stretch": p["dt_stretch"] * unit,
        "time_scale": unit,
    }


def bent_rod_state(
    s_nodes: np.ndarray, theta_nodes: np.ndarray, length: float, n_elements: int
) -> tuple[np.ndarray, np.ndarray]:
    """Node positions (3, n + 1) and directors (3, 3, n) of the half-cell rod in the x-y plane
    shape given by the tangent angle ``theta_nodes`` at arc lengths ``s_nodes`` (from the
    clamp, theta(0) = 0); in the units of ``length``."""
    h = length / (n_elements - 0.5)
    spline = CubicSpline(s_nodes, theta_nodes)
    theta = spline(h * np.arange(n_elements))  # element centres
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
    segment_rotary_inertia: bool = False,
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
    segment_rotary_inertia : bool
        Add rho A h^3 / 12 to every element's rotary inertia about its two bending axes: the
        rigid-segment inertia of vortexfiber's lumped nodes (``Rod.lumped_inertia``), about
        7000 times PyElastica's rho I h here. NOT the fair default (PyElastica builds the
        section's inertia and none of its examples change it); a model-difference check,
        which also lifts the shear-rotation step limit (pass ``dt``; the measured limit is
        for the default inertia).

    Returns
    -------
    dict
        times (k,) in s, tip (k, 3) in m, steps, dt, dt_crit, dt_shear_rotation, dt_stretch
        (s), wall_time_s, us_per_step, setup_time_s, dt_search_time_s, max_strain (largest
        |shear/stretch strain| at the end), finite.
    """
    _warm_up()
    unit = time_scale(length=length, diameter=diameter, density=density, E=E)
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
    p = _model(n_elements, length / diameter, True, G / E)  # scaled: L = 1, EI = 1, rho A = 1
    positions, directors = bent_rod_state(s_nodes / length, theta_nodes, 1.0, n_elements)
    rod = ea.CosseratRod.straight_rod(
        n_elements,
        positions[:, 0].copy(),
        np.array([1.0, 0.0, 0.0]),
        np.array([0.0, 1.0, 0.0]),
        n_elements * p["h"],
        p["radius"],
        p["rho"],
        youngs_modulus=p["E"],
        shear_modulus=p["G"],
        position=positions,
        directors=directors,
    )
    sim = _ReleaseSimulator()
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    sim.finalize()
    if segment_rotary_inertia:
        # in place: after finalize the rod's arrays are views into the memory block
        scale = 1.0 + p["area"] * p["h"] ** 2 / (12.0 * p["inertia"])
        for k in (0, 1):  # d1, d2: the bending axes (d3 is the tangent)
            rod.mass_second_moment_of_inertia[k, k, :] *= scale
            rod.inv_mass_second_moment_of_inertia[k, k, :] /= scale
    stepper = ea.PositionVerlet()
    dt_scaled = dt / unit
    setup_time = time.perf_counter() - t_setup

    tips = [rod.position_collection[:, -1].copy()]
    sim_time = 0.0
    t0 = time.perf_counter()
    for _ in range(n_samples):
        for _ in range(per_sample):
            sim_time = stepper.step(sim, sim_time, dt_scaled)
        tips.append(rod.position_collection[:, -1].copy())
    wall = time.perf_counter() - t0
    steps = n_samples * per_sample
    tip = length * np.array(tips)
    return {
        "times": sample_interval * np.arange(n_samples + 1),
        "tip": tip,
        "steps": steps,
        "dt": dt,
        "dt_crit": limits.get("dt_crit"),
        "dt_shear_rotation": limits.get("dt_shear_rotation"),
        "dt_stretch": limits.get("dt_stretch"),
        "dt_safety": dt_safety if limits else None,
        "time_scale": unit,
        "wall_time_s": wall,
        "us_per_step": 1e6 * wall / steps,
        "setup_time_s": setup_time,
        "dt_search_time_s": dt_search_time,
        "sim_time_s": float(sim_time) * unit,
        "max_strain": float(np.abs(rod.sigma).max()),
        "finite": bool(np.all(np.isfinite(tip))),
    }
