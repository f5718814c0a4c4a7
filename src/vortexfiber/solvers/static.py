"""Static equilibrium by stepwise loading with Newton iteration (the paper's sec. 2, 3.1).

The load factor goes from 0 to 1 in increments; each increment is solved by Newton-Raphson
(:mod:`vortexfiber.solvers.newton`) from a secant predictor. A failed increment is retried with
half the step; easy increments let the step grow. The result carries the state at every
converged increment and the full convergence history.

**Continuation** (``initial=``). From a given state ``q0`` the loads are not ramped from zero:
the path is the Newton homotopy ``r(q, 1) - (1 - lambda) r(q0, 1) = 0`` (Allgower & Georg 1990,
sec. 1.2), whose solution at ``lambda = 0`` is ``q0`` itself. When ``q0`` is an equilibrium of
other loads, this ramps linearly from those loads to the model's. Prescribed DOFs go linearly
from their values in ``q0`` to the model's values at load factor 1 (rotations along the
geodesic), so a state that already has them keeps them.

**Stability.** A converged solution is checked by
:func:`vortexfiber.solvers.stability.tangent_stability` (``StaticSettings.stability_check``):
an unstable equilibrium gets the status ``unstable`` and a message saying how to reach the
stable branch.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from vortexfiber.errors import InputError, SolverError
from vortexfiber.problem import Model
from vortexfiber.rod.mesh import RodState
from vortexfiber.rod.rotations import quat_conj, quat_exp, quat_log, quat_mul
from vortexfiber.solvers.newton import NewtonSettings, newton, scaled_norm, solve_scales
from vortexfiber.solvers.stability import check_stability
from vortexfiber.solvers.status import IncrementRecord, Status

__all__ = ["StaticSettings", "StaticSolution", "solve_static"]


@dataclass(frozen=True, kw_only=True)
class StaticSettings:
    """Stepwise loading settings.

    increments : initial number of equal load increments (the first step is 1/increments).
    max_increments : attempts allowed in total (converged plus cut).
    min_step : smallest load-factor step before giving up.
    max_step : largest load-factor step after growth.
    growth : step growth factor after an increment that converged in at most
        ``easy_iterations`` iterations.
    predictor : start each increment from the secant extrapolation of the last two.
    geometric_update : rotate element chords with their nodes in the Newton update when only
        one node has fixed positions (see :func:`vortexfiber.rod.assembly.update_state_geometric`).
    newton : the Newton settings of each increment.
    stability_check : check the stability of the converged equilibrium (the eigenvalues of the
        tangent nearest zero, see :func:`vortexfiber.solvers.stability.tangent_stability`);
        an unstable one gets the status ``unstable``. About one Newton iteration's cost.
    """

    increments: int = 1
    max_increments: int = 1000
    min_step: float = 1e-6
    max_step: float = 1.0
    growth: float = 2.0
    easy_iterations: int = 6
    predictor: bool = True
    geometric_update: bool = True
    newton: NewtonSettings = field(default_factory=NewtonSettings)
    stability_check: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.increments, int | np.integer) or self.increments < 1:
            raise InputError(f"increments must be an integer >= 1, got {self.increments!r}")
        if not 0 < self.min_step <= self.max_step <= 1:
            raise InputError("need 0 < min_step <= max_step <= 1")
        if self.growth < 1:
            raise InputError(f"growth must be >= 1, got {self.growth}")


@dataclass
class StaticSolution:
    """Result of :func:`solve_static`.

    positions : (steps, n, 3) node positions (m) at each stored load factor (the first entry
        is the reference state at load factor 0).
    quaternions : (steps, n, 4) node rotations.
    load_factors : (steps,).
    history : one :class:`IncrementRecord` per attempted increment (also the cut ones).
    diagnostics : ``"stability"`` holds the :class:`StabilityCheck` of the final state when
        it was checked.
    """

    model: Model
    positions: np.ndarray
    quaternions: np.ndarray
    load_factors: np.ndarray
    status: Status
    message: str
    history: list[IncrementRecord]
    wall_time: float
    diagnostics: dict = field(default_factory=dict)

    @property
    def state(self) -> RodState:
        """The final state."""
        return RodState(self.positions[-1], self.quaternions[-1])

    @property
    def converged(self) -> bool:
        """A stable equilibrium was found (False for ``unstable``, see :attr:`equilibrium`)."""
        return self.status is Status.CONVERGED

    @property
    def equilibrium(self) -> bool:
        """Newton converged: the state is an equilibrium, stable or not."""
        return self.status in (Status.CONVERGED, Status.UNSTABLE)

    @property
    def lowest_eigenvalue(self) -> float | None:
        """Lowest eigenvalue of the scaled tangent from the stability check (None if not run)."""
        check = self.diagnostics.get("stability")
        return None if check is None else float(check.lowest)

    @property
    def rotations(self) -> np.ndarray:
        """Final rotation matrices (n, 3, 3); columns are the directors d1, d2, d3."""
        return self.state.rotations

    @property
    def rotation_vectors(self) -> np.ndarray:
        """Final rotation vectors (n, 3) in rad (angle in [0, pi])."""
        from vortexfiber.rod.rotations import rotation_vectors

        return rotation_vectors(self.quaternions[-1])

    @property
    def displacements(self) -> np.ndarray:
        """Final displacements from the reference configuration (n, 3), m."""
        return self.positions[-1] - self.model.rod.nodes

    @property
    def iterations(self) -> int:
        return int(sum(h.iterations for h in self.history))

    @property
    def increments(self) -> int:
        return int(sum(1 for h in self.history if h.converged))

    def summary(self) -> str:
        cuts = sum(1 for h in self.history if not h.converged)
        return (
            f"{self.status}: load factor {self.load_factors[-1]:.4g} in {self.increments} "
            f"increments ({cuts} cut), {self.iterations} Newton iterations, "
            f"{self.wall_time * 1e3:.1f} ms"
        )


def _predict(state: RodState, prev: RodState | None, ratio: float) -> RodState:
    """Secant predictor: extrapolate the last converged increment by ``ratio``."""
    if prev is None or ratio <= 0:
        return state.copy()
    x = state.positions + ratio * (state.positions - prev.positions)
    q = np.empty_like(state.quaternions)
    for i in range(len(q)):
        rel = quat_log(quat_mul(state.quaternions[i], quat_conj(prev.quaternions[i])))
        q[i] = quat_mul(quat_exp(ratio * rel), state.quaternions[i])
    return RodState(x, q)


def _continuation_impose(model: Model, start: RodState):
    """``impose(state, lam)`` moving the fixed DOFs from ``start`` to the model's values."""
    end = model.impose(start, 1.0)
    fixed = model.fixed
    rot_nodes = np.flatnonzero(fixed[:, 3:].all(axis=1))
    rel = {
        int(i): quat_log(quat_mul(end.quaternions[i], quat_conj(start.quaternions[i])))
        for i in rot_nodes
    }

    def impose(state: RodState, lam: float) -> RodState:
        x = state.positions.copy()
        q = state.quaternions.copy()
        pos = fixed[:, :3]
        x[pos] = start.positions[pos] + lam * (end.positions[pos] - start.positions[pos])
        for i, r in rel.items():
            q[i] = quat_mul(quat_exp(lam * r), start.quaternions[i])
        return RodState(x, q)

    return impose


def solve_static(
    model: Model,
    *,
    increments: int | None = None,
    settings: StaticSettings | None = None,
    initial: RodState | None = None,
    progress: bool = False,
    raise_on_failure: bool = True,
    store_increments: bool = True,
) -> StaticSolution:
    """Static equilibrium of ``model`` at load factor 1 by stepwise loading.

    Parameters
    ----------
    model : the problem.
    increments : shortcut for ``settings.increments``.
    settings : :class:`StaticSettings`.
    initial : continue from this state instead of ramping the loads from zero at the
        reference configuration: the Newton homotopy of the module docstring, in
        ``increments`` steps (one by default); prescribed DOFs go from their values in
        ``initial`` to the model's. ``load_factors`` are then the homotopy parameter.
    progress : show the progress of the load factor (:mod:`vortexfiber.progress`).
    raise_on_failure : raise :class:`SolverError` when the load cannot be applied; otherwise
        return the solution with ``status`` FAILED and the last converged state.
    store_increments : keep every converged increment (else only the first and last).
    """
    settings = settings or StaticSettings()
    if increments is not None:
        settings = StaticSettings(**{**settings.__dict__, "increments": increments})
    model.check()
    rod = model.rod
    scales = solve_scales(model, settings.geometric_update)
    length, base_force, floor = scales.length, scales.base_force, scales.floor
    anchor = scales.anchor
    t0 = time.perf_counter()

    lam = 0.0
    step = 1.0 / settings.increments
    if initial is not None:
        state = initial.copy()
        impose = _continuation_impose(model, state)
        offset = model.residual(state, 1.0, False)[0]
    else:
        state = model.impose(rod.reference_state(), 0.0)
        impose = model.impose
        offset = None
    prev: RodState | None = None
    prev_step = 0.0
    xs = [state.positions.copy()]
    qs = [state.quaternions.copy()]
    lams = [0.0]
    history: list[IncrementRecord] = []
    bar = None
    if progress:
        from vortexfiber.progress import progress_bar

        bar = progress_bar("load factor", 1.0, "", bar_format="{l_bar}{bar}| {n:.3f}/1")
    status = Status.CONVERGED
    message = "converged"
    try:
        while lam < 1.0 - 1e-14:
            if len(history) >= settings.max_increments:
                status = Status.MAX_INCREMENTS
                message = (
                    f"stopped after {len(history)} increments at load factor {lam:.4g}; "
                    "raise solver.max_increments or use fewer, larger increments"
                )
                break
            step = min(step, 1.0 - lam, settings.max_step)
            target = lam + step
            guess = _predict(state, prev, step / prev_step if prev_step > 0 else 0.0)
            if not settings.predictor:
                guess = state.copy()
            guess = impose(guess, target)

            def residual(s: RodState, tangent: bool, lam_t: float = target):
                lf = lam_t if offset is None else 1.0
                r, ab, terms = model.residual(s, lf, tangent)
                if offset is not None:
                    r = r - (1.0 - lam_t) * offset
                fext = lf * model.dead.reshape(-1)
                for t in terms:
                    fext = fext + t.force.reshape(-1)
                return r, ab, scaled_norm(fext, length)

            result = newton(residual, guess, length, settings.newton, floor, base_force, anchor)
            rec = IncrementRecord(
                load_factor=target,
                step=step,
                iterations=result.iterations,
                residuals=result.residuals,
                converged=result.converged,
                line_search_cuts=result.line_search_cuts,
            )
            history.append(rec)
            if result.converged:
                prev, prev_step = state, step
                state = result.state
                lam = target
                if store_increments or lam >= 1.0 - 1e-14:
                    xs.append(state.positions.copy())
                    qs.append(state.quaternions.copy())
                    lams.append(lam)
                if bar is not None:
                    bar.n = lam
                    bar.refresh()
                if result.iterations <= settings.easy_iterations:
                    step *= settings.growth
            else:
                step *= 0.5
                prev = None  # restart the predictor after a cut
                if step < settings.min_step:
                    status = Status.FAILED
                    message = (
                        f"static solve failed at load factor {lam:.6g}: Newton "
                        f"{result.reason} for a step of {step * 2:.3g} and the step reached "
                        f"the minimum {settings.min_step:g}. Try more increments "
                        "(solver.increments), a finer mesh, or pseudo-transient continuation"
                    )
                    break
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    if not store_increments and lams[-1] != lam:
        xs.append(state.positions.copy())
        qs.append(state.quaternions.copy())
        lams.append(lam)
    sol = StaticSolution(
        model=model,
        positions=np.array(xs),
        quaternions=np.array(qs),
        load_factors=np.array(lams),
        status=status,
        message=message,
        history=history,
        wall_time=wall,
    )
    if settings.stability_check:
        check_stability(sol)
        sol.wall_time = time.perf_counter() - t0
    if sol.status not in (Status.CONVERGED, Status.UNSTABLE) and raise_on_failure:
        raise SolverError(message)
    return sol
