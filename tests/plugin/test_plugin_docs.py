"""The functions exuhoist.plugin exports document their arguments and results in numpydoc form
(the checks of tests/docstrings.py: Parameters naming every argument, Returns, and Raises when
the function raises)."""
import inspect

import pytest

import exuhoist.plugin as plugin
from docstrings import problems

FUNCTIONS = [(n, getattr(plugin, n)) for n in plugin.__all__
             if inspect.isfunction(getattr(plugin, n))]


def test_the_exports_are_found():
    names = {n for n, _ in FUNCTIONS}
    assert {"add_hoist", "add_balance_rope", "solve_static", "simulate", "solve_dynamic",
            "balance_rope_energy", "linearise", "reaction_force", "dynamic_settings",
            "attach_cable_end", "prescribe_coordinate", "u_loop_curve"} <= names
    assert len(names) >= 26


@pytest.mark.parametrize("name, func", FUNCTIONS, ids=[n for n, _ in FUNCTIONS])
def test_numpydoc_parameters_and_returns(name, func):
    assert not problems(name, func)
