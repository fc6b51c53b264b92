"""RBRSD stick-slip friction (plugin/rbrsd.py) on 1-DOF disks against closed-form solutions.

Driven disk: inertia J on a torsion spring k whose far end turns at the constant rate Om,
Coulomb friction on the disk (kinetic T_k, breakaway T_s >= T_k), internal torque
T_int = k (Om t - phi). From rest with a relaxed spring:
  stick until k Om t_1 = T_s                              -> t_1 = T_s / (k Om)
  slip (+): J phi'' = k (Om t - phi) - T_k. With y = Om t - phi - T_k/k (distance from the
    moving, friction-shifted equilibrium): y'' = -w^2 y, w = sqrt(k/J), y(0) = y0 = (T_s-T_k)/k,
    y'(0) = Om, so phi_dot = Om - y' = Om (1 - cos w tau) + y0 w sin w tau
    = 2 sin(w tau/2) [Om sin(w tau/2) + y0 w cos(w tau/2)], first zero at
    tau_slip = (2/w) (pi - atan(y0 w / Om)); there y = -y0, T_int = 2 T_k - T_s <= T_s: re-stick.
  stick again until T_int grows back to T_s: duration 2 (T_s - T_k) / (k Om); then periodic.
For T_s = T_k (the paper's single mu) the slip ends tangentially (y0 = 0, grazing), so the
re-stick test uses T_s = 1.5 T_k; the single-limit law is tested on the released oscillator
(amplitude loss 2 T_F/k per half period, MODEL.md s.5)."""
from __future__ import annotations

import numpy as np
import pytest

import exudyn as exu  # noqa: E402
import exudyn.itemInterface as eii  # noqa: E402

from exuhoist.plugin.rbrsd import (add_rbrsd, add_rbrsd_sensor, configure_settings,  # noqa: E402
                                   rbrsd_post_newton)

J, K, OM, TK, TS = 1.0, 100.0, 0.2, 4.0, 6.0


def _settings(h, t_end, configure=True):
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = int(round(t_end / h))
    ti.endTime = t_end
    ti.generalizedAlpha.spectralRadius = 0.8
    ti.newton.relativeTolerance = 1e-8
    ti.newton.absoluteTolerance = 1e-10
    ti.verboseMode = 0
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = h
    if configure:
        configure_settings(ss)
    return ss


def _solve(mbs, ss):
    s = exu.MainSolverImplicitSecondOrder()
    s.SolveSystem(mbs, ss)
    return s.it


def _scalar(x):
    return float(np.atleast_1d(x)[0])


def exact_driven_events(t_end, T_s=TS, T_k=TK):
    """Closed-form switch instants [(t, 'slip'|'stick')] of the driven disk (module docstring)."""
    w, y0 = np.sqrt(K / J), (T_s - T_k) / K
    t1 = T_s / (K * OM)
    tau = 2.0 / w * (np.pi - np.arctan(y0 * w / OM))
    cycle = tau + 2.0 * (T_s - T_k) / (K * OM)
    ev = []
    for m in range(1000):
        ts = t1 + m * cycle
        if ts >= t_end:
            break
        ev.append((ts, "slip"))
        if ts + tau < t_end:
            ev.append((ts + tau, "stick"))
    return ev


def _driven_disk(mbs, generic_node=False):
    """Disk on a driven spring; phi is a Node1D coordinate, or coordinate 1 of a 2-coordinate
    NodeGenericODE2 whose ObjectGenericODE2 supplies T_int as its generalized force row (the
    balance-rope pattern). Returns (node, index, internal torque callable, velocity sensor)."""
    if not generic_node:
        n = mbs.AddNode(eii.Node1D(referenceCoordinates=[0.0], initialCoordinates=[0.0],
                                   initialVelocities=[0.0]))
        mbs.AddObject(eii.ObjectMass1D(nodeNumber=n, mass=J))
        m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n, coordinate=0))
        gn = mbs.AddNode(eii.NodePointGround())
        gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
        mbs.AddObject(eii.CoordinateSpringDamper(markerNumbers=[gm, m], stiffness=K))
        mbs.AddLoad(eii.LoadCoordinate(markerNumber=m, load=0.0,
                                       loadUserFunction=lambda mbs, t, load: K * OM * t))

        def torque(mbs, t):
            return K * (OM * t - _scalar(mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates)))
        idx = 0
    else:
        n = mbs.AddNode(eii.NodeGenericODE2(numberOfODE2Coordinates=2, referenceCoordinates=[0, 0],
                                            initialCoordinates=[0.0, 0.0],
                                            initialCoordinates_t=[0.0, 0.0]))
        Kmat = np.diag([50.0, K])

        def force(t, q):
            return -Kmat @ np.asarray(q) + np.array([0.0, K * OM * t])

        mbs.AddObject(eii.ObjectGenericODE2(
            nodeNumbers=[n], massMatrix=np.diag([2.0, J]),
            forceUserFunction=lambda mbs, t, i, q, q_t: force(t, q),
            jacobianUserFunction=lambda mbs, t, i, q, q_t, f, f_t: f * Kmat))
        idx = 1

        def torque(mbs, t):
            q = mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates)
            return force(t, q)[idx]
    sv = mbs.AddSensor(eii.SensorNode(nodeNumber=n, storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Coordinates_t))
    return n, idx, torque, sv


@pytest.mark.parametrize("h", [0.01, 0.005])
def test_driven_disk_stick_slip_times(h):
    t_end = 3.0
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n, idx, torque, sv = _driven_disk(mbs)
    dev = add_rbrsd(mbs, (n, idx), TK, torque, breakaway_torque=TS)
    se = add_rbrsd_sensor(mbs, dev)
    sp = mbs.AddSensor(eii.SensorNode(nodeNumber=n, storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    it = _solve(mbs, _settings(h, t_end))
    t_cut = 2.9                                  # away from any exact event (2.785, 2.985)
    ex = exact_driven_events(t_cut)
    sim = [(t, k) for t, k in dev.switches if t < t_cut]
    assert [k for _, k in sim] == [k for _, k in ex]
    err = np.array([ts - te for (ts, _), (te, _) in zip(sim, ex)])
    # measured max |err| / h: 0.88 (h = 0.01), 0.75 (h = 0.005): O(h), no event location
    assert np.max(np.abs(err)) <= 1.5 * h
    d, v = mbs.GetSensorStoredData(se), mbs.GetSensorStoredData(sv)
    slip = d[:, 1] == 1.0
    assert np.all(d[slip, 2] == -TK)                          # exact Coulomb torque in slip
    assert np.max(np.abs(d[:, 2])) <= TS                       # never above the limit
    assert np.max(np.abs(v[~slip, 1])) < 1e-14                 # stick: phi_dot = 0
    # stuck angle of each re-stick: phi = Om t_stick - (2 T_k - T_s)/k (y = -y0 there);
    # measured max error 1.7e-3 rad (h = 0.01), 1.2e-3 rad (h = 0.005); slip travel 0.134 rad per cycle
    p = mbs.GetSensorStoredData(sp)
    for t_st in [t for t, k in ex if k == "stick"]:
        i = (p[:, 0] > t_st + 3 * h) & (p[:, 0] < t_st + 0.15)
        assert np.max(np.abs(p[i, 1] - (OM * t_st - (2 * TK - TS) / K))) < 3e-3
    assert it.newtonStepsCount / it.currentStepIndex < 1.3


def test_driven_disk_generic_node_coordinate_and_two_devices():
    """Same law on coordinate 1 of a NodeGenericODE2 (T_int from the object's force row), next
    to a Node1D device in the same mbs: one shared PostNewton hook, identical switch times."""
    h, t_end = 0.005, 2.0
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n1, i1, tq1, sv1 = _driven_disk(mbs)
    n2, i2, tq2, sv2 = _driven_disk(mbs, generic_node=True)
    d1 = add_rbrsd(mbs, (n1, i1), TK, tq1, breakaway_torque=TS)
    d2 = add_rbrsd(mbs, (n2, i2), TK, tq2, breakaway_torque=TS)
    mbs.Assemble()
    _solve(mbs, _settings(h, t_end))
    assert len(d1.switches) == len(d2.switches) >= 5
    assert np.allclose([t for t, _ in d1.switches], [t for t, _ in d2.switches], atol=1e-12)
    ex = exact_driven_events(t_end)
    assert np.max(np.abs(np.array([t for t, _ in d2.switches]) - [t for t, _ in ex])) <= 1.5 * h


def test_default_discontinuous_tolerance_is_handled():
    """Exudyn's default discontinuous.iterationTolerance = 1: the switch error SWITCH_ERROR still
    forces the repeat of the switching step; results equal the configured run."""
    res = []
    for configure in (True, False):
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        n, idx, torque, sv = _driven_disk(mbs)
        dev = add_rbrsd(mbs, (n, idx), TK, torque, breakaway_torque=TS)
        mbs.Assemble()
        _solve(mbs, _settings(0.01, 1.5, configure=configure))
        res.append((dev.switches, mbs.GetSensorStoredData(sv)))
    assert res[0][0] == res[1][0]
    assert np.array_equal(res[0][1], res[1][1])


def test_below_limit_stays_exactly_stuck():
    """Varying torque 0.9 T_F sin(5 t) + spring preload below the limit: phi and phi_dot stay
    EXACTLY at their initial values (no creep), friction torque = -T_int."""
    phi0 = 0.3
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n = mbs.AddNode(eii.Node1D(referenceCoordinates=[0.0], initialCoordinates=[phi0],
                               initialVelocities=[0.0]))
    mbs.AddObject(eii.ObjectMass1D(nodeNumber=n, mass=J))
    m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n, coordinate=0))
    gn = mbs.AddNode(eii.NodePointGround())
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    k = 5.0                                                   # preload k phi0 = 1.5 N m
    mbs.AddObject(eii.CoordinateSpringDamper(markerNumbers=[gm, m], stiffness=k))
    ext = lambda t: 0.5 * TK * np.sin(5 * t)                  # noqa: E731 |T_int| <= 3.5 < 4
    mbs.AddLoad(eii.LoadCoordinate(markerNumber=m, load=0.0,
                                   loadUserFunction=lambda mbs, t, load: ext(t)))

    def torque(mbs, t):
        return ext(t) - k * _scalar(mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates))

    dev = add_rbrsd(mbs, (n, 0), TK, torque)
    se = add_rbrsd_sensor(mbs, dev)
    sp = mbs.AddSensor(eii.SensorNode(nodeNumber=n, storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Coordinates))
    sv = mbs.AddSensor(eii.SensorNode(nodeNumber=n, storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Coordinates_t))
    mbs.Assemble()
    _solve(mbs, _settings(0.01, 2.0))
    p, v, d = (mbs.GetSensorStoredData(s) for s in (sp, sv, se))
    assert dev.switches == [] and dev.stick
    assert np.all(p[:, 1] == phi0) and np.all(v[:, 1] == 0.0)
    assert np.all(d[:, 1] == 0.0)
    assert np.allclose(d[:, 2], -(ext(d[:, 0]) - k * phi0), atol=1e-12)
    assert np.max(np.abs(d[:, 2])) < TK


# ----------------------------------------- single limit (paper's law): released oscillator
PHI0, K_O, T_F = 0.5, 100.0, 4.0


def _coulomb_oscillator_final():
    """Exact: amplitude drops by 2 T_F/k per half period; stops once |phi| <= T_F/k."""
    a, d, n = PHI0, T_F / K_O, 0
    while abs(a) > d:
        a = -np.sign(a) * (abs(a) - 2 * d)
        n += 1
    return a, n * np.pi / np.sqrt(K_O / J), n


def _oscillator(mbs):
    n = mbs.AddNode(eii.Node1D(referenceCoordinates=[0.0], initialCoordinates=[PHI0],
                               initialVelocities=[0.0]))
    mbs.AddObject(eii.ObjectMass1D(nodeNumber=n, mass=J))
    m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n, coordinate=0))
    gn = mbs.AddNode(eii.NodePointGround())
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    return n, m, gm


@pytest.mark.parametrize("h", [0.01, 0.005])
def test_released_oscillator_single_limit(h):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n, m, gm = _oscillator(mbs)
    mbs.AddObject(eii.CoordinateSpringDamper(markerNumbers=[gm, m], stiffness=K_O))
    dev = add_rbrsd(mbs, (n, 0), T_F, lambda mbs, t: -K_O * _scalar(
        mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates)), stick=False, direction=-1.0)
    s = mbs.AddSensor(eii.SensorNode(nodeNumber=n, storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    _solve(mbs, _settings(h, 3.0))
    phi_end, t_stop, n_half = _coulomb_oscillator_final()
    kinds = [k for _, k in dev.switches]
    assert kinds == ["reverse"] * (n_half - 1) + ["stick"]
    assert abs(dev.switches[-1][0] - t_stop) <= 2.5 * h
    half = np.pi / np.sqrt(K_O / J)
    rev = np.array([t for t, k in dev.switches if k == "reverse"])
    assert np.max(np.abs(rev - half * np.arange(1, n_half))) <= 1.5 * h
    assert abs(mbs.GetSensorStoredData(s)[-1, 1] - phi_end) < 0.1 * T_F / K_O * (h / 0.005)


def test_bristle_model_cross_check():
    """Exudyn's own ObjectConnectorCoordinateSpringDamperExt bristle friction (stick = stiff
    spring) on the same oscillator reaches the same final angle within 10 % of T_F/k."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n, m, gm = _oscillator(mbs)
    dn = mbs.AddNode(eii.NodeGenericData(numberOfDataCoordinates=3, initialCoordinates=[-T_F, 0, 0]))
    k_stick = 1e5
    mbs.AddObject(eii.ObjectConnectorCoordinateSpringDamperExt(
        markerNumbers=[gm, m], nodeNumber=dn, stiffness=K_O, dynamicFrictionForce=T_F,
        stickingStiffness=k_stick, stickingDamping=0.2 * np.sqrt(k_stick * J),
        frictionProportionalZone=0.0))
    s = mbs.AddSensor(eii.SensorNode(nodeNumber=n, storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    _solve(mbs, _settings(0.005, 3.0))
    phi_end, _, _ = _coulomb_oscillator_final()
    assert abs(mbs.GetSensorStoredData(s)[-1, 1] - phi_end) < 0.1 * T_F / K_O


def test_post_newton_callable_from_own_hook():
    """install_hook=False + the user's hook calling rbrsd_post_newton gives the same events."""
    out = []
    for install in (True, False):
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        n, idx, torque, sv = _driven_disk(mbs)
        dev = add_rbrsd(mbs, (n, idx), TK, torque, breakaway_torque=TS, install_hook=install)
        if not install:
            mbs.SetPostNewtonUserFunction(lambda mbs, t: rbrsd_post_newton(mbs, t))
        mbs.Assemble()
        _solve(mbs, _settings(0.01, 1.5))
        out.append(dev.switches)
    assert out[0] == out[1] and len(out[0]) >= 3


def test_post_newton_chain_keeps_the_users_functions():
    """A PostNewton function set before add_rbrsd, and one added with add_post_newton after,
    both run at every step, and the friction switches as without them; a function set with
    SetPostNewtonUserFunction afterwards replaces the chain, which check_post_newton reports."""
    from exuhoist.plugin.rbrsd import add_post_newton, check_post_newton
    out, calls = [], {"before": 0, "after": 0}

    def before(mbs, t):
        calls["before"] += 1
        return [0.0, -1.0]

    def after(mbs, t):
        calls["after"] += 1
        return [0.0, 0.5]          # a recommended step larger than h: changes nothing
    for users in (False, True):
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        n, idx, torque, sv = _driven_disk(mbs)
        if users:
            mbs.SetPostNewtonUserFunction(before)
        dev = add_rbrsd(mbs, (n, idx), TK, torque, breakaway_torque=TS)
        if users:
            add_post_newton(mbs, after)
        mbs.Assemble()
        check_post_newton(mbs)
        _solve(mbs, _settings(0.01, 1.5))
        out.append(dev.switches)
    assert out[0] == out[1] and len(out[0]) >= 3
    assert calls["before"] >= 150 and calls["after"] == calls["before"]     # >= 1 per step
    mbs.SetPostNewtonUserFunction(before)
    with pytest.raises(RuntimeError, match="add_post_newton"):
        check_post_newton(mbs)
    with pytest.raises(Exception, match="friction is switched off.*add_post_newton"):
        _solve(mbs, _settings(0.01, 0.1))         # Exudyn's own solver start finds it too


@pytest.mark.parametrize("stick_level", ["velocity", "position"])
@pytest.mark.parametrize("applied", [3.0, 6.0])
def test_static_solve_with_rbrsd(stick_level, applied):
    """SolveStatic runs the PostNewton hook too: spring k = 10 preloaded at phi0 = 0.1 plus a
    torque P + 1 (T_int = P + 1 - k phi). P = 3: |T_int| = 3 < 4, stays stuck at phi0;
    P = 6: |T_int| = 6 > 4, slips to the equilibrium P + 1 - k phi - T_F = 0 -> phi = 0.3."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n = mbs.AddNode(eii.Node1D(referenceCoordinates=[0.0], initialCoordinates=[0.1],
                               initialVelocities=[0.0]))
    mbs.AddObject(eii.ObjectMass1D(nodeNumber=n, mass=1.0))
    m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n, coordinate=0))
    gn = mbs.AddNode(eii.NodePointGround())
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    mbs.AddObject(eii.CoordinateSpringDamper(markerNumbers=[gm, m], stiffness=10.0))
    mbs.AddLoad(eii.LoadCoordinate(markerNumber=m, load=applied + 1.0))

    def phi():
        return _scalar(mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates))

    dev = add_rbrsd(mbs, (n, 0), 4.0, lambda mbs, t: applied + 1.0 - 10.0 * phi(),
                    stick_level=stick_level)
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.staticSolver.verboseMode = 0
    ss.solution.file.write = False
    configure_settings(ss)
    assert mbs.SolveStatic(ss)
    if applied < 4.0:                           # T_int(phi0) = applied
        assert dev.stick and phi() == 0.1
    else:
        assert not dev.stick and np.isclose(phi(), (applied + 1.0 - 4.0) / 10.0, rtol=1e-10)


def test_switch_to_stick_requests_a_jacobian_for_the_repeated_step():
    """rbrsd_post_newton asks the attached solver for a new Jacobian when a device switches to
    stick (Exudyn's modified Newton would otherwise repeat the step with a Jacobian in which
    the new stick constraint is absent); not after stick -> slip or a reversal (the old
    Jacobian converges on the new residual), not without a switch or without a solver; with
    none attached, the solver mbs.SolveDynamic stored in mbs.sys["dynamicSolver"]."""
    from exuhoist.plugin.rbrsd import attach_solver
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n, m, gm = _oscillator(mbs)
    torque = [10.0 * T_F]
    dev = add_rbrsd(mbs, (n, 0), T_F, lambda mbs, t: torque[0], stick=True)
    mbs.Assemble()

    class Conv:
        jacobianUpdateRequested = False

    class FakeSolver:
        conv = Conv()

    fake = FakeSolver()
    attach_solver(mbs, fake)
    cur = exu.ConfigurationType.Current
    assert rbrsd_post_newton(mbs, 0.01)[0] > 0 and not dev.stick        # stick -> slip
    assert fake.conv.jacobianUpdateRequested is False
    assert rbrsd_post_newton(mbs, 0.01)[0] == 0                          # same step: no switch
    mbs.systemData.SetODE2Coordinates_t([-1.0], configuration=cur)       # rate against dir
    torque[0] = -10.0 * T_F
    assert rbrsd_post_newton(mbs, 0.02)[0] > 0 and not dev.stick         # reversal
    assert dev.switches[-1][1] == "reverse" and fake.conv.jacobianUpdateRequested is False
    mbs.systemData.SetODE2Coordinates_t([1.0], configuration=cur)        # rate against dir
    torque[0] = 0.5 * T_F
    assert rbrsd_post_newton(mbs, 0.03)[0] > 0 and dev.stick             # slip -> stick
    assert fake.conv.jacobianUpdateRequested is True
    attach_solver(mbs, None)
    dev.set_stick(mbs, False, direction=1.0)
    mbs.systemData.SetODE2Coordinates_t([-1.0], configuration=cur)
    assert rbrsd_post_newton(mbs, 0.04)[0] > 0                           # no solver: no error
    # no solver attached: the one mbs.SolveDynamic keeps in mbs.sys (storeSolver=True) is asked
    stored = FakeSolver()
    stored.conv = Conv()
    mbs.sys["dynamicSolver"] = stored
    dev.set_stick(mbs, False, direction=1.0)
    mbs.systemData.SetODE2Coordinates_t([-1.0], configuration=cur)
    assert rbrsd_post_newton(mbs, 0.05)[0] > 0 and dev.stick             # slip -> stick
    assert stored.conv.jacobianUpdateRequested is True
