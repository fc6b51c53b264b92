"""benchmarks/iteration_profile.py on a short paper-hoist run: the window's Newton iterations
it reads from Exudyn's counters are the iterations a function in the PreNewton chain sees
(newton_trace's tracer, an independent count), and the reuse of the sparse LU's symbolic
analysis the run keeps (plugin/lu_pattern.py) against a fresh analysis at every factorisation
gives the same run to round-off: the same iterations, the same states to 1e-9 m / rad."""
from __future__ import annotations


import numpy as np
import pytest

from exuhoist.plugin.solver import TIMER_FIELDS
from cases import paper_run_full_newton
from script_modules import benchmark_module  # noqa: E402


iteration_profile = benchmark_module("iteration_profile")
newton_trace = benchmark_module("newton_trace")

WINDOW = 0.05


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return paper_run_full_newton(tmp_path_factory.mktemp("ip") / "run")


def _captured(monkeypatch):
    """Record the Solution of every resume and whether each build kept the LU's analysis."""
    import exuhoist.plugin.run as plugin_run
    got = {"solutions": [], "kept": []}
    resume = iteration_profile.resume

    def resumed(*args, **kw):
        sol = resume(*args, **kw)
        got["solutions"].append(sol)
        return sol

    enable = plugin_run.lu_pattern.enable

    def enabled(mbs, ss, items):
        out = enable(mbs, ss, items)
        got["kept"].append(bool(ss.linearSolver.reuseAnalyzedPattern))
        return out

    monkeypatch.setattr(iteration_profile, "resume", resumed)
    monkeypatch.setattr(plugin_run.lu_pattern, "enable", enabled)
    return got


def test_window_iterations_are_those_the_pre_newton_chain_sees(run_dir):
    r = iteration_profile.profile_window(run_dir, WINDOW)
    tracer = newton_trace.trace(run_dir, WINDOW)
    solves, _ = newton_trace.steps_of(tracer.rows)
    assert r["iterations"] == sum(len(v) for v in solves.values())
    assert r["steps"] == pytest.approx(WINDOW / r["h"])
    assert r["t_end"] == pytest.approx(0.1 + WINDOW)
    # full Newton: a Jacobian per iteration; the rope's Jacobian callback once per Jacobian
    assert r["jacobians"] == r["iterations"]
    assert r["jacobian_calls_torsion"] == r["jacobians"]
    assert set(r["timers"]) == set(TIMER_FIELDS)


def test_kept_analysis_is_the_same_run(run_dir, monkeypatch):
    got = _captured(monkeypatch)
    fresh = iteration_profile.profile_window(run_dir, WINDOW, keep_lu_analysis=False)
    assert got["kept"] == []
    kept = iteration_profile.profile_window(run_dir, WINDOW)
    assert got["kept"] == [True]
    a, b = got["solutions"]
    assert np.array_equal(a.t, b.t)
    np.testing.assert_allclose(b.balance_rope.r, a.balance_rope.r, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.balance_rope.phi, a.balance_rope.phi, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.conveyance, a.conveyance, rtol=0, atol=1e-9)
    assert fresh["iterations"] == kept["iterations"]


def test_off_band_pairs_of_a_contact_block_by_hand():
    # segments (0, 1) and (5, 6) touching: the four cross pairs both ways; (0, 1), (5, 6) and
    # the diagonal lie in the rope's own band; a pair of segments two nodes apart adds (2, 4)
    pairs = iteration_profile._off_band_pairs([[0, 1, 5, 6]])
    assert pairs == {(0, 5), (0, 6), (1, 5), (1, 6), (5, 0), (6, 0), (5, 1), (6, 1)}
    near = iteration_profile._off_band_pairs([[2, 3, 4, 5]])
    assert near == {(2, 4), (2, 5), (3, 5), (4, 2), (5, 2), (5, 3)}
