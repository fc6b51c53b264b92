"""simulate's options as objects (exuhoist/run/options.py): the classes name exactly the keywords
the backends take, and an object sets the same run as the plain keywords."""
import inspect

import numpy as np
import pytest

from exuhoist import Scenario
from exuhoist.run.options import (ExudynOptions, NumpyOptions, OutputOptions, SolverOptions,
                              merge_options)

SHARED = {f for cls in (SolverOptions, OutputOptions)
          for f in cls.__dataclass_fields__}


def _keywords(func):
    return {n for n, p in inspect.signature(func).parameters.items()
            if p.kind is p.KEYWORD_ONLY or (p.kind is p.POSITIONAL_OR_KEYWORD and
                                            n not in ("scenario", "t_end", "progress"))}


def test_option_classes_name_every_keyword_of_each_backend():
    """Every keyword of plugin.run.simulate and reference.run.simulate is in exactly one of
    the shared classes or the backend's own (the package-internal resume state aside)."""
    pytest.importorskip("exudyn")
    from exuhoist.plugin.run import simulate as exudyn_simulate
    from exuhoist.reference.run import simulate as numpy_simulate
    for func, cls, internal in ((exudyn_simulate, ExudynOptions, {"state"}),
                                (numpy_simulate, NumpyOptions, {"state"})):
        own = set(cls.__dataclass_fields__) - {"system_options"}
        assert not own & SHARED
        assert _keywords(func) - internal == own | SHARED, cls.__name__
    import exuhoist
    with pytest.raises(ValueError, match="takes no option state"):
        exuhoist.simulate(Scenario.paper(), 1.0, backend="exudyn", state=None)


def test_objects_merge_into_keywords_and_twice_is_an_error():
    kw = merge_options("exudyn", {"verbose": 0}, SolverOptions(h=0.005),
                       OutputOptions(out_dir="run", save_every=0.0),
                       ExudynOptions(moving_mesh=False))
    assert kw == {"h": 0.005, "out_dir": "run", "save_every": 0.0, "moving_mesh": False,
                  "verbose": 0}
    assert merge_options("numpy", {}, backend_options=NumpyOptions(
        system_options={"quadratic_velocity": False})) == {"quadratic_velocity": False}
    with pytest.raises(ValueError, match="h given twice"):
        merge_options("exudyn", {"h": 0.01}, SolverOptions(h=0.005))
    with pytest.raises(ValueError, match="for the numpy backend"):
        merge_options("exudyn", {}, backend_options=NumpyOptions())
    with pytest.raises(ValueError, match="expected SolverOptions"):
        merge_options("exudyn", {}, solver=OutputOptions())


def test_simulate_with_objects_is_the_same_run():
    """The small hoist of the reference's tests, 0.1 s on the NumPy backend: the same Solution
    from option objects as from keywords."""
    import exuhoist
    from test_reference_system import SMALL
    sc = Scenario.paper().with_updates(SMALL)
    a = exuhoist.simulate(sc, 0.1, backend="numpy", progress=False, h=0.01, output_interval=0.05,
                          reuse_jacobian=True)
    b = exuhoist.simulate(sc, 0.1, backend="numpy", progress=False,
                          solver=SolverOptions(h=0.01), output=OutputOptions(output_interval=0.05),
                          backend_options=NumpyOptions(reuse_jacobian=True))
    assert np.array_equal(a.t, b.t) and np.array_equal(a.balance_rope.r, b.balance_rope.r)
    with pytest.raises(ValueError, match="for the exudyn backend"):
        exuhoist.simulate(sc, 0.1, backend="numpy", backend_options=ExudynOptions())
