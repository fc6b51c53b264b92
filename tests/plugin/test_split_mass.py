"""Split mass (plugin/split_mass.py): constant massMatrix M0 + the remainder (M - M0) q_tt in
the force callback. Truths: Exudyn's generalized-alpha formulas for the Newton matrix's mass
coefficient; a one-dof oscillator whose whole mass sits in M0 (the same trajectory and, with
full Newton on a linear problem, ONE iteration per step only if the mass coefficient is right);
the mass-callback variant of the same hoisting rope, lengthening 200 -> 330 m, and a solver
restart at t = 8 s (initial accelerations with M0 alone are exact only after rebase)."""
from __future__ import annotations

import numpy as np
import pytest

import exudyn as exu  # noqa: E402
import exudyn.itemInterface as eii  # noqa: E402

from exuhoist.plugin.conveyance import add_conveyance  # noqa: E402
from exuhoist.plugin.hoisting_rope import add_hoisting_rope, rebase_rope_mass  # noqa: E402
from exuhoist.plugin.solver_start import solve_dynamic  # noqa: E402
from exuhoist.plugin.split_mass import (MassBaseError, current_accelerations,  # noqa: E402
                                        mass_container,
                                        newton_mass_factor)
from exuhoist import ExudynBackend


def _gen_alpha(rho):
    """(alpha_m, alpha_f, gamma, beta) of Exudyn's CSolverImplicitSecondOrder."""
    am, af = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    gamma = 0.5 + af - am
    return am, af, gamma, 0.25 * (gamma + 0.5) ** 2


@pytest.mark.parametrize("rho", [0.0, 0.3, 0.6, 0.8, 1.0])
@pytest.mark.parametrize("h", [1e-4, 1e-2, 0.3])
def test_mass_factor_matches_generalized_alpha(rho, h):
    am, af, gamma, beta = _gen_alpha(rho)
    assert newton_mass_factor(beta * h * h, gamma * h) == pytest.approx((1 - am) / (1 - af),
                                                                        rel=1e-12)


def test_mass_factor_newmark_and_static():
    assert newton_mass_factor(0.25 * 0.01**2, 0.5 * 0.01) == pytest.approx(1.0, rel=1e-12)
    assert newton_mass_factor(1.0, 0.0) == 0.0


def _settings(t0, t1, h=0.005, modified_newton=True, tolerances=(1e-10, 1e-8)):
    """Generalized-alpha (rho_inf 0.8) from t0 to t1 at step h; Newton (relative, absolute)
    tolerances."""
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.startTime, ti.endTime = t0, t1
    ti.numberOfSteps = int(round((t1 - t0) / h))
    ti.generalizedAlpha.spectralRadius = 0.8
    ti.newton.useModifiedNewton = modified_newton
    ti.newton.relativeTolerance, ti.newton.absoluteTolerance = tolerances
    ti.verboseMode = 0
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = h
    return ss


def _oscillator(split, fM_override=None, h=1e-3, t_end=1.0):
    """m(t) q_tt = -k q, m(t) = 1 + 3 t, k = 100, from q = 1 at rest: the mass by a
    massMatrixUserFunction, or split into M0 = m(0) and the remainder 3 t q_tt. Full Newton on
    a linear problem: one iteration per step iff the Newton matrix is exact."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n = mbs.AddNode(eii.NodeGenericODE2(numberOfODE2Coordinates=1, referenceCoordinates=[0.0],
                                        initialCoordinates=[1.0], initialCoordinates_t=[0.0]))
    ltg = {}

    def force(mbs, t, i, q, q_t):
        f = -100.0 * q[0]
        if split:
            if "l" not in ltg:
                ltg["l"] = np.asarray(mbs.systemData.GetObjectLTGODE2(i), int)
            f -= 3.0 * t * current_accelerations(mbs, ltg["l"])[0]
        return [f]

    def jac(mbs, t, i, q, q_t, fK, fD):
        fM = newton_mass_factor(fK, fD) if fM_override is None else fM_override
        return np.array([[fK * 100.0 + (fM * 3.0 * t if split else 0.0)]])

    kw = dict(nodeNumbers=[n], forceUserFunction=force, jacobianUserFunction=jac)
    if split:
        kw["massMatrix"] = mass_container(np.array([[1.0]]))
    else:
        kw["massMatrixUserFunction"] = lambda mbs, t, i, q, q_t: np.array([[1.0 + 3.0 * t]])
    mbs.AddObject(eii.ObjectGenericODE2(**kw))
    s = mbs.AddSensor(eii.SensorNode(nodeNumber=n, storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    ss = _settings(0.0, t_end, h, modified_newton=False, tolerances=(1e-12, 1e-12))
    solver = exu.MainSolverImplicitSecondOrder()
    solver.SolveSystem(mbs, ss)
    return (mbs.GetSensorStoredData(s)[:, 1],
            solver.it.newtonStepsCount / ss.timeIntegration.numberOfSteps)


def test_oscillator_split_equals_mass_callback():
    q_cb, it_cb = _oscillator(False)
    q_split, it_split = _oscillator(True)
    assert np.max(np.abs(q_split - q_cb)) < 1e-10
    assert it_split == pytest.approx(it_cb, abs=1e-12)
    _, it_wrong = _oscillator(True, fM_override=0.0)      # remainder left out of the Jacobian
    assert it_wrong > it_split + 0.5


def _rope(mass, t_start=0.0):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    conv = add_conveyance(mbs, 1.0e4, 9.81)
    a = 4.0                               # 200 m paid out at 4 m/s^2: 200 -> 328 m in 8 s
    lf = lambda t: (200.0 + 0.5 * a * t * t, a * t, a)              # noqa: E731
    rope = add_hoisting_rope(mbs, 1.097e8, 6.42, 0.01, 10, lf, 9.81, conveyance=conv, mass=mass)
    s = mbs.AddSensor(eii.SensorNode(nodeNumber=conv.node, storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    return SC, mbs, rope, s




def _run(mbs, s, t0, t1):
    solver = exu.MainSolverImplicitSecondOrder()
    solver.SolveSystem(mbs, _settings(t0, t1))
    return mbs.GetSensorStoredData(s), solver


def test_hoisting_rope_split_equals_callback():
    """Lengthening rope (its mass grows by 64 %): the same conveyance motion as the mass
    callback to round-off, the same Newton iterations."""
    _, mbs_c, _, s_c = _rope("callback")
    _, mbs_s, _, s_s = _rope("split")
    d_c, sol_c = _run(mbs_c, s_c, 0.0, 8.0)
    d_s, sol_s = _run(mbs_s, s_s, 0.0, 8.0)
    span = np.ptp(d_c[:, 1])
    assert np.max(np.abs(d_s[:, 1] - d_c[:, 1])) < 1e-9 * span
    assert sol_s.it.newtonStepsCount == sol_c.it.newtonStepsCount


def _restart(mass, rebase, solve=None):
    """Run 0 -> 8 s, restart a new solver from that state at 8 s, run to 9 s (``solve``:
    the restart's solve, default a plain Exudyn solver)."""
    _, mbs, rope, s = _rope(mass)
    _run(mbs, s, 0.0, 8.0)
    sd = mbs.systemData
    cur, ini = exu.ConfigurationType.Current, exu.ConfigurationType.Initial
    sd.SetODE2Coordinates(sd.GetODE2Coordinates(configuration=cur), configuration=ini)
    sd.SetODE2Coordinates_t(sd.GetODE2Coordinates_t(configuration=cur), configuration=ini)
    if rebase:
        rebase_rope_mass(mbs, rope, 8.0)
    if solve is None:
        d, _ = _run(mbs, s, 8.0, 9.0)
    else:
        solve(mbs, rope, _settings(8.0, 9.0))
        d = mbs.GetSensorStoredData(s)
    return d[:, 1]


def test_restart_needs_rebase():
    """A restart at 8 s: Exudyn's initial accelerations see M0 only. After rebase_rope_mass,
    or started by plugin.solve_dynamic, the split run is the callback run to round-off;
    without it the start is refused by name (the stale M0 = M(l(0)) is 0.61 of the mass)."""
    ref = _restart("callback", False)
    span = np.ptp(ref)
    assert np.max(np.abs(_restart("split", True) - ref)) < 1e-9 * span
    assert np.max(np.abs(_restart("split", False, solve=solve_dynamic) - ref)) < 1e-9 * span
    with pytest.raises(Exception, match=r"starts at t = 8 s.*based for a start at t = 0 s"
                                        r".*rebase_rope_mass") as err:
        _restart("split", False)
    assert "MassBaseError" in str(err.value) or isinstance(err.value, MassBaseError)


def _balance_rope(element, mass="split"):
    """A free 6-element balance rope (a twisted, stretched helix turn, tests/plugin/test_energy.py's
    arc) with its first node's position held: it falls and swings."""
    from exuhoist.plugin.balance_rope import add_balance_rope
    from exuhoist.model.section import RopeSection
    from .test_energy import G, J_M, LE, P, _arc_state
    X, V = _arc_state(LE, seed=5)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    kw = dict(element=element) if element == "kernel" else dict(mass=mass)
    items = add_balance_rope(mbs, LE, RopeSection(**P, J_m=J_M, zeta_B=0.0), X, g=G,
                             initial_velocities=V, show=False, **kw)
    node = items.cable_nodes[0]
    for c in range(3):
        m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=c))
        g = mbs.AddNode(eii.NodePointGround(visualization=eii.VNodePointGround(show=False)))
        gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=g, coordinate=0))
        mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, m],
                                               visualization=eii.VCoordinateConstraint(show=False)))
    mbs.Assemble()
    return SC, mbs, items


def _balance_rope_restart(element, mass, start):
    """0 -> 0.02 s, then a new solver from that state to 0.03 s started by ``start``;
    returns the final ODE2 coordinates."""
    SC, mbs, items = _balance_rope(element, mass)
    ss = _settings(0.0, 0.02, h=1e-3)
    exu.MainSolverImplicitSecondOrder().SolveSystem(mbs, ss)
    sd = mbs.systemData
    cur, ini = exu.ConfigurationType.Current, exu.ConfigurationType.Initial
    sd.SetSystemState(sd.GetSystemState(configuration=cur), configuration=ini)
    start(mbs, items, _settings(0.02, 0.03, h=1e-3))
    return np.array(sd.GetODE2Coordinates(), float)


@pytest.mark.parametrize("element", ["cable", "kernel"])
def test_balance_rope_restart_needs_rebase(element):
    """The balance rope's rotary mass M_rot(q) (and, on the kernel element, its whole mass):
    a restart at 0.02 s with Exudyn's own solver and no re-basing is refused by name;
    plugin.solve_dynamic re-bases it, and on the cable element its run is the mass callback's
    run to the Newton tolerance."""
    def plain(mbs, items, ss):
        exu.MainSolverImplicitSecondOrder().SolveSystem(mbs, ss)
    with pytest.raises(Exception, match=r"starts at t = 0.02 s.*balance rope.*"
                                        r"rebase_rotary_mass"):
        _balance_rope_restart(element, "split", plain)
    q = _balance_rope_restart(element, "split", solve_dynamic)
    assert np.all(np.isfinite(q))
    if element == "cable":
        ref = _balance_rope_restart(element, "callback", plain)
        assert np.max(np.abs(q - ref)) < 1e-9 * np.max(np.abs(ref))


@pytest.mark.slow          # two paper-hoist runs with the mass callback (the slow variant)
def test_hoist_split_equals_callback():
    """The paper hoist, 0.3 s from the static state with a forced chart switch at 0.1 s (a
    solver restart, rebase_mass): split and callback masses give the same run (both on
    Exudyn's cable elements, moving_mesh=False: the mass callback has no moving-mesh
    element)."""
    import exuhoist
    sc = exuhoist.Scenario.paper()
    runs = [exuhoist.simulate(sc, t_end=0.3, progress=False, backend=ExudynBackend(hoist_options=dict(mass=m), chart_following=[(0.1, 0.6)], moving_mesh=False))
            for m in ("callback", "split")]
    a, b = runs
    assert a.info["chart_switch_count"] == b.info["chart_switch_count"] == 1
    for x, y in ((a.conveyance, b.conveyance), (a.end_twist_rate, b.end_twist_rate),
                 (a.balance_rope.r, b.balance_rope.r), (a.balance_rope.phi, b.balance_rope.phi)):
        assert np.max(np.abs(x - y)) < 1e-8 * max(np.max(np.abs(x)), 1.0)
    assert a.info["newton_iterations"] == b.info["newton_iterations"]
