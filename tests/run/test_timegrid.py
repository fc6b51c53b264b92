"""The run's time grid: whole steps of h, outputs on steps, an off-grid end time moved up to
the next step (exuhoist.run.timegrid), in both backends."""
import math
import warnings

import numpy as np
import pytest

from exuhoist import Scenario
from exuhoist.run.timegrid import TimeGridWarning, time_grid


def test_off_grid_end_time_moves_up_with_a_warning():
    with pytest.warns(TimeGridWarning, match="ends at t = 0.5"):
        g = time_grid(0.4999, 0.01, 0.05)
    assert (g.n_steps, g.t_end, g.t_end_requested) == (50, 0.5, 0.4999) and g.snapped
    with pytest.warns(TimeGridWarning):
        assert time_grid(0.5001, 0.01, 0.05).n_steps == 51


def test_end_time_on_the_grid_up_to_round_off_is_kept():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for t in (0.3, 0.1 + 0.2, 158.0, 2.0 * 0.7):
            g = time_grid(t, 0.01, 0.05)
            assert g.t_end == t and not g.snapped
            assert g.n_steps == round(t / 0.01)


@pytest.mark.parametrize("t_end", [-1.0, 0.0, math.nan, math.inf, 0.005, "x", None])
def test_bad_end_time_refused(t_end):
    with pytest.raises(ValueError, match="t_end"):
        time_grid(t_end, 0.01, 0.05)


def test_output_interval_must_be_whole_steps():
    with pytest.raises(ValueError, match="0.01 s or 0.02 s"):
        time_grid(1.0, 0.01, 0.015)
    assert time_grid(1.0, 0.01, 0.05).steps_per_output == 5


def test_output_times_end_on_t_end():
    g = time_grid(0.12, 0.01, 0.05)
    assert np.allclose(g.output_times(), [0.05, 0.1, 0.12])
    assert np.allclose(g.output_times(0.05), [0.1, 0.12])


@pytest.fixture(scope="module")
def paper_static():
    from exuhoist.plugin.static import solve_static
    return solve_static(Scenario.paper())


def test_plugin_off_grid_end_time_runs_the_grid(paper_static):
    """simulate(t_end = 0.2999) is the t_end = 0.3 run, to the bit: the same 30 steps of h (an
    end time off the grid used to shorten every step and end each output interval with a
    sliver step, which broke the RBRSD's stick/slip iteration)."""
    from exuhoist.plugin.run import simulate
    sc = Scenario.paper()
    ref = simulate(sc, 0.3, progress=False, static=paper_static)
    with pytest.warns(TimeGridWarning):
        odd = simulate(sc, 0.2999, progress=False, static=paper_static)
    assert odd.info["t_end"] == 0.3 and odd.info["t_end_requested"] == 0.2999
    assert odd.info["steps"] == ref.info["steps"] == 30
    assert np.array_equal(odd.t, ref.t)
    assert np.array_equal(odd.balance_rope.r, ref.balance_rope.r)
    assert np.array_equal(odd.end_twist_rate, ref.end_twist_rate)
    assert np.array_equal(odd.conveyance, ref.conveyance)


def test_reference_off_grid_end_time_runs_the_grid():
    """The NumPy backend: the same grid (a small scenario, 0.1 s)."""
    from exuhoist.reference.run import simulate
    from cases import small
    sc = small()
    ref = simulate(sc, 0.1, progress=False, output_interval=0.05)
    with pytest.warns(TimeGridWarning):
        odd = simulate(sc, 0.0951, progress=False, output_interval=0.05)
    assert odd.info["t_end"] == pytest.approx(0.1, abs=1e-15)
    assert np.array_equal(odd.t, ref.t)
    assert np.array_equal(odd.balance_rope.r, ref.balance_rope.r)
