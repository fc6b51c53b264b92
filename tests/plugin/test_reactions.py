"""plugin.reaction_force: the force a support exerts on a rope, from the constraints'
multipliers, against closed forms (a rope hanging from a pin, or from a held conveyance,
carries its weight rho g L there) and against Exudyn's own joint output."""
import numpy as np
import pytest

import exudyn as exu
import exudyn.itemInterface as eii  # noqa: E402

from exuhoist.plugin import (add_cable, add_conveyance, attach_cable_end,  # noqa: E402
                             dynamic_settings, pin_end, prescribe_coordinate, reaction_force)

RHO, EA, EI, G, L, N_EL, M_C = 6.42, 1.097e8, 52.12, 9.81, 50.0, 10, 1000.0
WEIGHT = RHO * G * L


def _hanging(support):
    """A straight rope hanging along -Y from its top node, held by ``support`` (pin: a
    SphericalJoint; attach: three CoordinateConstraints; conveyance: attached to a conveyance
    coordinate q_C that is itself held), solved statically. Returns (mbs, cable, constraints
    of the top, extras)."""
    le = np.full(N_EL, L / N_EL)
    s = np.concatenate([[0.0], np.cumsum(le)])
    P, S = np.zeros((s.size, 3)), np.zeros((s.size, 3))
    P[:, 1], S[:, 1] = -s, -1.0
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    cable = add_cable(mbs, le, P, S, RHO, EA, EI, gravity=(0.0, -G, 0.0))
    extras = {"SC": SC}
    zero = lambda t: np.zeros(3)                              # noqa: E731
    if support == "pin":
        top = [pin_end(mbs, cable.end_markers[0], P[0])[2]]
    elif support == "attach":
        top = attach_cable_end(mbs, cable, 0, zero, zero)
    else:
        conv = add_conveyance(mbs, M_C, G)
        top = attach_cable_end(mbs, cable, 0, zero, zero, coupling_marker=conv.marker)
        extras["conveyance"] = conv
        extras["hold"] = prescribe_coordinate(mbs, conv.marker, lambda t: 0.0, lambda t: 0.0)[2]
    extras["sensor"] = mbs.AddSensor(eii.SensorNode(
        nodeNumber=cable.nodes[-1], storeInternal=True,
        outputVariableType=exu.OutputVariableType.Displacement))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.staticSolver.verboseMode = 0
    ss.staticSolver.numberOfLoadSteps = 10
    ss.staticSolver.newton.relativeTolerance = 1e-10
    ss.staticSolver.newton.absoluteTolerance = 1e-6
    assert mbs.SolveStatic(ss)
    sd = mbs.systemData
    sd.SetSystemState(sd.GetSystemState(exu.ConfigurationType.Current),
                      exu.ConfigurationType.Initial)
    return mbs, cable, top, extras


def _steps(mbs, t_end=0.05):
    mbs.SolveDynamic(dynamic_settings(0.01, t_end, relative_tolerance=1e-10,
                                      absolute_tolerance=1e-8),
                     solverType=exu.DynamicSolverType.GeneralizedAlpha)


@pytest.mark.parametrize("support", ["pin", "attach", "conveyance"])
def test_a_hanging_rope_weighs_on_its_support(support):
    """Static equilibrium: the support holds the rope up with its whole weight rho g L (the
    Newton residual, 1e-6 N, bounds the difference); after dynamic steps from that state the
    rope is still at rest and so is the reaction, though Exudyn's dynamic solver stores the
    multipliers with the other sign."""
    mbs, cable, top, _ = _hanging(support)
    expect = np.array([0.0, WEIGHT, 0.0])
    assert reaction_force(mbs, top, cable.nodes[0]) == pytest.approx(expect, abs=1e-6 * WEIGHT)
    lam_static = np.asarray(mbs.systemData.GetAECoordinates(), float)
    _steps(mbs)
    assert reaction_force(mbs, top, cable.nodes[0]) == pytest.approx(expect, abs=1e-6 * WEIGHT)
    lam_dynamic = np.asarray(mbs.systemData.GetAECoordinates(), float)
    assert lam_dynamic == pytest.approx(-lam_static, abs=1e-6 * WEIGHT)


def test_the_pin_agrees_with_exudyns_joint_force():
    """The SphericalJoint's own output (its multipliers, global frame) is the reaction on the
    rope after a static solve and its negative after a dynamic one."""
    mbs, cable, top, _ = _hanging("pin")
    joint = lambda: np.asarray(mbs.GetObjectOutput(top[0], exu.OutputVariableType.Force))  # noqa: E731
    assert reaction_force(mbs, top[0], cable.nodes[0]) == pytest.approx(joint(), rel=1e-12)
    _steps(mbs)
    assert reaction_force(mbs, top[0], cable.nodes[0]) == pytest.approx(-joint(), rel=1e-12)


def test_a_held_conveyance_carries_the_rope_and_its_own_weight():
    """The rope's attachment pulls the conveyance down (q_C positive down) with rho g L; the
    constraint holding q_C pushes it up with M_C g + rho g L. Both in the coordinate q_C of a
    Node1D (coordinates=(0,))."""
    mbs, cable, top, ex = _hanging("conveyance")
    conv = ex["conveyance"].node
    assert reaction_force(mbs, top, conv, (0,)) == pytest.approx([WEIGHT], rel=1e-8)
    assert reaction_force(mbs, ex["hold"], conv, (0,)) == pytest.approx(
        [-(M_C * G + WEIGHT)], rel=1e-8)
    whole = reaction_force(mbs, [*top, ex["hold"]])
    assert whole.shape == (mbs.systemData.ODE2Size(),)
    i = mbs.GetNodeODE2Index(conv)
    assert whole[i] == pytest.approx(-M_C * G, rel=1e-8)


def test_the_call_leaves_the_system_as_it_was():
    """The state, the time and the sensors' stored data are those of the last solve (a
    solver's initialisation, which the call needs, would reset them)."""
    mbs, cable, top, ex = _hanging("pin")
    _steps(mbs, 0.05)
    sd = mbs.systemData
    before = [np.array(x) for x in sd.GetSystemState()], sd.GetTime()
    rows = np.array(mbs.GetSensorStoredData(ex["sensor"]))
    reaction_force(mbs, top, cable.nodes[0])
    after = [np.array(x) for x in sd.GetSystemState()], sd.GetTime()
    assert all(np.array_equal(a, b) for a, b in zip(before[0], after[0]))
    assert after[1] == before[1] == pytest.approx(0.05)
    assert np.array_equal(np.array(mbs.GetSensorStoredData(ex["sensor"])), rows)


def test_bad_calls_are_refused():
    mbs, cable, top, _ = _hanging("pin")
    with pytest.raises(ValueError, match="no Lagrange multipliers"):
        reaction_force(mbs, cable.objects[0], cable.nodes[0])
    with pytest.raises(ValueError, match="does not exist"):
        reaction_force(mbs, 10_000)
    with pytest.raises(ValueError, match="has 6 ODE2 coordinates"):
        reaction_force(mbs, top, cable.nodes[0], (6,))
    SC = exu.SystemContainer()
    fresh = SC.AddSystem()
    items = add_cable(fresh, [1.0], [[0, 0, 0], [0, -1, 0]], [[0, -1, 0], [0, -1, 0]], RHO, EA,
                      EI)
    joint = pin_end(fresh, items.end_markers[0])[2]
    with pytest.raises(ValueError, match="not assembled"):
        reaction_force(fresh, joint)
    fresh.Assemble()                  # multipliers 0, unbalanced gravity: no solve yet
    with pytest.raises(ValueError, match="solve the system"):
        reaction_force(fresh, joint, items.nodes[0])


def test_a_falling_rope_obeys_the_momentum_balance():
    """Released from its unstretched reference, the rope falls and stretches: the pin's pull
    is no longer its weight but R_Y = rho g L + dp_Y/dt (Newton's second law for the whole
    rope; the internal forces cancel), p_Y = e_Y^T M q_t with e_Y the rigid translation along Y
    (the position Y coordinates of every node)."""
    from exuhoist.plugin import linearise
    le = np.full(N_EL, L / N_EL)
    s = np.concatenate([[0.0], np.cumsum(le)])
    P, S = np.zeros((s.size, 3)), np.zeros((s.size, 3))
    P[:, 1], S[:, 1] = -s, -1.0
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    cable = add_cable(mbs, le, P, S, RHO, EA, EI, gravity=(0.0, -G, 0.0))
    joint = pin_end(mbs, cable.end_markers[0], P[0])[2]
    mbs.Assemble()
    _steps(mbs, 0.1)
    sd = mbs.systemData
    q, q_tt = np.array(sd.GetODE2Coordinates()), np.array(sd.GetODE2Coordinates_tt())
    R = reaction_force(mbs, joint, cable.nodes[0])
    M = linearise(mbs, q=q).M                       # the cable's mass matrix is constant
    e_y = np.zeros(q.size)
    e_y[[mbs.GetNodeODE2Index(n) + 1 for n in cable.nodes]] = 1.0
    dp = float(e_y @ (M @ q_tt))
    assert abs(dp) > 0.1 * WEIGHT                    # far from static
    assert R[1] == pytest.approx(WEIGHT + dp, rel=1e-6)


def test_a_support_that_carries_nothing_reports_zero():
    """Without gravity the pinned rope at rest needs no support: zero, not an error (the
    multipliers balance nothing, and nothing is unbalanced)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    cable = add_cable(mbs, [1.0, 1.0], [[0, 0, 0], [0, -1, 0], [0, -2, 0]],
                      [[0, -1, 0]] * 3, RHO, EA, EI, gravity=None)
    joint = pin_end(mbs, cable.end_markers[0])[2]
    mbs.Assemble()
    assert np.array_equal(reaction_force(mbs, joint, cable.nodes[0]), np.zeros(3))
