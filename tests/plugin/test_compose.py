"""The hoist composed with a user's own Exudyn items (examples/compose_in_exudyn.py): a mass
hung from the left conveyance on a spring, its own sensor and PostNewton function, Exudyn's
own SolveDynamic."""
import sys
from pathlib import Path

import numpy as np
import pytest

import exuhoist

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))
import compose_in_exudyn as ex  # noqa: E402

MASS, FREQ = 2000.0, 4.0


@pytest.fixture(scope="module")
def static():
    return exuhoist.solve_static(exuhoist.Scenario.paper(), backend="exudyn")


def test_static_start_takes_the_users_load(static):
    """With a jerk-limited trip (a(0) = 0, a = j t) the start is static: over the first 0.05 s
    (before the sheave's wave front reaches it) the left conveyance stays at rest absolutely,
    so its q_C (relative to the rigid hoisting motion) grows by the travel s(t) = j t^3 / 6
    (1e-5 m) when add_hoist knows the load's weight (conveyance_loads); without it the unbalanced weight m g accelerates the conveyance
    at up to m g / M_C (it and the hung mass move together, the rope holds them back only as
    its stretch grows: at least a quarter of 1/2 (m g / M_C) t^2)."""
    sc = exuhoist.Scenario.paper().with_updates({"trip.profile": "s_curve"})
    w, t_end = MASS * sc.g, 0.05
    moved = {}
    for loads in (None, (0.0, 0.0)):
        r = ex.run(t_end, scenario=sc, mass=MASS, frequency=FREQ, static=static,
                   conveyance_loads=loads)
        moved[loads is None] = np.max(np.abs(r["q_conveyance"] - r["q_C0"]))
    assert moved[True] <= 1.05 * float(exuhoist.Trip(sc).s(t_end))
    assert moved[False] > 0.25 * 0.5 * w / sc.conveyances.M_left * t_end ** 2
    with pytest.raises(ValueError, match="conveyance_loads"):
        ex.build(sc, MASS, FREQ, static=static, conveyance_loads=(1.0, np.nan))


def test_example_runs_on_exudyns_solver(static):
    """Paper trip (the sheave accelerates at a_max from t = 0). Until the wave front from the
    sheave reaches the left conveyance (t_w = l_L0 / sqrt(Q_a / rho) = 0.22 s) the conveyance
    and the hung mass both stay at rest absolutely, so the spring keeps its static stretch
    m g / k (the rod's dispersion lets a small precursor through: 1e-3). After it, the rope
    pulls the conveyance and the stretch moves towards m (g + a) / k, overshooting that by at
    most the step response's overshoot (damping ratio 0.3: 37 % of m a / k). The solve is
    stopped at 0.2 s and continued by plugin.solve_dynamic, so the bounds hold across a solver
    start at t != 0 too; a plain Exudyn start there without re-basing is refused by name."""
    sc = exuhoist.Scenario.paper()
    hr = sc.hoisting_ropes
    t_w = sc.trip.l_left_0 / np.sqrt(hr.Q_a_left / hr.rho_left)
    r = ex.run(0.4, continue_at=0.2, scenario=sc, mass=MASS, frequency=FREQ, static=static)
    assert np.all(np.diff(r["t"]) > 0) and r["t"][-1] == pytest.approx(0.4)
    t, d, d_qs, k = r["t"], r["stretch"], r["quasi_static"], r["k"]
    d0, a = MASS * sc.g / k, float(exuhoist.Trip(sc).a(0.1))
    assert a > 0 and d[0] == pytest.approx(d0, rel=1e-9)
    before = t < 0.7 * t_w
    assert np.max(np.abs(d[before] / d0 - 1.0)) < 1e-3
    assert d[-1] > d0 + 0.25 * (MASS * a / k)                          # moving towards d_qs
    assert np.max(d) <= d_qs[-1] + 0.37 * MASS * a / k
    assert r["post_newton_calls"] >= round(0.4 / sc.solver.h)           # at least once a step


def test_plain_exudyn_restart_without_rebase_is_refused(static):
    """The split mass matrices were based for t = 0: a second mbs.SolveDynamic from 0.05 s
    without items.rebase_mass would compute its initial accelerations with them."""
    def plain(mbs, items, ss):
        mbs.SolveDynamic(ss, solverType=ex.exu.DynamicSolverType.GeneralizedAlpha)
    with pytest.raises(Exception, match=r"starts at t = 0.05 s.*items.rebase_mass"):
        ex.run(0.1, continue_at=0.05, continue_with=plain, mass=MASS, frequency=FREQ,
               static=static)
