"""The dynamic run of a scenario: the free fibre end from its release at the nip to the wrap.

``solver.mode = "dynamic"``. The fibre starts straight from the nip to its head in the spindle
inlet (the tail ``solver.release_offset`` off the axis at the nip) and at rest; at t = 0 the
tail leaves the nip and the air takes it. The motion is integrated in the laboratory frame
(:func:`vortexfiber.solvers.dynamic.solve_dynamic`) with drag from the air velocity relative
to the moving fibre, the penalty contact with the spindle (with friction when
``contact.friction_coefficient > 0``) and the lumped segment inertia; there is no chamber
wall (the casing follows the spindle downstream, a surface this model does not have yet).
The head is held at the
inlet with its rotation about the spindle axis free (the yarn in the bore turns with the
fibre; the static model holds that rotation only as the gauge of its rotating frame), or is
drawn into the bore at the delivery speed (``solver.drive_head``).

The run ends at ``solver.t_end`` or once the fibre has wrapped and settled: its wrap angles
on every cone section it covers stayed within 0.5 deg, and its turns within 0.05, for
``solver.settle_time``. A fibre that settles whirls steadily about the spindle: the state the
static model solves in its rotating frame (``solver.frame = "whirl"``).

Known limitation (issue 4 is open): in the default scenario the tail passes the spindle tip
at about 0.55 ms at some 100 m/s and, with no chamber wall to stop it, is flung out past the
chamber radius; at about 0.75 ms the Newton iterations then need steps below 1e-8 s, which the
run reports as a SolverError (``dt_min`` is 1 % of ``solver.dt``) instead of crawling on. Runs
of the release phase before that work; so do runs started from a given state (``initial``,
velocities).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from vortexfiber.analysis import wrap_metrics
from vortexfiber.config import Scenario
from vortexfiber.errors import ConfigError
from vortexfiber.rod.mesh import RodState
from vortexfiber.rod.rotations import quat_exp, quat_mul
from vortexfiber.solvers.dynamic import DynamicSettings, DynamicSolution, solve_dynamic
from vortexfiber.solvers.newton import NewtonSettings

__all__ = ["SETTLE_ANGLE_DEG", "SETTLE_TURNS", "release_state", "solve_dynamic_scenario"]

#: Steadiness of a settled wrap over ``solver.settle_time``.
SETTLE_ANGLE_DEG = 0.5
SETTLE_TURNS = 0.05


def release_state(p, offset: float) -> RodState:
    """The fibre straight from the head to the tail at ``offset`` (m) off the axis at the nip:
    the reference (axial) line turned about the y axis through the head (the tail lies
    ``L (1 - cos a)``, a micrometre, downstream of the nip plane)."""
    rod = p.model.rod
    head = rod.nodes[0]
    free = p.free_length
    if not 0.0 <= offset < free:
        raise ConfigError(
            f"solver.release_offset = {offset:g} m: must be in [0, {free:g}) m (the free length)"
        )
    angle = math.asin(offset / free)  # the tail exactly ``offset`` off the axis
    rot = quat_exp(np.array([0.0, -angle, 0.0]))  # tail (at -z) moves towards +x
    c, s = math.cos(angle), math.sin(angle)
    m = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    x = head + (rod.nodes - head) @ m.T
    q = np.array([quat_mul(rot, qi) for qi in rod.reference_quaternions])
    return RodState(x, q)


def _ramp(t_ramp: float):
    if t_ramp <= 0:
        return lambda _t: 1.0
    return lambda t: 1.0 if t >= t_ramp else 0.5 * (1.0 - math.cos(math.pi * t / t_ramp))


class _Settled:
    """The stop test: wrapped, and steady over the settle time."""

    def __init__(self, p, settle_time: float) -> None:
        self.p = p
        self.window = settle_time
        self.records: list[tuple[float, np.ndarray, float]] = []

    def __call__(self, t: float, state: RodState, velocities: np.ndarray) -> str | None:
        if self.window <= 0:
            return None
        p = self.p
        gap = p.spindle.signed_distance(state.positions)[0] - 0.5 * p.fibre.diameter
        w = wrap_metrics(
            state.positions,
            p.spindle,
            contact_gap=gap,
            contact_tolerance=max(10e-6, 2 * p.fibre.diameter),
        )
        on = np.asarray(w.segment_count) > 0
        turns = float(np.sum(w.section_turns))
        if not on.any() or abs(turns) < 0.25:
            self.records.clear()
            return None
        angles = np.where(on, np.asarray(w.wrap_angle_deg, dtype=float), np.nan)
        self.records.append((t, angles, turns))
        while self.records and self.records[0][0] < t - self.window - 1e-12:
            self.records.pop(0)
        if t - self.records[0][0] < self.window * (1 - 1e-9):
            return None
        a = np.array([r[1] for r in self.records])
        tr = np.array([r[2] for r in self.records])
        if np.any(np.isnan(a) != np.isnan(a[-1])):
            return None
        spread = np.nanmax(a, axis=0) - np.nanmin(a, axis=0)
        if np.all(spread[~np.isnan(a[-1])] < SETTLE_ANGLE_DEG) and np.ptp(tr) < SETTLE_TURNS:
            return (
                f"settled at t = {1e3 * t:.3g} ms: wrap angles steady within "
                f"{SETTLE_ANGLE_DEG} deg and turns within {SETTLE_TURNS} over the last "
                f"{1e3 * self.window:.3g} ms"
            )
        return None


def solve_dynamic_scenario(
    scenario: Scenario,
    *,
    base_dir: Path | None = None,
    progress: bool = False,
    initial: RodState | None = None,
    velocities: np.ndarray | None = None,
    angular_velocities: np.ndarray | None = None,
):
    """Integrate a scenario's fibre in time (``solver.mode = "dynamic"``): a ScenarioRun whose
    ``solution`` is a :class:`~vortexfiber.solvers.dynamic.DynamicSolution`.

    ``initial`` and the velocities replace the release from the nip (for example to start
    from a static solution); by default the fibre starts straight and at rest.
    """
    from vortexfiber.scenario import ScenarioRun, build_problem

    sv = scenario.solver
    if sv.mode != "dynamic":
        raise ConfigError(f"solver.mode = {sv.mode!r}: the dynamic run needs 'dynamic'")
    t0 = time.perf_counter()
    lab = replace(scenario, solver=replace(sv, frame="laboratory"))
    p = build_problem(lab, base_dir=base_dir)
    model = p.model
    model.fixed[0, 5] = False  # the head turns freely about the spindle axis
    model._ab = None
    p.drag.scale_with_load = True  # the load factor is the flow ramp
    start = release_state(p, sv.release_offset) if initial is None else initial
    head_v = None
    if sv.drive_head:
        head_v = np.zeros((model.rod.n_nodes, 3))
        head_v[0, 2] = scenario.process.delivery_speed
    settings = DynamicSettings(
        t_end=sv.t_end,
        dt=sv.dt,
        integrator=sv.integrator,
        rho_inf=sv.rho_inf,
        error_tolerance=sv.error_tolerance,
        # a step that must fall below 1 % of solver.dt is an event the step control cannot
        # pass (the tail striking a wall at speed): fail with a clear message, not crawl on
        dt_min=1e-2 * sv.dt,
        output_interval=sv.output_interval,
        isotropic_rotary_inertia=True,
        newton=NewtonSettings(
            tolerance=sv.tolerance,
            increment_tolerance=1e-10,
            max_iterations=min(sv.max_iterations, 15),
            max_translation=5.0 * p.fibre.diameter,
            line_search="residual",
        ),
    )

    def set_time(t: float) -> None:
        p.drag.time = t

    settled = _Settled(p, sv.settle_time if initial is None else 0.0)
    sol = solve_dynamic(
        model,
        start,
        settings=settings,
        velocities=velocities,
        angular_velocities=angular_velocities,
        load_factor=_ramp(sv.flow_ramp_time),
        set_time=set_time,
        prescribed_velocity=head_v,
        stop=settled,
        progress=progress,
    )
    return _finish(scenario, p, sol, t0, ScenarioRun)


def _finish(scenario: Scenario, p, sol: DynamicSolution, t0: float, run_cls):
    rod = p.model.rod
    drag_f, contact_f, gaps = [], [], []
    for k, t in enumerate(sol.times):
        st = RodState(sol.positions[k], sol.quaternions[k])
        p.drag.time = float(t)
        v = sol.velocities[k]
        drag_f.append(p.drag.evaluate(rod, st, 1.0, False, v).force[:, :3])
        if p.contact is not None:
            contact_f.append(p.contact.evaluate(rod, st, 1.0, False, v).force[:, :3])
            gaps.append(p.contact.gaps(st.positions)[0])
        else:
            contact_f.append(np.zeros((rod.n_nodes, 3)))
            gaps.append(p.spindle.signed_distance(st.positions)[0] - 0.5 * p.fibre.diameter)
    gap_all = np.array(gaps)
    max_pen = float(max(0.0, -np.min(gap_all)))
    wrap = wrap_metrics(
        sol.positions[-1],
        p.spindle,
        contact_gap=gap_all[-1],
        contact_tolerance=max(10e-6, 2 * p.fibre.diameter),
    )
    sv = scenario.solver
    head = (
        "head drawn into the bore at the delivery speed"
        if sv.drive_head
        else ("head held at the inlet, free to turn about the axis")
    )
    method = (
        f"dynamic ({sol.integrator}"
        + (f", rho_inf {sv.rho_inf:g}" if sol.integrator == "generalized-alpha" else "")
        + f"), laboratory frame, released straight from the nip at t = 0; {head}; adaptive "
        f"step to {sv.error_tolerance:g} m; {sol.message}"
    )
    return run_cls(
        problem=p,
        solution=sol,  # type: ignore[arg-type]
        omega=None,
        drag_force=np.array(drag_f),
        contact_force=np.array(contact_f),
        gap=gap_all,
        max_penetration=max_pen,
        wrap=wrap,
        method=method,
        wall_time=time.perf_counter() - t0,
        penalty_stiffness=p.contact.stiffness if p.contact is not None else 0.0,
        diagnostics={"max_penetration_over_time": max_pen},
    )
