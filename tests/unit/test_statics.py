"""Static solver: path independence, constraints, loads, history, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tests.conftest import newton_correction, relative_tolerance

import vortexfiber as vf
from vortexfiber.validation.cases import MATTIASSON, cantilever


def _solve(increments: int, growth: float = 1.0) -> tuple[np.ndarray, float]:
    """Final positions and their Newton correction (see tests/conftest.py)."""
    model = cantilever(20).add_force(-1, [0.0, 5.0, 0.0]).add_moment(-1, [0.0, 0.0, -1.0])
    settings = vf.StaticSettings(increments=increments, growth=growth)
    sol = vf.solve_static(model, settings=settings)
    assert sol.increments >= increments
    return sol.positions[-1], newton_correction(model, sol.state)


def test_path_independence() -> None:
    """The same equilibrium in 1, 5 or 20 increments: the positions agree to within what
    the solutions' own residuals allow (their next Newton corrections, about 1e-11 m here)
    plus round-off, not to a bound that a late last Newton step could miss."""
    (one, d1), (five, d5), (twenty, d20) = _solve(1), _solve(5), _solve(20)
    assert np.max(np.abs(one - five)) <= 2 * (d1 + d5) + 1e-12
    assert np.max(np.abs(one - twenty)) <= 2 * (d1 + d20) + 1e-12


def test_stores_every_increment_and_history() -> None:
    model = cantilever(10).add_force(-1, [0.0, 2.0, 0.0])
    sol = vf.solve_static(model, settings=vf.StaticSettings(increments=4, growth=1.0))
    np.testing.assert_allclose(sol.load_factors, [0, 0.25, 0.5, 0.75, 1.0])
    assert sol.positions.shape == (5, 11, 3)
    assert all(h.converged for h in sol.history)
    # each increment stopped by the solver's criterion (tolerance or round-off floor of
    # EA = 1e7, from the problem's stiffness and load, not from this machine)
    assert all(h.residuals[-1] <= relative_tolerance(model) for h in sol.history)
    assert sol.status is vf.Status.CONVERGED
    assert "converged" in sol.summary()


def test_distributed_load_matches_resultant() -> None:
    # a small uniform load q on a cantilever: linear theory tip deflection q L^4 / (8 EI)
    model = cantilever(40).add_distributed_force([0.0, 1e-3, 0.0])
    sol = vf.solve_static(model)
    assert sol.positions[-1, -1, 1] == pytest.approx(1e-3 / 8, rel=2e-3)


def test_prescribed_rotation_rolls_up() -> None:
    # rotating the tip by pi about z with its position free equals an end moment problem
    model = cantilever(10)
    model.prescribe(-1, rotation=[0.0, 0.0, math.pi / 2])
    model.fix(-1, "x y z")  # tip position held too
    model.prescribe(-1, displacement=[0.0, 0.0, 0.0])
    sol = vf.solve_static(model)
    np.testing.assert_allclose(sol.positions[-1, -1], [1.0, 0.0, 0.0], atol=1e-12)
    assert sol.rotation_vectors[-1, 2] == pytest.approx(math.pi / 2, abs=1e-12)


def test_pin_and_planar_constraints() -> None:
    # simply supported beam (pin + roller) under a mid-span force: linear deflection P L^3/48EI
    nodes = np.linspace([0, 0, 0], [1.0, 0, 0], 41)
    model = vf.Model(vf.Rod(nodes, vf.Section(EA=1e7, GA=1e7, EI=1.0, GJ=1.0)))
    model.fix(0, "x y z rx ry").fix(-1, "y z rx ry")
    model.add_force(20, [0.0, -1e-4, 0.0])
    sol = vf.solve_static(model)
    assert sol.positions[-1, 20, 1] == pytest.approx(-1e-4 / 48, rel=1e-3)


def test_inextensible_and_torsion_free_options() -> None:
    nodes = np.linspace([0, 0, 0], [1.0, 0, 0], 51)
    section = vf.Section(EA=1.0, EI=1.0, GJ=0.0, torsion_free=True, inextensible=True)
    model = vf.Model(vf.Rod(nodes, section)).clamp(0).add_force(-1, [0.0, 10.0, 3.0])
    sol = vf.solve_static(model, increments=2)
    strains, _ = model.rod.strains(sol.state)
    assert np.max(np.abs(strains)) < 1e-4  # inextensible and unshearable
    # torsion-free: the twist carries no moment, and a planar load stays as accurate
    model2 = vf.Model(vf.Rod(nodes, section)).clamp(0).add_force(-1, [0.0, 10.0, 0.0])
    tip = vf.solve_static(model2).positions[-1, -1]
    assert tip[1] == pytest.approx(MATTIASSON[10][0], rel=1e-3)


def test_failure_raises_with_advice() -> None:
    model = cantilever(10).add_force(-1, [0.0, 50.0, 0.0])
    settings = vf.StaticSettings(
        increments=1, min_step=0.5, max_step=1.0, newton=vf.NewtonSettings(max_iterations=2)
    )
    with pytest.raises(vf.SolverError, match=r"load factor .*increments"):
        vf.solve_static(model, settings=settings)
    sol = vf.solve_static(model, settings=settings, raise_on_failure=False)
    assert sol.status is vf.Status.FAILED
    assert sol.load_factors[-1] < 1.0


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: vf.Section(EA=-1.0, EI=1.0, GJ=1.0), "EA"),
        (lambda: vf.Section(EA=1.0, EI=0.0, GJ=1.0), "EI"),
        (lambda: vf.Section(EA=1.0, EI=1.0, GJ=float("nan")), "GJ"),
        (
            lambda: vf.Rod([[0, 0, 0], [0, 0, 0], [1, 0, 0]], vf.Section(EA=1, EI=1, GJ=1)),
            "coincide",
        ),
        (lambda: vf.Rod([[0, 0, 0]], vf.Section(EA=1, EI=1, GJ=1)), "n >= 2"),
        (lambda: vf.Rod([[0, 0, 0], [np.nan, 0, 0]], vf.Section(EA=1, EI=1, GJ=1)), "NaN"),
        (lambda: cantilever(4).add_force(-1, [np.nan, 0, 0]), "NaN"),
        (lambda: cantilever(4).add_force(7, [1, 0, 0]), "out of range"),
        (lambda: cantilever(4).fix(0, "w"), "unknown DOF"),
        (lambda: vf.StaticSettings(increments=0), "increments"),
        (lambda: vf.NewtonSettings(line_search="wolfe"), "line_search"),
    ],
)
def test_bad_input_is_named(build, match: str) -> None:
    with pytest.raises(vf.InputError, match=match):
        build()


def test_unconstrained_model_is_rejected() -> None:
    nodes = np.linspace([0, 0, 0], [1.0, 0, 0], 5)
    model = vf.Model(vf.Rod(nodes, vf.Section(EA=1, EI=1, GJ=1))).add_force(-1, [0, 1, 0])
    with pytest.raises(vf.ModelError, match="rigid-body"):
        vf.solve_static(model)
    model.pin(0)  # rotations still free
    with pytest.raises(vf.ModelError, match="rigid-body"):
        vf.solve_static(model)


@pytest.mark.parametrize("search", ["residual", "monotone"])
def test_line_search_variants_converge(search: str) -> None:
    model = cantilever(20).add_force(-1, [0.0, 3.0, 0.0])
    settings = vf.StaticSettings(increments=4, newton=vf.NewtonSettings(line_search=search))
    sol = vf.solve_static(model, settings=settings)
    assert sol.positions[-1, -1, 1] == pytest.approx(MATTIASSON[3][0], rel=2e-3)


def test_lumped_inertia_sums_to_rod_mass() -> None:
    section = vf.Section.circular(diameter=10.56e-6, E=9.9e9, density=1520.0)
    rod = vf.Rod(np.linspace([0, 0, 0], [0.038, 0, 0], 39), section)
    mass, inertia = rod.lumped_inertia()
    assert mass.sum() == pytest.approx(1520.0 * math.pi * 10.56e-6**2 / 4 * 0.038, rel=1e-12)
    assert np.all(inertia > 0)
