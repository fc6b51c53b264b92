"""Exudyn's generalized-alpha solver for the hoist (MODEL.md s.6): its settings, its start
from the current state (the split masses re-based first), and its carry-over across a jump of
the trip's acceleration."""
from __future__ import annotations

import numpy as np
import exudyn as exu

from .cable import dynamic_settings
from .lu_pattern import new_solver
from .rbrsd import attach_solver, configure_settings

__all__ = ["hoist_settings", "start_solver", "cross_acceleration_jump", "mass_bases",
           "set_mass_bases", "TIMER_FIELDS"]


def hoist_settings(scenario, t_end, h=None, rho_inf=None, newton_rtol=None, newton_atol=1e-4,
                   jacobian_each_step=True, modified_newton=True, verbose=0,
                   max_modified_newton_iterations=None):
    """SimulationSettings for the hoist's generalized-alpha solve.

    Generalized-alpha with the scenario's h, rho_inf, relative Newton tolerance and max
    iterations; absolute tolerance 1e-4 (an N-scale residual; the scenario's newton_atol is
    the NumPy reference's scaled tolerance); modified Newton with a Jacobian update per step;
    EigenSparse; adaptive step (halved on a Newton failure); RBRSD discontinuous-iteration
    settings (rbrsd.configure_settings); the relative tolerance judged against the step's
    first residual only (Exudyn's ``adaptInitialResidual`` off: with it a first iterate whose
    residual grows, as a Newton start from accelerations of ringing stiff modes can give,
    raises the reference and accepts an unconverged step).
    Reasons: docs/design.md "Generalized-alpha and Newton".

    Parameters
    ----------
    scenario : Scenario
        The hoist; scenario.solver gives the defaults and newton_max_iterations.
    t_end : float
        End time [s].
    h : float, default None
        Time step [s] (None: scenario.solver.h).
    rho_inf : float, default None
        Spectral radius at infinity (None: scenario.solver.rho_inf).
    newton_rtol : float, default None
        Relative Newton tolerance (None: scenario.solver.newton_rtol).
    newton_atol : float, default 1e-4
        Absolute Newton tolerance (an N-scale residual).
    jacobian_each_step : bool, default True
        newton.modifiedNewtonJacUpdatePerStep: a Jacobian update per step.
    modified_newton : bool, default True
        newton.useModifiedNewton (False: full Newton).
    verbose : int, default 0
        timeIntegration.verboseMode.
    max_modified_newton_iterations : int, default None
        newton.maxModifiedNewtonIterations (None: Exudyn's 8).

    Returns
    -------
    exudyn.SimulationSettings
        The settings, ready for plugin.solve_dynamic or mbs.SolveDynamic.
    """
    sv = scenario.solver
    ss = dynamic_settings(sv.h if h is None else h, t_end,
                          spectral_radius=sv.rho_inf if rho_inf is None else rho_inf,
                          relative_tolerance=sv.newton_rtol if newton_rtol is None else newton_rtol,
                          absolute_tolerance=newton_atol, jacobian_each_step=jacobian_each_step,
                          modified_newton=modified_newton, verbose=verbose)
    ss.timeIntegration.newton.maxIterations = int(sv.newton_max_iterations)
    if max_modified_newton_iterations is not None:
        ss.timeIntegration.newton.maxModifiedNewtonIterations = int(max_modified_newton_iterations)
    ss.timeIntegration.adaptiveStep = True        # halve on Newton failure, as Exudyn does
    ss.timeIntegration.newton.adaptInitialResidual = False
    configure_settings(ss)
    return ss


#: Exudyn solver timers recorded per output (cumulative seconds): residual (ODE2 right-hand
#: side incl. the user force functions), Jacobian (incl. the user Jacobians), factorisation,
#: Newton increment (back substitution), PostNewton (the RBRSD hook), mass matrix
TIMER_FIELDS = ("ODE2RHS", "totalJacobian", "factorization", "newtonIncrement", "postNewton",
                "massMatrix")


def start_solver(mbs, items, ss, t, state=None, h=None, accelerations=None):
    """A new generalized-alpha solver initialised at time t from the current state (the split
    masses re-based first, plugin/split_mass.py), attached for the RBRSD hook.

    h: the step (it.maxStepSize, with which SolveSteps starts every call) set exactly, instead
    of Exudyn's (endTime - startTime)/numberOfSteps, which differs from h in the last bits
    depending on t_end: two runs to different end times then make the same steps.

    state: a checkpoint (``snapshot_state``) whose integrator state the solver takes over instead
    of starting afresh (resume): the split-mass bases M0 the interrupted solver had, Exudyn's
    algorithmic accelerations a_alg (passed as the initial accelerations with
    computeInitialAccelerations off: InitializeSolverInitialConditions copies them into the
    solver's aAlgorithmic, which has no setter), then the accelerations q_tt of the last step
    and the step size it.maxStepSize. With these the next step is the one the uninterrupted
    run makes (CSolverImplicitSecondOrder: the step's predictor uses q, q_t, q_tt and a_alg;
    Newton starts from zero multipliers; SolveSteps restarts the step size at maxStepSize).

    accelerations: (q_tt, a_alg, ae) global vectors (accelerations, algorithmic
    accelerations, multipliers) to continue with after a restart in which only the frame's
    chart changed (switch_chart): the masses are re-based as at any start."""
    from .rbrsd import check_post_newton
    check_post_newton(mbs)
    sd = mbs.systemData
    resumed = from_checkpoint = state is not None
    if resumed and np.size(state.get("a_alg", ())) != sd.ODE2Size():
        raise ValueError(f"resume: the checkpoint's algorithmic accelerations a_alg have "
                         f"{np.size(state.get('a_alg', ()))} values, the system "
                         f"{sd.ODE2Size()} coordinates: the checkpoint is damaged")
    if resumed:
        set_mass_bases(mbs, items, state)
    else:
        items.rebase_mass(mbs, t)
    items.mark_mass_start(ss.timeIntegration.startTime)
    carried_ae = None
    if accelerations is not None and not resumed:        # a restart that carries them on
        q_tt, a_alg, carried_ae = accelerations
        ti = ss.timeIntegration
        state = dict(a_alg=a_alg, q_tt=q_tt, max_step=h if h is not None else
                     (ti.endTime - ti.startTime) / ti.numberOfSteps)
        resumed = True
        sd.SetAECoordinates(list(carried_ae), configuration=exu.ConfigurationType.Initial)
    if not from_checkpoint:     # a resume continues the checkpoint's pattern (restore_state)
        new_solver(items)
    solver = exu.MainSolverImplicitSecondOrder()
    if not resumed:
        solver.InitializeSolver(mbs, ss)
        if h is not None:
            solver.it.maxStepSize = float(h)
    else:
        ga = ss.timeIntegration.generalizedAlpha
        flags = ga.computeInitialAccelerations, ga.resetAccelerations
        sd.SetODE2Coordinates_tt(list(state["a_alg"]), configuration=exu.ConfigurationType.Initial)
        ga.computeInitialAccelerations, ga.resetAccelerations = False, False
        try:
            solver.InitializeSolver(mbs, ss)
        finally:
            ga.computeInitialAccelerations, ga.resetAccelerations = flags
        sd.SetODE2Coordinates_tt(list(state["q_tt"]), configuration=exu.ConfigurationType.Current)
        if carried_ae is not None:
            sd.SetAECoordinates(list(carried_ae), configuration=exu.ConfigurationType.Current)
        solver.it.maxStepSize = float(state["max_step"])
    attach_solver(mbs, solver)
    return solver


def _hold_state(mbs):
    """Copy the current coordinates (ODE2, their rates, data) to the Initial configuration,
    from which InitializeSolver starts."""
    sd = mbs.systemData
    cur, ini = exu.ConfigurationType.Current, exu.ConfigurationType.Initial
    sd.SetODE2Coordinates(list(sd.GetODE2Coordinates(configuration=cur)), configuration=ini)
    sd.SetODE2Coordinates_t(list(sd.GetODE2Coordinates_t(configuration=cur)), configuration=ini)
    data = sd.GetDataCoordinates(configuration=cur)
    if len(data):
        sd.SetDataCoordinates(list(data), configuration=ini)


def _time_caches_cleared(items):
    """Forget what the user functions cached for the current time (the trip clock's side
    changes at the same t)."""
    for v in items.views:
        v.cache.clear()
        v.balance_rope.coupling.forget_time()
        for d in (v.rbrsd_left, v.rbrsd_right):
            if d is not None:
                d.invalidate()


def cross_acceleration_jump(mbs, items, ss, solver, t, h):
    """The solver carried across a jump of the trip's acceleration at t, where a step has just
    ended with the left-limit forcing (TripClock.side = -1): a new solver at t whose
    accelerations, algorithmic accelerations and multipliers are the old ones plus the jumps
    the forcing's jump causes at the current state, i.e. the differences of the consistent
    values for the right and the left limit (each from an Exudyn initialisation at t). As in
    the NumPy reference (reference/run.py ``_restart``): generalized-alpha then stays second
    order across the jump, where integrating through it costs an O(h) velocity error, and a
    restart from consistent accelerations alone would wake the light, stiff torsion modes the
    scheme damps numerically. Returns the new solver; the old one is finalised."""
    sd = mbs.systemData
    cur = exu.ConfigurationType.Current
    q_tt = np.array(sd.GetODE2Coordinates_tt(configuration=cur), float)
    a_alg = np.asarray(solver.GetAAlgorithmic(), float).copy()
    ae = np.array(sd.GetAECoordinates(configuration=cur), float)
    solver.FinalizeSolver(mbs, ss)
    _hold_state(mbs)
    ti = ss.timeIntegration
    ti.startTime = t
    ti.numberOfSteps = max(1, int(round((ti.endTime - t) / h))) if ti.endTime > t else 1
    clock = items.clock
    consistent = []
    try:
        for side in (-1, 0):
            clock.side = side
            _time_caches_cleared(items)
            s = start_solver(mbs, items, ss, t, h=h)
            consistent.append((np.array(sd.GetODE2Coordinates_tt(configuration=cur), float),
                               np.array(sd.GetAECoordinates(configuration=cur), float)))
            s.FinalizeSolver(mbs, ss)
            _hold_state(mbs)
    finally:
        clock.side = 0
        _time_caches_cleared(items)
    (aL, lL), (aR, lR) = consistent
    d = aR - aL
    return start_solver(mbs, items, ss, t, h=h, accelerations=(q_tt + d, a_alg + d, ae + (lR - lL)))


def mass_bases(items):
    """Split-mass bases M0 in use (plugin/split_mass.py): the rotary mass's CSR data and the
    two hoisting ropes' matrices (empty arrays where the mass is not split)."""
    tc = items.balance_rope.coupling
    base = tc.mass_base() if tc.mass_split else {}
    out = dict(rotary_M0=np.asarray(base.get("data", ()), float))
    if "L0" in base:                                        # the whole-rope element
        out["rope_L0"] = base["L0"]
    for side, rope in (("left", items.rope_left), ("right", items.rope_right)):
        out[f"rope_M0_{side}"] = np.asarray(rope.cache["M0"] if rope.mass_split else (), float)
    return out


def set_mass_bases(mbs, items, state):
    """Write stored split-mass bases (``mass_bases``) back to the objects' massMatrix."""
    from .split_mass import mass_container
    tc = items.balance_rope.coupling
    if tc.mass_split:
        extra = {"L0": state["rope_L0"]} if "rope_L0" in state else {}
        tc.rebase_mass(mbs, items.balance_rope.torsion_object, data=state["rotary_M0"], **extra)
    for side, rope in (("left", items.rope_left), ("right", items.rope_right)):
        if rope.mass_split:
            M0 = np.array(state[f"rope_M0_{side}"], float)
            rope.cache["M0"] = M0
            rope.cache.pop("dM_t", None)
            mbs.SetObjectParameter(rope.object, "massMatrix", mass_container(M0))
