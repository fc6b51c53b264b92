"""What the Exudyn static solve says when it fails (plugin/static.py): the stage, and a remedy
that names the scenario's keys (solver.static_load_steps, mesh.element_lengths), not an API
argument; on a mesh too coarse for the loop's bend, the element length the bend needs, which
is checked here by solving that mesh.

The truths: the stage at which a solve fails, and the same hoist solved with the element
length the message gives."""
from __future__ import annotations

import pytest

exu = pytest.importorskip("exudyn")

from exuhoist import Scenario  # noqa: E402
from exuhoist.errors import StaticSolveError  # noqa: E402


def test_a_coarse_loop_says_which_elements_the_bend_needs():
    """Uniform 5 m elements (4 m in the 16 m part V): the release of the reference strain
    fails, and the message says that the bend needs elements of at most S_c/3 = 0.833 m at the
    loop; 5 m elements with 0.8 m in part V converge (the remedy holds)."""
    from exuhoist.plugin.static import solve_static
    coarse = Scenario.paper().with_updates({"mesh.element_lengths": [5.0] * 9})
    with pytest.raises(StaticSolveError) as err:
        solve_static(coarse)
    msg = str(err.value)
    assert "release of the reference strain" in msg
    assert "elements at the loop are 4 m long" in msg and "at most about S_c/3 = 0.833 m" in msg
    assert "mesh.element_lengths[4]" in msg
    fixed = coarse.with_updates({"mesh.element_lengths": [5.0, 5.0, 5.0, 5.0, 0.8, 5.0, 5.0,
                                                          5.0, 5.0]})
    sol = solve_static(fixed)
    assert sol.balance_rope.r.shape[1] == 3


def test_the_gravity_stage_names_the_scenario_key(monkeypatch):
    """A gravity stage that fails (Exudyn's static solver made to fail) names
    solver.static_load_steps and its value, and for a limp rope (EI = 0.1 N m^2) says so."""
    import exuhoist.plugin.static as pstatic
    from exuhoist.cli import _one_line

    class Failing:
        def __init__(self):
            self.it = type("it", (), {"newtonStepsCount": 0})()

        def SolveSystem(self, mbs, ss):
            return False
    monkeypatch.setattr(pstatic.exu, "MainSolverStatic", Failing)
    sc = Scenario.paper().with_updates({"mesh.element_lengths": [5, 5, 5, 5, 0.4, 5, 5, 5, 5],
                                        "solver.static_load_steps": 40})
    with pytest.raises(StaticSolveError) as err:
        pstatic.solve_static(sc)
    msg = str(err.value)
    assert "'gravity on the stress-free U'" in msg and "load_steps=" not in msg
    assert "try more solver.static_load_steps (now 40: 20 for gravity)" in msg
    assert _one_line(err.value).count("solver.static_load_steps") == 1
    with pytest.raises(StaticSolveError, match=r"balance_rope.EI = 0.1 N m\^2 makes the loop "
                                               r"nearly a string"):
        pstatic.solve_static(sc.with_updates({"balance_rope.EI": 0.1}))
