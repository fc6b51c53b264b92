"""The adaptive Newton choice of the Exudyn backend (plugin/newton.py NewtonPolicy): its state machine on a
scripted fallback history, and that a switch acts on a running Exudyn solver at once (full
Newton: one Jacobian per iteration)."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import exudyn as exu  # noqa: E402
import exudyn.itemInterface as eii  # noqa: E402

from exuhoist.plugin.newton import NewtonPolicy as _NewtonPolicy  # noqa: E402


def _fake():
    ss = SimpleNamespace(timeIntegration=SimpleNamespace(
        newton=SimpleNamespace(useModifiedNewton=True)))
    solver = SimpleNamespace(it=SimpleNamespace(rejectedModifiedNewtonSteps=0),
                             newton=SimpleNamespace(useModifiedNewton=True))
    return ss, solver


def test_policy_state_machine():
    """5 steps per 0.05 s interval: 1 fallback stays modified, 2 switch to full for 1 s; a probe
    with a fallback doubles the hold (2 s), a clean probe keeps the modified Newton."""
    ss, solver = _fake()
    pol = _NewtonPolicy(ss, True, 5)
    pol.restarted(solver)
    t = 0.0

    def interval(fallbacks):
        nonlocal t
        t = round(t + 0.05, 10)
        solver.it.rejectedModifiedNewtonSteps += fallbacks
        pol.after_interval(solver, t)
        assert ss.timeIntegration.newton.useModifiedNewton == solver.newton.useModifiedNewton
        return solver.newton.useModifiedNewton

    assert interval(1) is True
    assert interval(2) is False                      # switch at t = 0.10, full until 1.10
    while t < 1.05:
        assert interval(0) is False
    assert interval(0) is True                       # 1.10: probe the modified Newton
    assert interval(1) is False                      # the probe fell back: hold 2 s
    assert pol.hold == 2.0
    while t < 3.10:
        assert interval(0) is False
    assert interval(0) is True                       # probe at 3.15
    assert interval(0) is True and pol.hold == 1.0   # clean probe: modified, hold reset
    assert pol.switches == 2
    assert pol.info(t)["full_newton_time"] == pytest.approx(1.0 + 2.0)
    off = _NewtonPolicy(ss, False, 5)
    solver.it.rejectedModifiedNewtonSteps += 5
    off.after_interval(solver, t + 0.05)
    assert solver.newton.useModifiedNewton is True   # disabled: nothing changes


def test_switch_acts_on_a_running_solver():
    """A hardening spring: modified Newton needs fewer Jacobians than iterations; after the
    policy's switch the next interval has exactly one Jacobian per iteration."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n = mbs.AddNode(eii.NodeGenericODE2(numberOfODE2Coordinates=1, referenceCoordinates=[0.0],
                                        initialCoordinates=[1.0], initialCoordinates_t=[0.0]))
    mbs.AddObject(eii.ObjectGenericODE2(
        nodeNumbers=[n], massMatrix=exu.MatrixContainer(np.array([[1.0]])),
        forceUserFunction=lambda mbs, t, i, q, qt: [-100.0 * q[0] - 1e4 * q[0] ** 3],
        jacobianUserFunction=lambda mbs, t, i, q, qt, fK, fD:
            np.array([[fK * (100.0 + 3e4 * q[0] ** 2)]])))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps, ti.endTime, ti.verboseMode = 200, 0.2, 0
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance, ti.newton.absoluteTolerance = 1e-10, 1e-10
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, ss)

    def run_to(t):
        it0, j0 = solver.it.newtonStepsCount, solver.it.newtonJacobiCount
        solver.it.endTime = t
        assert solver.SolveSteps(mbs, ss)
        return solver.it.newtonStepsCount - it0, solver.it.newtonJacobiCount - j0

    it_m, jac_m = run_to(0.1)
    assert jac_m < it_m
    pol = _NewtonPolicy(ss, True, 100, share=-1.0)   # switch on the next interval
    pol.restarted(solver)
    pol.after_interval(solver, 0.1)
    assert solver.newton.useModifiedNewton is False
    it_f, jac_f = run_to(0.2)
    assert jac_f == it_f > 0
    solver.FinalizeSolver(mbs, ss)
