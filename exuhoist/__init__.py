"""exuhoist: friction-hoist balance-rope dynamics on the Exudyn multibody engine."""
from .model.scenario import Scenario
from .model.mesh import balance_rope_mesh, BalanceRopeMesh
from .model.trip import Trip
from .api import solve_static, simulate, resume
from .errors import NotBuiltError, ScenarioError, SimulationError, StaticSolveError
from .results.solution import StaticSolution, Solution, load
from .studies.sweeps import sweep
from .studies.identify import identify

__version__ = "0.1.0"
__all__ = ["Scenario", "ScenarioError", "balance_rope_mesh", "BalanceRopeMesh", "Trip",
           "solve_static", "simulate", "resume", "NotBuiltError", "StaticSolution", "Solution",
           "load", "sweep", "identify", "SimulationError", "StaticSolveError", "ExudynBackend",
           "NumpyBackend"]

#: the backend classes, imported on first use (the Exudyn one imports exudyn)
_BACKENDS = {"ExudynBackend": "exuhoist.plugin.run", "NumpyBackend": "exuhoist.reference.run"}


def __getattr__(name):
    if name in _BACKENDS:
        from importlib import import_module
        return getattr(import_module(_BACKENDS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
