"""Every function the public modules export documents its arguments, results and errors in
numpydoc form (tests/docstrings.py): exuhoist.api, the NumPy backend's run module, exuhoist.modes
and exuhoist.studies (exuhoist.plugin: tests/plugin/test_plugin_docs.py)."""
import importlib
import inspect

import pytest

from docstrings import documented, problems, raises, sections

MODULES = ("exuhoist.api", "exuhoist.reference.run", "exuhoist.modes", "exuhoist.studies")


def _functions():
    out = []
    for name in MODULES:
        module = importlib.import_module(name)
        for n in module.__all__:
            obj = getattr(module, n)
            if inspect.isfunction(obj):
                out.append((f"{name}.{n}", obj))
    return out


FUNCTIONS = _functions()


def test_the_exports_are_found():
    names = {n.rpartition(".")[2] for n, _ in FUNCTIONS}
    assert {"solve_static", "simulate", "resume", "make_integrator", "natural_frequencies",
            "constrained_modes", "null_space_basis", "sweep", "run_spec", "read_sweep",
            "load_results", "case_metrics", "plot_maps", "parse_set"} <= names


@pytest.mark.parametrize("name, func", FUNCTIONS, ids=[n for n, _ in FUNCTIONS])
def test_numpydoc(name, func):
    assert not problems(name, func)


def test_the_backend_objects_document_their_options():
    """NumpyBackend's Parameters name each option it adds to the shared Backend's."""
    import dataclasses
    from exuhoist.reference.run import NumpyBackend
    from exuhoist.run.trip_run import Backend
    own = {f.name for f in dataclasses.fields(NumpyBackend)} - {
        f.name for f in dataclasses.fields(Backend)}
    assert own and own <= documented(sections(inspect.getdoc(NumpyBackend))["Parameters"])


def test_the_checker_finds_what_is_missing():
    def bare(a, b=1):
        """No sections."""
        raise ValueError(a)

    def partial(a, b=1):
        """Half done.

        Parameters
        ----------
        a : int
            A.

        Returns
        -------
        int
            A.
        """
        if a:
            raise ValueError(a)
        return a

    def nested(a):
        """Raises only inside a nested function.

        Parameters
        ----------
        a, b : int
            A.

        Returns
        -------
        None
        """
        def inner():
            raise ValueError(a)
        return inner

    found = problems("bare", bare)
    assert any("Parameters" in p for p in found) and any("Returns" in p for p in found)
    assert any("Raises" in p for p in found)
    found = problems("partial", partial)
    assert any("['b']" in p for p in found) and any("Raises" in p for p in found)
    assert raises(partial) and not raises(nested)
    assert problems("nested", nested) == []
