"""simulate's backends as objects carrying their options (run/trip_run.py Backend,
plugin/run.py ExudynBackend, reference/run.py NumpyBackend): the options both take are declared
once, a name selects the defaults, bad options are refused at construction, and a resume
rebuilds the options a run stored."""
import dataclasses
import inspect

import numpy as np
import pytest

import exuhoist
from exuhoist import ExudynBackend, NumpyBackend, Scenario
from exuhoist.backends import get_backend
from exuhoist.run.trip_run import Backend

SHARED = {"loop_following", "remesh_interval", "chart_following"}


def _own(cls):
    """The fields a class declares itself (not inherited)."""
    base = {f.name for f in dataclasses.fields(Backend)}
    return {f.name for f in dataclasses.fields(cls)} - base


def test_shared_options_are_declared_once():
    assert {f.name for f in dataclasses.fields(Backend)} == SHARED
    for cls in (ExudynBackend, NumpyBackend):
        assert SHARED <= {f.name for f in dataclasses.fields(cls)}
        assert not _own(cls) & SHARED
        # no backend option is also a keyword of simulate (one place for each option)
        run_keywords = set(inspect.signature(exuhoist.simulate).parameters)
        assert not _own(cls) & run_keywords, cls.__name__


def test_a_name_is_the_backend_with_its_defaults():
    assert get_backend("exudyn") == ExudynBackend()
    assert get_backend("numpy") == NumpyBackend()
    b = NumpyBackend(reuse_jacobian=True)
    assert get_backend(b) is b
    with pytest.raises(ValueError, match="backend = 'fortran': allowed values"):
        get_backend("fortran")


def test_bad_options_are_refused_when_the_backend_is_made():
    with pytest.raises(TypeError, match="reuse_jacobian"):
        ExudynBackend(reuse_jacobian=True)          # the other backend's option
    with pytest.raises(TypeError, match="moving_mesh"):
        NumpyBackend(moving_mesh=True)
    with pytest.raises(ValueError, match="modified_newton"):
        ExudynBackend(modified_newton="sometimes")
    with pytest.raises(ValueError, match="moving_mesh replaces loop_following"):
        ExudynBackend(moving_mesh=True, loop_following=True)
    with pytest.raises(ValueError, match="remesh_acceleration"):
        NumpyBackend(remesh_acceleration="guess")
    with pytest.raises(ValueError, match="chart_following"):
        NumpyBackend(chart_following="yes")
    with pytest.raises(TypeError, match="moving_mesh"):
        exuhoist.simulate(Scenario.paper(), 0.1, moving_mesh=False)   # not a run keyword


def test_backend_object_sets_the_same_run_as_its_name():
    """The small hoist of the reference's tests, 0.1 s on the NumPy backend: the same Solution
    from the name as from the object with the defaults; an option changes the run."""
    from cases import SMALL
    sc = Scenario.paper().with_updates(SMALL)
    kw = dict(progress=False, h=0.01, output_interval=0.05)
    a = exuhoist.simulate(sc, 0.1, backend="numpy", **kw)
    b = exuhoist.simulate(sc, 0.1, backend=NumpyBackend(), **kw)
    assert np.array_equal(a.t, b.t) and np.array_equal(a.balance_rope.r, b.balance_rope.r)
    c = exuhoist.simulate(sc, 0.1, backend=NumpyBackend(reuse_jacobian=True), **kw)
    assert c.info["jacobians"] < a.info["jacobians"]


def test_resume_rebuilds_the_stored_options(tmp_path):
    """A run with a non-default option, interrupted and resumed without naming it, continues
    with it (the checkpoint keeps the backend's options)."""
    from cases import SMALL
    sc = Scenario.paper().with_updates(SMALL)
    backend = NumpyBackend(reuse_jacobian=True, remesh_interval=0.05)
    exuhoist.simulate(sc, 0.1, backend=backend, progress=False, out_dir=tmp_path,
                      output_interval=0.05)
    from exuhoist.reference.checkpoint import read_checkpoint
    _, meta, _ = read_checkpoint(tmp_path)
    assert NumpyBackend.from_meta(meta) == backend
    cont = exuhoist.resume(tmp_path, t_end=0.15, progress=False)
    assert cont.t[-1] == pytest.approx(0.15)
    with pytest.raises(ValueError, match="holds a 'numpy' run"):
        exuhoist.resume(tmp_path, t_end=0.2, progress=False, backend=ExudynBackend())
