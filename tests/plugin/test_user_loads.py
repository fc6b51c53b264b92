"""The static start sees the loads a user adds by hand on the hoist (plugin/user_loads.py):
a LoadCoordinate on a conveyance is included by plugin.solve_dynamic, refused by a plain
mbs.SolveDynamic, and a load the static start cannot take is refused by name."""
import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np
import pytest

import exuhoist
from exuhoist.errors import UserLoadError
from exuhoist.plugin import add_hoist, hoist_settings, solve_dynamic

LOAD, T_END = 5000.0, 0.05


@pytest.fixture(scope="module")
def scenario():
    # a jerk-limited trip: a(0) = 0, so that a static start stays at rest at first
    return exuhoist.Scenario.paper().with_updates({"trip.profile": "s_curve"})


@pytest.fixture(scope="module")
def static(scenario):
    return exuhoist.solve_static(scenario, backend="exudyn")


def _build(sc, static, conveyance_loads, on="conveyance"):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_hoist(mbs, sc, static, show=False, conveyance_loads=conveyance_loads)
    if on == "conveyance":
        marker = items.conveyance_left.marker
    else:                                       # a coordinate of the left hoisting rope
        marker = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=items.rope_left.node,
                                                        coordinate=3))
    mbs.AddLoad(eii.LoadCoordinate(markerNumber=marker, load=LOAD, name="userLoad"))
    sensor = mbs.AddSensor(eii.SensorNode(nodeNumber=items.conveyance_left.node,
                                          storeInternal=True,
                                          outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    return SC, mbs, items, sensor


def _settings(sc):
    ss = hoist_settings(sc, T_END)
    ss.timeIntegration.numberOfSteps = int(round(T_END / sc.solver.h))
    return ss


def _motion(sc, static, conveyance_loads, plain=False):
    SC, mbs, items, sensor = _build(sc, static, conveyance_loads)
    ss = _settings(sc)
    if plain:
        mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    else:
        solve_dynamic(mbs, items, ss)
    d = mbs.GetSensorStoredData(sensor)
    return d[:, 0], d[:, 1], float(items.q_C0[0])


def test_a_load_added_by_hand_starts_in_equilibrium(scenario, static):
    """5 kN on the left conveyance's q_C, not declared: solve_dynamic stretches the start
    under it. Until the sheave's wave front reaches the conveyance it stays at rest
    absolutely, so q_C - q_C0 grows by the travel s(t) only, as in the run with the load
    declared (conveyance_loads), within 1e-6 m. The start's q_C0 is lower by the rope's
    elastic stretch under the end load, F l_L0 / Q_a (a uniform bar: exact at the nodes)."""
    sc = scenario
    t, q, q0 = _motion(sc, static, None)
    t_d, q_d, q0_d = _motion(sc, static, (LOAD, 0.0), plain=True)
    assert np.array_equal(t, t_d)
    assert np.max(np.abs((q - q0) - (q_d - q0_d))) < 1e-6
    assert np.max(np.abs(q - q0)) <= 1.05 * float(exuhoist.Trip(sc).s(T_END))
    _, _, items, _ = _build(sc, static, (0.0, 1.0))      # no user load on the left
    stretch = LOAD * sc.trip.l_left_0 / sc.hoisting_ropes.Q_a_left
    assert q0 - float(items.q_C0[0]) == pytest.approx(stretch, rel=1e-9)
    assert q0 == pytest.approx(q0_d, rel=1e-12)
    # a start declared to carry nothing on the left, with the 5 kN there: refused
    with pytest.raises(UserLoadError, match=r"userLoad.*declares 0 N on the left"):
        _motion(sc, static, (0.0, 1.0))


def test_plain_solve_dynamic_refuses_an_undeclared_load(scenario, static):
    """mbs.SolveDynamic cannot re-stretch the start: an undeclared conveyance load is refused
    with a message naming the load, solve_dynamic and conveyance_loads."""
    with pytest.raises(Exception, match=r"(?s)userLoad.*solve_dynamic.*conveyance_loads"):
        _motion(scenario, static, None, plain=True)


def test_a_load_the_static_start_cannot_take_is_refused(scenario, static):
    """A LoadCoordinate on a hoisting rope's nodal w: the static start does not solve for it;
    the message names the load, where it acts and what takes a load."""
    SC, mbs, items, _ = _build(scenario, static, None, on="rope")
    with pytest.raises(UserLoadError, match=r"(?s)userLoad.*left hoisting rope 0.*"
                                            r"conveyance_left.marker.*conveyance_loads"):
        solve_dynamic(mbs, items, _settings(scenario))
