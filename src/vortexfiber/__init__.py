"""vortexfiber: flexible textile fibres as elastic thin rods in jet vortex spinning airflow.

The rod model follows Han, Gao & Chen (elastic thin-rod finite element model of a free-end
fibre in jet vortex spinning): nodes with six degrees of freedom on rigid micro-segments, joined
by elastic thin-rod elements, loads lumped at the nodes, statics by stepwise loading with Newton
iteration.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

from vortexfiber.errors import ConfigError, InputError, ModelError, SolverError, VortexfiberError
from vortexfiber.problem import Model
from vortexfiber.rod.mesh import Rod, RodState, arc_nodes
from vortexfiber.rod.section import Section
from vortexfiber.solvers.newton import NewtonSettings
from vortexfiber.solvers.static import StaticSettings, StaticSolution, solve_static
from vortexfiber.solvers.status import Status

__version__ = "0.1.0"

if TYPE_CHECKING:
    from vortexfiber.config import Scenario
    from vortexfiber.run import RunOutputs

# the scenario layer (configuration, the vortex-spinning problem, the run pipeline) loads on
# first use, so that `import vortexfiber` for the rod core stays light
_LAZY = {
    "load_preset": "vortexfiber.config",
    "load_scenario": "vortexfiber.config",
    "apply_overrides": "vortexfiber.config",
    "list_presets": "vortexfiber.config",
    "Scenario": "vortexfiber.config",
    "solve_scenario": "vortexfiber.scenario",
}


def run_scenario(scenario: Scenario, out: str | os.PathLike[str], **kwargs: Any) -> RunOutputs:
    """Solve a scenario and write its outputs: :func:`vortexfiber.run.run`."""
    from vortexfiber.run import run

    return run(scenario, out, **kwargs)


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'vortexfiber' has no attribute {name!r}")


__all__ = [
    "ConfigError",
    "InputError",
    "Model",
    "ModelError",
    "NewtonSettings",
    "Rod",
    "RodState",
    "Scenario",
    "Section",
    "SolverError",
    "StaticSettings",
    "StaticSolution",
    "Status",
    "VortexfiberError",
    "__version__",
    "apply_overrides",
    "arc_nodes",
    "list_presets",
    "load_preset",
    "load_scenario",
    "run_scenario",
    "solve_scenario",
    "solve_static",
]
