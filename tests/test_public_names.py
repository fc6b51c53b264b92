"""The public names a user's Exudyn script imports resolve to the objects that implement them."""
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
