"""exuhoist: friction-hoist balance-rope dynamics on the Exudyn multibody engine."""
from .scenario import Scenario, ScenarioError
from .mesh import balance_rope_mesh, BalanceRopeMesh
from .trip import Trip
from .api import solve_static, simulate, resume, NotBuiltError
from .solution import StaticSolution, Solution, load
from .studies import sweep
from .options import SolverOptions, OutputOptions, ExudynOptions, NumpyOptions

__version__ = "0.1.0"
__all__ = ["Scenario", "ScenarioError", "balance_rope_mesh", "BalanceRopeMesh", "Trip",
           "solve_static", "simulate", "resume", "NotBuiltError", "StaticSolution", "Solution", "load",
           "sweep", "SimulationError", "SolverOptions", "OutputOptions", "ExudynOptions",
           "NumpyOptions"]


def __getattr__(name):
    if name == "SimulationError":       # a failed integration (its .partial keeps the results)
        from .progress import SimulationError
        return SimulationError
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _source_checkout_validation():
    """``exuhoist.validation`` in a source checkout: the suite lives in the top-level
    ``validation/`` folder, which pyproject.toml installs as the subpackage
    ``exuhoist/validation``; this mounts the checkout's folder under the same name, so that
    one import path serves the checkout and the installed package."""
    import importlib.util
    import sys
    from pathlib import Path
    here = Path(__file__).resolve().parent
    src = here.parent / "validation"
    name = __name__ + ".validation"
    if (name in sys.modules or (here / "validation").is_dir()
            or not (here.parent / "pyproject.toml").is_file()
            or not (src / "__init__.py").is_file()):
        return
    spec = importlib.util.spec_from_file_location(name, src / "__init__.py",
                                                  submodule_search_locations=[str(src)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    globals()["validation"] = module


_source_checkout_validation()
