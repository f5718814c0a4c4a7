"""vortexfiber: flexible textile fibres as elastic thin rods in jet vortex spinning airflow.

The rod model follows Han, Gao & Chen (elastic thin-rod finite element model of a free-end
fibre in jet vortex spinning): nodes with six degrees of freedom on rigid micro-segments, joined
by elastic thin-rod elements, loads lumped at the nodes, statics by stepwise loading with Newton
iteration.
"""

from vortexfiber.errors import ConfigError, InputError, ModelError, SolverError, VortexfiberError
from vortexfiber.problem import Model
from vortexfiber.rod.mesh import Rod, RodState, arc_nodes
from vortexfiber.rod.section import Section
from vortexfiber.solvers.newton import NewtonSettings
from vortexfiber.solvers.static import StaticSettings, StaticSolution, solve_static
from vortexfiber.solvers.status import Status

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "InputError",
    "Model",
    "ModelError",
    "NewtonSettings",
    "Rod",
    "RodState",
    "Section",
    "SolverError",
    "StaticSettings",
    "StaticSolution",
    "Status",
    "VortexfiberError",
    "__version__",
    "arc_nodes",
    "solve_static",
]
