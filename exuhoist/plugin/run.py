"""simulate(): the hoist trip with Exudyn's generalized-alpha (MODEL.md s.6) -> Solution.

The system of plugin/hoist.py (add_hoist) starts from its static equilibrium at t = 0 (zero
velocities, static RBRSD state). Exudyn's implicit second-order solver (generalized-alpha,
spectral radius scenario.solver.rho_inf, step scenario.solver.h, modified Newton with one
Jacobian per step: docs/design.md "Generalized-alpha and Newton") is initialised ONCE and advanced output interval by
output interval (MainSolverImplicitSecondOrder.SolveSteps with it.endTime moved on: the
integrator state, incl. the algorithmic accelerations, carries over exactly -- checked against
one SolveSystem call to round-off). After each interval the outputs are read from the state;
at the first output after every ``save_every`` simulated seconds (progress.SavePolicy) the
partial Solution and a checkpoint are written to out_dir.
Outputs as the NumPy reference (reference/run.py): conveyance = total q_C (static + dynamic,
positive down, relative to the rigid motion); hoisting_left/right = nodal w; balance rope r, phi;
end twist rates; RBRSD slip flags and the friction torque on the rope ends.
The balance rope's mesh: the axially moving mesh by default (moving_mesh_default; re-split
at output times, resplit_moving_mesh), or loop following (at output times the fine part V is
moved onto the loop: remesh_loop_following, remap, new cable lengths and torsion operators,
Assemble). Either change, a chart switch of the torsion frame and a jump of the trip's
acceleration re-initialise the solver at that time (_start_solver: the split masses re-based
first); there are no other re-initialisations during a run.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import exudyn as exu

from ..model.kinematics import (chain_energy, chart_schedule, choose_chart, remap_chart,
                          remap_chart_accelerations,
                          singular_distance, twist_in_chart)
from ..model.mesh import (loop_coordinate, loop_following_available, shift_and_remap, shift_plan,
                    shifted_mesh)
from ..results.records import remesh_info
from ..results.solution import BalanceRopeState, Solution
from .cable import dynamic_settings
from .hoist import add_hoist
from .hoisting_rope import rope_coordinates
from ..model.clearance import set_clearance, set_linking
from ..run.timegrid import time_grid
from ..run.progress import (CHECKPOINT_NAME, PARTIAL_NAME, SAVE_EVERY, Progress, SavePolicy,
                        SimulationError)
from ..results.records import ChartSwitch, RemeshRecord
from ..run.driver import Recorder, RunState, StepFailure, Stepper, drive, first_outputs, \
    write_checkpoint
from ..run.driver import read_checkpoint as _read_checkpoint
from ..files import locked
from .rbrsd import attach_solver, configure_settings
from ..model.tension import rope_end_tensions
from ..model.trip import stored_trip

__all__ = ["simulate", "resume", "read_checkpoint", "SimulationError", "build_hoist", "hoist_settings",
           "remesh_loop_following", "switch_chart", "PARTIAL_NAME", "CHECKPOINT_NAME"]



def hoist_settings(scenario, t_end, h=None, rho_inf=None, newton_rtol=None, newton_atol=1e-4,
                   jacobian_each_step=True, modified_newton=True, verbose=0,
                   max_modified_newton_iterations=None):
    """SimulationSettings for the hoist's generalized-alpha solve.

    Generalized-alpha with the scenario's h, rho_inf, relative Newton tolerance and max
    iterations; absolute tolerance 1e-4 (an N-scale residual; the scenario's newton_atol is
    the NumPy reference's scaled tolerance); modified Newton with a Jacobian update per step;
    EigenSparse; adaptive step (halved on a Newton failure); RBRSD discontinuous-iteration
    settings (rbrsd.configure_settings).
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
    configure_settings(ss)
    return ss


def build_hoist(scenario, static=None, **hoist_options):
    """(SC, mbs, HoistItems): a new SystemContainer with the assembled hoist."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_hoist(mbs, scenario, static=static, **hoist_options)
    mbs.Assemble()
    if hasattr(SC, "renderer") and hasattr(SC.renderer, "Attach"):
        SC.renderer.Attach()     # the renderer links to the first SystemContainer made (the
                                 # static solve makes its own): SC.renderer.Start() needs this one
    return SC, mbs, items


def _rope_energy(mbs, items, X, V):
    """Balance-rope strain + translational kinetic energy of the absolute state X, V ((n, 8),
    exuhoist order) on the CURRENT mesh of items (kinematics.chain_energy: the same functional
    on both sides of a remesh, Green axial strain)."""
    br = (items.rope_scenario or items.scenario).balance_rope
    tc = items.balance_rope.coupling
    if getattr(tc, "motion", None) is not None:
        # the nodal rates are mesh rates: the kinetic energy of the material velocity field
        strain = chain_energy(X, np.zeros_like(V), items.mesh.element_lengths, br.rho, br.Q_a,
                              0.5 * (br.Q_b + br.Q_c), br.Q_d, br.EI, psi=tc.psi)
        x = np.empty(tc.n)
        v = np.empty(tc.n)
        x[tc.perm], v[tc.perm] = np.asarray(X, float).ravel(), np.asarray(V, float).ravel()
        return strain + tc.kinetic_energy(x - tc.ref, v, items.cache.get("t_energy", 0.0))
    return chain_energy(X, V, items.mesh.element_lengths, br.rho, br.Q_a, 0.5 * (br.Q_b + br.Q_c),
                        br.Q_d, br.EI, psi=tc.psi)


def _attachment_forces(mbs, items):
    """(2,) Lagrange multipliers of the Y attachment constraints (left, right) in the current
    configuration: the balance rope's end force on each conveyance coupling [N]."""
    sd = mbs.systemData
    ae = np.asarray(sd.GetAECoordinates(configuration=exu.ConfigurationType.Current), float)
    out = []
    for att in (items.attachment_left, items.attachment_right):
        idx = np.asarray(sd.GetObjectLTGAE(att[1]), int)
        out.append(float(ae[idx[0]]) if idx.size else np.nan)
    return np.array(out)


def _attachment_force_vectors(mbs, items):
    """(2, 3) force of all balance ropes on each conveyance at their attachments [N] (the sum
    of ``_rope_attachment_force_vectors`` over the ropes of the set)."""
    return np.sum([_rope_attachment_force_vectors(mbs, v) for v in items.views], axis=0)


def _rope_attachment_force_vectors(mbs, items):
    """(2, 3) force of the balance rope on each conveyance at its attachment [N], global X, Y, Z
    (Y up; at rest about (0, -P, 0)): the multipliers lambda of the three CoordinateConstraints
    of cable.attach_cable_end. Exudyn adds C_q^T lambda to the left-hand side, so the
    constraint pushes the rope with -C_q^T lambda: C_q = +1 on the rope's X and Z (ground
    constraints), -1 on its Y (the Y constraint couples q_C with factor -1); the rope pushes
    the conveyance back with the opposite force: (+lambda_X, -lambda_Y, +lambda_Z)."""
    sd = mbs.systemData
    ae = np.asarray(sd.GetAECoordinates(configuration=exu.ConfigurationType.Current), float)
    out = np.full((2, 3), np.nan)
    for k, att in enumerate((items.attachment_left, items.attachment_right)):
        for i, c in enumerate(att):
            idx = np.asarray(sd.GetObjectLTGAE(c), int)
            if idx.size:
                out[k, i] = (-1.0 if i == 1 else 1.0) * float(ae[idx[0]])
    return out


def _rope_channels(mbs, items, t, wl, wr):
    """(sheave tensions (2,), conveyance tensions (2,), conveyance accelerations (2,)) at time t
    from the hoisting ropes' nodal w (given) and rates (exuhoist/model/tension.py), and the
    conveyances' absolute vertical accelerations, positive up: -(l_ddot + q_C_tt) (the
    conveyance hangs l(t) + q_C below the sheave)."""
    hr = items.scenario.hoisting_ropes
    sd = mbs.systemData
    qtt = np.asarray(sd.GetODE2Coordinates_tt(configuration=exu.ConfigurationType.Current), float)
    Ts, Tc, acc = np.zeros(2), np.zeros(2), np.zeros(2)
    for k, (rope, w, Qa) in enumerate(((items.rope_left, wl, hr.Q_a_left),
                                       (items.rope_right, wr, hr.Q_a_right))):
        l, l_dot, l_ddot = rope.length_function(t)
        w_t = rope_coordinates(mbs, rope, velocities=True)
        Ts[k], Tc[k] = rope_end_tensions(w, w_t, l, l_dot, Qa, hr.zeta_v)
        conv = (items.conveyance_left, items.conveyance_right)[k]
        acc[k] = -(l_ddot + qtt[mbs.GetNodeODE2Index(conv.node)])
    return Ts, Tc, acc


def remesh_loop_following(mbs, items, t, k=None):
    """Loop-following remesh of the Exudyn hoist at time t (between SolveSteps calls).

    k from the current attachment heights (mesh.loop_coordinate; or the given k);
    if k != 0: the pattern moves by sign(k) one coarse element at a time (mesh.shifted_mesh,
    mesh.remap of the absolute (r, phi, r', phi') and of the velocities), the cables'
    'length' parameters and the torsion object's operators (TorsionCoupling.
    set_element_lengths) are updated and the system is re-assembled; the remapped state is
    written to the Initial configuration (displacements = absolute - the unchanged node
    reference coordinates) together with the unchanged hoisting-rope / conveyance / torsion
    coordinates. The caller re-initialises the solver from it (a consistent restart: Exudyn's
    generalized-alpha computes the initial accelerations of the remapped state).
    Returns None or a records.RemeshRecord, as reference.run.remesh_loop_following (energy: strain +
    kinetic on the reference element chain; attachment force: the Y multipliers of the
    attachment constraints, before = last converged step, after = filled in by simulate() from
    the restarted solver's initial (consistent) multipliers)."""
    br = items.balance_rope
    X, V = br.coordinates(mbs), br.velocities(mbs)
    s_loop = loop_coordinate(items.mesh.length, X[0, 1], X[-1, 1])
    if k is None:
        k = shift_plan(items.mesh, s_loop)
    if k == 0:
        return None
    E0 = _rope_energy(mbs, items, X, V)
    F0 = _attachment_forces(mbs, items)
    m, (Xn, Vn) = shift_and_remap(items.mesh, np.stack([X, V]), k)
    _set_mesh(mbs, items, m)
    _write_rope_state(mbs, items, Xn, Vn, assemble=True)
    E1 = _rope_energy(mbs, items, Xn, Vn)
    # attachment_force_after / force_jump: filled in by simulate() after the solver restart
    return RemeshRecord(t=float(t), k=int(k), s_loop=float(s_loop), energy_before=E0,
                        energy_after=E1, attachment_force_before=F0)


def resplit_moving_mesh(mbs, items, t):
    """Re-split the axially moving mesh (moving_mesh.resplit) at time t when its transition
    elements have changed by half a coarse element; None or a records.RemeshRecord
    (k = +1 / -1, s_loop NaN; energy on the mesh at t before and after)."""
    from ..model.moving_mesh import resplit, resplit_due
    br = items.balance_rope
    motion = br.coupling.motion
    k = resplit_due(motion, t)
    if k == 0:
        return None
    X, V = br.coordinates(mbs), br.velocities(mbs)
    m0 = motion.mesh_at(t)
    items.mesh = m0
    items.cache["t_energy"] = t
    E0 = _rope_energy(mbs, items, X, V)
    F0 = _attachment_forces(mbs, items)
    new, Xn, Vn = resplit(motion, t, X, V, k)
    br.coupling.set_motion(new)
    _set_moving_mesh(items, new.mesh)
    _write_rope_state(mbs, items, Xn, Vn, assemble=False)
    items.cache["t_energy"] = t
    E1 = _rope_energy(mbs, items, Xn, Vn)
    return RemeshRecord(t=float(t), k=int(k), s_loop=float(np.nan), energy_before=E0,
                        energy_after=E1, attachment_force_before=F0)


def _set_moving_mesh(items, m):
    """Bookkeeping of the current mesh m of a moving-mesh hoist (no Exudyn parameters)."""
    br = items.balance_rope
    br.element_lengths = m.element_lengths.copy()
    br.node_s = m.node_s.copy()
    br.cable.element_lengths = m.element_lengths.copy()
    top = items.owner or items              # a rope of a set: the set's contact object
    if top.contact is not None:
        top.contact.contact.set_arc(_contact_arcs(top))
    items.mesh = m


#: Exudyn solver timers recorded per output (cumulative seconds): residual (ODE2 right-hand
#: side incl. the user force functions), Jacobian (incl. the user Jacobians), factorisation,
#: Newton increment (back substitution), PostNewton (the RBRSD hook), mass matrix
TIMER_FIELDS = ("ODE2RHS", "totalJacobian", "factorization", "newtonIncrement", "postNewton",
                "massMatrix")


class _NewtonPolicy:
    """Newton variant per output interval (simulate(modified_newton="adaptive")): the modified
    Newton (a Jacobian per step) until more than ``share`` of an interval's steps fall back to
    full Newton (Exudyn's it.rejectedModifiedNewtonSteps); then full Newton for ``hold``
    simulated seconds and a one-interval probe of the modified one: a probe in which a step
    falls back again doubles the hold (up to ``max_hold``), a clean one keeps the modified
    Newton. A switch is written to the solver's own copy of the Newton settings (taken at
    InitializeSolver; changing ss alone acts only from the next restart), so it needs none.
    Why (docs/design.md "Generalized-alpha and Newton"): in the big swing most steps of the
    modified Newton fall back to full Newton, elsewhere it is the cheaper one. Disabled: the
    settings stay."""

    def __init__(self, ss, enabled, steps_per_interval, share=0.3, hold=1.0, max_hold=8.0):
        self.ss, self.enabled = ss, bool(enabled)
        self.steps, self.share = int(steps_per_interval), float(share)
        self.hold0, self.max_hold = float(hold), float(max_hold)
        self.hold = self.hold0
        self._last, self._until, self._t_full, self._probing = 0, None, None, False
        self.switches, self.full_time = 0, 0.0

    def restarted(self, solver):
        self._last = int(solver.it.rejectedModifiedNewtonSteps)

    def _set(self, solver, modified):
        # the solver works on its own copy of the Newton settings (taken at InitializeSolver);
        # ss carries the choice over a restart
        self.ss.timeIntegration.newton.useModifiedNewton = modified
        solver.newton.useModifiedNewton = modified

    def _full(self, solver, t):
        self._set(solver, False)
        self._until, self._t_full = t + self.hold, t
        self.switches += 1

    def after_interval(self, solver, t):
        if not self.enabled:
            return
        rejected = int(solver.it.rejectedModifiedNewtonSteps)
        fell_back, self._last = rejected - self._last, rejected
        if self._until is not None:                      # full Newton
            if t >= self._until - 1e-9:
                self.full_time += t - self._t_full
                self._until, self._probing = None, True
                self._set(solver, True)
        elif self._probing:
            self._probing = False
            if fell_back > 0:
                self.hold = min(2.0 * self.hold, self.max_hold)
                self._full(solver, t)
            else:
                self.hold = self.hold0
        elif fell_back > self.share * self.steps:
            self._full(solver, t)

    def state(self):
        """The policy's state (JSON-able), for a checkpoint: a resumed run goes on with the
        Newton variant, hold and probe the uninterrupted run would have."""
        return dict(modified=bool(self.ss.timeIntegration.newton.useModifiedNewton),
                    hold=self.hold, until=self._until, t_full=self._t_full,
                    probing=self._probing, switches=self.switches, full_time=self.full_time)

    def set_state(self, st):
        """Take back ``state()`` before the resumed run's solver is initialised (the solver
        copies the Newton variant from ss at InitializeSolver)."""
        self.ss.timeIntegration.newton.useModifiedNewton = bool(st["modified"])
        self.hold, self._until, self._t_full = float(st["hold"]), st["until"], st["t_full"]
        self._probing, self.switches = bool(st["probing"]), int(st["switches"])
        self.full_time = float(st["full_time"])

    def info(self, t):
        """newton_policy, full_newton_switches, full_newton_time [simulated s] up to t."""
        ongoing = t - self._t_full if self._until is not None else 0.0
        return dict(newton_policy="adaptive" if self.enabled else
                    ("modified" if self.ss.timeIntegration.newton.useModifiedNewton else "full"),
                    full_newton_switches=self.switches, full_newton_time=self.full_time + ongoing)


def _start_solver(mbs, items, ss, t, state=None, h=None, accelerations=None):
    """A new generalized-alpha solver initialised at time t from the current state (the split
    masses re-based first, plugin/split_mass.py), attached for the RBRSD hook.

    h: the step (it.maxStepSize, with which SolveSteps starts every call) set exactly, instead
    of Exudyn's (endTime - startTime)/numberOfSteps, which differs from h in the last bits
    depending on t_end: two runs to different end times then make the same steps.

    state: a checkpoint (``_snapshot``) whose integrator state the solver takes over instead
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
    resumed = state is not None and np.size(state.get("a_alg", ())) == sd.ODE2Size()
    if resumed:
        _set_mass_bases(mbs, items, state)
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
            s = _start_solver(mbs, items, ss, t, h=h)
            consistent.append((np.array(sd.GetODE2Coordinates_tt(configuration=cur), float),
                               np.array(sd.GetAECoordinates(configuration=cur), float)))
            s.FinalizeSolver(mbs, ss)
            _hold_state(mbs)
    finally:
        clock.side = 0
        _time_caches_cleared(items)
    (aL, lL), (aR, lR) = consistent
    d = aR - aL
    return _start_solver(mbs, items, ss, t, h=h, accelerations=(q_tt + d, a_alg + d, ae + (lR - lL)))


def _mass_bases(items):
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


def _set_mass_bases(mbs, items, state):
    """Write stored split-mass bases (``_mass_bases``) back to the objects' massMatrix."""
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


def switch_chart(mbs, items, t, psi=None, accelerations=()):
    """Move the balance rope's frame to another chart (kinematics.py "Charts") at time t
    (between SolveSteps calls), if the current one comes within 37 degrees (asin 0.6) of a tangent.

    psi None: kinematics.choose_chart over the node slopes (None = no switch); the phi
    coordinates and rates are carried over (kinematics.remap_chart: positions and slopes
    unchanged, the twist tau kept at the nodes), the torsion object evaluates in the new chart
    (TorsionCoupling.set_chart) and the state is written to the Initial and Current
    configurations; the caller restarts the solver, as after a remesh. Returns None or a
    records.ChartSwitch (attachment_force_after filled in by simulate() after the restart).
    accelerations: global ODE2 acceleration vectors (the solver's q_tt and algorithmic a_alg)
    whose rope rows are carried to the new chart with the state
    (kinematics.remap_chart_accelerations), in place, for a restart that continues with them
    (_start_solver(accelerations=...)) instead of solving for initial accelerations: the
    remapped twist field differs from the old one between the nodes by the interpolation
    error of the chart offset, and the rope's stiff, light torsion answers that with
    accelerations of 1e4-1e6 m/s^2 on the slopes, which a generalized-alpha start from them
    turns into a diverging first Newton step."""
    if psi is False:
        return None
    br = items.balance_rope
    tc = br.coupling
    X, V = br.coordinates(mbs), br.velocities(mbs)
    if psi is None:
        psi = choose_chart(X[:, 4:7], tc.psi)
        if psi is None:
            return None
    psi0 = tc.psi
    items.cache["t_energy"] = t
    d0 = float(np.min(singular_distance(X[:, 4:7], psi0)))
    E0 = _rope_energy(mbs, items, X, V)
    F0 = _attachment_forces(mbs, items)
    le = items.mesh.element_lengths
    Xn, Vn = remap_chart(X, V, le, psi0, psi)
    if len(accelerations):
        ltg, perm, n = br.ltg(mbs), tc.perm, br.n_nodes
        for arr in accelerations:               # global vectors, changed in place
            x = np.asarray(arr, float)[ltg]
            An = remap_chart_accelerations(X, V, x[perm].reshape(n, 8), le, psi0, psi)
            x[perm] = An.ravel()
            arr[ltg] = x
    tc.set_chart(psi)
    _write_rope_state(mbs, items, Xn, Vn, assemble=False)
    items.cache["t_energy"] = t
    E1 = _rope_energy(mbs, items, Xn, Vn)
    return ChartSwitch(t=float(t), psi_from=float(psi0), psi_to=float(psi), distance_before=d0,
                       distance_after=float(np.min(singular_distance(X[:, 4:7], psi))),
                       energy_before=E0, energy_after=E1, attachment_force_before=F0)


def _write_rope_state(mbs, items, Xn, Vn, assemble):
    """Write the balance rope's absolute state Xn, Vn ((n, 8), exuhoist order) with the other
    coordinates unchanged to the Initial and Current configurations (after an Assemble if the
    parameters changed) and clear the state caches; the solver is then re-initialised."""
    br = items.balance_rope
    sd = mbs.systemData
    cur = exu.ConfigurationType.Current
    q = np.array(sd.GetODE2Coordinates(configuration=cur), float)
    qt = np.array(sd.GetODE2Coordinates_t(configuration=cur), float)
    ltg = br.ltg(mbs)
    qn = br.global_vector(mbs, Xn, q_template=q)
    qtn = qt.copy()
    x = np.empty(br.coupling.n)
    x[br.coupling.perm] = Vn.ravel()
    qtn[ltg] = x
    data = np.array(sd.GetDataCoordinates(configuration=cur), float)
    if assemble:
        mbs.Assemble()
    ini = exu.ConfigurationType.Initial
    sd.SetODE2Coordinates(list(qn), configuration=ini)
    sd.SetODE2Coordinates_t(list(qtn), configuration=ini)
    sd.SetODE2Coordinates(list(qn), configuration=cur)
    sd.SetODE2Coordinates_t(list(qtn), configuration=cur)
    if data.size:
        sd.SetDataCoordinates(list(data), configuration=ini)
        sd.SetDataCoordinates(list(data), configuration=cur)
    items.cache.clear()
    for d in (items.rbrsd_left, items.rbrsd_right):
        if d is not None:
            d.invalidate()


def _set_mesh(mbs, items, m):
    """Give the balance rope of an assembled hoist the element lengths of mesh m (same element
    count): cable 'length' parameters, torsion operators, bookkeeping; the caller assembles."""
    br = items.balance_rope
    le_old = np.asarray(br.element_lengths, float)
    if br.cable.objects:                 # Exudyn's cable elements (element="cable")
        for e in np.flatnonzero(np.abs(m.element_lengths - le_old) > 1e-12):
            mbs.SetObjectParameter(br.cable.objects[e], "length", float(m.element_lengths[e]))
    br.coupling.set_element_lengths(m.element_lengths)
    br.element_lengths = m.element_lengths.copy()
    br.node_s = m.node_s.copy()
    br.cable.element_lengths = m.element_lengths.copy()
    top = items.owner or items              # a rope of a set: the set's contact object
    if top.contact is not None:
        top.contact.contact.set_arc(_contact_arcs(top))
    items.mesh = m


def _contact_arcs(items):
    """Node arc lengths of the ropes the contact object holds, rope after rope (one rope:
    its own)."""
    return np.concatenate([np.asarray(v.balance_rope.node_s, float) for v in items.views])


# ---------------------------------------------------------------- checkpoints (--resume)
def _snapshot(mbs, items, t, k_out, solver=None, policy=None):
    """The state needed to continue a run from output k_out at time t (Current configuration:
    the converged step, or the remapped state right after a remesh): coordinates, velocities,
    accelerations, data coordinates, mesh, chart, RBRSD states (stick, direction, stick
    offset); with the solver its integrator state (algorithmic accelerations a_alg, the exact
    time it.currentTime, the step size it.maxStepSize, the split-mass bases M0); the Newton
    policy's state; the contact's broad-phase cache (candidate pairs and the positions they
    were found at). Everything a step depends on (docs/design.md "Checkpoints and resume"), so that a resumed
    run repeats the uninterrupted one."""
    import json
    sd = mbs.systemData
    cur = exu.ConfigurationType.Current
    devs = [d for d in (items.rbrsd_left, items.rbrsd_right)]
    snap = dict(t=float(t), k_out=int(k_out),
                q=np.array(sd.GetODE2Coordinates(configuration=cur), float),
                q_t=np.array(sd.GetODE2Coordinates_t(configuration=cur), float),
                q_tt=np.array(sd.GetODE2Coordinates_tt(configuration=cur), float),
                data=np.array(sd.GetDataCoordinates(configuration=cur), float),
                element_lengths=np.asarray(items.mesh.element_lengths, float).copy(),
                psi=float(items.balance_rope.coupling.psi),
                stick=np.array([1.0 if d is None or d.stick else 0.0 for d in devs]),
                direction=np.array([1.0 if d is None else d.direction for d in devs]),
                stick_offset=np.array([0.0 if d is None else
                                       float(mbs.GetObjectParameter(d.constraint, "offset"))
                                       for d in devs]),
                **_motion_snapshot(items))
    if solver is not None:
        snap.update(a_alg=np.asarray(solver.GetAAlgorithmic(), float).copy(),
                    t_solver=float(solver.it.currentTime), max_step=float(solver.it.maxStepSize),
                    **_mass_bases(items))
    if policy is not None:
        snap["newton_policy"] = np.array(json.dumps(policy.state()))
    if items.contact is not None:
        snap.update(items.contact.contact.broad_phase_state())
    return snap


def _motion_snapshot(items):
    """The moving mesh's reference (node material coordinates, part counts, c_ref), if any."""
    motion = getattr(items.balance_rope.coupling, "motion", None)
    if motion is None:
        return {}
    return dict(motion_node_s=np.asarray(motion.mesh.node_s, float).copy(),
                motion_parts=np.asarray(motion.mesh.part_elements, int),
                motion_c_ref=float(motion.c_ref))


def _restore_motion(items, snap):
    """The moving mesh of a checkpoint (the hoist built with moving_mesh=True)."""
    from ..model.mesh import BalanceRopeMesh
    from ..model.moving_mesh import MeshMotion, pattern_weights
    br = items.balance_rope
    motion = br.coupling.motion
    if motion is None or "motion_node_s" not in snap:
        raise ValueError("resume: the checkpoint and the rebuilt hoist disagree on the moving "
                         "mesh")
    s = np.asarray(snap["motion_node_s"], float)
    n = tuple(int(k) for k in snap["motion_parts"])
    if s.size != motion.mesh.n_nodes or sum(n) != motion.mesh.n_elements:
        raise ValueError("resume: the checkpoint's moving mesh does not fit the scenario's mesh")
    le = np.diff(s)
    part = np.repeat(np.arange(9), n)
    m = BalanceRopeMesh(element_lengths=le, node_s=s, element_part=part,
                        part_lengths=tuple(float(le[part == k].sum()) for k in range(9)),
                        part_elements=n)
    new = MeshMotion(m, pattern_weights(m), motion.travel, float(snap["motion_c_ref"]),
                     motion.coarse)
    br.coupling.set_motion(new)
    _set_moving_mesh(items, new.mesh_at(float(snap["t"])))


def _write_checkpoint(out_dir, snap, meta):
    """checkpoint.npz: the state arrays of _snapshot and a JSON string of run bookkeeping
    (run_loop.write_checkpoint: written atomically, like the solution files)."""
    write_checkpoint(out_dir, snap, meta)


def read_checkpoint(run_dir):
    """(snapshot dict, meta dict, partial Solution) of a run folder written by simulate(out_dir=)
    (an interrupted run: solution.partial.npz; a finished one: solution.npz). Raises
    FileNotFoundError / ValueError with the reason when the folder cannot be resumed."""
    return _read_checkpoint(
        run_dir, arrays=("q", "q_t", "data", "element_lengths", "stick", "direction"),
        meta_keys=("t_end", "h", "output_interval", "remeshes", "counts", "next_check",
                   "next_save", "wall_integration", "rbrsd_switches", "loop_following",
                   "remesh_interval"))


_first_outputs = first_outputs


def _restore(mbs, items, snap, state):
    """Put an assembled, freshly built hoist into the state of a checkpoint (its arrays
    ``snap`` and its run_loop.RunState): the mesh after the recorded remesh shifts (or the
    moving mesh), the coordinates, velocities and data coordinates, the RBRSD states."""
    sd = mbs.systemData
    if snap["q"].size != sd.ODE2Size():
        raise ValueError(f"resume: checkpoint has {snap['q'].size} coordinates, the hoist built "
                         f"from its scenario {sd.ODE2Size()}")
    if state.settings.get("moving_mesh"):
        _restore_motion(items, snap)
    else:
        K = int(sum(int(r["k"]) for r in state.remeshes))
        m = shifted_mesh(items.mesh, K) if K else items.mesh
        le = np.asarray(snap["element_lengths"], float)
        if m.element_lengths.shape != le.shape or np.max(np.abs(m.element_lengths - le)) > 1e-9:
            raise ValueError("resume: the checkpoint's mesh is not the scenario's mesh shifted by "
                             f"the recorded remeshes (k = {K}); was the scenario changed?")
        _set_mesh(mbs, items, m)
    items.balance_rope.coupling.set_chart(float(snap.get("psi", 0.0)))
    mbs.Assemble()
    for cfg in (exu.ConfigurationType.Initial, exu.ConfigurationType.Current):
        sd.SetODE2Coordinates(list(snap["q"]), configuration=cfg)
        sd.SetODE2Coordinates_t(list(snap["q_t"]), configuration=cfg)
        if snap["data"].size:
            sd.SetDataCoordinates(list(snap["data"]), configuration=cfg)
    items.cache.clear()
    offsets = snap.get("stick_offset", np.full(2, np.nan))
    for d, st, dr, off in zip((items.rbrsd_left, items.rbrsd_right), snap["stick"],
                              snap["direction"], offsets):
        if d is not None:
            d.invalidate()
            d.set_stick(mbs, bool(st), direction=float(dr))
            if np.isfinite(off):          # the stick position (position-level constraint)
                mbs.SetObjectParameter(d.constraint, "offset", float(off))
    if items.contact is not None and "contact_pairs" in snap:
        items.contact.contact.set_broad_phase_state(snap)


def resume(run_dir, t_end=None, progress=True, **options) -> Solution:
    """Continue an interrupted run (or extend a finished one) stored by simulate(out_dir=).

    The hoist is rebuilt from the stored scenario (static solve again), put into the
    checkpoint's state (mesh, coordinates, velocities, RBRSD states) and integrated on to
    t_end with a solver restart (consistent accelerations, as at a remesh).

    Parameters
    ----------
    run_dir : str or pathlib.Path
        The run folder simulate(out_dir=run_dir) wrote.
    t_end : float, default None
        End time [s] (None: the original run's t_end).
    progress : bool, default True
        Show a progress line on stderr.
    **options
        Further keywords for simulate (not out_dir, output_interval, h or state, which are
        the run's); loop_following, remesh_interval, moving_mesh and chart_following (a
        forced chart schedule too) default to the original run's.

    Returns
    -------
    Solution
        The whole Solution from t = 0.

    Raises
    ------
    ValueError
        For a run of several balance ropes, of separate hoisting ropes (tension_balancing =
        false) or of another backend, a damaged checkpoint, a t_end the run already reached,
        or one of the run's own out_dir, output_interval, h, state among the options.
    FileNotFoundError
        When run_dir holds no resumable run.
    SimulationError
        When the time integration stops before t_end (as simulate).
    """
    fixed = sorted(set(options) & {"out_dir", "output_interval", "h", "state"})
    if fixed:
        raise ValueError(f"resume: {', '.join(fixed)} are the stored run's (its folder, output "
                         f"interval and step) and cannot be changed on resume")
    snap, meta, part = read_checkpoint(run_dir)
    if part.scenario.balance_rope.count > 1 or part.scenario.balance_rope.ropes:
        raise ValueError(f"{run_dir}: resuming a run with several balance ropes "
                         f"(balance_rope.count > 1) is not built; run it again")
    if not part.scenario.hoisting_ropes.tension_balancing:
        raise ValueError(f"{run_dir}: resuming a run with separate hoisting ropes "
                         f"(hoisting_ropes.tension_balancing = false) is not built; run it again")
    if part.backend != "exudyn":
        raise ValueError(f"{run_dir} holds a {part.backend!r} run; resume it with that backend")
    state = RunState.from_meta(meta, snap, records=part)
    t_end = float(meta["t_end"] if t_end is None else t_end)
    options.setdefault("loop_following", meta["loop_following"])
    options.setdefault("remesh_interval", meta["remesh_interval"])
    options.setdefault("moving_mesh", meta.get("moving_mesh", False))
    options.setdefault("chart_following", meta.get("chart_following", True))
    return simulate(part.scenario, t_end, progress=progress, out_dir=run_dir,
                    output_interval=meta["output_interval"], h=meta["h"], state=state,
                    **options)


def _first_line(text):
    lines = [ln.strip() for ln in str(text).splitlines() if ln.strip()]
    for ln in lines:
        if ln.startswith(("ValueError", "RuntimeError", "FloatingPointError")):
            return ln
    return lines[0] if lines else str(text)


def _failure_message(t_failed, t_target, reason, t_kept, out_dir):
    why = _first_line(reason)
    msg = (f"Exudyn's time integration failed at t = {t_failed:.6g} s (output interval ending "
           f"at {t_target:.6g} s): {why}")
    if "frame singular" in str(reason):
        msg += (". The balance rope's tangent turned (nearly) along the singular axis of the "
                "ANCF16LC frame (MODEL.md Eq. 8: Z, or the axis of the chart in use, "
                "kinematics.py 'Charts'); with chart_following the chart is changed long before "
                "that, so the tangents turned within one output interval (or the iteration "
                "diverged)")
    kept = f"results up to t = {t_kept:g} s are kept"
    if out_dir is not None:
        kept += f" in {Path(out_dir) / PARTIAL_NAME} (with {CHECKPOINT_NAME})"
    return msg + "; " + kept


def moving_mesh_default(scenario, loop_following=None, hoist_options=None) -> bool:
    """simulate(moving_mesh=None): the axially moving mesh for balance ropes whose meshes
    allow it (parts I and IX of equal elements, as the re-split needs; each rope of a set on
    its own), unless a
    loop-following or fixed mesh is asked for (loop_following not None), the rope's element
    is chosen (hoist_options balance_rope_options element) or its rotary mass is frozen
    (mass_update="constant") or given by a callback (mass="callback")."""
    from ..model.mesh import balance_rope_mesh, loop_following_available
    ho = dict(hoist_options or {})
    bro = dict(ho.get("balance_rope_options") or {})
    br = scenario.balance_rope
    if (loop_following is not None or "moving_mesh" in ho or "element" in bro
            or bro.get("mass_update") == "constant" or ho.get("mass", "split") != "split"
            or bro.get("mass", "split") != "split"):
        return False
    from ..model.rope_set import rope_scenario
    return all(loop_following_available(balance_rope_mesh(rope_scenario(scenario, k)))
               for k in range(br.count))


class _ExudynStepper(Stepper):
    """The Exudyn backend's side of run_loop.drive: one generalized-alpha solver advanced by
    SolveSteps from output to output (crossing the trip's acceleration jumps with
    cross_acceleration_jump), the outputs read from the system's state, and at an output the
    moving mesh's re-split, chart switches and loop-following remeshes followed by a solver
    restart. ``state``: the RunState the run starts from (its counts, switches and crossed
    jumps are carried on); ``timers``: Exudyn's timers of the solvers closed so far."""

    label = "exudyn"
    resumable = True

    def __init__(self, mbs, items, ss, h, t_end, state, solver, newton_policy, *, moving_mesh,
                 chart_following, forced_chart, loop_following):
        self.mbs, self.items, self.ss, self.h, self.t_end = mbs, items, ss, h, t_end
        self.solver, self.newton_policy = solver, newton_policy
        self.moving_mesh, self.chart_following = moving_mesh, chart_following
        self.forced_chart, self.loop_following = forced_chart, loop_following
        self.br = items.balance_rope
        self.devs = (items.rbrsd_left, items.rbrsd_right)
        self.others = items.views[1:]          # ropes 1..N-1 of a set (balance_rope.count)
        self.t_now = float(state.t)
        self.closed = [int(c) for c in state.counts]  # Newton iterations / Jacobians so far
        self.switches_before = int(state.rbrsd_switches)
        self.crossed = list(state.crossed)
        # jumps of the trip's acceleration still ahead (Trip.acceleration_jumps)
        find_jumps = getattr(items.trip, "acceleration_jumps", None)
        self.jumps = [float(x) for x in (find_jumps(t_end) if find_jumps else ())
                      if x > self.t_now]
        self.timers = [0.0] * len(TIMER_FIELDS)
        self.wall_at_output = []   # (t, integration wall s, Newton its, Jacobians, timers)

    @property
    def t(self):
        return self.t_now

    def _close(self):
        """Add the current solver's Newton counts and timers to those of closed solvers."""
        it0 = self.solver.it
        self.closed[0] += int(it0.newtonStepsCount)
        self.closed[1] += int(it0.newtonJacobiCount)
        for j, f in enumerate(TIMER_FIELDS):
            self.timers[j] += getattr(self.solver.timer, f)

    def _solve(self, t_end):
        self.solver.it.endTime = t_end
        try:
            return self.solver.SolveSteps(self.mbs, self.ss), None
        except Exception as exc:   # noqa: BLE001 - a user function raised inside Exudyn
            return False, str(exc)

    def advance(self, t_target):
        mbs, items, ss, hh = self.mbs, self.items, self.ss, self.h
        jumps = self.jumps
        # a jump of the trip's acceleration inside (t_now, t_target]: a step ends on it with
        # the left-limit forcing, and the solver is carried across it
        eps_t = 1e-9 * max(1.0, t_target)
        while jumps and jumps[0] <= self.t_now + eps_t:
            jumps.pop(0)
        t_seg = jumps[0] if jumps and jumps[0] < t_target + eps_t else t_target
        on_jump = bool(jumps) and t_seg == jumps[0]
        items.clock.side = -1 if on_jump else 0
        try:
            ok, reason = self._solve(t_seg)
        finally:
            items.clock.side = 0
        self.t_now = float(self.solver.it.currentTime)
        if ok and on_jump and self.t_now >= t_seg - eps_t:
            jumps.pop(0)
            self._close()
            self.solver = cross_acceleration_jump(mbs, items, ss, self.solver, t_seg, hh)
            self.newton_policy.restarted(self.solver)
            self.crossed.append(t_seg)
            if t_seg < t_target - eps_t:         # the rest of the output interval
                ok, reason = self._solve(t_target)
                self.t_now = float(self.solver.it.currentTime)
        if not ok or self.t_now < t_target - 1e-9 * max(1.0, t_target):
            if reason is None:
                reason = self.solver.GetErrorString()
            try:
                self.solver.FinalizeSolver(mbs, ss)
            except Exception:      # noqa: BLE001 - the failure itself is reported
                pass
            raise StepFailure(self.t_now, dict(failed=True, t_failed=self.t_now,
                                               error=_first_line(reason)), reason)
        self.newton_policy.after_interval(self.solver, t_target)
        if self.moving_mesh:
            for v in items.views:
                v.mesh = v.balance_rope.coupling.motion.mesh_at(t_target)

    def record(self, t, recorder):
        mbs, items, br, devs = self.mbs, self.items, self.br, self.devs
        X = br.coordinates(mbs)
        V = br.velocities(mbs)
        wl = rope_coordinates(mbs, items.rope_left)
        wr = rope_coordinates(mbs, items.rope_right)
        phi, rate = twist_in_chart(X, V, br.coupling.psi)        # in the paper's chart
        row = dict(t=float(t), conv=[wl[-1], wr[-1]], wl=wl, wr=wr, r=X[:, 0:3].copy(), phi=phi,
                   rate=[rate[0], rate[-1]],
                   slip=[0.0 if (d is None or d.stick) else 1.0 for d in devs],
                   torque=[0.0 if d is None else d.friction_torque(mbs, t) for d in devs],
                   s=(br.coupling.motion.mesh_at(t).node_s if self.moving_mesh
                      else np.asarray(br.node_s, float).copy()))
        ropes = []
        for v in self.others:
            Xo, Vo = v.balance_rope.coordinates(mbs), v.balance_rope.velocities(mbs)
            ropes.append((Xo, Vo, twist_in_chart(Xo, Vo, v.balance_rope.coupling.psi)[0],
                          v.balance_rope.coupling.motion.mesh_at(t).node_s if self.moving_mesh
                          else np.asarray(v.balance_rope.node_s, float).copy()))
        if items.contact is not None:
            # several ropes: one contact over all of them, rope after rope
            Rc = np.concatenate([X[:, 0:3]] + [o[0][:, 0:3] for o in ropes])
            Vc = np.concatenate([V[:, 0:3]] + [o[1][:, 0:3] for o in ropes])
            row["contact"] = items.contact.contact.state(Rc, Vc)
        if self.others:
            Rs = [X[:, 0:3]] + [o[0][:, 0:3] for o in ropes]
            row["clear"] = set_clearance(Rs) + (set_linking(Rs),)
        Ts, Tc, acc = _rope_channels(mbs, items, t, wl, wr)
        if items.hoisting_rope_set is not None:    # ropes per side: each, and the side's sum
            row["rope_T"] = items.rope_tensions(mbs, t)
            Ts, Tc = (x.sum(axis=1) for x in row["rope_T"])
        row.update(T_sheave=Ts, T_conv=Tc, acc_conv=acc,
                   F_att=_attachment_force_vectors(mbs, items),
                   others=[(o[0][:, 0:3].copy(), o[2], o[3]) for o in ropes])
        recorder.append(**row)

    def adapt(self, t_target, remesh_due):
        mbs, items, ss, hh = self.mbs, self.items, self.ss, self.h
        changed = []
        wall_r = time.perf_counter()
        resplits = []
        for j, v in enumerate(items.views if self.moving_mesh else ()):   # each rope's own
            r = resplit_moving_mesh(mbs, v, t_target)
            if r is not None:
                r.rope = j
                resplits.append(r)
        acc = None
        # a chart switch waits for the output after a re-split (which solves for new
        # initial accelerations) and otherwise carries the accelerations over
        if self.chart_following and not resplits:
            acc = (np.array(mbs.systemData.GetODE2Coordinates_tt(), float),
                   np.asarray(self.solver.GetAAlgorithmic(), float).copy(),
                   np.array(mbs.systemData.GetAECoordinates(), float))
            psi = self.forced_chart(t_target)      # once per output: for every rope
            for j, v in enumerate(items.views):
                c = switch_chart(mbs, v, t_target, psi=psi, accelerations=acc[:2])
                if c is not None:
                    c.rope = j
                    changed.append(c)
        changed += resplits
        if self.loop_following and remesh_due:
            for j, v in enumerate(items.views):        # each rope of a set on its own
                r = remesh_loop_following(mbs, v, t_target)
                if r is not None:
                    r.rope = j
                    changed.append(r)
        if changed:
            self._close()
            self.solver.FinalizeSolver(mbs, ss)
            ss.timeIntegration.startTime = t_target
            ss.timeIntegration.numberOfSteps = max(1, int(round((self.t_end - t_target) / hh)))
            only_charts = all(isinstance(r, ChartSwitch) for r in changed)
            self.solver = _start_solver(mbs, items, ss, t_target, h=hh,
                                        accelerations=acc if only_charts else None)
            self.newton_policy.restarted(self.solver)
            F1 = _attachment_forces(mbs, items)
            for r in changed:
                # a restart that carries the multipliers over does not measure them;
                # wall: remap + Assemble + restart
                r.restarted(F1, wall=time.perf_counter() - wall_r, measured=not only_charts)
        return changed

    def statistics(self):
        it = self.solver.it
        return dict(counts=[self.closed[0] + int(it.newtonStepsCount),
                            self.closed[1] + int(it.newtonJacobiCount)],
                    rbrsd_switches=self.switches_before + int(sum(len(d.switches)
                                                                  for d in self.devs
                                                                  if d is not None)),
                    crossed=list(self.crossed))

    def observe(self, state):
        tm = self.solver.timer
        self.wall_at_output.append((state.t, state.wall_integration) + tuple(state.counts)
                                   + tuple(self.timers[j] + getattr(tm, f)
                                           for j, f in enumerate(TIMER_FIELDS)))

    def snapshot(self, state):
        return _snapshot(self.mbs, self.items, state.t, state.k_out, self.solver,
                         self.newton_policy)

    def checkpoint(self, out_dir, state):
        _write_checkpoint(out_dir, state.snapshot, state.checkpoint_meta())

    def failure_message(self, failure, t_target, t_kept, out_dir):
        return _failure_message(failure.t_failed, t_target, failure.reason, t_kept, out_dir)


@locked("out_dir")
def simulate(scenario, t_end, progress=True, out_dir=None, output_interval=None, *, h=None,
             rho_inf=None, newton_atol=1e-4, newton_rtol=None, modified_newton="adaptive",
             static=None, save_every=SAVE_EVERY, save_every_wall=None, verbose=0,
             hoist_options=None,
             loop_following=None, remesh_interval=None, chart_following=True,
             moving_mesh=None, newton_options=None, state=None) -> Solution:
    """Integrate the hoist from the static state at t = 0 to t_end with Exudyn.

    The output loop is run_loop.drive with this backend's stepper (_ExudynStepper).
    Checkpoints: with out_dir, ``checkpoint.npz`` (the full state at the last output, see
    _snapshot) is written with every partial file, at the end, and when the run is interrupted
    (KeyboardInterrupt, e.g. Ctrl-C, or SIGTERM through the CLI): ``resume(out_dir)``
    continues it (or extends a finished run to a later t_end).

    Parameters
    ----------
    scenario : Scenario
        The hoist and its trip, solver and output settings.
    t_end : float
        End time [s].
    progress : bool, default True
        Show a progress line on stderr (progress.Progress).
    out_dir : str or pathlib.Path, default None
        Run folder: ``solution.partial.npz`` and ``checkpoint.npz`` are written at the first
        output after every ``save_every`` simulated seconds and, if ``save_every_wall`` is
        given, also after that many wall seconds without a save (progress.SavePolicy); the
        partial file is removed at the end, when ``solution.npz`` is written there. The folder
        is locked for the run (runfolder.py). None: nothing is written.
    output_interval : float, default None
        Output interval [s] (None: scenario.output.interval), rounded to whole steps.
    h : float, default None
        Time step [s]; overrides scenario.solver.h.
    rho_inf : float, default None
        Spectral radius at infinity; overrides scenario.solver.rho_inf.
    newton_atol : float, default 1e-4
        Absolute Newton tolerance.
    newton_rtol : float, default None
        Relative Newton tolerance (None: scenario.solver.newton_rtol).
    modified_newton : {True, False, 'adaptive'}, default 'adaptive'
        True: modified Newton, a Jacobian per step; False: full Newton; 'adaptive'
        (_NewtonPolicy): modified, and full Newton for a while wherever more than 30 % of an
        output interval's steps had to fall back to it.
    static : StaticSolution, default None
        The static solution to start from (None: plugin.static.solve_static).
    save_every : float, default 5
        Simulated seconds between saves to out_dir (0: at every output).
    save_every_wall : float, default None
        Wall seconds without a save after which out_dir is saved too (None: no such saves).
    verbose : int, default 0
        Exudyn's timeIntegration.verboseMode; < 0: timers only (show.computationTime).
    hoist_options : dict, default None
        Keywords for add_hoist.
    loop_following : bool or None, default None
        True: move the fine part V onto the loop at output times at least ``remesh_interval``
        apart (remesh_loop_following, then a solver restart from the remapped state with
        consistent accelerations); balance_rope.s becomes (nt, n) once a remesh happened;
        info as in the reference backend (remesh_times, remesh_k, remesh_energy_jump,
        remesh_force_jump, ...). None: when the mesh allows it (and the moving mesh is not
        used). False: a fixed mesh.
    remesh_interval : float, default None
        Least time [s] between remeshes of loop_following (None: every output interval).
    chart_following : bool or list of (float, float), default True
        True: at every output check whether a node's tangent came within 37 degrees
        (asin 0.6) of the singular axis of the frame's chart and if so move to the best chart
        (switch_chart, kinematics.py "Charts"; a solver restart as after a remesh): the loop
        may turn about the vertical in a big swing, and the paper's Eq. 8 frame is singular
        for a tangent along Z. Stored phi and end twist rates are always in the paper's chart
        (kinematics.twist_in_chart; undefined only where the tangent is along Z); info
        chart_switches lists the switches. A list of (t, psi) pairs instead forces those
        switches (at the first output at or after each t; for tests and studies) and no
        others.
    moving_mesh : bool or None, default None
        True: the balance rope on the axially moving mesh (exuhoist/model/moving_mesh.py: the
        loop's fine part stays put while the rope's material flows through it; the whole
        rope in one Exudyn object, plugin/rope_element.py; no Jacobian update forced per
        step). None: the moving mesh wherever :func:`moving_mesh_default` allows it (each
        balance rope with parts I and IX of equal elements, no loop-following or fixed mesh
        asked for), else Exudyn's cable elements. False: Exudyn's cable elements (on the
        loop-following mesh where the mesh allows it). The two descriptions converge to the
        same motion as the bend is refined; on Table 2's 0.2 m elements the moving mesh's
        Kelvin-Voigt damping, read in material strain rates of a rope flowing through the
        bend's bending boundary layer (about sqrt(EI / T) long), makes the loop's in-plane
        extremes differ slightly more from a fine mesh (README, mesh study).
    newton_options : dict, default None
        Exudyn Newton settings (ss.timeIntegration.newton attribute names) set after
        hoist_settings.
    state : run_loop.RunState, default None
        The state of a checkpoint to continue from (resume() builds it from the run folder,
        with the checkpoint's arrays and the outputs so far); None: a run from t = 0.

    Returns
    -------
    Solution
        Backend "exudyn", the same fields as the reference backend. ``info``: q_CL0/q_CR0
        (static conveyance displacements), balance_load_left/right, static end torques, wall
        times, steps, Newton iterations, wall_per_simulated_second, and the remesh and chart
        entries above.

    Raises
    ------
    ValueError
        For settings that do not fit: moving_mesh with loop_following, an unknown
        modified_newton or newton_options name, loop_following on a mesh without equal
        elements in parts I and IX or with mass_update='constant', a ``state`` of another h
        or output interval or already at t_end. runfolder.RunFolderError (a ValueError) when
        out_dir is in use by another run.
    SimulationError
        When the time integration stops before t_end (its ``partial`` holds the Solution up
        to the last output before the failure).
    """
    sv = scenario.solver
    grid = time_grid(t_end, sv.h if h is None else h,
                     scenario.output.interval if output_interval is None else output_interval)
    wall0 = time.perf_counter()
    if moving_mesh is None:
        moving_mesh = moving_mesh_default(scenario, loop_following, hoist_options)
    moving_mesh = bool(moving_mesh)
    if moving_mesh:
        if loop_following:
            raise ValueError("moving_mesh replaces loop_following: give one of them")
        loop_following = False
        hoist_options = dict(hoist_options or {}, moving_mesh=True)
    SC, mbs, items = build_hoist(scenario, static=static, **(hoist_options or {}))
    wall_build = time.perf_counter() - wall0
    hh, dt_out, n_per, t_end = grid.h, grid.output_interval, grid.steps_per_output, grid.t_end
    n_out = int(np.ceil(t_end / dt_out - 1e-9))
    if modified_newton not in (True, False, "adaptive"):
        raise ValueError(f"modified_newton must be True, False or 'adaptive', got {modified_newton!r}")
    ss = hoist_settings(scenario, t_end, h=hh, rho_inf=rho_inf, newton_atol=newton_atol,
                        newton_rtol=newton_rtol, modified_newton=bool(modified_newton),
                        verbose=verbose, jacobian_each_step=not moving_mesh)
    for key, value in (newton_options or {}).items():
        if not hasattr(ss.timeIntegration.newton, key):
            raise ValueError(f"newton_options: {key!r} is not an Exudyn Newton setting")
        setattr(ss.timeIntegration.newton, key, value)
    ss.timeIntegration.verboseMode = verbose
    if verbose < 0:              # timers only
        ss.timeIntegration.verboseMode = 0
        ss.show.computationTime = True
    newton_policy = _NewtonPolicy(ss, modified_newton == "adaptive", n_per)
    ss.timeIntegration.numberOfSteps = grid.n_steps
    br = items.balance_rope
    # a singular frame in a Newton iterate (a diverging first step after a restart, say) gives
    # a NaN force, so that Exudyn halves the step instead of stopping the run; a state that
    # really reaches the chart's axis then ends in the minimum step size (and chart_following
    # switches charts long before that)
    for b in items.balance_ropes:
        b.coupling.nan_on_singular = True
    frozen_mass = br.coupling.mass_update == "constant" and br.coupling.J_m > 0
    if loop_following is None:
        # the frozen rotary mass matrix (mass_update="constant") belongs to the initial mesh
        loop_following = (all(loop_following_available(v.mesh) for v in items.views)
                          and not frozen_mass)
    elif loop_following and not all(loop_following_available(v.mesh) for v in items.views):
        raise ValueError("loop_following needs equal element lengths in parts I and IX")
    elif loop_following and frozen_mass:
        raise ValueError("loop_following does not support mass_update='constant' (the frozen "
                         "rotary mass matrix belongs to the initial mesh)")
    loop_following = bool(loop_following)
    remesh_dt = dt_out if remesh_interval is None else float(remesh_interval)
    st = items.static.balance_rope
    static_state = BalanceRopeState(s=np.asarray(st.s), r=np.asarray(st.r), phi=np.asarray(st.phi),
                                    q=None if st.q is None else np.asarray(st.q),
                                    axial_force=st.axial_force, twisting_moment=st.twisting_moment)
    out_dir = Path(out_dir) if out_dir is not None else None
    recorder = Recorder(scenario, "exudyn", br.node_s, static=static_state,
                        trip=lambda: stored_trip(items.trip, scenario, t_end, hh),
                        other_ropes=[(v.balance_rope.node_s, v.balance_rope.n_nodes)
                                     for v in items.views[1:]])
    base_info = dict(q_CL0=float(items.q_C0[0]), q_CR0=float(items.q_C0[1]),
                     balance_load_left=float(items.P[0]), balance_load_right=float(items.P[1]),
                     static_end_torque_left=float(items.end_torques[0]),
                     static_end_torque_right=float(items.end_torques[1]),
                     h=hh, rho_inf=float(ss.timeIntegration.generalizedAlpha.spectralRadius),
                     output_interval=dt_out, n_coordinates=int(mbs.systemData.ODE2Size()),
                     wall_time_build=wall_build, t_end=float(t_end),
                     t_end_requested=grid.t_end_requested)
    saves = SavePolicy(save_every, save_every_wall,
                       next_save=None if state is None else state.next_save)
    resumed = state is not None
    if not resumed:
        state = RunState(next_check=remesh_dt)
    else:
        snap0 = state.snapshot
        t_now = state.t
        if abs(state.settings["output_interval"] - dt_out) > 1e-12 or abs(state.settings["h"] - hh) > 1e-15:
            raise ValueError(f"resume: the run used h = {state.settings['h']:g} s and output "
                             f"interval {state.settings['output_interval']:g} s; got {hh:g} s "
                             f"and {dt_out:g} s")
        if not t_end > t_now + 0.5 * hh:
            raise ValueError(f"resume: the run already reached t = {t_now:g} s >= t_end = "
                             f"{t_end:g} s (pass a later t_end to extend it)")
        _restore(mbs, items, snap0, state)
        recorder.restore(state.records, items.contact is not None)
        if "newton_policy" in snap0:
            import json
            newton_policy.set_state(json.loads(str(snap0["newton_policy"])))
        # the solver's own clock (steps of h added up), not the output time it ends near
        ss.timeIntegration.startTime = float(snap0.get("t_solver", t_now))
        ss.timeIntegration.numberOfSteps = max(1, int(round((t_end - t_now) / hh)))
    state.settings = dict(t_end=float(t_end), h=hh, output_interval=dt_out,
                          loop_following=loop_following, remesh_interval=remesh_dt,
                          moving_mesh=moving_mesh,
                          chart_following=(chart_following if isinstance(chart_following, bool)
                                           else [[float(t), float(p)]
                                                 for t, p in chart_following]),
                          n_coordinates=int(mbs.systemData.ODE2Size()))
    solver = _start_solver(mbs, items, ss, state.t, state=state.snapshot if resumed else None,
                           h=hh)
    newton_policy.restarted(solver)
    stepper = _ExudynStepper(mbs, items, ss, hh, t_end, state, solver, newton_policy,
                             moving_mesh=moving_mesh, chart_following=chart_following,
                             forced_chart=chart_schedule(chart_following),
                             loop_following=loop_following)
    # output k at k dt_out however long the run is (min(k dt_out, t_end) would end the
    # interval 1e-16 s earlier in a run that stops there: not the same steps)
    times = [k * dt_out if k * dt_out <= t_end * (1 + 1e-12) else t_end
             for k in range(1, n_out + 1)]
    try:
        drive(stepper, recorder, times, state, saves=saves,
              progress=Progress(progress, "exudyn", state.t), out_dir=out_dir,
              base_info=base_info, remesh_every=remesh_dt if loop_following else None,
              signals=True)
    finally:
        attach_solver(mbs, None)        # a later solve of this mbs brings its own solver
    solver = stepper.solver
    wall_int = state.wall_integration
    steps = int(round(stepper.t / hh))
    newton, jac = state.counts
    solver.FinalizeSolver(mbs, ss)
    info = dict(base_info, wall_time=time.perf_counter() - wall0, wall_time_integration=wall_int,
                wall_per_simulated_second=wall_int / max(t_end, 1e-300), steps=steps,
                newton_iterations=newton, newton_iterations_per_step=newton / max(steps, 1),
                jacobians=jac, rbrsd_switches=state.rbrsd_switches,
                force_calls_torsion=int(br.coupling.stats["force"]),
                jacobian_calls_torsion=int(br.coupling.stats["jacobian"]))
    info.update(newton_policy.info(stepper.t))
    info["acceleration_jumps_crossed"] = list(state.crossed)
    info.update(remesh_info(loop_following or moving_mesh, state.remeshes))
    info["moving_mesh"] = moving_mesh
    info["wall_at_output"] = np.array(stepper.wall_at_output).reshape(-1, 4 + len(TIMER_FIELDS))
    info["wall_at_output_columns"] = ("t wall newton_iterations jacobians "
                                      + " ".join(TIMER_FIELDS))
    if resumed:
        info.update(resumed_from=float(state.resumed_from))
    sol = recorder.solution(info, charts=state.charts)
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        sol.save(out_dir / "solution.npz")
        stepper.checkpoint(out_dir, state)         # a finished run can be extended
        partial = out_dir / PARTIAL_NAME
        if partial.exists():
            partial.unlink()
    return sol
