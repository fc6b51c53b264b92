"""exuhoist: friction-hoist balance-rope dynamics on the Exudyn multibody engine."""
from .model.scenario import Scenario
from .model.mesh import balance_rope_mesh, BalanceRopeMesh
from .model.trip import Trip
from .api import solve_static, simulate, resume
from .errors import NotBuiltError, ScenarioError, SimulationError
from .results.solution import StaticSolution, Solution, load
from .studies.sweeps import sweep
from .run.options import SolverOptions, OutputOptions, ExudynOptions, NumpyOptions

__version__ = "0.1.0"
__all__ = ["Scenario", "ScenarioError", "balance_rope_mesh", "BalanceRopeMesh", "Trip",
           "solve_static", "simulate", "resume", "NotBuiltError", "StaticSolution", "Solution", "load",
           "sweep", "SimulationError", "SolverOptions", "OutputOptions", "ExudynOptions",
           "NumpyOptions"]

