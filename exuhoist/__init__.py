"""exuhoist: friction-hoist balance-rope dynamics on the Exudyn multibody engine.

The public names (docs/api.md): this package's ``__all__``, and those of ``exuhoist.plugin``
(the hoist as Exudyn items, and what a rope model of one's own is composed with),
``exuhoist.modes`` (natural frequencies) and ``exuhoist.studies`` (parameter studies)."""
from .model.scenario import Scenario
from .model.mesh import balance_rope_mesh, BalanceRopeMesh
from .model.ropes import costello
from .model.trip import Trip
from .api import solve_static, simulate, resume
from .errors import (ConstructionError, IdentifiabilityWarning, IdentificationError,
                     InconsistentStartWarning, MassBaseError, NotBuiltError, RecordError,
                     ResourceError, RunFolderError, ScenarioError, SimulationError,
                     SolutionFileError, StaticSolveError, TimeGridWarning)
from .results.compare import compare
from .results.export import export
from .results.solution import StaticSolution, Solution, load
from .studies.sweeps import sweep
from .studies.identify import identify
from .studies.ensemble import ensemble

__version__ = "0.1.0"
__all__ = [
    # scenario and trip
    "Scenario", "Trip", "balance_rope_mesh", "BalanceRopeMesh", "costello",
    # solving
    "solve_static", "simulate", "resume", "ExudynBackend", "NumpyBackend",
    # results
    "Solution", "StaticSolution", "load", "export", "compare",
    # parameter studies
    "sweep", "ensemble", "identify",
    # errors and warnings
    "ScenarioError", "ConstructionError", "ResourceError", "RunFolderError",
    "SolutionFileError", "NotBuiltError", "StaticSolveError", "SimulationError",
    "MassBaseError", "RecordError", "IdentificationError", "TimeGridWarning",
    "InconsistentStartWarning", "IdentifiabilityWarning",
]

#: the backend classes, imported on first use (the Exudyn one imports exudyn)
_BACKENDS = {"ExudynBackend": "exuhoist.plugin.run", "NumpyBackend": "exuhoist.reference.run"}


def __getattr__(name):
    if name in _BACKENDS:
        from importlib import import_module
        return getattr(import_module(_BACKENDS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
