"""The paper's assumption 3 (no tensile and no torsional elasticity) in the scenario: the
steady whirl is found, and the wrap hardly differs from the elastic fibre's (the fibre is
nearly inextensible anyway, and the air exerts no torque about its axis)."""

from __future__ import annotations

import numpy as np
import pytest

from vortexfiber.config import apply_overrides, load_preset
from vortexfiber.scenario import solve_scenario


@pytest.mark.slow
def test_inextensible_torsion_free_fibre_wraps_like_the_elastic_one() -> None:
    base = ["mesh.elements=150"]
    elastic = solve_scenario(apply_overrides(load_preset(), base))
    paper = solve_scenario(
        apply_overrides(
            load_preset(), [*base, "fiber.inextensible=true", "fiber.torsion_free=true"]
        )
    )
    assert paper.solution.converged
    print(
        "wrap angles elastic / assumption 3:",
        elastic.wrap.wrap_angle_deg,
        paper.wrap.wrap_angle_deg,
    )
    np.testing.assert_allclose(paper.wrap.wrap_angle_deg, elastic.wrap.wrap_angle_deg, atol=1.0)
    assert paper.omega == pytest.approx(elastic.omega, rel=0.01)
    assert paper.max_penetration <= paper.problem.allowed_penetration
