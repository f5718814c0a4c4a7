"""Time integration against closed-form references (docs/validation.md).

- cantilever natural frequencies (Euler-Bernoulli, clamped-free beta_n L, Blevins 2001 Table
  8-1) from the eigen-analysis of the linearised model (1e-3) and from time integration of the
  released mode shapes (0.5 %);
- energy and momentum of a free rod released from a bent shape;
- the measured order of every integrator against its declared order;
- a dynamic run started at a static equilibrium stays there.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from vortexfiber.problem import Model
from vortexfiber.rod.assembly import update_state
from vortexfiber.rod.mesh import Rod, RodState
from vortexfiber.rod.section import Section
from vortexfiber.solvers.dynamic import (
    INTEGRATORS,
    DynamicSettings,
    make_integrator,
    momenta,
    solve_dynamic,
)
from vortexfiber.solvers.modes import natural_modes
from vortexfiber.solvers.newton import NewtonSettings
from vortexfiber.solvers.static import solve_static

BETA_L = (1.87510407, 4.69409113, 7.85475744)
L = 0.038


def _rod(ne: int, slenderness: float) -> Rod:
    sec = Section.circular(E=10e9, G=3.8e9, density=1500.0, diameter=L / slenderness)
    x = np.zeros((ne + 1, 3))
    x[:, 0] = np.linspace(0.0, L, ne + 1)
    return Rod(x, sec)


def _omega_eb(rod: Rod, k: int) -> float:
    ei = rod.section.bending[0]
    mu = rod.section.mass_per_length
    return BETA_L[k] ** 2 * math.sqrt(ei / (mu * L**4))


def _displaced(state: RodState, d: np.ndarray) -> RodState:
    x = np.empty_like(state.positions)
    q = np.empty_like(state.quaternions)
    update_state(state.positions, state.quaternions, d.reshape(-1), 1.0, x, q)
    return RodState(x, q)


def test_cantilever_frequencies_from_eigen_analysis():
    rod = _rod(80, 3000.0)
    model = Model(rod).clamp(0)
    modes = natural_modes(model, count=6)
    # bending modes come in pairs (y and z); take one of each pair
    omega = modes.omega[::2][:3]
    for k in range(3):
        assert omega[k] == pytest.approx(_omega_eb(rod, k), rel=1e-3)


def _period(t: np.ndarray, y: np.ndarray) -> float:
    s = np.sign(y)
    i = np.flatnonzero(s[:-1] * s[1:] < 0)
    tc = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    return 2.0 * float(np.mean(np.diff(tc)))


@pytest.mark.parametrize("integrator", ["generalized-alpha", "energy-momentum"])
def test_cantilever_frequencies_from_time_integration(integrator):
    rod = _rod(40, 3000.0)
    model = Model(rod).clamp(0)
    modes = natural_modes(model, count=6)
    start = rod.reference_state()
    mass, _ = rod.lumped_inertia()
    for k in range(3):
        shape = modes.shapes[2 * k]
        w = modes.omega[2 * k]
        amp = 1e-4 * L / np.max(np.abs(shape[:, :3]))
        period = 2 * math.pi / w
        sol = solve_dynamic(
            model,
            _displaced(start, amp * shape),
            settings=DynamicSettings(
                t_end=2.6 * period,
                dt=period / 80,
                integrator=integrator,
                rho_inf=1.0,
                adaptive=False,
            ),
        )
        # modal coordinate: mass-weighted projection of the displacement on the shape
        disp = sol.positions - rod.nodes[None]
        y = np.einsum("sni,ni,n->s", disp, shape[:, :3], mass)
        measured = _period(sol.times, y)
        assert 2 * math.pi / measured == pytest.approx(_omega_eb(rod, k), rel=5e-3)


def _free_rod_release(integrator: str, rho_inf: float, periods: float, steps_per_period: int):
    """A free rod (L/d = 50) released from a bent shape, with a rigid drift and spin."""
    ne = 20
    rod = _rod(ne, 50.0)
    model = Model(rod)  # no constraints, no loads
    # shear-free arc of 1 rad in the xy plane: node frames tangent to the arc
    phi = np.linspace(0.0, 1.0, ne + 1)
    radius = L / 1.0
    x = np.column_stack([radius * np.sin(phi), radius * (1 - np.cos(phi)), 0 * phi])
    q = np.column_stack([np.cos(phi / 2), 0 * phi, 0 * phi, np.sin(phi / 2)])
    start = RodState(x, q)
    v = np.tile([0.01, -0.02, 0.005], (ne + 1, 1))
    spin = np.array([0.0, 0.0, 0.5])  # rad/s, a rigid spin about z
    v = v + np.cross(spin, x - x.mean(axis=0))
    w = np.tile(spin, (ne + 1, 1))
    w_free = 4.73004074**2 * math.sqrt(
        rod.section.bending[0] / (rod.section.mass_per_length * L**4)
    )
    period = 2 * math.pi / w_free
    sol = solve_dynamic(
        model,
        start,
        velocities=v,
        angular_velocities=w,
        settings=DynamicSettings(
            t_end=periods * period,
            dt=period / steps_per_period,
            integrator=integrator,
            rho_inf=rho_inf,
            adaptive=False,
        ),
    )
    return rod, sol, period


@pytest.mark.parametrize("integrator", ["midpoint", "energy-momentum", "generalized-alpha"])
def test_free_rod_momentum_is_conserved(integrator):
    rod, sol, _ = _free_rod_release(integrator, 0.8, 1.0, 40)
    mass, inertia = rod.lumped_inertia()
    p, ang = [], []
    for k in range(len(sol.times)):
        st = RodState(sol.positions[k], sol.quaternions[k])
        pk, lk = momenta(mass, inertia, st, sol.velocities[k], sol.angular_velocities[k])
        p.append(pk)
        ang.append(lk)
    p = np.array(p)
    ang = np.array(ang)
    # linear momentum: exact for all three (self-equilibrated internal forces, lumped mass)
    assert np.max(np.abs(p - p[0])) <= 1e-9 * np.max(np.abs(p[0]))
    if integrator != "generalized-alpha":
        # angular momentum: exact for the midpoint family (x_{n+1} x v_{n+1} - x_n x v_n
        # = x_m x dv)
        assert np.max(np.abs(ang - ang[0])) <= 1e-8 * np.max(np.abs(ang[0]))
    else:
        # generalised-alpha balances momentum at t_{n+1}, not over the step: small drift
        assert np.max(np.abs(ang - ang[0])) <= 1e-2 * np.max(np.abs(ang[0]))


def test_energy_momentum_scheme_conserves_energy():
    _, sol, _ = _free_rod_release("energy-momentum", 0.8, 3.0, 50)
    energy = sol.kinetic_energy + sol.strain_energy
    drift_per_period = abs(energy[-1] - energy[0]) / energy[0] / 3.0
    assert drift_per_period < 1e-6
    assert np.ptp(energy) / energy[0] < 1e-6


def test_generalized_alpha_dissipates_monotonically():
    """A free straight rod set bending by a smooth velocity field (Legendre P2 across it):
    with rho_inf < 1 the energy decays from half period to half period. (Step by step
    the physical energy of generalised-alpha wobbles by about 5e-5 of itself: the method
    dissipates its own algorithmic energy, not this one, monotonically.)"""
    rod = _rod(20, 50.0)
    model = Model(rod)
    s = rod.arc_length / L
    speed = 0.05
    v = np.zeros((rod.n_nodes, 3))
    v[:, 1] = speed * (3 * (2 * s - 1) ** 2 - 1) / 2
    w = np.zeros((rod.n_nodes, 3))
    w[:, 2] = 6 * speed * (2 * s - 1) / L  # d v_y / dx: no shear rate
    omega = 4.73004074**2 * math.sqrt(rod.section.bending[0] / (rod.section.mass_per_length * L**4))
    period = 2 * math.pi / omega
    energies = []
    for rho in (1.0, 0.5):
        sol = solve_dynamic(
            model,
            velocities=v,
            angular_velocities=w,
            settings=DynamicSettings(
                t_end=3 * period,
                dt=period / 40,
                integrator="generalized-alpha",
                rho_inf=rho,
                adaptive=False,
                output_interval=period / 2,
            ),
        )
        energies.append(sol.kinetic_energy + sol.strain_energy)
    conservative, damped = energies
    assert np.all(np.diff(damped) <= 1e-12 * damped[0])
    assert damped[-1] < 0.999 * damped[0]
    # rho_inf = 1 is the non-dissipative member: far less decay than with 0.5
    assert abs(conservative[-1] - conservative[0]) < 0.1 * (damped[0] - damped[-1])


def _order_problem(integrator: str, steps: int) -> np.ndarray:
    """First-mode coordinate of a cantilever thrown from straight in its first mode shape to a
    large (0.2 L) swing, a quarter period on. A smooth problem: stretching and shear stiffness
    are set to 400 EI/L^2 and the rotary inertia raised 1e4 times, so that every mode of the
    10 elements is resolved by the steps (with the fibre's true stiffness ratios the
    unresolved stretching modes leave an error floor near 1e-10 L that hides the order)."""
    base = _rod(10, 200.0)
    sec = base.section
    ei = sec.bending[0]
    assert sec.rotary_inertia is not None
    sec = replace(
        sec,
        EA=400 * ei / L**2,
        GA=400 * ei / L**2,
        rotary_inertia=tuple(1e4 * np.array(sec.rotary_inertia)),
    )
    rod = Rod(base.nodes, sec)
    model = Model(rod).clamp(0)
    shape = natural_modes(model, count=1).shapes[0]
    shape = shape / np.max(np.abs(shape[:, :3]))
    omega1 = _omega_eb(rod, 0)
    t_end = 0.25 * 2 * math.pi / omega1
    sol = solve_dynamic(
        model,
        velocities=0.2 * L * omega1 * shape[:, :3],
        angular_velocities=0.2 * L * omega1 * shape[:, 3:],
        settings=DynamicSettings(
            t_end=t_end,
            dt=t_end / steps,
            integrator=integrator,
            rho_inf=0.8,
            adaptive=False,
            newton=NewtonSettings(tolerance=1e-12, increment_tolerance=1e-15, max_iterations=30),
        ),
    )
    mass, _ = rod.lumped_inertia()
    return np.array([np.einsum("ni,ni,n->", sol.positions[-1] - rod.nodes, shape[:, :3], mass)])


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_measured_order_equals_declared_order(integrator):
    ref = _order_problem(integrator, 1280)
    steps = np.array([40, 80, 160, 320])
    err = [float(np.linalg.norm(_order_problem(integrator, int(n)) - ref)) for n in steps]
    slope = np.polyfit(np.log(1.0 / steps), np.log(err), 1)[0]
    # observed 2.26-2.29 for all three (pre-asymptotic excess over 2 on the coarsest steps)
    assert slope == pytest.approx(make_integrator(integrator).order, abs=0.35)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_run_started_at_equilibrium_stays_there(integrator):
    rod = _rod(20, 3000.0)
    model = Model(rod).clamp(0)
    ei = rod.section.bending[0]
    model.add_force(-1, [0.0, 3.0 * ei / L**2, 0.0])  # large deflection
    eq = solve_static(model)
    start = RodState(eq.positions[-1], eq.quaternions[-1])
    period = 2 * math.pi / _omega_eb(rod, 0)
    sol = solve_dynamic(
        model,
        start,
        settings=DynamicSettings(t_end=period, dt=period / 20, integrator=integrator),
    )
    # to the solvers' tolerances (the static solve leaves an imbalance of about 1e-9 of the
    # load; the deflection is 0.8 L): observed 1.6e-8 L at most
    assert np.max(np.abs(sol.positions - start.positions[None])) < 1e-7 * L
