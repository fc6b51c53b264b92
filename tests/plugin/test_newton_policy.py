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
        newton=SimpleNamespace(useModifiedNewton=True, modifiedNewtonJacUpdatePerStep=True)))
    solver = SimpleNamespace(it=SimpleNamespace(rejectedModifiedNewtonSteps=0, newtonStepsCount=0,
                                                newtonJacobiCount=0),
                             newton=SimpleNamespace(useModifiedNewton=True,
                                                    modifiedNewtonJacUpdatePerStep=True))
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


def _fake_counts(per_step=False):
    ss = SimpleNamespace(timeIntegration=SimpleNamespace(newton=SimpleNamespace(
        useModifiedNewton=True, modifiedNewtonJacUpdatePerStep=per_step)))
    solver = SimpleNamespace(
        it=SimpleNamespace(rejectedModifiedNewtonSteps=0, newtonStepsCount=0, newtonJacobiCount=0),
        newton=SimpleNamespace(useModifiedNewton=True, modifiedNewtonJacUpdatePerStep=per_step))
    return ss, solver


def _script(pol, ss, solver, counts, t0=0.0, dt=0.05):
    """Feed intervals of (iterations, Jacobians, fallbacks, contact) per mode -- counts(mode)
    gives them for the mode the solver runs -- and return the modes and variants chosen."""
    t, out = t0, []
    for c in counts:
        mode = "per_step" if solver.newton.modifiedNewtonJacUpdatePerStep else "reuse"
        its, jacs, fb, contact = c(mode, solver.newton.useModifiedNewton)
        solver.it.newtonStepsCount += its
        solver.it.newtonJacobiCount += jacs
        solver.it.rejectedModifiedNewtonSteps += fb
        t = round(t + dt, 10)
        pol.after_interval(solver, t, contact=contact)
        n, sn = ss.timeIntegration.newton, solver.newton
        assert (n.useModifiedNewton, n.modifiedNewtonJacUpdatePerStep) == \
            (sn.useModifiedNewton, sn.modifiedNewtonJacUpdatePerStep)
        out.append((sn.useModifiedNewton, sn.modifiedNewtonJacUpdatePerStep))
    return t, out


def test_cheaper_choice_takes_the_cheaper_variant():
    """5 steps per interval; reuse costs (15 + 5)/5 + 4 * 1/5 = 4.8, a Jacobian per step
    (10 + 5)/5 + 4 * 5/5 = 7: starting per step, reuse is probed at once (no cost of it
    known) and kept after the 3 probe intervals; per step is probed again 1 s later, loses,
    and the wait doubles to 2 s. Where reuse becomes dear (40 iterations, 4 Jacobians: 12.2,
    15 % above per step's 7) it is left at once."""
    from exuhoist.plugin.newton import CheaperChoice
    jc = CheaperChoice(("reuse", "per_step"), "per_step", 5)
    counts = {"reuse": (15, 1), "per_step": (10, 5)}
    t, modes = 0.0, []
    for _ in range(28):
        t = round(t + 0.05, 10)
        modes.append(jc.after_interval(t, *counts[jc.mode]))
    assert modes[:4] == ["reuse"] * 4
    assert jc.cost["per_step"] == pytest.approx(7.0) and jc.cost["reuse"] == pytest.approx(4.8)
    # at 1.2 s per step is probed for 3 intervals, loses: back to reuse, wait 2 s
    assert modes[23:28] == ["per_step", "per_step", "per_step", "reuse", "reuse"]
    assert jc.wait == 2.0 and jc.next_probe == pytest.approx(1.35 + 2.0)
    counts["reuse"] = (40, 4)
    for _ in range(3):
        t = round(t + 0.05, 10)
        mode = jc.after_interval(t, *counts[jc.mode])
    assert mode == "per_step" and jc.switches == 4
    assert jc.after_interval(t + 0.05, 0, 0) == "per_step"           # no steps: no change
    with pytest.raises(ValueError, match="mode"):
        CheaperChoice(("a", "b"), "c", 5)


def test_contact_holds_full_newton_without_probes():
    """An interval with rope-rope contact switches to full Newton at once (no fallback needed)
    and no probe of the modified Newton runs until an interval without contact; the next
    interval's steps start from zero accelerations; the Jacobian choice is not fed by
    full-Newton intervals."""
    ss, solver = _fake_counts()
    pol = _NewtonPolicy(ss, True, 5)
    pol.restarted(solver)
    quiet = lambda mode, mod: (10, 1, 0, False)
    touch = lambda mode, mod: (30, 30, 0, True)
    t, modes = _script(pol, ss, solver, [quiet, touch])
    assert modes[-1][0] is False and pol.switches == 1
    assert pol.predict is False                     # the next steps start from zero
    costs = dict(pol.jacobian.cost)
    t, modes = _script(pol, ss, solver, [touch] * 60, t0=t)         # 3 s in contact
    assert not any(m[0] for m in modes) and pol.switches == 1
    assert pol.jacobian.cost == costs
    t, modes = _script(pol, ss, solver, [quiet, quiet], t0=t)
    assert [m[0] for m in modes] == [True, True]                    # probe, kept
    assert pol.predict is True
    assert pol.info(t)["full_newton_time"] == pytest.approx(3.05)


def test_policy_state_resumes_the_same_decisions():
    """A policy set from another's state() in the middle of a script makes the same decisions
    as the uninterrupted one (its state is what a checkpoint keeps)."""
    import json
    rng = np.random.default_rng(0)
    script = []
    for k in range(120):
        its, jacs = int(rng.integers(5, 40)), int(rng.integers(1, 6))
        fb, contact = int(rng.integers(0, 3)) * (k % 7 == 0), bool(40 <= k < 55)
        script.append(lambda mode, mod, c=(its, jacs, fb, contact):
                      (c[0] + (5 if mode == "per_step" else 0), c[1] * (3 if mode == "per_step" else 1), c[2], c[3]))
    ss, solver = _fake_counts()
    pol = _NewtonPolicy(ss, True, 5)
    pol.restarted(solver)
    _, ref = _script(pol, ss, solver, script)
    ss1, solver1 = _fake_counts()
    first = _NewtonPolicy(ss1, True, 5)
    first.restarted(solver1)
    t, a = _script(first, ss1, solver1, script[:70])
    st = json.loads(json.dumps(first.state()))
    ss2, solver2 = _fake_counts()
    second = _NewtonPolicy(ss2, True, 5)
    second.set_state(st)
    # the resumed solver starts with the settings ss carries and zero counts
    solver2.newton.useModifiedNewton = ss2.timeIntegration.newton.useModifiedNewton
    solver2.newton.modifiedNewtonJacUpdatePerStep = \
        ss2.timeIntegration.newton.modifiedNewtonJacUpdatePerStep
    second.restarted(solver2)
    _, b = _script(second, ss2, solver2, script[70:], t0=t)
    assert a + b == ref
    assert len(set(ref)) >= 3                        # the script visits several variants


def test_set_state_keeps_a_forced_variant():
    """A disabled policy (modified_newton=True or False given) keeps the Newton settings it
    was given when a checkpoint's state says otherwise."""
    for forced in (True, False):
        ss, _ = _fake_counts(per_step=True)
        ss.timeIntegration.newton.useModifiedNewton = forced
        pol = _NewtonPolicy(ss, False, 5)
        pol.set_state(dict(modified=not forced, per_step=False, hold=2.0, until=None,
                           t_full=None, probing=False, switches=3, full_time=1.0,
                           jacobian=None))
        assert ss.timeIntegration.newton.useModifiedNewton is forced
        assert ss.timeIntegration.newton.modifiedNewtonJacUpdatePerStep is True
