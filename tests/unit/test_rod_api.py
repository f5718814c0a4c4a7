"""The rod API on a newcomer's path: continuation from a given state, signed modal eigenvalues,
a clear error for a section without rotary inertia, the BLAS thread limit of small dense
eigenproblems."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from tests.conftest import newton_correction
from threadpoolctl import threadpool_info

import vortexfiber as vf
from vortexfiber.errors import InputError
from vortexfiber.solvers import modes as modes_module
from vortexfiber.solvers.dynamic import DynamicSettings, solve_dynamic
from vortexfiber.solvers.modes import natural_modes
from vortexfiber.validation.cases import MATTIASSON, cantilever


def _correction(sol: vf.StaticSolution) -> float:
    """The next Newton step's size from a solution (tests/conftest.py): two converged states
    of one equilibrium agree to within the sum of theirs, on any machine."""
    return newton_correction(sol.model, sol.state)


def _tip_force_model(load: float, n: int = 20) -> vf.Model:
    return cantilever(n).add_force(-1, [0.0, load, 0.0])


def test_continuation_from_a_solution_matches_a_direct_solve_in_fewer_iterations() -> None:
    """Mattiasson's cantilever at P L^2/EI = 3, continued to 4: the same state as a direct
    solve from the reference configuration, in far fewer Newton iterations."""
    low = vf.solve_static(_tip_force_model(3.0), increments=3)
    direct = vf.solve_static(_tip_force_model(4.0), increments=4)
    cont = vf.solve_static(_tip_force_model(4.0), initial=low.state)
    assert cont.converged and direct.converged
    bound = 2 * (_correction(cont) + _correction(direct)) + 1e-12
    np.testing.assert_allclose(cont.positions[-1], direct.positions[-1], rtol=0, atol=bound)
    # the published tip deflection (Mattiasson 1981, Table 1) on 20 elements
    v_ref, u_ref, _ = MATTIASSON[4]
    tip = cont.positions[-1, -1]
    assert tip[1] == pytest.approx(v_ref, rel=2e-3)
    assert 1.0 - tip[0] == pytest.approx(u_ref, rel=3e-3)
    # continuation: one increment from the start state (no ramp from zero load)
    assert cont.increments == 1
    assert cont.positions[0] == pytest.approx(low.positions[-1])
    assert 2 * cont.iterations <= direct.iterations, (cont.iterations, direct.iterations)
    # in two increments the path goes through the equilibrium at 3.5 (from the start state's
    # loads to the model's), not through 2 (a ramp from zero)
    half = vf.solve_static(_tip_force_model(4.0), initial=low.state, increments=2)
    mid = vf.solve_static(_tip_force_model(3.5), increments=3)
    assert half.load_factors.tolist() == [0.0, 0.5, 1.0]
    from vortexfiber.rod.mesh import RodState

    halfway = RodState(half.positions[1], half.quaternions[1])
    bound = 2 * (newton_correction(mid.model, halfway) + _correction(mid)) + 1e-12
    np.testing.assert_allclose(half.positions[1], mid.positions[-1], rtol=0, atol=bound)


def test_continuation_keeps_prescribed_values() -> None:
    """A prescribed tip displacement is held through the continuation (not reset to the
    reference at load factor 0), and a changed one is reached as by a direct solve."""
    pull = np.array([0.0, 0.3, 0.0])

    def model(disp: np.ndarray) -> vf.Model:
        return cantilever(16).prescribe(-1, displacement=disp).add_force(8, [0.0, 0.5, 0.0])

    first = vf.solve_static(model(pull), increments=2)
    again = vf.solve_static(model(pull), initial=first.state)
    ref_tip = np.array([1.0, 0.0, 0.0])
    for x in again.positions:
        np.testing.assert_allclose(x[-1], ref_tip + pull, atol=1e-14)
    bound = 2 * (_correction(again) + _correction(first)) + 1e-12
    np.testing.assert_allclose(again.positions[-1], first.positions[-1], rtol=0, atol=bound)
    assert again.iterations <= 1  # already an equilibrium
    # a larger pull, continued from the first: the prescribed value moves 0.3 -> 0.4 m
    more = np.array([0.0, 0.4, 0.0])
    cont = vf.solve_static(model(more), initial=first.state)
    direct = vf.solve_static(model(more), increments=2)
    np.testing.assert_allclose(cont.positions[-1, -1], ref_tip + more, atol=1e-14)
    bound = 2 * (_correction(cont) + _correction(direct)) + 1e-12
    np.testing.assert_allclose(cont.positions[-1], direct.positions[-1], rtol=0, atol=bound)


def _pinned_column(n: int, load: float) -> tuple[vf.Model, float]:
    """Pinned-pinned column (L = 1, EI = 1, m = 1) under an axial end force ``load * P_E``."""
    nodes = np.linspace([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], n + 1)
    stiff = 1e7
    section = vf.Section(
        EA=stiff,
        GA=stiff,
        EI=1.0,
        GJ=1.0,
        mass_per_length=1.0,
        rotary_inertia=(2e-7, 1e-7, 1e-7),  # rhoI = m EI / EA: a homogeneous section
    )
    model = vf.Model(vf.Rod(nodes, section)).pin(0).fix(0, "rx").fix(-1, "y z")
    p_euler = math.pi**2
    model.add_force(-1, [-load * p_euler, 0.0, 0.0])
    return model, p_euler


@pytest.mark.parametrize("ratio", [0.5, 1.25])
def test_modes_of_a_compressed_column_keep_their_sign(ratio: float) -> None:
    """Pinned-pinned column: omega_1^2 = (pi/L)^4 EI/m (1 - P/P_E) (Timoshenko & Gere 1961,
    sec. 2.20), negative above the Euler load; returned as such, not clipped to 0."""
    model, _ = _pinned_column(40, ratio)
    sol = vf.solve_static(model)
    modes = natural_modes(model, sol.state, count=2)
    expected = math.pi**4 * (1.0 - ratio)
    assert modes.omega_squared[0] == pytest.approx(expected, rel=1e-2)
    assert modes.omega_squared[1] == pytest.approx(expected, rel=1e-2)  # the other plane
    if ratio > 1:
        assert sol.status is vf.Status.UNSTABLE
        assert modes.omega[0] == pytest.approx(-math.sqrt(-expected), rel=1e-2)
        assert not modes.stable[0]
        assert modes.frequency_hz[0] < 0
    else:
        assert sol.converged
        assert modes.omega[0] == pytest.approx(math.sqrt(expected), rel=1e-2)
        assert modes.stable.all()


def test_section_without_rotary_inertia_is_a_clear_error() -> None:
    section = vf.Section(EA=1e4, GA=1e4, EI=1.0, GJ=1.0, mass_per_length=1.0)
    nodes = np.linspace([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 11)
    model = vf.Model(vf.Rod(nodes, section)).clamp(0)
    with pytest.raises(InputError, match=r"natural_modes: .*Section\.rotary_inertia"):
        natural_modes(model)
    with pytest.raises(InputError, match=r"solve_dynamic: .*Section\.diameter"):
        solve_dynamic(model, settings=DynamicSettings(t_end=1e-3, dt=1e-4))
    # with the homogeneous section's rotary inertia (rhoI = m EI / EA) the cantilever's first
    # bending frequency is Euler-Bernoulli's 1.87510^2 sqrt(EI / (m L^4)) rad/s
    full = vf.Section(
        EA=1e4, GA=1e4, EI=1.0, GJ=1.0, mass_per_length=1.0, rotary_inertia=(2e-4, 1e-4, 1e-4)
    )
    omega = natural_modes(vf.Model(vf.Rod(nodes, full)).clamp(0), count=1).omega[0]
    assert omega == pytest.approx(1.8751040687**2, rel=1e-2)


def _blas_threads() -> list[int]:
    return [int(p["num_threads"]) for p in threadpool_info() if p["user_api"] == "blas"]


def test_small_dense_eigenproblems_run_on_one_blas_thread(monkeypatch) -> None:
    """natural_modes calls LAPACK with the BLAS pools limited to one thread, and restores them."""
    seen: list[list[int]] = []
    real_eigh = scipy.linalg.eigh

    def eigh(*args, **kwargs):
        seen.append(_blas_threads())
        return real_eigh(*args, **kwargs)

    monkeypatch.setattr(modes_module.scipy.linalg, "eigh", eigh)
    before = _blas_threads()
    assert before, "threadpoolctl finds no BLAS library"
    model, _ = _pinned_column(10, 0.0)
    modes = natural_modes(model, count=1)
    assert seen == [[1] * len(before)]
    assert _blas_threads() == before
    assert modes.omega[0] == pytest.approx(math.pi**2, rel=2e-2)


def _scaled_dense(model: vf.Model, state) -> np.ndarray:
    from tests.conftest import dense_tangent

    from vortexfiber.solvers.stability import _metric

    free = ~model.fixed_mask()
    s = 1.0 / np.sqrt(_metric(model)[free])
    return s[:, None] * dense_tangent(model, state)[np.ix_(free, free)] * s[None, :]


def test_stability_check_of_a_non_symmetric_tangent_matches_dense_eigenvalues() -> None:
    """A column in an axial flow (air drag: a non-symmetric tangent) with unequal bending
    stiffnesses, compressed between its two Euler loads: one negative eigenvalue. The sparse
    shift-invert check agrees with the dense QZ eigenvalues (a peer), and the determinant's
    sign flags the instability when the negative eigenvalue is not among those computed."""
    from vortexfiber.flow.uniform import UniformFlow
    from vortexfiber.loads.aero import AirDrag
    from vortexfiber.solvers.stability import tangent_stability

    nodes = np.linspace([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 13)
    section = vf.Section(EA=1e6, GA=1e6, EI=(1.0, 4.0), GJ=1.0)
    model = vf.Model(vf.Rod(nodes, section)).clamp(0)
    model.add_load(AirDrag(UniformFlow(velocity=(30.0, 0.0, 0.0)), 0.02))
    model.add_force(-1, [-9.0, 0.0, 0.0])  # between the Euler loads pi^2/4 and pi^2
    sol = vf.solve_static(model, settings=vf.StaticSettings(increments=4, stability_check=False))
    dense = scipy.linalg.eigvals(_scaled_dense(model, sol.state))
    negative = np.sort(dense.real[dense.real < 0])
    assert negative.size == 1
    check = tangent_stability(model, sol.state, count=4)
    assert not check.symmetric and not check.stable and check.negative == 1
    assert check.lowest == pytest.approx(negative[0], rel=1e-8)
    nearest = dense[np.argsort(np.abs(dense))[:4]]
    np.testing.assert_allclose(np.sort(check.eigenvalues.real), np.sort(nearest.real), rtol=1e-8)
    # computing only the eigenvalue nearest zero (a positive one here), the negative
    # determinant still marks the state unstable
    one = tangent_stability(model, sol.state, count=1)
    assert one.lowest == pytest.approx(nearest.real[np.argmin(np.abs(nearest))], rel=1e-8)
    assert one.lowest > 0 and one.negative == 1 and not one.stable
