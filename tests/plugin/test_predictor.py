"""The Newton start from the accelerations of the last steps (plugin/predictor.py): on a small
nonlinear system it converges to the step's own root (the same run within what the Newton
tolerance accepts), in fewer iterations, the linear guess in fewer than the last
accelerations, its first residuals one order of h smaller; a solver restarted from a
checkpoint-like state with the predictor's kept step starts repeats the run bit for bit."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

exu = pytest.importorskip("exudyn")
import exudyn.itemInterface as eii  # noqa: E402

from exuhoist.plugin.predictor import AccelerationPredictor  # noqa: E402

H, T_END, ATOL = 0.01, 2.0, 1e-8
K, K3 = 400.0, 4e3          # a hardening spring on a unit mass, released from 0.5 m


def _system(predict, user_pre_newton=None, extrapolate=True):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n = mbs.AddNode(eii.NodeGenericODE2(numberOfODE2Coordinates=1, referenceCoordinates=[0.0],
                                        initialCoordinates=[0.5], initialCoordinates_t=[0.0]))
    mbs.AddObject(eii.ObjectGenericODE2(
        nodeNumbers=[n], massMatrix=exu.MatrixContainer(np.eye(1)),
        forceUserFunction=lambda mbs, t, i, q, qt: [-K * q[0] - K3 * q[0] ** 3],
        jacobianUserFunction=lambda mbs, t, i, q, qt, fK, fD:
            np.array([[fK * (K + 3 * K3 * q[0] ** 2)]])))
    if user_pre_newton is not None:
        mbs.SetPreNewtonResidualUserFunction(user_pre_newton)
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps, ti.endTime, ti.verboseMode = int(round(T_END / H)), T_END, 0
    ti.generalizedAlpha.spectralRadius = 0.8
    ti.newton.useModifiedNewton = True
    ti.newton.modifiedNewtonJacUpdatePerStep = True
    # the absolute tolerance alone decides (the relative one is judged against the first
    # iterate's residual, which the predictor changes)
    ti.newton.relativeTolerance, ti.newton.absoluteTolerance = 1e-14, ATOL
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    predictor = AccelerationPredictor(mbs, extrapolate=extrapolate) if predict else None
    return mbs, ss, predictor


def _start(mbs, ss, predictor, state=None):
    solver = exu.MainSolverImplicitSecondOrder()
    sd = mbs.systemData
    ga = ss.timeIntegration.generalizedAlpha
    if state is None:
        solver.InitializeSolver(mbs, ss)
    else:   # as plugin/solver.py start_solver(state=...): a_alg through the Initial q_tt
        ini, cur = exu.ConfigurationType.Initial, exu.ConfigurationType.Current
        sd.SetODE2Coordinates(state["q"], configuration=ini)
        sd.SetODE2Coordinates_t(state["q_t"], configuration=ini)
        sd.SetODE2Coordinates_tt(state["a_alg"], configuration=ini)
        ss.timeIntegration.startTime = state["t"]
        ga.computeInitialAccelerations = ga.resetAccelerations = False
        solver.InitializeSolver(mbs, ss)
        ga.computeInitialAccelerations = ga.resetAccelerations = True
        sd.SetODE2Coordinates_tt(state["q_tt"], configuration=cur)
    solver.it.maxStepSize = H
    if predictor is not None:
        predictor.attach(solver)
    return solver


def _run(predict, user_pre_newton=None, extrapolate=True):
    """The run to T_END in two SolveSteps calls (ending at 1 s and at T_END, as the plugin
    advances output interval by output interval)."""
    mbs, ss, predictor = _system(predict, user_pre_newton, extrapolate)
    solver = _start(mbs, ss, predictor)
    for t in (1.0, T_END):
        solver.it.endTime = t
        assert solver.SolveSteps(mbs, ss)
    sd = mbs.systemData
    return (np.array(sd.GetODE2Coordinates()), np.array(sd.GetODE2Coordinates_t()),
            int(solver.it.newtonStepsCount), predictor)


@pytest.mark.parametrize("extrapolate", [False, True])
def test_same_run_in_fewer_iterations(extrapolate):
    """200 steps of the modified Newton: the predicted start takes fewer iterations and ends
    where Exudyn's zero start ends, within what the tolerance accepts: a step's accepted
    residual ATOL moves its state by at most ATOL / (beta' m) (the iteration matrix is at least
    the mass term beta' M), 200 such errors carried over the run at most 200 ATOL / (beta' m)
    in q (with a margin of 10 for the oscillator's phase)."""
    calls = []
    q0, v0, it0, _ = _run(False)
    q1, v1, it1, pred = _run(True, lambda mbs, t, i, d: calls.append(i), extrapolate)
    assert pred.steps == int(round(T_END / H))
    assert pred.extrapolated == (pred.steps - 1 if extrapolate else 0)
    assert it1 <= 0.95 * it0, (it1, it0)
    rho = 0.8
    am, af = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    beta = 0.25 * (1 - am + af) ** 2
    beta_p = (1 - am) / (H * H * beta * (1 - af))
    bound = 10 * 200 * ATOL / beta_p
    assert abs(q1[0] - q0[0]) <= bound and abs(q1[0]) > 0.05
    assert abs(v1[0] - v0[0]) <= bound / H
    assert len(calls) >= it1                  # a PreNewton function set before stays called


def _first_residuals(h, extrapolate):
    """Median first Newton residual over the steps of 0.5 s (all but the first), step h."""
    mbs, ss, predictor = _system(True, extrapolate=extrapolate)
    ss.timeIntegration.numberOfSteps = int(round(0.5 / h))
    ss.timeIntegration.endTime = 0.5
    solver = _start(mbs, ss, predictor)
    solver.it.maxStepSize = h
    first = []
    # after the predictor (the chain's last function) has moved the first iterate
    mbs.variables["exuhoist.pre_newton_chain"].append(
        lambda mbs, t, i, d: first.append(None) if i == 1 else None)

    def residual_of_first(mbs, t, i, d):
        if i == 1:
            first[-1] = float(solver.conv.residual)
    mbs.variables["exuhoist.pre_newton_chain"].append(residual_of_first)
    solver.it.endTime = 0.5
    assert solver.SolveSteps(mbs, ss)
    return float(np.median(first[2:]))


def test_linear_guess_is_an_order_of_h_closer():
    """The first iterate's residual (before the first Newton increment) is the guess's error
    in the end-of-step accelerations times the iteration matrix, M + O(h^2) on a mass: from
    the last accelerations h a_dot, first order in h, from the linear guess h^2 a_ddot /
    2, second order (the ratio of the residuals at h and h / 2: 2 and 4, within a quarter of
    an order for the oscillator's phases)."""
    r = {ex: [_first_residuals(h, ex) for h in (0.01, 0.005)] for ex in (False, True)}
    order = {ex: np.log2(a / b) for ex, (a, b) in r.items()}
    assert 0.75 < order[False] < 1.25, order
    assert 1.75 < order[True] < 2.25, order
    assert r[True][0] < r[False][0]


@pytest.mark.parametrize("kept", [True, False])
def test_restarted_solver_repeats_the_run(kept):
    """Stopped at 1 s and restarted from the checkpoint's state (q, q_t, a_alg, q_tt, as a
    resumed run: plugin/solver.py start_solver) with the predictor's kept step starts
    (``state`` / ``restore``), the predicted run repeats the run in one go bit for bit;
    without them its first step starts from the last accelerations, and the run differs."""
    q_ref, v_ref, it_ref, _ = _run(True)
    mbs, ss, predictor = _system(True)
    solver = _start(mbs, ss, predictor)
    solver.it.endTime = 1.0
    assert solver.SolveSteps(mbs, ss)
    sd = mbs.systemData
    state = dict(t=float(solver.it.currentTime), q=list(sd.GetODE2Coordinates()),
                 q_t=list(sd.GetODE2Coordinates_t()), q_tt=list(sd.GetODE2Coordinates_tt()),
                 a_alg=list(solver.GetAAlgorithmic()))
    kept_starts = predictor.state()
    assert set(kept_starts) == {"predictor_t", "predictor_a"}
    its = int(solver.it.newtonStepsCount)
    solver.FinalizeSolver(mbs, ss)
    mbs2, ss2, predictor2 = _system(True)
    ss2.timeIntegration.numberOfSteps = int(round((T_END - state["t"]) / H))
    solver2 = _start(mbs2, ss2, predictor2, state)
    if kept:
        predictor2.restore(kept_starts)
    assert solver2.SolveSteps(mbs2, ss2)
    sd2 = mbs2.systemData
    same = (np.array_equal(sd2.GetODE2Coordinates(), q_ref)
            and np.array_equal(sd2.GetODE2Coordinates_t(), v_ref))
    assert same == kept
    if kept:
        assert its + int(solver2.it.newtonStepsCount) == it_ref


def test_near_contact_keeps_the_zero_start():
    """A step whose contact clearance is below the threshold starts from Exudyn's zero."""
    contact = SimpleNamespace(clearance=0.05)
    mbs, ss, _ = _system(False)
    predictor = AccelerationPredictor(mbs, contact=contact, clearance=0.1)
    solver = _start(mbs, ss, predictor)
    solver.it.endTime = 0.1
    assert solver.SolveSteps(mbs, ss)
    assert predictor.steps == 0
    contact.clearance = 0.2
    solver.it.endTime = 0.2
    assert solver.SolveSteps(mbs, ss)
    assert predictor.steps == 10
