"""PyElastica 1.0 peer for the Mattiasson cantilever benchmark (static large deflection).

A straight cantilever of length L, clamped at s = 0, carries a dead transverse tip force P with
P L^2 / EI = 10 (Mattiasson 1981, "Numerical results from large deflection beam and frame
problems analysed by means of elliptic integrals", Int. J. Numer. Meth. Eng. 17, 145-153).
Exact elastica tip values: v/L = 0.81061, u/L = 0.55500, rotation 1.43029 rad.

PyElastica has no static solver; its only route to a static state is damped dynamic
relaxation: explicit PositionVerlet steps with a linear damper until the motion dies out. This
module sets that up as favourably as PyElastica allows, so that the comparison with the
vortexfiber Newton solver is honest:

* Clamp. ``OneEndFixedBC`` fixes node 0 and the director of element 0. In the stiff-shear limit
  this imposes x(h/2) = h/2 e_x and theta(h/2) = 0, i.e. the discrete clamp sits at the centre
  of the clamped element, so a rod whose node 0 is *at* the clamp has an effective free length
  L - h/2: a first-order error, measured at 50 elements as 1.04e-2 in v/L and 0.99e-2 in u/L
  (1.3 % and 1.8 % relative), which matches the exact elastica of free length L - h/2 (1.02e-2,
  0.99e-2). With ``half_cell_clamp=True`` the rod starts half an element behind the clamp point
  (node 0 at x = -h/2, h = L / (n - 1/2)) so the clamped element's centre is at the clamp and the
  free length is exactly L; the fully relaxed v/L error is then 6.5e-4, 1.5e-4, 3.0e-5 at 25, 50,
  100 elements (second order). PyElastica's own cantilever examples
  (examples/CantileverDistributedLoad) place node 0 at the clamp, i.e. ``half_cell_clamp=False``.
* Material. Circular section of diameter d = L / slenderness, so EA L^2/EI = 16 slenderness^2
  (>= 1e6 for slenderness >= 250): inextensible and unshearable in the limit. Shear modulus
  G = E times ``shear_modulus_ratio`` (1 by default). Units are scaled so that L = 1 m,
  EI = 1 N m^2 and rho A = 1 kg/m; statics does not depend on the mass scale and the first
  linear cantilever frequency is then omega_1 = 1.8751^2 = 3.5160 rad/s in every case.
* Time step. ``dt = dt_safety * dt_crit`` with dt_crit found empirically by bisection
  (:func:`find_stable_dt`): the largest dt for which 4000 undamped PositionVerlet steps under the
  full tip load keep every shear/stretch strain below 1e-2 (the static strains are ~1e-5; an
  unstable step grows them by ~e^80 or more within the window once dt exceeds dt_crit by 1e-4).
  The limit is NOT the stretching-wave one (h / sqrt(E/rho)): it is the element
  rotation-against-shear mode, omega_max^2 = alpha_c G A / (rho I) with alpha_c = 27/28, which
  gives dt_crit ~ d / (2 sqrt(alpha_c G / rho)), 10x smaller than h/c at slenderness 250 and
  143x smaller at 3600. The bisection result agrees with that formula to ~1 %.
* Damping. ``AnalyticalLinearDamper`` with ``uniform_damping_constant = gamma`` (exact
  exponential decay of nodal velocities and element angular velocities, no extra time-step
  restriction). The default gamma was tuned by a small search for the fewest steps to
  convergence (see :data:`DEFAULT_DAMPING`); because the slow dynamics are the bending modes,
  the optimum in units of omega_1 does not depend on slenderness.
* Load. ``EndpointForces`` at the last node, applied in full from the first step (a ramp was
  slower in the search; ``ramp_time`` switches one on).
* Stopping. PositionVerlet steps in blocks of ``check_every``; between blocks the tip is compared
  with the reference and the kinetic energy KE is turned into a bound on the remaining motion,
  a_rem = sqrt(2 KE / k_tip) with the (softest, hence conservative) linear tip stiffness
  k_tip = 3 EI / L^3. Converged when max(|e_v|, |e_u|) + a_rem / L <= tol. A run whose discrete
  equilibrium lies outside the tolerance (no half-cell clamp) stops when a_rem / L <= tol / 10
  and the tip has moved less than tol / 10 over a quarter period of the first mode ("settled")
  and reports converged = False with its error.
* Timing. ``wall_time_s`` covers only the stepping loop, convergence checks included. Imports,
  numba JIT (a 20-step warm-up solve on a small rod with the same modules, run once per process
  before timing), the dt bisection and building/finalizing the simulator are excluded; the
  latter two are reported as ``dt_search_time_s`` and ``setup_time_s``.
"""

from __future__ import annotations

import functools
import math
import time
from typing import Any

import elastica as ea
import numpy as np
from elastica.version import VERSION as PYELASTICA_VERSION
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

#: Mattiasson (1981) tip values for P L^2 / EI = 10.
MATTIASSON_LOAD = 10.0
MATTIASSON_V_OVER_L = 0.81061
MATTIASSON_U_OVER_L = 0.55500
MATTIASSON_ROTATION = 1.43029

#: First linear cantilever frequency in the scaled units (L = 1, EI = 1, rho A = 1): 1.8751^2.
OMEGA_1 = 1.875104068711961**2

#: Tuned uniform damping constant gamma (1/s) as a multiple of omega_1. :func:`damping_search`
#: at L/d = 250, 50 elements, half-cell clamp, constant load, tol = 1e-3 gave steps (x1000)
#: 1.0: 2115, 1.5: 1460, 2.0: 1057, 2.5: 873, 3.0: 718, 3.25: 742, 3.5: 761, 3.6: 752,
#: 3.75: 636, 3.9: 720, 4.0: 778, 4.5: 998, 6.0: 1476 (a load ramp of 0.1 s / 0.3 s at 3.75
#: gave 662 / 717). Flat within ~20 % over 3-4 omega_1; 3.75 was the fewest.
DEFAULT_DAMPING_OVER_OMEGA1 = 3.75
DEFAULT_DAMPING = DEFAULT_DAMPING_OVER_OMEGA1 * OMEGA_1

#: PyElastica's shear correction factor (rod/factory_function.py, Kaneko 1975).
_ALPHA_C = 27.0 / 28.0

_L = 1.0
_EI = 1.0
_RHO_A = 1.0

_WARMED_UP = False


class _CantileverSimulator(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
    pass


def elastica_reference(load: float = MATTIASSON_LOAD) -> dict[str, float]:
    """Exact inextensible elastica tip values for a dead transverse tip force.

    Shooting on theta'' = -(P/EI) cos(theta), theta(0) = 0, theta'(L) = 0 (Mattiasson 1981
    evaluates the same problem with elliptic integrals).

    Parameters
    ----------
    load : float
        P L^2 / EI.

    Returns
    -------
    dict
        ``v_over_L``, ``u_over_L`` (axial shortening) and ``rotation`` (rad) at the tip.
    """

    def rhs(_s: float, y: np.ndarray) -> list[float]:
        theta, kappa, _x, _y = y
        return [kappa, -load * math.cos(theta), math.cos(theta), math.sin(theta)]

    def shoot(kappa0: float) -> np.ndarray:
        sol = solve_ivp(rhs, (0.0, 1.0), [0.0, kappa0, 0.0, 0.0], rtol=1e-12, atol=1e-13)
        return sol.y[:, -1]

    kappa0 = brentq(lambda k: shoot(k)[1], 0.0, load, xtol=1e-14)
    theta_l, _, x_l, y_l = shoot(kappa0)
    return {"v_over_L": float(y_l), "u_over_L": float(1.0 - x_l), "rotation": float(theta_l)}


def _reference(load: float) -> dict[str, float]:
    if load == MATTIASSON_LOAD:
        return {
            "v_over_L": MATTIASSON_V_OVER_L,
            "u_over_L": MATTIASSON_U_OVER_L,
            "rotation": MATTIASSON_ROTATION,
        }
    return elastica_reference(load)


def _model(
    n_elements: int, slenderness: float, half_cell_clamp: bool, shear_modulus_ratio: float
) -> dict[str, float]:
    """Scaled model parameters (SI, L = 1 m, EI = 1 N m^2, rho A = 1 kg/m)."""
    d = _L / slenderness
    radius = 0.5 * d
    area = math.pi * radius**2
    inertia = math.pi * radius**4 / 4.0
    youngs = _EI / inertia
    rho = _RHO_A / area
    shear = shear_modulus_ratio * youngs
    h = _L / (n_elements - 0.5) if half_cell_clamp else _L / n_elements
    return {
        "d": d,
        "radius": radius,
        "area": area,
        "inertia": inertia,
        "E": youngs,
        "G": shear,
        "rho": rho,
        "h": h,
        "x0": -0.5 * h if half_cell_clamp else 0.0,
        "EA_L2_over_EI": youngs * area * _L**2 / _EI,
        # Stretching-wave limit of a lumped-mass chain: dt < h / c.
        "dt_stretch": h / math.sqrt(youngs / rho),
        # Element rotation against shear: omega^2 = alpha_c G A / (rho I), dt < 2 / omega.
        "dt_shear_rotation": d / (2.0 * math.sqrt(_ALPHA_C * shear / rho)),
    }


def _build(
    n_elements: int,
    slenderness: float,
    load: float,
    half_cell_clamp: bool,
    shear_modulus_ratio: float,
    dt: float,
    damping: float | None,
    ramp_time: float,
    rotational_inertia_scale: float = 1.0,
) -> tuple[_CantileverSimulator, Any, dict[str, float]]:
    p = _model(n_elements, slenderness, half_cell_clamp, shear_modulus_ratio)
    sim = _CantileverSimulator()
    rod = ea.CosseratRod.straight_rod(
        n_elements,
        np.array([p["x0"], 0.0, 0.0]),
        np.array([1.0, 0.0, 0.0]),
        np.array([0.0, 1.0, 0.0]),
        n_elements * p["h"],
        p["radius"],
        p["rho"],
        youngs_modulus=p["E"],
        shear_modulus=p["G"],
    )
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    force = load * _EI / _L**2
    # ramp_time = 0: full load from the first force evaluation (at t = dt / 2).
    ramp = ramp_time if ramp_time > 0.0 else 0.5 * dt
    sim.add_forcing_to(rod).using(
        ea.EndpointForces, np.zeros(3), np.array([0.0, force, 0.0]), ramp_up_time=ramp
    )
    if damping is not None and damping > 0.0:
        sim.dampen(rod).using(
            ea.AnalyticalLinearDamper, uniform_damping_constant=damping, time_step=dt
        )
    sim.finalize()
    if rotational_inertia_scale != 1.0:
        # In place: after finalize the rod's arrays are views into the memory block.
        rod.mass_second_moment_of_inertia *= rotational_inertia_scale
        rod.inv_mass_second_moment_of_inertia /= rotational_inertia_scale
    return sim, rod, p


def _warm_up() -> None:
    """Load/compile every numba kernel the solve uses, on a small rod, once per process."""
    global _WARMED_UP
    if _WARMED_UP:
        return
    sim, rod, p = _build(6, 50.0, 1.0, True, 1.0, 1e-6, 1.0, 0.0)
    stepper = ea.PositionVerlet()
    t = 0.0
    for _ in range(20):
        t = stepper.step(sim, t, 1e-7)
    _state(rod, p, 1.0)
    _WARMED_UP = True


def _state(rod: Any, p: dict[str, float], load: float) -> tuple[float, float, float, float]:
    """Tip v/L, u/L, rotation (rad) and remaining-motion bound a_rem / L from kinetic energy."""
    tip = rod.position_collection[:, -1]
    v = tip[1] / _L
    u = (_L - tip[0]) / _L
    d3 = rod.director_collection[2, :, -1]
    # Last element's tangent at s = L - h/2; theta'(L) = 0, so the error is O(h^2).
    rotation = math.atan2(d3[1], d3[0])
    kinetic = rod.compute_translational_energy() + rod.compute_rotational_energy()
    k_tip = 3.0 * _EI / _L**3
    a_rem = math.sqrt(max(2.0 * float(kinetic), 0.0) / k_tip) / _L
    return float(v), float(u), float(rotation), a_rem


@functools.lru_cache(maxsize=64)
def find_stable_dt(
    n_elements: int = 50,
    slenderness: float = 250.0,
    load: float = MATTIASSON_LOAD,
    half_cell_clamp: bool = True,
    shear_modulus_ratio: float = 1.0,
    rotational_inertia_scale: float = 1.0,
    window: int = 4000,
    rel_tol: float = 1e-3,
) -> float:
    """Largest stable PositionVerlet step, by bisection on blow-up.

    A trial dt is stable when ``window`` undamped steps from the straight rod under the full tip
    load keep every shear/stretch strain |sigma| below 1e-2 (static strains are ~1e-5).

    Returns
    -------
    float
        The stable end of the final bracket (relative width ``rel_tol``), seconds.
    """
    _warm_up()
    p = _model(n_elements, slenderness, half_cell_clamp, shear_modulus_ratio)
    estimate = min(p["dt_stretch"], p["dt_shear_rotation"] * math.sqrt(rotational_inertia_scale))

    def stable(dt: float) -> bool:
        sim, rod, _ = _build(
            n_elements,
            slenderness,
            load,
            half_cell_clamp,
            shear_modulus_ratio,
            dt,
            None,
            0.0,
            rotational_inertia_scale,
        )
        stepper = ea.PositionVerlet()
        t = 0.0
        for i in range(window):
            t = stepper.step(sim, t, dt)
            if i % 50 == 49 and not np.abs(rod.sigma).max() < 1e-2:
                return False
        return bool(np.abs(rod.sigma).max() < 1e-2)

    lo, hi = 0.5 * estimate, 1.5 * estimate
    while not stable(lo):
        lo, hi = 0.5 * lo, lo
    while stable(hi):
        lo, hi = hi, 2.0 * hi
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        if stable(mid):
            lo = mid
        else:
            hi = mid
    return lo


def solve_pyelastica_cantilever(
    n_elements: int = 50,
    slenderness: float = 250.0,
    load: float = MATTIASSON_LOAD,
    tol: float = 1e-3,
    half_cell_clamp: bool = True,
    damping: float | None = None,
    dt_safety: float = 0.95,
    max_steps: int = 2_000_000,
    verbose: bool = False,
    *,
    max_wall_s: float = 120.0,
    dt: float | None = None,
    ramp_time: float = 0.0,
    shear_modulus_ratio: float = 1.0,
    rotational_inertia_scale: float = 1.0,
    check_every: int = 200,
    record_history: bool = False,
    extra_steps: int = 0,
) -> dict[str, Any]:
    """Solve the cantilever statics with PyElastica by damped dynamic relaxation.

    Parameters
    ----------
    n_elements : int
        Number of Cosserat elements between the clamp and the tip.
    slenderness : float
        L / d of the circular section; EA L^2 / EI = 16 slenderness^2.
    load : float
        P L^2 / EI. The reference is Mattiasson's for 10, the shooting solution otherwise.
    tol : float
        Convergence tolerance on |tip - reference| / L in v and u (motion bound included).
    half_cell_clamp : bool
        Start the rod half an element behind the clamp (second-order clamp, see module doc).
    damping : float or None
        ``uniform_damping_constant`` gamma of ``AnalyticalLinearDamper`` in 1/s (scaled units,
        omega_1 = 3.516 rad/s). None: :data:`DEFAULT_DAMPING`.
    dt_safety : float
        dt = dt_safety * :func:`find_stable_dt` (ignored when ``dt`` is given).
    max_steps : int
        Step cap.
    verbose : bool
        Print progress at every 100th check.
    max_wall_s : float
        Wall-time cap of the stepping loop, seconds.
    dt : float or None
        Explicit time step in seconds, overriding the bisection.
    ramp_time : float
        Linear load ramp duration in seconds; 0 applies the full load at once.
    shear_modulus_ratio : float
        G / E.
    rotational_inertia_scale : float
        Multiplies every element's mass second moment of inertia (statics is unchanged; the
        shear-rotation mode slows down and dt_crit grows ~ sqrt(scale) up to ~0.7 h/c).
        NOT part of the fair default: PyElastica's API builds physical inertia and none of its
        examples scale it. 1 (default) keeps PyElastica's inertia.
    check_every : int
        Steps per block between convergence checks.
    record_history : bool
        Return (time, v/L, u/L) at every check as ``history`` (3, n_checks).
    extra_steps : int
        After stopping, keep stepping this many steps and report the worst tip error seen
        (``max_error_after``), to confirm that a converged run stays within ``tol``.

    Returns
    -------
    dict
        wall_time_s, steps, dt, tip_v_over_L, tip_u_over_L, tip_rotation, error_v, error_u,
        error_rotation, converged, settled, blew_up, a_rem_over_L, sim_time_s, damping,
        dt_crit, dt_stretch, dt_shear_rotation, dt_search_time_s, setup_time_s,
        us_per_step, plus the inputs; history and max_error_after when requested.
    """
    _warm_up()
    ref = _reference(load)
    gamma = DEFAULT_DAMPING if damping is None else float(damping)

    t_search = time.perf_counter()
    dt_crit = None
    if dt is None:
        dt_crit = find_stable_dt(
            n_elements,
            slenderness,
            load,
            half_cell_clamp,
            shear_modulus_ratio,
            rotational_inertia_scale,
        )
        dt = dt_safety * dt_crit
    dt_search_time = time.perf_counter() - t_search

    t_setup = time.perf_counter()
    sim, rod, p = _build(
        n_elements,
        slenderness,
        load,
        half_cell_clamp,
        shear_modulus_ratio,
        dt,
        gamma,
        ramp_time,
        rotational_inertia_scale,
    )
    stepper = ea.PositionVerlet()
    setup_time = time.perf_counter() - t_setup

    history: list[tuple[float, float, float]] = []
    sim_time = 0.0
    steps = 0
    converged = settled = blew_up = False
    v = u = rotation = a_rem = float("nan")
    n_checks = 0
    # Settling needs a_rem <= tol/10 with the tip still (drift <= tol/10) for a quarter period of
    # the first mode: KE alone vanishes at every turning point of an oscillation.
    settle_window = 0.5 * math.pi / OMEGA_1
    settle_from: tuple[float, float, float] | None = None

    t0 = time.perf_counter()
    while True:
        for _ in range(check_every):
            sim_time = stepper.step(sim, sim_time, dt)
        steps += check_every
        n_checks += 1
        v, u, rotation, a_rem = _state(rod, p, load)
        if record_history:
            history.append((float(sim_time), v, u))
        if not (math.isfinite(v) and math.isfinite(u) and math.isfinite(a_rem)) or a_rem > 1e3:
            blew_up = True
            break
        err = max(abs(v - ref["v_over_L"]), abs(u - ref["u_over_L"]))
        loaded = sim_time >= ramp_time
        if loaded and err + a_rem <= tol:
            converged = settled = True
            break
        if loaded and a_rem <= 0.1 * tol:
            if settle_from is None or max(abs(v - settle_from[1]), abs(u - settle_from[2])) > (
                0.1 * tol
            ):
                settle_from = (float(sim_time), v, u)
            elif sim_time - settle_from[0] >= settle_window:
                # Discrete equilibrium reached but outside tol (e.g. no half-cell clamp).
                settled = True
                break
        else:
            settle_from = None
        elapsed = time.perf_counter() - t0
        if steps >= max_steps or elapsed >= max_wall_s:
            break
        if verbose and n_checks % 100 == 0:
            print(
                f"  step {steps:>10d}  t={sim_time:.4g}s  v/L={v:.6f}  u/L={u:.6f}  "
                f"err={err:.3e}  a_rem/L={a_rem:.3e}  wall={elapsed:.1f}s",
                flush=True,
            )
    wall = time.perf_counter() - t0

    result: dict[str, Any] = {
        "n_elements": n_elements,
        "slenderness": slenderness,
        "load": load,
        "tol": tol,
        "half_cell_clamp": half_cell_clamp,
        "shear_modulus_ratio": shear_modulus_ratio,
        "rotational_inertia_scale": rotational_inertia_scale,
        "EA_L2_over_EI": p["EA_L2_over_EI"],
        "damping": gamma,
        "damping_over_omega1": gamma / OMEGA_1,
        "ramp_time": ramp_time,
        "dt": float(dt),
        "dt_crit": dt_crit,
        "dt_safety": dt_safety if dt_crit is not None else None,
        "dt_stretch": p["dt_stretch"],
        "dt_shear_rotation": p["dt_shear_rotation"],
        "dt_search_time_s": dt_search_time,
        "setup_time_s": setup_time,
        "wall_time_s": wall,
        "steps": steps,
        "us_per_step": 1e6 * wall / max(steps, 1),
        "sim_time_s": float(sim_time),
        "tip_v_over_L": v,
        "tip_u_over_L": u,
        "tip_rotation": rotation,
        "error_v": abs(v - ref["v_over_L"]),
        "error_u": abs(u - ref["u_over_L"]),
        "error_rotation": abs(rotation - ref["rotation"]),
        "a_rem_over_L": a_rem,
        "converged": converged,
        "settled": settled,
        "blew_up": blew_up,
    }
    if record_history:
        result["history"] = np.array(history).T
    if extra_steps > 0 and not blew_up:
        worst = 0.0
        for i in range(extra_steps):
            sim_time = stepper.step(sim, sim_time, dt)
            if i % check_every == check_every - 1:
                v2, u2, _, _ = _state(rod, p, load)
                worst = max(worst, abs(v2 - ref["v_over_L"]), abs(u2 - ref["u_over_L"]))
        result["max_error_after"] = worst
    return result


def projected_steps(capped: dict[str, Any], reference: dict[str, Any]) -> float:
    """Steps a capped run would need, from a converged run of the same physical problem.

    The slow dynamics (bending modes, damping gamma) are the same in physical time at every
    slenderness in the scaled units, so the converged run's simulated time divided by the
    capped run's dt is the projection. Check it with ``record_history`` (the capped run's tip
    trajectory must lie on the converged run's).
    """
    return reference["sim_time_s"] / capped["dt"]


def damping_search(
    factors: tuple[float, ...] = (
        1.0,
        1.5,
        2.0,
        2.5,
        3.0,
        3.25,
        3.5,
        3.6,
        3.75,
        3.9,
        4.0,
        4.5,
        6.0,
    ),
    **kwargs: Any,
) -> list[dict[str, Any]]:
    """Steps to convergence for gamma = factor * omega_1 (other arguments as the solver)."""
    return [solve_pyelastica_cantilever(damping=f * OMEGA_1, **kwargs) for f in factors]


def _row(label: str, r: dict[str, Any], projection: float | None = None) -> str:
    steps = f"{r['steps']:,}"
    if projection is not None:
        steps += f" (proj. {projection:.3g})"
    status = "yes" if r["converged"] else ("settled" if r["settled"] else "capped")
    return (
        f"{label:<34s} {steps:>25s} {r['dt']:>10.3e} {r['wall_time_s']:>8.2f} "
        f"{r['us_per_step']:>6.1f} {r['tip_v_over_L']:>9.6f} {r['tip_u_over_L']:>9.6f} "
        f"{r['tip_rotation']:>8.5f} {r['error_v']:>9.2e} {r['error_u']:>9.2e} "
        f"{r['a_rem_over_L']:>8.1e} {status:>7s}"
    )


def main(extras: bool = False) -> None:
    """Print the benchmark table (slenderness 250 and 3600, with and without half-cell clamp).

    With ``extras`` also run the rotational-inertia-scaled variant (not the fair default).
    """
    ref = elastica_reference(MATTIASSON_LOAD)
    print(
        f"PyElastica {PYELASTICA_VERSION} damped dynamic relaxation (PositionVerlet), "
        "Mattiasson cantilever P L^2/EI = 10, 50 elements, G = E, tol = 1e-3"
    )
    print(
        f"reference (Mattiasson 1981): v/L={MATTIASSON_V_OVER_L} u/L={MATTIASSON_U_OVER_L} "
        f"rot={MATTIASSON_ROTATION}; shooting check: v/L={ref['v_over_L']:.6f} "
        f"u/L={ref['u_over_L']:.6f} rot={ref['rotation']:.6f}"
    )
    print(
        "AnalyticalLinearDamper uniform_damping_constant = "
        f"{DEFAULT_DAMPING_OVER_OMEGA1} omega_1 = {DEFAULT_DAMPING:.4f} 1/s; constant end load; "
        "dt = 0.95 dt_crit (bisection); cap 2e6 steps / 120 s"
    )
    header = (
        f"{'case':<34s} {'steps':>25s} {'dt [s]':>10s} {'wall [s]':>8s} {'us/st':>6s} "
        f"{'v/L':>9s} {'u/L':>9s} {'rot':>8s} {'err_v':>9s} {'err_u':>9s} {'a_rem/L':>8s} "
        f"{'status':>7s}"
    )
    print(header)
    print("-" * len(header))
    cases: list[tuple[str, float, bool, float]] = [
        ("L/d=250 half-cell clamp", 250.0, True, 1.0),
        ("L/d=250 node at clamp", 250.0, False, 1.0),
        ("L/d=3600 half-cell clamp", 3600.0, True, 1.0),
        ("L/d=3600 node at clamp", 3600.0, False, 1.0),
    ]
    if extras:
        for slenderness in (250.0, 3600.0):
            p = _model(50, slenderness, True, 1.0)
            scale = (p["dt_stretch"] / p["dt_shear_rotation"]) ** 2
            cases.append(
                (f"L/d={slenderness:g} half-cell J x {scale:.3g} (*)", slenderness, True, scale)
            )
    done: dict[tuple[bool, float], dict[str, Any]] = {}
    notes: list[str] = []
    for label, slenderness, half, scale in cases:
        r = solve_pyelastica_cantilever(
            slenderness=slenderness,
            half_cell_clamp=half,
            max_steps=2_000_000,
            max_wall_s=120.0,
            rotational_inertia_scale=scale,
            record_history=True,
        )
        projection = None
        base = done.get((half, 1.0))
        if r["settled"] and slenderness == 250.0:
            done[(half, scale)] = r
        elif not r["settled"] and base is not None:
            projection = projected_steps(r, base)
            # The capped run's tip trajectory must follow the converged run's (same physical
            # time scale), which is what the projection assumes.
            t_c, v_c, _ = r["history"]
            t_b, v_b, _ = base["history"]
            dv = np.max(np.abs(v_c - np.interp(t_c, t_b, v_b)))
            hours = projection * r["us_per_step"] / 3.6e9
            notes.append(
                f"{label}: projected {projection:.3g} steps, ~{hours:.2g}"
                f" h at {r['us_per_step']:.0f} us/step; capped at t = {r['sim_time_s']:.3g} s of"
                f" {base['sim_time_s']:.3g} s; max |v - v(L/d=250)| on the way = {dv:.1e}"
            )
        print(_row(label, r, projection), flush=True)
    for note in notes:
        print(note)
    if extras:
        print(
            "(*) rotational inertia scaled so the shear-rotation limit meets the stretching one;"
            " not PyElastica's physical inertia, not the fair default."
        )


if __name__ == "__main__":
    import sys

    main(extras="--extras" in sys.argv[1:])
