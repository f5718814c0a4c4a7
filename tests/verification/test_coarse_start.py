"""The coarse start of a steady-whirl solve (solver.coarse_elements) ends at the fine mesh's
own equilibrium: the same wrap angles, turns and whirl rate as the march on the fine mesh from
the laid-back start (docs/physics.md sec. 7), for the default scenario and the paper's
assumptions (paper-han), on 200 elements from 100, and for the default on 150 (where a quick
stall test in the fine solve once made it fail and march again from the laid-back start)."""

from __future__ import annotations

import numpy as np
import pytest

from vortexfiber.config import apply_overrides, load_preset
from vortexfiber.scenario import solve_scenario


@pytest.mark.slow
@pytest.mark.parametrize(
    ("preset", "elements"),
    [("mvs-viscose-19.4tex", 200), ("paper-han", 200), ("mvs-viscose-19.4tex", 150)],
)
def test_coarse_start_reaches_the_direct_march_equilibrium(preset: str, elements: int) -> None:
    runs = []
    for coarse in (0, 100):
        s = apply_overrides(
            load_preset(preset), [f"mesh.elements={elements}", f"solver.coarse_elements={coarse}"]
        )
        runs.append(solve_scenario(s, stability_check=False))
    direct, started = runs
    assert direct.solution.converged and started.solution.converged
    info = started.diagnostics["coarse_start"]
    assert info["elements"] == 100 and info["fine_solve_from_it_failed"] is None
    assert "coarse_start" not in direct.diagnostics
    # the same equilibrium to within the solves' tolerance, not merely the mesh error
    np.testing.assert_allclose(
        started.wrap.wrap_angle_deg, direct.wrap.wrap_angle_deg, rtol=0, atol=0.01
    )
    assert started.wrap.total_turns == pytest.approx(direct.wrap.total_turns, abs=1e-3)
    assert started.omega == pytest.approx(direct.omega, rel=1e-6)

    # and the fine solve from the coarse start is short: the march ran on the coarse mesh (in
    # Newton iterations, 2026-12-25: 258 / 108 / 129 against 1996 / 1767 / 1664; paper-han's
    # fine solve creeps through 139 mostly one-iteration steps, the direct march takes 301)
    def iterations(run) -> int:
        return sum(h.iterations for h in run.solution.history)

    assert iterations(started) < 0.25 * iterations(direct)
