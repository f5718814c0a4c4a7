"""Pseudo-transient (viscously regularised) continuation to a static equilibrium.

The static path of a free-end fibre from straight to wrapped is not monotone: the tail buckles
under the air load, flips over the spindle tip and slides onto the cone, with contact switching
on along the way (docs/physics.md sec. 7). Plain load stepping meets limit points there. This solver
applies the full load and marches in pseudo-time: each step solves

    r(q_k) + c l_i (x_k - x_{k-1}) = 0

(a viscous drag of ``c`` N/m^2 per unit length on every node's translation, with the node's
micro-segment length ``l_i``) by Newton, so the fibre moves a bounded distance per step along
a physically plausible, over-damped path. The regularisation ``c`` shrinks as the true residual
falls (switched evolution relaxation, Mulder & van Leer 1985); when it is small the
unregularised problem is solved by Newton from there, and the final state is accepted only if
its residual *without* the regularisation meets the tolerance: a true static equilibrium.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit

from vortexfiber.errors import InputError, SolverError
from vortexfiber.loads.base import LoadTerms
from vortexfiber.problem import Model
from vortexfiber.rod.assembly import NDOF, update_state_geometric
from vortexfiber.rod.mesh import RodState
from vortexfiber.rod.rotations import (
    jl_inv_coefficient,
    quat_conj,
    quat_log,
    quat_mul,
    quaternion_products,
    rotation_vectors,
)
from vortexfiber.solvers.newton import NewtonSettings, newton, scaled_norm, solve_scales
from vortexfiber.solvers.stability import check_stability
from vortexfiber.solvers.static import StaticSolution
from vortexfiber.solvers.status import IncrementRecord, Status, iteration_effort

__all__ = [
    "DampingController",
    "PseudoTransientSettings",
    "SecantPredictor",
    "finish_march",
    "solve_pseudo_transient",
]


@dataclass(frozen=True, kw_only=True)
class PseudoTransientSettings:
    """Settings of the pseudo-transient continuation.

    initial_damping : c_0 in N/m^2 (None: from the load, so that the first step moves the
        fibre about ``initial_motion`` times its length).
    initial_motion : fraction of the fibre length moved by the first pseudo step.
    start_damping : the regularisation of the first step (None: ``initial_damping``); a
        re-solve from an equilibrium (raised contact stiffness) starts where the last march
        ended (``diagnostics["damping"]``) instead of at c_0.
    max_steps : pseudo-time steps allowed.
    switch_residual : once the true relative residual is below this (or c has fallen below
        ``final_damping * c_0``) the unregularised Newton solve is attempted from the current
        state; its convergence ends the march.
    final_damping : see ``switch_residual``.
    growth_limit : c changes by at most this factor per step.
    easy_iterations : a step whose Newton solve took at most this many iterations halves c.
    max_motion : largest node motion per step as a fraction of the fibre length; larger
        motions make the next step shorter.
    failure_margin, memory_decay : the controller's memory of failed steps. A step whose
        Newton solve failed at the regularisation c_f is retried at 4 c_f, and from then on c
        stays above a floor, ``failure_margin * c_f`` at first, that shrinks by
        ``memory_decay`` per converged step: without it the controller halves c straight back
        to the value that failed, and every third step fails (4,300 of the 7,202 Newton
        iterations of the default scenario went into failed steps before this memory). A
        failure while the floor is still above a quarter of c drops the memory instead
        (failures that a larger c does not cure). A judgement, tuned on the default scenario
        at 10, 100 and 400 elements. ``failure_margin = 0``: no memory. A steady-whirl march
        that stalls with the memory is marched again without it.
    stall_iterations, stall_fraction : a step's Newton solve whose residual is still above
        ``stall_fraction`` times its start after ``stall_iterations`` iterations is abandoned
        (NewtonSettings.stall_iterations); 0: never. A retry of a failed step gets the full
        ``newton.max_iterations`` unless ``stall_retries``; the unregularised (final) solve
        always does. Measured on the steady whirl, 100 elements from the laid-back start
        (2026-12-24, 19.4 tex / paper-han / 14.5 tex): 12 and 1 (before) took 2395 / 2339 /
        2541 Newton iterations, 28 / 16 / 30 % of them in failed steps; 6 and 0.5, 2125 /
        2118 / 2452 and 14 / 9.9 / 23 %, the same equilibria. The creeping failures that this
        cuts short fall a few per cent per iteration for 25 iterations, their steps cut by the
        trust region and the contact limit. Lower (4, or 0.2-0.3) abandons steps that would
        have converged and costs more steps in all. ``stall_retries`` saves another 2-4 % on
        those marches, but on coarse meshes (12 elements, examples/sweeps/quick.toml) a march
        with it ran out of its 2000 steps where the full-budget retries converged: off.
    patience : in the steady whirl, a Newton solve (a step's, its retry's or the
        unregularised one's) whose residual has not gone below its best since the first
        iteration in this many iterations is abandoned
        (:func:`vortexfiber.solvers.status.no_progress`); 0: never. Measured on the default
        scenario (100 elements from the laid-back start, 2026-12-25): the converged steps'
        longest such run was 7 iterations (2 of 234 steps), the failed ones' up to 21 (their
        residual wanders at 1e2 after a contact jump); the unregularised solves that converged
        had runs of at most 2, the one that failed climbed 1e5 times and stayed. With
        ``patience`` > 0 a solve whose last three residuals each lie above 10 times its best
        before them is abandoned too (:func:`vortexfiber.solvers.status.left_its_best`; on the
        same histories: converged solves at most 2 in a row, failed ones up to 8). A
        judgement by those measurements.
    predictor : start each step's Newton solve from the secant extrapolation of the last two
        converged states (positions, rotations and, in the whirl, the whirl rate) over the
        step's pseudo-time, at most twice the last step's change (:class:`SecantPredictor`),
        instead of from the last state. The march creeps along slow modes (a fibre sliding
        round the spindle against friction) for hundreds of steps; from the last state, each
        step's first Newton iterate raised the residual some 1000 times before converging.
        False: the last state, as before (the steps then solve the same equations from
        another start).
    plain_retry_fraction : after a failed unregularised solve, the march tries it again once
        the true residual has fallen to this fraction of the residual it failed at (or 8 steps
        later). 0.1 (was 0.5): near the end of a march the unregularised Newton iterations
        diverge from residuals as small as 1e-6 until the march has gone further, and each
        failed try costs the full iteration budget; measured on the default scenario's fine
        solve from the coarse start, 534 -> 386 Newton iterations (wasted share 61 -> 42 %),
        the same equilibrium (a judgement by measurement). In the steady whirl those
        divergences came from the linearised turn of the fibre about the spindle axis (a
        near-neutral mode), which the whirl solver now applies exactly
        (:func:`vortexfiber.solvers.whirl.update_state_whirl`: 386 -> 127 iterations).
    turn_damping : in the steady whirl (:func:`vortexfiber.solvers.whirl.solve_whirl`), the
        weight of the turn of the fibre about the spindle axis in the regularisation: the drag
        ``c l dx`` acts on each step's motion less ``1 - turn_damping`` times its mean turn
        about the axis (the turn ``theta = sum l (e_z x x) . dx / sum l r^2``, a rank-one
        term that the bordered Newton solve takes exactly). The turn is near-neutral (a
        symmetry broken only by the head 0.09 mm off the axis): with the full drag (1.0) the
        default fibre's coarse march crept round the spindle over 930 steps, each moving the
        turn a fraction of a degree, while c could not fall below about m' Omega^2 (where the
        centrifugal load makes the step's tangent singular as the tail leaves the casing).
        0.001 (without ``gap_limit``): 931 -> 308 steps, 5490 -> 2483 Newton iterations, the
        same equilibrium (a judgement by measurement: 0.01 took 368 steps, 0 (no drag on the
        turn) 419); with ``gap_limit`` 238 steps, 2395 iterations. The scenario's solves from
        a near-equilibrium (the fine solve from the coarse start) use 1.0 and no gap limit.
    gap_limit : in the steady whirl, shorten a Newton step that would push a node deeper
        into a wall (spindle or casing) than twice the penalty's smoothing below its gap (to
        first order, :func:`vortexfiber.solvers.whirl.contact_step_limit`). The tail rests on
        the casing at the onset of the penalty, whose stiffness is nearly zero there: the
        linear step pushed nodes several micrometres into the wall, the next residual was
        1e3 times the last, and Newton diverged.
    rotation_damping : in the steady whirl, damp the node rotations too, ``c l^3 / 12`` per unit
        rotation (the drag's moment on a segment of length l turning about its middle;
        :class:`_Damper`), as the march already did for torsion-free rods. Without it the
        regularised step holds the translations and leaves the rotations free, and the twist of
        an elastic fibre is held only by GJ / L: from the laid-back start (round the tip edge
        its chords turn by 29 deg on 100 elements, 43 deg on 60, and the elements start with
        shear strains up to 0.10 and 0.16 and stretches up to 1 and 2 %), Newton's first
        increments twisted nodes by up to 400 rad, the rotation cap cut every step to a few
        thousandths of itself, and on 40, 50 and 60 elements the default scenario's march
        stalled at any regularisation. Measured on the march from the laid-back start (100
        elements, 19.4 tex unless stated, 2026-12-25, off -> on): default 2034 -> 1685 Newton
        iterations, 10.9 -> 9.2 % in failed steps; 14.5 tex 2000 -> 1708, 11.9 -> 5.6 %; 1.1 /
        1.67 dtex 2448 / 1995 -> 1773 / 1625; frictionless 2251 -> 1666; the four 12-element
        cases of examples/sweeps/quick.toml 5229-6093 -> 1361-1579; 20 elements 4352 -> 2896;
        40-60 elements stalled -> converged. The equilibria are the same: wrap angles and whirl
        rates to the printed digits (0.0001 deg, 7 digits) on the default, 14.5 tex,
        frictionless and 1.67 dtex runs and on 150, 200 and 800 elements; the 12-element cases'
        whirl rates (tolerance 1e-4) within 0.07 %. The damping falls with c, so it is gone from
        the final unregularised solve. In the solves from a near-equilibrium (the fine solve
        from the coarse start, measured before that start was unstretched,
        :func:`vortexfiber.rod.resample.place_unstretched`) it is about neutral: 106 -> 134
        Newton iterations on the default, 113 -> 129 on 200 elements, 130 -> 119 on 150, 115 ->
        105 at 1.67 dtex, 553 -> 544 frictionless, the same on 14.5 tex and 800 elements; but on
        10 elements the 14.5 tex solve from the 19.4 tex whirl stalled without it and converged
        with it in 31 steps (tests/unit/test_head_position.py), so it is on there too.
    newton : Newton settings of each step.
    """

    initial_damping: float | None = None
    start_damping: float | None = None
    initial_motion: float = 0.01
    max_steps: int = 400
    final_damping: float = 1e-4
    switch_residual: float = 1e-3
    growth_limit: float = 2.0
    max_motion: float = 0.05
    easy_iterations: int = 6
    failure_margin: float = 2.0
    memory_decay: float = 0.97
    stall_iterations: int = 6
    stall_fraction: float = 0.5
    stall_retries: bool = False
    patience: int = 8
    predictor: bool = True
    plain_retry_fraction: float = 0.1
    turn_damping: float = 0.001
    gap_limit: bool = True
    rotation_damping: bool = True
    store_every: int = 1
    newton: NewtonSettings = field(default_factory=lambda: NewtonSettings(max_iterations=15))

    def __post_init__(self) -> None:
        if self.max_steps < 1 or not 0 < self.initial_motion < 1:
            raise InputError("pseudo-transient: need max_steps >= 1 and 0 < initial_motion < 1")
        bad_margin = self.failure_margin != 0 and self.failure_margin < 1
        if bad_margin or not 0 < self.memory_decay <= 1 or self.stall_iterations < 0:
            raise InputError(
                "pseudo-transient: need failure_margin = 0 (no memory) or >= 1, "
                "0 < memory_decay <= 1 and stall_iterations >= 0"
            )
        if self.patience < 0:
            raise InputError("pseudo-transient: need patience >= 0")
        if not 0 < self.stall_fraction <= 1:
            raise InputError("pseudo-transient: need 0 < stall_fraction <= 1")
        if not 0 < self.plain_retry_fraction <= 1:
            raise InputError("pseudo-transient: need 0 < plain_retry_fraction <= 1")
        if not 0 <= self.turn_damping <= 1:
            raise InputError("pseudo-transient: need 0 <= turn_damping <= 1")


def stall_message(step: int) -> str:
    """The failure message of a march whose Newton solves fail at any regularisation."""
    return (
        "pseudo-transient continuation stalled: Newton failed even with a regularisation 1e8 "
        f"times the last one that converged (step {step + 1}); refine the mesh (mesh.elements, "
        "mesh.grading) or check the loads"
    )


def next_damping(
    c: float,
    settings: PseudoTransientSettings,
    *,
    residual: float,
    last_residual: float,
    motion: float,
    iterations: int,
) -> float:
    """The regularisation for the next pseudo step.

    Switched evolution relaxation (c proportional to the residual) combined with a control of
    the motion per step towards ``max_motion / 2`` (a step that moved little lets the next one
    go further) and of the Newton effort (an easy solve halves c). The change per step is
    limited to ``growth_limit``.
    """
    ratio = residual / last_residual if np.isfinite(last_residual) and last_residual > 0 else 1.0
    ratio = min(ratio, max(motion / (0.5 * settings.max_motion), 1e-3))
    if iterations <= settings.easy_iterations:
        ratio *= 0.5
    if motion > settings.max_motion:
        ratio = max(ratio, motion / settings.max_motion)
    return c * float(np.clip(ratio, 1.0 / settings.growth_limit, settings.growth_limit))


class DampingController:
    """The regularisation ``c`` of the pseudo-time march, with the memory of failed steps.

    ``c0`` is the reference regularisation (the switch to the plain solve is at
    ``final_damping * c0``); ``c`` the current one (default ``c0``), so that a re-solve can go
    on from where a march ended. The march stalls when c has grown 1e8 times over the last
    converged step's (13 failures in a row).
    """

    def __init__(self, c0: float, settings: PseudoTransientSettings, c: float | None = None):
        self.c0 = c0
        self.c = c0 if c is None else c
        self.settings = settings
        self.floor = 0.0
        self.working = self.c  # the c of the last converged step (the stall bound's base)
        self.plain_below = np.inf  # after a failed plain solve: the residual to reach first
        self.since_plain = 0  # converged steps since the last failed plain solve
        self.plain_wait = 8  # converged steps before a retry whatever the residual

    def failed(self) -> bool:
        """A step failed: retry at 4 c and remember c (a floor ``failure_margin * c``), unless
        a floor from an earlier failure is still in force: then the failures do not depend on
        c alone, and the memory is dropped instead (a floor raised on every failure would
        grow without bound on a mesh whose steps fail at random). True when c passed the stall
        bound."""
        if 4.0 * self.floor > self.c:
            self.floor = 0.0
        else:
            self.floor = self.settings.failure_margin * self.c
        self.c *= 4.0
        return self.c > 1e8 * max(self.working, self.c0)

    def converged(
        self, *, residual: float, last_residual: float, motion: float, iterations: int
    ) -> None:
        """A step converged: the next c (:func:`next_damping`), kept above the fading floor."""
        self.working = self.c
        self.floor *= self.settings.memory_decay
        c = next_damping(
            self.c,
            self.settings,
            residual=residual,
            last_residual=last_residual,
            motion=motion,
            iterations=iterations,
        )
        self.c = max(c, min(self.floor, self.c))

    def plain_due(self, residual: float) -> bool:
        """Whether to try the unregularised solve (residual relative to the reference): once
        the residual or c is small enough, and after a failed attempt only once the residual
        has fallen to ``plain_retry_fraction`` of it or 8 steps later. Call once per converged
        step."""
        self.since_plain += 1
        return (residual <= self.plain_below or self.since_plain > self.plain_wait) and (
            residual <= self.settings.switch_residual
            or self.c <= self.settings.final_damping * self.c0
        )

    def plain_failed(self, residual: float) -> None:
        """The unregularised solve failed at this residual: march on until it has fallen to
        ``plain_retry_fraction`` of it, or for 8 steps; a retry after such a wait that fails
        again (the residual had not fallen) doubles the wait, up to 64 steps.

        The backoff, measured on the fine solves from the coarse start (2026-12-25, Newton
        iterations of fine solve + coarse march, wasted ones in brackets): torsion-free
        default 577 (189) + 2579 -> 415 (70) + 2462, with assumption 3 357 (101) + 3609 ->
        499 (81) + 3339, paper-han on 200 elements 258 (58) -> 228 (22), frictionless 547
        (142) + 1693 -> 509 (55) + 1706; the default, 14.5 tex, paper-han and 150 / 800
        elements unchanged; the 100-element marches of 16 cases 9.4 -> 9.0 % wasted. There a
        torsion-free fibre's march sat at a true residual of 1e-6 while its unregularised
        solves diverged in the twist every 8 steps (about 10 iterations each) and its
        regularised steps took 1 or 2. The same equilibria. A judgement by measurement."""
        if self.since_plain > self.plain_wait and residual > self.plain_below:
            self.plain_wait = min(2 * self.plain_wait, 64)
        self.plain_below = self.settings.plain_retry_fraction * residual
        self.since_plain = 0


class SecantPredictor:
    """The start of a pseudo step: the last two converged states extrapolated in pseudo-time.

    With the states ``a`` (older) and ``b`` (newer) reached over the pseudo-time ``dt_ab``, a
    step of ``dt`` starts from ``b`` moved on by ``s = min(dt / dt_ab, 2)`` times the change
    from ``a`` to ``b``, taken as a Newton increment (node translations ``x_b - x_a`` and the
    rotation vectors of ``q_b q_a^-1``) and applied as Newton applies its increments
    (:func:`vortexfiber.rod.assembly.update_state_geometric`: element chords turn with the
    mean rotation of their nodes, plus the rest of the displacement difference); a scalar
    (the whirl rate) is extrapolated linearly. The regularised step still solves
    ``r(q) + c l (x - x_b) = 0``; only Newton's start changes.

    Measured on the default scenario (400 elements): 8446 -> 5795 Newton iterations, 89 -> 65
    failed steps, the same equilibrium (whirl rate to 1e-12). A variant that continues rigid
    rotations exactly (each chord turned by its nodes' mean rotation vector, its stretch and
    shear added) took 12,414 iterations with 287 failed steps: a judgement by measurement.
    """

    def __init__(self, anchor: int, enabled: bool = True) -> None:
        self.anchor = anchor
        self.enabled = enabled
        self._last: tuple[RodState, float] | None = None  # state, scalar
        self._increment: tuple[np.ndarray, float, float] | None = None  # d, d scalar, dt

    def record(self, state: RodState, scalar: float = 0.0, dt: float = np.inf) -> None:
        """A converged step: ``state`` (and ``scalar``) reached after the pseudo-time ``dt``
        (infinite: a state that does not continue the last one)."""
        if not self.enabled:
            return
        self._increment = None
        if self._last is not None and np.isfinite(dt) and dt > 0:
            old, old_scalar = self._last
            d = np.zeros((len(state.positions), NDOF))
            d[:, :3] = state.positions - old.positions
            rel = quaternion_products(state.quaternions, old.quaternions * [1.0, -1, -1, -1])
            d[:, 3:] = rotation_vectors(rel)
            self._increment = (d.reshape(-1), scalar - old_scalar, dt)
        self._last = (state.copy(), scalar)

    def reset(self) -> None:
        """Forget the recorded states (the next step starts from its last state)."""
        self._last = None
        self._increment = None

    def start(self, state: RodState, scalar: float, dt: float) -> tuple[RodState, float]:
        """Newton's start for a step of ``dt`` from ``state`` (the last recorded one)."""
        if not self.enabled or self._increment is None:
            return state, scalar
        d, d_scalar, dt_last = self._increment
        s = min(dt / dt_last, 2.0)
        x, q = np.empty_like(state.positions), np.empty_like(state.quaternions)
        update_state_geometric(state.positions, state.quaternions, d, s, x, q, self.anchor)
        return RodState(x, q), scalar + s * d_scalar


def finish_march(
    model: Model,
    stored: tuple[list[np.ndarray], list[np.ndarray], list[float]],
    history: list[IncrementRecord],
    outcome: tuple[Status, str],
    t0: float,
    diagnostics: dict,
    *,
    stability_check: bool,
    raise_on_failure: bool,
) -> StaticSolution:
    """The :class:`StaticSolution` of a pseudo-time march (here and in the whirl solver): the
    stored states and pseudo-times, the step history and effort, ``diagnostics`` added; the
    stability check of the end state; a :class:`SolverError` for a failed march when asked."""
    xs, qs, taus = stored
    status, message = outcome
    elapsed = time.perf_counter() - t0
    sol = StaticSolution(
        model=model,
        positions=np.array(xs),
        quaternions=np.array(qs),
        load_factors=np.ones(len(xs)),
        status=status,
        message=message,
        history=history,
        wall_time=elapsed,
        diagnostics={
            "pseudo_time": np.array(taus),
            **diagnostics,
            "effort": iteration_effort([(h.iterations, h.converged) for h in history], elapsed),
        },
    )
    if stability_check:
        check_stability(sol)  # the status becomes "unstable" for an unstable equilibrium
    if status is not Status.CONVERGED and raise_on_failure:
        raise SolverError(message)
    return sol


def step_newton(settings: PseudoTransientSettings) -> NewtonSettings:
    """The Newton settings of a regularised step (with the stall test)."""
    return replace(
        settings.newton,
        stall_iterations=settings.stall_iterations,
        stall_fraction=settings.stall_fraction,
    )


@njit(cache=True)
def _rotational_damping(q, q_prev, cr, force, jac):
    """The rotational part of :class:`_Damper`: at each node the moment ``-cr psi`` of the
    rotation ``psi = log(q q_prev^-1)`` into ``force[:, 3:]`` and its Jacobian
    ``-cr J_l^{-1}(psi)`` (``d psi / d theta``) into ``jac[:, 3:, 3:]``."""
    for i in range(q.shape[0]):
        psi = quat_log(quat_mul(q[i], quat_conj(q_prev[i])))
        z = psi[0] * psi[0] + psi[1] * psi[1] + psi[2] * psi[2]
        a, _ = jl_inv_coefficient(z)
        c = cr[i]
        for r in range(3):
            force[i, 3 + r] = -c * psi[r]
            for k in range(3):
                # J_l^{-1} = I - [psi] / 2 + a (psi psi^T - z I)
                jac[i, 3 + r, 3 + k] = -c * a * psi[r] * psi[k]
            jac[i, 3 + r, 3 + r] -= c * (1.0 - a * z)
        jac[i, 3, 4] -= c * 0.5 * psi[2]
        jac[i, 3, 5] += c * 0.5 * psi[1]
        jac[i, 4, 3] += c * 0.5 * psi[2]
        jac[i, 4, 5] -= c * 0.5 * psi[0]
        jac[i, 5, 3] -= c * 0.5 * psi[1]
        jac[i, 5, 4] += c * 0.5 * psi[0]


class _Damper:
    """The regularising drag as a load with its exact node Jacobian.

    Translations: ``-c l (x - x_prev)``. With ``rotational`` also the rotations:
    ``-c l^3 / 12 psi`` with the rotation ``psi = log(q q_prev^-1)`` since the last step (the
    rotational damping of a segment of length l under the same drag per length),
    ``d psi / d theta = J_l^{-1}(psi)``. The solvers switch it on for torsion-free rods, whose
    twist is otherwise held by nothing but a regularising stiffness, and the steady whirl's
    march for every rod (``PseudoTransientSettings.rotation_damping``); the lab-frame march
    leaves it off for elastic rods, because it changes the path of the march (and a wrapped
    fibre has more than one steady state).

    ``turn_weight`` < 1 (the steady whirl's ``turn_damping``): the drag acts on the motion less
    ``1 - turn_weight`` times its mean turn about the z axis since the last step (lever
    ``e_z x x_prev``); the rank-one part of its Jacobian, ``-beta m m^T`` with ``m = l (e_z x
    x_prev)`` and ``beta`` from :meth:`turn_coefficient`, is not in the node blocks: the solver
    that uses it must add it (:func:`vortexfiber.solvers.whirl._bordered_newton` does).
    """

    name = "pseudo-transient damping"

    def __init__(self, seg: np.ndarray, rotational: bool = False, turn_weight: float = 1.0) -> None:
        self.seg = seg
        self.c = 0.0
        self.prev = np.zeros((len(seg), 3))
        self.prev_q: np.ndarray | None = None
        self.rotational = rotational
        self.turn_weight = turn_weight
        self.lever = np.zeros((len(seg), 3))  # e_z x x_prev: the turn about the axis
        self.lever_norm = 0.0  # sum l |e_z x x_prev|^2

    def set_previous(self, state: RodState) -> None:
        self.prev = state.positions.copy()
        if self.rotational:
            self.prev_q = state.quaternions.copy()
        if self.turn_weight != 1.0:
            self.lever = np.column_stack(
                [-self.prev[:, 1], self.prev[:, 0], np.zeros(len(self.prev))]
            )
            self.lever_norm = float(np.sum(self.seg[:, None] * self.lever**2))

    def turn_coefficient(self) -> float:
        """beta of the rank-one part ``-beta m m^T`` (``m = l (e_z x x_prev)``) of the
        drag's Jacobian d r / d x: the turn about the axis damped by ``turn_weight`` c."""
        if self.turn_weight == 1.0 or self.lever_norm <= 0:
            return 0.0
        return self.c * (1.0 - self.turn_weight) / self.lever_norm

    def turn_vector(self) -> np.ndarray:
        """``m`` (6n,): ``l (e_z x x_prev)`` on the node translations, zero on the rotations."""
        m = np.zeros((len(self.seg), 6))
        m[:, :3] = self.seg[:, None] * self.lever
        return m.reshape(-1)

    def terms(self, state: RodState) -> LoadTerms:
        n = len(self.seg)
        force = np.zeros((n, 6))
        dx = state.positions - self.prev
        force[:, :3] = -(self.c * self.seg)[:, None] * dx
        beta = self.turn_coefficient()
        if beta:
            m = self.seg[:, None] * self.lever
            force[:, :3] += beta * float(np.sum(m * dx)) * m
        jac = np.zeros((n, 6, 6))
        jac[:, 0, 0] = jac[:, 1, 1] = jac[:, 2, 2] = -self.c * self.seg
        if self.prev_q is not None:
            _rotational_damping(
                state.quaternions, self.prev_q, self.c * self.seg**3 / 12.0, force, jac
            )
        return LoadTerms(force=force, node_jacobian=jac)


def solve_pseudo_transient(
    model: Model,
    *,
    settings: PseudoTransientSettings | None = None,
    initial: RodState | None = None,
    progress: bool = False,
    raise_on_failure: bool = True,
    stability_check: bool = True,
) -> StaticSolution:
    """Static equilibrium of ``model`` at load factor 1 by pseudo-transient continuation.

    ``stability_check``: check the converged equilibrium
    (:func:`vortexfiber.solvers.stability.check_stability`; status ``unstable`` if it is not).
    """
    settings = settings or PseudoTransientSettings()
    model.check()
    rod = model.rod
    scales = solve_scales(model, True)
    length, base_force, floor = scales.length, scales.base_force, scales.floor
    anchor = scales.anchor
    damper = _Damper(rod.segment_lengths(), rotational=rod.section.torsion_free)
    state = model.impose(initial.copy() if initial is not None else rod.reference_state(), 1.0)

    def true_residual(s: RodState) -> tuple[float, float]:
        r, _, terms = model.residual(s, 1.0, False)
        fext = model.dead.reshape(-1).copy()
        for t in terms:
            fext += t.force.reshape(-1)
        return scaled_norm(r, length), scaled_norm(fext, length)

    res, fext = true_residual(state)
    ref = max(fext, base_force)
    if settings.initial_damping is not None:
        c0 = settings.initial_damping
    else:
        # first step moves about initial_motion * L: c l dx ~ load per length
        c0 = (fext / max(float(np.mean(damper.seg)), 1e-300)) / (settings.initial_motion * length)
    ctl = DampingController(c0, settings, settings.start_damping)
    t0 = time.perf_counter()
    xs, qs, taus = [state.positions.copy()], [state.quaternions.copy()], [0.0]
    history: list[IncrementRecord] = []
    tau = 0.0
    status, message = Status.FAILED, ""
    bar = None
    if progress:
        from vortexfiber.progress import progress_bar

        bar = progress_bar("pseudo-time steps", None, "steps", leave=False)
    last_res = res
    step_settings = step_newton(settings)
    predictor = SecantPredictor(anchor, settings.predictor)
    predictor.record(state)
    try:
        for k in range(settings.max_steps):
            c = ctl.c
            damper.c = c
            damper.set_previous(state)
            start, _ = predictor.start(state, 0.0, 1.0 / c)

            def residual(s: RodState, tangent: bool):
                r, ab, _ = model.residual(s, 1.0, tangent, extra=(damper.terms(s),))
                return r, ab, ref

            # a retry after a failed step gets the full iteration budget
            retry = bool(history) and not history[-1].converged
            result = newton(
                residual,
                start,
                length,
                settings.newton if retry else step_settings,
                floor,
                base_force,
                anchor,
            )
            rec = IncrementRecord(
                load_factor=1.0,
                step=1.0 / c if c > 0 else np.inf,
                iterations=result.iterations,
                residuals=result.residuals,
                converged=result.converged,
                line_search_cuts=result.line_search_cuts,
            )
            history.append(rec)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(residual=f"{last_res / ref:.1e}", damping=f"{c / c0:.1e}")
            if not result.converged:
                if ctl.failed():
                    message = stall_message(k)
                    break
                continue
            state = result.state
            tau += 1.0 / c
            predictor.record(state, 0.0, 1.0 / c)
            res, _ = true_residual(state)
            if k % settings.store_every == 0:
                xs.append(state.positions.copy())
                qs.append(state.quaternions.copy())
                taus.append(tau)
            if ctl.plain_due(res / ref):
                # close to equilibrium: the unregularised Newton solve decides
                plain = newton(
                    lambda s_, tangent: (*model.residual(s_, 1.0, tangent)[:2], ref),
                    state,
                    length,
                    settings.newton,  # the decisive solve: the full budget
                    floor,
                    base_force,
                    anchor,
                )
                history.append(
                    IncrementRecord(1.0, np.inf, plain.iterations, plain.residuals, plain.converged)
                )
                if plain.converged:
                    state = plain.state
                    xs.append(state.positions.copy())
                    qs.append(state.quaternions.copy())
                    # the unregularised solve (infinite pseudo-time) one more step on, so that
                    # the pseudo-times stay strictly increasing (a judgement, for time axes)
                    tau += 1.0 / c
                    taus.append(tau)
                    status, message = (
                        Status.CONVERGED,
                        (
                            f"static equilibrium by pseudo-transient continuation in {k + 1} "
                            f"steps and a final Newton solve ({plain.iterations} iterations)"
                        ),
                    )
                    break
                ctl.plain_failed(res / ref)
            # SER: the pseudo step grows as the true residual falls; easy Newton solves and small
            # motions let it grow further, large motions shrink it
            motion = float(np.max(np.abs(state.positions - damper.prev))) / length
            ctl.converged(
                residual=res, last_residual=last_res, motion=motion, iterations=result.iterations
            )
            last_res = res
        else:
            message = (
                f"pseudo-transient continuation did not reach a static equilibrium in "
                f"{settings.max_steps} steps (residual {res / ref:.2e}); raise "
                "max_steps or check that the load admits an equilibrium"
            )
    finally:
        if bar is not None:
            bar.close()
    if xs[-1] is not state.positions and not np.array_equal(xs[-1], state.positions):
        xs.append(state.positions.copy())
        qs.append(state.quaternions.copy())
        taus.append(tau)
    return finish_march(
        model,
        (xs, qs, taus),
        history,
        (status, message),
        t0,
        {"initial_damping": c0, "damping": ctl.c},
        stability_check=stability_check,
        raise_on_failure=raise_on_failure,
    )
