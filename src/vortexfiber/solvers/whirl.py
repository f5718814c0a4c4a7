"""Steady whirl of a free-end fibre: static equilibrium in a frame rotating about the axis.

A fibre on an axisymmetric spindle in a swirling flow cannot be at rest in the laboratory
frame: the contact with a surface of revolution carries no torque about the axis, so the air's
torque on the wrapped tail would have to pass through the few micrometres of fibre at the
head, and the fibre would wind up without end. What the paper calls the fibre's "static
balance" (sec. 3.1) is therefore solved here as the steady state of a fibre that whirls with
the vortex at an angular velocity ``Omega`` (the free ends of vortex-spun fibres rotate at
about 3e5 rpm, docs/physics.md sec. 4). In the frame rotating with the fibre the state is static:
the air moves relative to it with ``w = u - Omega e_z x x``, each lumped mass feels the
centrifugal force, and ``Omega`` is the extra unknown fixed by the torque balance about the
axis, ``T(q, Omega) = sum_i (e_z x x_i) . (F_air,i + F_fric,i) = 0`` (the normal contact
force on a surface of revolution and the centrifugal force have no torque about the axis; the
Coulomb friction of the fibre sliding over the walls at rest, the model's
:class:`vortexfiber.loads.friction.WhirlFriction` loads, opposes the air's torque). The head's
rotation about the axis is held (it only fixes the gauge of the symmetry).
With the quasi-steady take-up (``takeup``, docs/physics.md sec. 10) the
Coriolis and transport inertia of the material sliding along the shape join the balance.

Each Newton step solves the bordered system

    [K   dr/dOmega] [dq    ]     [r]
    [dT/dq  dT/dOmega] [dOmega] = -[T]

with two back-substitutions of the banded LU of ``K``. The march in pseudo-time of
:mod:`vortexfiber.solvers.pseudo` (a viscous regularisation that bounds the motion per step and
decays as the residual falls) carries the fibre from its initial shape to the equilibrium; the
last step is solved without the regularisation, so the result is a true steady state.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from vortexfiber.errors import SolverError
from vortexfiber.loads.aero import AirDrag, _ez_cross
from vortexfiber.loads.contact import PenaltyContact
from vortexfiber.loads.friction import WhirlFriction
from vortexfiber.loads.inertia import CentrifugalLoad
from vortexfiber.loads.takeup import TakeUpInertia
from vortexfiber.problem import Model
from vortexfiber.rod.assembly import update_state_geometric
from vortexfiber.rod.mesh import RodState
from vortexfiber.solvers.linalg import BandLU
from vortexfiber.solvers.newton import next_needs_tangent, scaled_norm, solve_scales
from vortexfiber.solvers.pseudo import (
    DampingController,
    PseudoTransientSettings,
    SecantPredictor,
    _Damper,
    finish_march,
    stall_message,
)
from vortexfiber.solvers.static import StaticSolution
from vortexfiber.solvers.status import (
    IncrementRecord,
    Status,
    iteration_effort,
    left_its_best,
    no_progress,
)

__all__ = ["WhirlResult", "air_torque", "initial_whirl_rate", "solve_whirl", "whirl_frictions"]


@dataclass
class WhirlResult:
    """A bordered Newton solve."""

    state: RodState
    omega: float
    converged: bool
    iterations: int
    residuals: list[float]
    reason: str
    tangents: int = 0


def air_torque(drag_force: np.ndarray, positions: np.ndarray) -> float:
    """Torque about +z (N m) of nodal forces (n, 6) at positions (n, 3) (air or friction)."""
    return float(np.sum(drag_force[:, :3] * _ez_cross(positions)))


def whirl_frictions(model: Model) -> list[int]:
    """Indices of the model's whirl-friction loads (they enter the torque balance)."""
    return [i for i, ld in enumerate(model.loads) if isinstance(ld, WhirlFriction)]


def _torque_gradient(drag_force, element_jacobian, positions, node_jacobian=None) -> np.ndarray:
    """dT/dq (6n,): T = sum_j F_j . (e_z x x_j), with the force's element or node Jacobian."""
    n = len(positions)
    t = _ez_cross(positions)
    g = np.zeros((n, 6))
    g[:, :3] = np.cross(drag_force[:, :3], np.array([0.0, 0.0, 1.0]))
    if node_jacobian is not None:
        g += np.einsum("nkm,nk->nm", node_jacobian[:, 0:3, :], t)
    if element_jacobian is not None:
        ta, tb = t[:-1], t[1:]
        for i in range(2):  # d/dx of local node i
            cols = slice(6 * i, 6 * i + 3)
            contrib = np.einsum("ekm,ek->em", element_jacobian[:, 0:3, cols], ta)
            contrib += np.einsum("ekm,ek->em", element_jacobian[:, 6:9, cols], tb)
            g[i : n - 1 + i, :3] += contrib
    return g.reshape(-1)


def _total_torque(model: Model, drag: AirDrag, terms: list, positions: np.ndarray) -> float:
    """Torque about +z of the air, the whirl friction and the take-up inertia (the torque
    balance's T)."""
    out = air_torque(terms[model.loads.index(drag)].force, positions)
    for k, ld in enumerate(model.loads):
        if isinstance(ld, WhirlFriction | TakeUpInertia):
            out += air_torque(terms[k].force, positions)
    return out


def initial_whirl_rate(drag: AirDrag, positions: np.ndarray) -> float:
    """A first guess of Omega: the mean air angular velocity u_theta / r seen by the fibre,
    weighted by r^2 (the torque lever) over the nodes away from the axis."""
    r = np.hypot(positions[:, 0], positions[:, 1])
    u = drag.flow.velocity(positions, drag.time)
    ut = np.sum(u * _ez_cross(positions), axis=1) / np.maximum(r, 1e-12)
    w = np.where(r > 0.1 * max(float(r.max()), 1e-12), r**2, 0.0)
    if w.sum() == 0:
        return 0.0
    return float(np.sum(w * ut / np.maximum(r, 1e-12)) / w.sum())


def update_state_whirl(
    x: np.ndarray,
    q: np.ndarray,
    d: np.ndarray,
    alpha: float,
    x_out: np.ndarray,
    q_out: np.ndarray,
    anchor: int,
) -> None:
    """The Newton update of the whirl, exact along the turn of the fibre about the axis.

    The steady whirl has a near-neutral mode: the whole fibre turned about the spindle axis
    (a symmetry of the spindle, casing and swirl, broken only by the head held 0.09 mm off
    the axis; :func:`vortexfiber.solvers.stability.tangent_stability`). Close to
    equilibrium a Newton increment is mostly that turn (0.01 rad from a relative residual of
    3.5e-7 on the default fibre), and applied linearly, even chord by chord
    (:func:`vortexfiber.rod.assembly.update_state_geometric`), its second-order error moves
    the tail on the casing by a few tenths of a micrometre across the wall, as much as the
    penalty's smoothing zone: the next residual is 1e5 times the last, and Newton diverges.
    Here the increment's mean turn about the axis, ``theta = sum (e_z x x_i) . d_i / sum
    r_i^2`` (node translations), is taken out, the rest applied by the geometric update,
    and the turn then applied exactly (positions and frames rotated by ``alpha theta`` about
    the axis, the anchor moved back to its place by a common translation of order ``theta^2
    r_anchor``). To first order this is ``x + alpha d``: Newton keeps its convergence rate.
    """
    dd = d.reshape(-1, 6)
    lever = _ez_cross(x)
    w = lever.copy()
    w[anchor] = 0.0  # the anchor's motion is its own (held, in the whirl)
    total = float(np.sum(w * w))
    theta = float(np.sum(w * dd[:, :3])) / total if total > 0 else 0.0
    rest = dd.copy()
    rest[:, :3] -= theta * lever
    rest[:, 5] -= theta
    update_state_geometric(x, q, rest.reshape(-1), alpha, x_out, q_out, anchor)
    a = alpha * theta
    c, s = np.cos(a), np.sin(a)
    xr, yr = x_out[:, 0].copy(), x_out[:, 1].copy()
    x_out[:, 0] = c * xr - s * yr
    x_out[:, 1] = s * xr + c * yr
    x_out += x[anchor] + alpha * dd[anchor, :3] - x_out[anchor]
    ch, sh = np.cos(0.5 * a), np.sin(0.5 * a)
    w, qx, qy, qz = (q_out[:, k].copy() for k in range(4))
    q_out[:, 0] = ch * w - sh * qz
    q_out[:, 1] = ch * qx - sh * qy
    q_out[:, 2] = ch * qy + sh * qx
    q_out[:, 3] = ch * qz + sh * w


def contact_step_limit(
    walls: list[PenaltyContact], x: np.ndarray, dx: np.ndarray, alpha: float
) -> float:
    """The Newton step length ``alpha``, shortened so that no node of the step ``dx`` (n, 3)
    from ``x`` goes, to first order (the wall normal at ``x``), more than twice the penalty's
    smoothing into a wall below its current gap or zero, whichever is less.

    A node resting on a wall within the penalty's smoothing zone feels almost no contact
    stiffness, and the linear step can push it several micrometres in (the tail of the
    default fibre on the casing); the penalty force there is 1e3 times the residual and
    Newton diverged. Close to a solution the steps are small and never shortened: Newton's
    convergence rate is kept.
    """
    for w in walls:
        d, nrm, _ = w.wall.signed_distance(x)
        g = d - w.radius
        dg = np.sum(nrm * dx, axis=1)
        room = g - np.minimum(g, 0.0) + 2.0 * w.smoothing
        bad = dg * alpha < -room
        if np.any(bad):
            alpha = float(min(alpha, np.min(room[bad] / -dg[bad])))
    return alpha


def _bordered_newton(
    model: Model,
    drag: AirDrag,
    centrifugal: CentrifugalLoad | None,
    state: RodState,
    omega: float,
    damper: _Damper | None,
    anchor: int,
    ref: float,
    torque_ref: float,
    tol: float,
    max_iterations: int,
    max_rotation: float,
    max_translation: float | None = None,
    stall_iterations: int = 0,
    takeup: TakeUpInertia | None = None,
    gap_limit: bool = False,
    stall_fraction: float = 1.0,
    patience: int = 0,
) -> WhirlResult:
    """Newton on the bordered system (see the module docstring) from ``(state, omega)``.

    The step is capped like :func:`vortexfiber.solvers.newton.newton`'s: at most
    ``max_rotation`` rad and ``max_translation`` m (None: no cap) on any node, with the whirl
    rate's update scaled alike. An iterate that the last contraction predicts to be converged
    is evaluated without the tangent first; a solve still above ``stall_fraction`` times its
    starting residual after ``stall_iterations`` iterations (0: never) is abandoned
    ("stalled"); so is one whose residual has not gone below its best since the first
    iteration (the start excluded: a good first step may raise it) in ``patience`` iterations
    (0: never; "no progress"). ``takeup``: the
    Coriolis and transport inertia of the quasi-steady take-up (a load of the model); its
    torque about the axis joins the balance, and its whirl-rate derivative the border.
    """
    rod = model.rod
    length = rod.length
    fixed = model.fixed_mask()
    x, q = state.positions.copy(), state.quaternions.copy()
    xt, qt = np.empty_like(x), np.empty_like(q)
    k_drag = model.loads.index(drag)
    k_take = model.loads.index(takeup) if takeup is not None else None
    tterm = None
    k_fric = whirl_frictions(model)
    frictions = [ld for ld in model.loads if isinstance(ld, WhirlFriction)]
    fterms: list = []
    walls = [ld for ld in model.loads if isinstance(ld, PenaltyContact)] if gap_limit else []

    def evaluate(s: RodState, om: float, tangent: bool):
        nonlocal tterm
        drag.frame_rotation = om
        if centrifugal is not None:
            centrifugal.omega = om
        if takeup is not None:
            takeup.omega = om
        for fr in frictions:
            fr.frame_rotation = om
        extra = (damper.terms(s),) if damper is not None else ()
        r, ab, terms = model.residual(s, 1.0, tangent, extra=extra)
        dterm = terms[k_drag]
        torque = air_torque(dterm.force, s.positions)
        if k_take is not None:
            tterm = terms[k_take]
            torque += air_torque(tterm.force, s.positions)
        fterms[:] = [terms[k] for k in k_fric]
        for ft in fterms:
            torque += air_torque(ft.force, s.positions)
        return r, ab, dterm, torque

    s = RodState(x, q)
    r, ab, dterm, torque = evaluate(s, omega, True)
    tangents = 1
    history: list[float] = []
    for it in range(max_iterations + 1):
        res = max(scaled_norm(r, length) / ref, abs(torque) / torque_ref)
        history.append(res)
        if not np.isfinite(res):
            return WhirlResult(s, omega, False, it, history, "residual is NaN", tangents)
        if res <= tol:
            return WhirlResult(s, omega, True, it, history, "residual", tangents)
        if it == max_iterations:
            break
        if stall_iterations and it >= stall_iterations and res > stall_fraction * history[0]:
            return WhirlResult(s, omega, False, it, history, "stalled", tangents)
        if no_progress(history, patience) or (patience and left_its_best(history)):
            return WhirlResult(s, omega, False, it, history, "no progress", tangents)
        if ab is None:  # skipped on a predicted convergence that did not come
            r, ab, dterm, torque = evaluate(s, omega, True)
            tangents += 1
        dfd = drag.omega_derivative(rod, s)
        dr_dom = -dfd.reshape(-1)
        if centrifugal is not None:
            dr_dom -= centrifugal.omega_derivative(rod, s).reshape(-1)
        dT_dq = _torque_gradient(dterm.force, dterm.element_jacobian, s.positions)
        dT_dom = float(np.sum(dfd[:, :3] * _ez_cross(s.positions)))
        if takeup is not None and tterm is not None:
            dft = takeup.omega_derivative(rod, s)
            dr_dom -= dft.reshape(-1)
            dr_dom[fixed] = 0.0
            g_take = _torque_gradient(tterm.force, tterm.element_jacobian, s.positions)
            g_take[fixed] = 0.0
            dT_dq += g_take
            dT_dom += float(np.sum(dft[:, :3] * _ez_cross(s.positions)))
        for fr, ft in zip(frictions, fterms, strict=True):
            dff = fr.omega_derivative(rod, s)
            dr_dom -= dff.reshape(-1)
            dT_dq += _torque_gradient(ft.force, None, s.positions, ft.node_jacobian)
            dT_dom += float(np.sum(dff[:, :3] * _ez_cross(s.positions)))
        dr_dom[fixed] = 0.0
        dT_dq[fixed] = 0.0
        try:
            lu = BandLU(ab)
        except SolverError:
            return WhirlResult(s, omega, False, it, history, "singular tangent", tangents)
        y = lu.solve(-r)
        z = lu.solve(dr_dom)
        beta = damper.turn_coefficient() if damper is not None else 0.0
        if damper is not None and beta:
            # the drag's rank-one turn part of the tangent, K - beta m m^T (pseudo.py, _Damper):
            # with s = m . dq, dq = y - z dOmega + beta s u (u = K^-1 m), and s and dOmega
            # from the 2x2 system of s's definition and the torque balance
            m = damper.turn_vector()
            m[fixed] = 0.0
            u = lu.solve(m)
            mat = np.array(
                [
                    [1.0 - beta * float(m @ u), float(m @ z)],
                    [beta * float(dT_dq @ u), dT_dom - float(dT_dq @ z)],
                ]
            )
            rhs = np.array([float(m @ y), -torque - float(dT_dq @ y)])
            det = float(np.linalg.det(mat))
            if det == 0 or not np.isfinite(det):
                return WhirlResult(
                    s, omega, False, it, history, "torque balance is singular", tangents
                )
            sm, dom = np.linalg.solve(mat, rhs)
            d = y - z * dom + beta * sm * u
        else:
            denom = dT_dom - float(dT_dq @ z)
            if denom == 0 or not np.isfinite(denom):
                return WhirlResult(
                    s, omega, False, it, history, "torque balance is singular", tangents
                )
            dom = (-torque - float(dT_dq @ y)) / denom
            d = y - z * dom
        dd = d.reshape(-1, 6)
        rot = float(np.max(np.linalg.norm(dd[:, 3:], axis=1)))
        alpha = 1.0 if rot <= max_rotation else max_rotation / rot
        if max_translation is not None:
            mt = float(np.max(np.abs(dd[:, :3])))
            if mt * alpha > max_translation:
                alpha = max_translation / mt
        alpha = contact_step_limit(walls, x, dd[:, :3], alpha)
        update_state_whirl(x, q, d, alpha, xt, qt, anchor)
        x, xt = xt, x
        q, qt = qt, q
        omega += alpha * dom
        s = RodState(x, q)
        want = next_needs_tangent(res, history[-2] if len(history) > 1 else None, tol)
        r, ab, dterm, torque = evaluate(s, omega, want)
        tangents += int(want)
    return WhirlResult(s, omega, False, max_iterations, history, "no convergence", tangents)


def solve_whirl(
    model: Model,
    drag: AirDrag,
    centrifugal: CentrifugalLoad | None,
    *,
    head: int = 0,
    omega0: float | None = None,
    initial: RodState | None = None,
    settings: PseudoTransientSettings | None = None,
    progress: bool = False,
    raise_on_failure: bool = True,
    stability_check: bool = True,
    takeup: TakeUpInertia | None = None,
) -> StaticSolution:
    """Steady whirling equilibrium of a fibre held at ``head`` (see the module docstring).

    ``model`` must contain ``drag`` (and ``centrifugal``, if given) among its loads, and the
    head node must be clamped. Returns a :class:`StaticSolution` whose ``diagnostics`` hold
    ``omega`` (rad/s) and its history. ``initial`` is the start state (default: the
    reference configuration). ``stability_check``: check the converged whirl at its rate
    (:func:`vortexfiber.solvers.stability.check_stability`; status ``unstable`` if it is not).
    ``takeup``: the inertia of the quasi-steady take-up (one of the model's loads; its torque
    joins the balance: :mod:`vortexfiber.solvers.takeup`).
    """
    settings = settings or PseudoTransientSettings()
    model.check()
    if drag not in model.loads:
        raise SolverError("solve_whirl: the drag load must be one of the model's loads")
    rod = model.rod
    scales = solve_scales(model, True)
    length, base_force, floor = scales.length, scales.base_force, scales.floor
    state = model.impose(initial.copy() if initial is not None else rod.reference_state(), 1.0)
    omega = initial_whirl_rate(drag, state.positions) if omega0 is None else float(omega0)
    drag.frame_rotation = omega
    if centrifugal is not None:
        centrifugal.omega = omega
    if takeup is not None:
        takeup.omega = omega
    for ld in model.loads:
        if isinstance(ld, WhirlFriction):
            ld.frame_rotation = omega
    _, _, terms = model.residual(state, 1.0, False)
    fext = sum((t.force for t in terms), np.zeros((rod.n_nodes, 6)))
    ref = max(scaled_norm(fext.reshape(-1), length), base_force)
    radius = max(float(np.max(np.hypot(state.positions[:, 0], state.positions[:, 1]))), 1e-6)
    torque_ref = ref * radius
    tol = max(settings.newton.tolerance, floor / ref)
    damper = _Damper(
        rod.segment_lengths(),
        rotational=rod.section.torsion_free or settings.rotation_damping,
        turn_weight=settings.turn_damping,
    )
    c0 = (
        settings.initial_damping
        if settings.initial_damping is not None
        else (ref / float(np.mean(damper.seg))) / (settings.initial_motion * length)
    )
    ctl = DampingController(c0, settings, settings.start_damping)
    t0 = time.perf_counter()
    xs, qs, oms = [state.positions.copy()], [state.quaternions.copy()], [omega]
    taus = [0.0]  # pseudo-time (sum of the steps 1/c) of each stored state
    history: list[IncrementRecord] = []
    status, message = Status.FAILED, ""
    last_res = np.inf
    bar = None
    if progress:
        from vortexfiber.progress import progress_bar

        # the step count is open-ended (it ends when the residual is met): count, rate, residual
        bar = progress_bar("steady whirl, pseudo-time steps", None, "steps", leave=False)
    newton_it = settings.newton.max_iterations
    stalled = False
    caps = (settings.newton.max_rotation, settings.newton.max_translation)
    predictor = SecantPredictor(head, settings.predictor)
    predictor.record(state, omega)
    try:
        for k in range(settings.max_steps):
            c = ctl.c
            damper.c = c
            damper.set_previous(state)
            start, omega_start = predictor.start(state, omega, 1.0 / c)
            res_step = _bordered_newton(
                model,
                drag,
                centrifugal,
                start,
                omega_start,
                damper,
                head,
                ref,
                torque_ref,
                tol,
                newton_it,
                *caps,
                (
                    settings.stall_iterations
                    if settings.stall_retries or not (history and not history[-1].converged)
                    else 0  # a retry after a failed step: the full iteration budget
                ),
                takeup,
                settings.gap_limit,
                settings.stall_fraction,
                settings.patience,
            )
            history.append(
                IncrementRecord(
                    1.0, 1.0 / c, res_step.iterations, res_step.residuals, res_step.converged
                )
            )
            if bar is not None:
                bar.update(1)
            if not res_step.converged:
                if ctl.failed():
                    message = stall_message(k)
                    stalled = True
                    break
                continue
            motion = float(np.max(np.abs(res_step.state.positions - state.positions))) / length
            state, omega = res_step.state, res_step.omega
            predictor.record(state, omega, 1.0 / c)
            xs.append(state.positions.copy())
            qs.append(state.quaternions.copy())
            oms.append(omega)
            taus.append(taus[-1] + 1.0 / c)
            # true residual without the regularisation
            plain_r, _, plain_terms = model.residual(state, 1.0, False)
            res = max(
                scaled_norm(plain_r, length) / ref,
                abs(_total_torque(model, drag, plain_terms, state.positions)) / torque_ref,
            )
            if bar is not None:
                bar.set_postfix(residual=f"{res:.1e}", omega=f"{omega:.3g}")
            if ctl.plain_due(res):
                final = _bordered_newton(
                    model,
                    drag,
                    centrifugal,
                    state,
                    omega,
                    None,
                    head,
                    ref,
                    torque_ref,
                    tol,
                    newton_it,
                    *caps,
                    0,  # the decisive solve: the full budget
                    takeup,
                    settings.gap_limit,
                    1.0,
                    settings.patience,  # but not once it has stopped making progress
                )
                history.append(
                    IncrementRecord(1.0, np.inf, final.iterations, final.residuals, final.converged)
                )
                if final.converged:
                    state, omega = final.state, final.omega
                    xs.append(state.positions.copy())
                    qs.append(state.quaternions.copy())
                    oms.append(omega)
                    # the unregularised solve (infinite pseudo-time) one more step on, so that
                    # the pseudo-times stay strictly increasing (a judgement, for time axes)
                    taus.append(taus[-1] + 1.0 / c)
                    status = Status.CONVERGED
                    message = (
                        f"steady whirl at {omega:.4g} rad/s ({omega * 30 / np.pi:.4g} rpm) by "
                        f"pseudo-transient continuation in {k + 1} steps and a final Newton "
                        f"solve ({final.iterations} iterations)"
                    )
                    break
                ctl.plain_failed(res)
            ctl.converged(
                residual=res,
                last_residual=last_res,
                motion=motion,
                iterations=res_step.iterations,
            )
            last_res = res
        else:
            message = (
                f"no steady whirl found in {settings.max_steps} pseudo-time steps (residual "
                f"{last_res:.2e}); raise solver.max_increments or refine the mesh"
            )
    finally:
        if bar is not None:
            bar.close()
    if stalled and (settings.failure_margin > 0 or settings.newton.max_translation is not None):
        # the march with the failure memory and the translation cap ran into a state that no
        # regularisation gets out of (the whirl rate is not regularised): march again without
        # them, as before both were introduced (coarse meshes, e.g. examples/sweeps/quick.toml)
        retry = solve_whirl(
            model,
            drag,
            centrifugal,
            head=head,
            omega0=omega0,
            initial=initial,
            settings=replace(
                settings,
                failure_margin=0.0,
                newton=replace(settings.newton, max_translation=None),
            ),
            progress=progress,
            raise_on_failure=raise_on_failure,
            takeup=takeup,
        )
        for h in history:
            h.converged = False  # the discarded march counts as wasted effort
        retry.history = history + retry.history
        retry.wall_time = time.perf_counter() - t0
        retry.diagnostics["effort"] = iteration_effort(
            [(h.iterations, h.converged) for h in retry.history], retry.wall_time
        )
        return retry
    drag.frame_rotation = omega
    if centrifugal is not None:
        centrifugal.omega = omega
    if takeup is not None:
        takeup.omega = omega
    for ld in model.loads:
        if isinstance(ld, WhirlFriction):
            ld.frame_rotation = omega
    return finish_march(
        model,
        (xs, qs, taus),
        history,
        (status, message),
        t0,
        {
            "omega": omega,
            "omega_history": np.array(oms),
            "torque_reference": torque_ref,  # N m: |T| / torque_reference <= tolerance
            "tolerance": tol,
            "initial_damping": c0,
            "damping": ctl.c,
        },
        stability_check=stability_check,
        raise_on_failure=raise_on_failure,
    )
