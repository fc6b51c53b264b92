"""The public names a user's Exudyn script imports resolve to the objects that implement them."""
import re

import pytest

import exudyn  # noqa: F401  (a required dependency)


def test_plugin_exports_the_builders():
    import exuhoist.plugin as plugin
    from exuhoist.plugin import hoist, run, static
    for name in plugin.__all__:
        assert getattr(plugin, name) is not None, name
    assert plugin.add_hoist is hoist.add_hoist
    assert plugin.solve_static is static.solve_static
    assert plugin.simulate is run.simulate
    with pytest.raises(AttributeError):
        plugin.no_such_builder


def test_simulation_error_is_public():
    import exuhoist
    from exuhoist.errors import SimulationError
    assert exuhoist.SimulationError is SimulationError
    assert issubclass(SimulationError, RuntimeError)


@pytest.mark.parametrize("call, words", [
    (lambda ex: ex.simulate(ex.Scenario.paper(), 0.1, backend="numpy", moving_mesh=True),
     "moving_mesh"),
    (lambda ex: ex.simulate(ex.Scenario.paper(), 0.1, checkpoint_evry=3.0), "checkpoint_evry"),
    (lambda ex: ex.NumpyBackend(moving_mesh=True), "moving_mesh"),
    (lambda ex: ex.ExudynBackend(quadratic_velocity=False), "quadratic_velocity"),
    (lambda ex: ex.resume("no-such-run", h=0.01), "'h'"),
])
def test_simulate_refuses_an_option_it_does_not_take(call, words):
    """A backend's option given to the other backend or to simulate itself, a misspelt one, or
    a run's own step given to resume, is refused before any work (the static solve alone takes
    seconds) instead of failing deep inside or being ignored."""
    import exuhoist
    with pytest.raises(TypeError, match=words):
        call(exuhoist)


PUBLIC_MODULES = ("exuhoist", "exuhoist.plugin", "exuhoist.modes", "exuhoist.studies")


@pytest.mark.parametrize("name", PUBLIC_MODULES)
def test_every_exported_name_exists_and_is_documented(name):
    """Each name of a public module's __all__ resolves, once, and docs/api.md lists it (as
    ``name`` or ``name(...)`` in a table row)."""
    import importlib
    from pathlib import Path
    module = importlib.import_module(name)
    assert len(module.__all__) == len(set(module.__all__)), name
    page = (Path(__file__).resolve().parents[1] / "docs" / "api.md").read_text()
    section = page.split(f"## `{name}`", 1)[1].split("\n## ", 1)[0]
    undocumented = [n for n in module.__all__
                    if getattr(module, n) is None or not re.search(rf"\| `{n}[`(]", section)]
    assert not undocumented, (name, undocumented)


def test_the_top_level_names_are_the_implementing_objects():
    import exuhoist
    from exuhoist import errors
    from exuhoist.model.ropes import costello
    from exuhoist.results import compare, export, solution
    for n in ("ScenarioError", "ConstructionError", "ResourceError", "RunFolderError",
              "SolutionFileError", "NotBuiltError", "StaticSolveError", "SimulationError",
              "MassBaseError", "TimeGridWarning", "InconsistentStartWarning"):
        assert getattr(exuhoist, n) is getattr(errors, n), n
    assert exuhoist.costello is costello and exuhoist.load is solution.load
    assert exuhoist.export is export.export and exuhoist.compare is compare.compare
    assert exuhoist.plugin.StaticSolveError is errors.StaticSolveError
    assert exuhoist.plugin.MassBaseError is errors.MassBaseError


def test_the_composing_helpers_are_exported():
    import inspect
    import exuhoist.plugin as plugin
    from exuhoist.plugin import cable, hoisting_rope, initial_conditions, reactions
    from exuhoist.plugin import linearise as linearise_function
    assert plugin.dynamic_settings is cable.dynamic_settings
    assert plugin.attach_cable_end is cable.attach_cable_end
    assert plugin.u_loop_curve is cable.u_loop_curve and plugin.CableItems is cable.CableItems
    assert plugin.prescribe_coordinate is hoisting_rope.prescribe_coordinate
    assert plugin.check_consistent_start is initial_conditions.check_consistent_start
    assert plugin.reaction_force is reactions.reaction_force
    assert inspect.isfunction(linearise_function) and linearise_function.__name__ == "linearise"


def test_linearise_stays_the_function_whatever_was_imported_first():
    """plugin.linearise shares its module's name: importing the module first (as the backend
    registry does) must not make ``from exuhoist.plugin import linearise`` the module."""
    import subprocess
    import sys
    code = ("import importlib, inspect; importlib.import_module('exuhoist.plugin.linearise'); "
            "import exuhoist.modes; from exuhoist.plugin import linearise; "
            "print(inspect.isfunction(linearise))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "True"


def test_modes_and_studies_export_no_internals():
    import exuhoist
    import exuhoist.modes as modes
    import exuhoist.studies as studies
    assert not {"ReducedPencil", "EnergySplit", "classify", "SHORT", "FAMILY_MIN",
                "rows_to_csr"} & set(modes.__all__)
    assert not [n for n in (*modes.__all__, *studies.__all__) if n.startswith("_")]
    assert studies.sweep is exuhoist.sweep
    from exuhoist.studies import sweeps
    assert set(sweeps.__all__) <= set(studies.__all__)
    assert {"identify", "run_folder"} <= set(studies.__all__)
    assert studies.identify is exuhoist.identify


def test_each_backend_simulate_takes_only_its_own_backend():
    import exuhoist
    from exuhoist.plugin import run as plugin_run
    from exuhoist.reference import run as reference_run
    sc = exuhoist.Scenario.paper()
    with pytest.raises(TypeError, match="NumpyBackend"):
        reference_run.simulate(sc, 0.1, backend=exuhoist.ExudynBackend())
    with pytest.raises(TypeError, match="ExudynBackend"):
        plugin_run.simulate(sc, 0.1, backend=exuhoist.NumpyBackend())
