"""The Exudyn backend across a jump of the trip's acceleration: a step ends on the jump with
the left-limit forcing and the solver is carried across it (plugin/run.py
``cross_acceleration_jump``), so generalized-alpha stays second order in h after the jump."""
import numpy as np
import pytest

import exuhoist
from exuhoist.model.scenario import Scenario
from exuhoist.model.trip import Trip

from cases import SMALL as REFERENCE_SMALL

# the small hoist of the reference's tests (50 m balance rope) on a triangular trip of 0.5 m:
# a_max = 0.75 m/s^2 until t = sqrt(0.5 / 0.75) = 0.8165 s (off the 0.02 s output grid),
# then -a_max; Newton converged far below the step's error (the order is the integrator's)
SMALL = {**REFERENCE_SMALL, "trip.travel": 0.5, "solver.newton_rtol": 1e-8}


@pytest.fixture(scope="module")
def runs():
    sc = Scenario.paper().with_updates(SMALL)
    st = exuhoist.solve_static(sc, backend="numpy")
    return sc, {h: exuhoist.simulate(sc, 1.0, backend="exudyn", progress=False, h=h,
                                     output_interval=0.02, static=st)
                for h in (0.02, 0.01, 0.005)}


def test_second_order_in_h_across_the_acceleration_jump(runs):
    """Errors against the h/4 run fall by (1 - 1/16) / (1/4 - 1/16) = 5 per halving of h for
    an exactly second-order scheme, before AND after the jump (integrating through the jump
    instead leaves an O(h) velocity error: there the error after the jump does not fall at
    all). Bound 3.5 (the reference's own test of the same property)."""
    sc, sols = runs
    t_jump = float(np.sqrt(0.5 / 0.75))
    assert Trip(sc).acceleration_jumps(1.0) == [pytest.approx(t_jump)]
    ref = sols[0.005]
    i_jump = int(np.searchsorted(ref.t, t_jump))          # first output after the jump
    err = {}
    for h in (0.02, 0.01):
        e = np.abs(sols[h].conveyance[:, 0] - ref.conveyance[:, 0])
        eb = np.abs(sols[h].balance_rope.r - ref.balance_rope.r).max(axis=(1, 2))
        err[h] = (max(e[:i_jump].max(), eb[:i_jump].max()),
                  max(e[i_jump:].max(), eb[i_jump:].max()))
    assert err[0.02][0] / err[0.01][0] > 3.5, err
    assert err[0.02][1] / err[0.01][1] > 3.5, err
    for h, sol in sols.items():
        assert sol.info["acceleration_jumps_crossed"] == [pytest.approx(t_jump)]
        np.testing.assert_allclose(sol.t, np.arange(51) * 0.02, atol=1e-12)

