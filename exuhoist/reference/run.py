"""simulate(): the NumPy reference trip dynamics (MODEL.md s.6) -> exuhoist.results.solution.Solution.

The coupled hoist (system.HoistSystem) is started from its static equilibrium at t = 0 (zero
velocities, the static RBRSD state) and integrated by the reference generalized-alpha
(genalpha.GeneralizedAlpha, GGL index-2 stabilised form, semismooth Coulomb friction on the two
end twist angles). Solver settings come from scenario.solver (h, rho_inf, Newton tolerances),
the output interval from scenario.output.interval.
Loop following (default when the mesh allows it): at output times the fine part V is
moved onto the U-loop (remesh_loop_following); q, v and the integrator's acc / algorithmic a
are remapped with the same linear Hermite map, so the integration continues without a restart.
Several balance ropes (reference/rope_set.py): the set's system, each rope remeshed and its
chart switched on its own (its RopeView), ropes 1..N-1 and the clearance recorded per output.
The output loop (progress, partial saves and checkpoints, failures, Ctrl-C) is run_loop.drive
with this backend's stepper (_ReferenceStepper). A checkpoint (checkpoint.npz, _snapshot) holds
the whole state the next step depends on, so that resume() continues an interrupted run as the
uninterrupted one would have gone on (bit for bit with the default full Newton).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..model.kinematics import chart_schedule, choose_chart, remap_chart, singular_distance, twist_in_chart
from ..model.mesh import (BalanceRopeMesh, fine_part_centre, loop_coordinate,
                    loop_following_available, shift_and_remap, shift_plan, shifted_mesh)
from ..results.records import chart_info, remesh_info
from ..results.solution import Solution
from ..model.tension import rope_end_tensions
from ..run.timegrid import time_grid
from ..model.trip import stored_trip
from ..run.progress import CHECKPOINT_NAME, PARTIAL_NAME, SAVE_EVERY, Progress, SavePolicy
from ..results.records import ChartSwitch, RemeshRecord
from ..model.rope_set import is_rope_set
from ..run.driver import (Recorder, RunState, StepFailure, Stepper, drive, read_checkpoint as
                        _read_checkpoint, write_checkpoint)
from ..files import locked
from .genalpha import GeneralizedAlpha, NewtonFailure, NewtonOptions
from .system import HoistSystem

__all__ = ["simulate", "resume", "read_checkpoint", "make_integrator", "remesh_loop_following",
           "switch_chart"]


def make_integrator(scenario, system=None, initial=None, *, h=None, rho_inf=None,
                    reuse_jacobian=False, formulation="ggl", initial_friction="static",
                    start="consistent", **system_options):
    """(system, integrator, initial state) ready to run from the static state at t = 0.

    initial_friction="static": the friction state is the static RBRSD state (both ends slipping
    at -+mu|T_m| when the static solve found them at the limit: a zero-rate end at its limit is
    stick/slip ambiguous and the static loading path decides); the consistent accelerations
    are computed with those torques. "consistent": genalpha's own stick test at t = 0 (an end
    whose holding torque does not exceed the limit sticks)."""
    if system is None and not scenario.hoisting_ropes.tension_balancing:
        from .hoisting_rope_set import HoistRopeSetSystem      # separate hoisting ropes
        system = HoistRopeSetSystem(scenario, **system_options)
    if system is None and is_rope_set(scenario):
        from .rope_set import BalanceRopeSetSystem            # several balance ropes
        system = BalanceRopeSetSystem(scenario, **system_options)
    S = HoistSystem(scenario, **system_options) if system is None else system
    ini = S.initial_state() if initial is None else initial
    sv = scenario.solver
    newton = NewtonOptions(rtol=sv.newton_rtol, atol=sv.newton_atol,
                           max_iter=sv.newton_max_iterations, reuse_jacobian=reuse_jacobian)
    ga = GeneralizedAlpha(S, sv.h if h is None else h, sv.rho_inf if rho_inf is None else rho_inf,
                          friction=S.friction(), newton=newton, formulation=formulation)
    if initial_friction not in ("static", "consistent"):
        raise ValueError("initial_friction must be 'static' or 'consistent'")
    if start not in ("consistent", "perturbed"):
        raise ValueError("start must be 'consistent' or 'perturbed'")
    # start="perturbed": a0 = acc(t0 + (alpha_m - alpha_f) h) of the Taylor-shifted state, with
    # the forcing of t = 0+ (the trip is at rest for t < 0). Measured on the paper case (60
    # steps): 115 Newton iterations against 69 with a0 = acc0 ("consistent", default) -- the
    # shifted state wakes the stiff, light torsional modes -- and the same q to 1e-8 m.
    am, af = ga.params[:2]
    s = (am - af) * ga.h
    shift = lambda acc: (ini.q + s * ini.v + 0.5 * s * s * acc, ini.v + s * acc)
    if initial_friction == "static" and np.any(ini.friction_state != 0):
        # the static RBRSD state: ends at the limit slip, with the limit torque as a known force
        lamT = -S.friction_bound() * ini.friction_state.astype(float)
        acc, lam, _ = _acceleration(S, ini.q, ini.v, 0.0, lamT)
        a0 = _acceleration(S, *shift(acc), 0.0, lamT)[0] if start == "perturbed" else acc
        ga.initialize(ini.q, ini.v, 0.0, acc0=acc, lam0=lam, a0=a0)
        ga.friction_state = ini.friction_state.copy()
        ga.lam_T = lamT
    else:                                          # stick test |lam_T| <= mu |T_m| at t = 0
        ga.initialize(ini.q, ini.v, 0.0, start="consistent")
        if start == "perturbed":
            ga.initialize(*shift(ga.acc.copy()), 0.0, start="consistent")
            a0 = ga.acc.copy()
            ga.initialize(ini.q, ini.v, 0.0, a0=a0)
    return S, ga, ini


# ---------------------------------------------------------------------- loop following
def remesh_loop_following(S, ga, *, acceleration="remap", force=False, k=None):
    """Loop-following remesh of the reference system S with integrator ga at its current time.

    k = shift_plan(S.mesh, loop_coordinate(...)) (or the given k); if k != 0 the part
    pattern moves by sign(k) one coarse element at a time (mesh.shifted_mesh; each one-element
    shift refines exactly at the front of the loop and coarsens in the straight rope behind
    it), the balance-rope q, v and the integrator's acc and algorithmic a are remapped
    (mesh.remap, Hermite evaluation: exact at common nodes and where the new mesh refines),
    the element chain is rebuilt (HoistSystem.set_balance_rope_mesh) and the integrator
    continues. acceleration="remap" (default): acc and a remapped like q and v, lam and the
    friction state kept (no restart transient: the remapped fields are the old ones wherever
    the mesh refines); "consistent": restart with the consistent (acc, lam, stuck lam_T) of
    the remapped (q, v) on the new mesh, a = acc.
    Returns None (no shift) or a records.RemeshRecord: energies = balance-rope strain +
    kinetic, attachment forces (2,) = the Y multipliers of the attachment constraints from the
    consistent acceleration problem (the force of the balance rope on each conveyance)."""
    if acceleration not in ("remap", "consistent"):
        raise ValueError("acceleration must be 'remap' or 'consistent'")
    wall0 = time.perf_counter()
    iB, nn = S.iB, S.el.n_nodes
    q, v = ga.q.copy(), ga.v.copy()
    s_loop = loop_coordinate(S.mesh.length, q[S.i_endL[1]], q[S.i_endR[1]])
    if k is None:
        k = shift_plan(S.mesh, s_loop)
    if k == 0 and not force:
        return None
    t = ga.t
    stick = ga.friction_state == 0
    el0 = S.el
    E0 = el0.strain_energy(q[iB]) + el0.kinetic_energy(q[iB], v[iB])
    _, lam0, _ = _acceleration(S, q, v, t, ga.lam_T, stick)
    old = S.mesh
    fields = np.stack([q[iB], v[iB], ga.acc[iB], ga.a[iB]]).reshape(4, nn, 8)
    step_mesh, fields = shift_and_remap(old, fields, k)
    fields = fields.reshape(4, -1)
    q[iB], v[iB] = fields[0], fields[1]
    S.set_balance_rope_mesh(step_mesh)
    el1 = S.el
    E1 = el1.strain_energy(q[iB]) + el1.kinetic_energy(q[iB], v[iB])
    acc1, lam1, lamT1 = _acceleration(S, q, v, t, ga.lam_T, stick)
    if acceleration == "remap":
        acc, a = ga.acc.copy(), ga.a.copy()
        acc[iB], a[iB] = fields[2], fields[3]
        ga.set_state(t, q, v, acc, a=a, lam=ga.lam)
    elif acceleration == "consistent":
        ga.set_state(t, q, v, acc1, a=acc1.copy(), lam=lam1)
        ga.lam_T = lamT1
    ga.reset_factorisation()            # the iteration matrix belongs to the old mesh
    rec = RemeshRecord(t=float(t), k=int(k), s_loop=float(s_loop), energy_before=float(E0),
                       energy_after=float(E1), attachment_force_before=lam0[[3, 6]],
                       fine_part_centre_after=fine_part_centre(step_mesh))
    rec.restarted(lam1[[3, 6]], wall=time.perf_counter() - wall0)
    return rec


def switch_chart(S, ga, psi=None):
    """Move the balance rope's frame to another chart (kinematics.py "Charts") at the
    integrator's current time, if a node tangent came within 37 degrees (asin 0.6) of the current chart's
    singular axis (kinematics.choose_chart; or to the given psi). q, v are carried over by
    kinematics.remap_chart and the integrator restarts with the consistent (acc, lam, stuck
    lam_T) of the new chart. Returns None or a records.ChartSwitch."""
    if psi is False:
        return None
    iB, nn = S.iB, S.el.n_nodes
    q, v = ga.q.copy(), ga.v.copy()
    X, V = q[iB].reshape(nn, 8), v[iB].reshape(nn, 8)
    psi0 = S.el.psi
    if psi is None:
        psi = choose_chart(X[:, 4:7], psi0)
        if psi is None:
            return None
    t = ga.t
    stick = ga.friction_state == 0
    E0 = S.el.strain_energy(q[iB]) + S.el.kinetic_energy(q[iB], v[iB])
    _, lam0, _ = _acceleration(S, q, v, t, ga.lam_T, stick)
    Xn, Vn = remap_chart(X, V, S.mesh.element_lengths, psi0, psi)
    q[iB], v[iB] = Xn.ravel(), Vn.ravel()
    S.set_chart(psi)
    E1 = S.el.strain_energy(q[iB]) + S.el.kinetic_energy(q[iB], v[iB])
    acc1, lam1, lamT1 = _acceleration(S, q, v, t, ga.lam_T, stick)
    ga.set_state(t, q, v, acc1, a=acc1.copy(), lam=lam1)
    ga.lam_T = lamT1
    ga.reset_factorisation()
    rec = ChartSwitch(t=float(t), psi_from=float(psi0), psi_to=float(psi),
                      distance_before=float(np.min(singular_distance(X[:, 4:7], psi0))),
                      distance_after=float(np.min(singular_distance(X[:, 4:7], psi))),
                      energy_before=float(E0), energy_after=float(E1),
                      attachment_force_before=lam0[[3, 6]])
    rec.restarted(lam1[[3, 6]])
    return rec


def _acceleration(S, q, v, t, lamT, stick=None):
    """Consistent (acc, lam, lam_T) for given friction states: slipping ends carry the known
    torque lamT, stuck ends (mask ``stick``) have zero twist acceleration and a reaction torque:
    [M G^T W_s^T; G 0 0; W_s 0 0] [acc; lam; -lam_s] = [-f + W_T^T lamT_slip; c; 0]."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    stick = np.zeros(len(S.i_twist), bool) if stick is None else np.asarray(stick, bool)
    lamT = np.where(stick, 0.0, lamT)
    M = S.mass(q, t)
    rhs_q = -S.force(q, v, t)
    rhs_q[S.i_twist] += lamT
    idx = S.i_twist[stick]
    Ws = sp.csr_matrix((np.ones(idx.size), (np.arange(idx.size), idx)), shape=(idx.size, S.n))
    Gall = sp.vstack([S.B, Ws]).tocsr()
    A = sp.bmat([[M, Gall.T], [Gall, None]], format="csc")
    x = spla.splu(A).solve(np.concatenate([rhs_q, S.constraint_acc_rhs(q, v, t),
                                           np.zeros(idx.size)]))
    lamT = lamT.copy()
    lamT[stick] = -x[S.n + S.m:]
    return x[:S.n], x[S.n:S.n + S.m], lamT


def _restart(S, ga, t):
    """Carry the integrator across a jump of the trip's acceleration at t (a step has just
    ended on t with the left-limit forcing): add to acc_n, a_n, lam and the stuck friction
    torques the jumps that the forcing's jump causes at the current (q, v) and friction states,
    i.e. the differences of the consistent values for the right and left limits. Keeping the
    left-limit acc_n / a_n costs an O(h) velocity error (measured on the small trip: order 1
    instead of 2 after the jump); a full restart with consistent accelerations would instead
    wake the stiff, light torsional modes that generalized-alpha damps numerically."""
    stick = ga.friction_state == 0
    S.time_side = -1
    try:
        accL, lamL, lamTL = _acceleration(S, ga.q, ga.v, t, ga.lam_T, stick)
    finally:
        S.time_side = 0
    accR, lamR, lamTR = _acceleration(S, ga.q, ga.v, t, ga.lam_T, stick)
    d = accR - accL
    lamT = ga.lam_T + np.where(stick, lamTR - lamTL, 0.0)
    ga.set_state(t, ga.q, ga.v, ga.acc + d, a=ga.a + d, lam=ga.lam + (lamR - lamL))
    ga.lam_T = lamT


def _channels(S, ga):
    """(sheave tensions (2,), conveyance tensions (2,), conveyance accelerations (2,) positive
    up, attachment forces (2, 3)) of the integrator's current state. Tensions: exuhoist/model/tension.py
    on each rope's w and w_t; accelerations -(l_ddot + q_C_tt) (the conveyance hangs l(t) + q_C
    below the sheave); attachment force of the balance rope on each conveyance, global X, Y, Z:
    the multipliers of g5-g7 / g8-g10 (M acc + f + G^T lam = ..., G = +1 on the rope end's
    coordinates: the conveyance holds the rope with -lam, the rope pulls it with +lam)."""
    hr = S.scenario.hoisting_ropes
    t = ga.t
    l, l_dot, l_ddot = S.lengths(t)
    Ts, Tc = np.zeros(2), np.zeros(2)
    for k, (sl, Qa) in enumerate(((S.iL, hr.Q_a_left), (S.iR, hr.Q_a_right))):
        Ts[k], Tc[k] = rope_end_tensions(ga.q[sl], ga.v[sl], l[k], l_dot[k], Qa, hr.zeta_v)
    acc = -(l_ddot + ga.acc[S.i_conv])
    lam = np.asarray(ga.lam, float)
    F = np.stack([lam[2:5], lam[5:8]]) if lam.size >= 8 else np.full((2, 3), np.nan)
    if hasattr(S, "attachment_force"):     # several balance ropes: the sum over the ropes
        F = S.attachment_force(lam)
    return Ts, Tc, acc, F


def _events(trip, t_end):
    """Times where the trip's acceleration jumps (phase boundaries, an emergency stop, the
    ends of a table): steps end there exactly and the integrator restarts there (_restart).
    A trip object without ``acceleration_jumps``: the boundaries of its ``phases``."""
    if hasattr(trip, "acceleration_jumps"):
        return trip.acceleration_jumps(t_end)
    ph = getattr(trip, "phases", None)
    if ph is None:
        return []
    ts = np.cumsum([ph.t_acc, ph.t_cruise, ph.t_dec])
    return sorted({float(t) for t in ts if 0 < t < t_end})


def _output_times(t_end, dt_out, h):
    """The output times min(k dt_out, t_end), k = 1, 2, ... up to the first within 1e-9 h of
    t_end (the integrator's time is set to each exactly when a step ends within that)."""
    eps = 1e-9 * h
    times, k = [], 1
    while True:
        times.append(min(k * dt_out, t_end))
        if times[-1] >= t_end - eps:
            return times
        k += 1


class _ReferenceStepper(Stepper):
    """The NumPy reference's side of run_loop.drive: ga stepped with steps of at most ga.h that
    end exactly on every output time and on the events (the trip's acceleration jumps: the step
    ending on one sees the left limit of the trip acceleration, and the integrator is carried
    across it with the right limit, _restart); the outputs read from ga's state; at an output
    the chart switch and the loop-following remesh (remapped state, no restart), of each rope
    of a set on its own (views: the set's RopeViews, else [S])."""

    label = "numpy"

    def __init__(self, S, ga, events, *, views, chart_following, forced_chart, loop_following,
                 remesh_acceleration, resumable=False, crossed=()):
        self.S, self.ga, self.ev, self.views = S, ga, list(events), list(views)
        self.chart_following, self.forced_chart = chart_following, forced_chart
        self.loop_following, self.remesh_acceleration = loop_following, remesh_acceleration
        self.resumable = bool(resumable)       # checkpoints: one balance rope, built here
        self.crossed = list(crossed)

    @property
    def t(self):
        return float(self.ga.t)

    def advance(self, t_out):
        system, ga, ev = self.S, self.ga, self.ev
        h = ga.h
        eps = 1e-9 * h
        try:
            while abs(ga.t - t_out) > eps:
                while ev and ev[0] <= ga.t + eps:
                    ev.pop(0)
                target = min(t_out, ev[0]) if ev else t_out
                hs = min(h, target - ga.t)
                if target - (ga.t + hs) < 1e-3 * h:    # do not leave a sliver before the target
                    hs = target - ga.t
                on_event = bool(ev) and abs(ga.t + hs - ev[0]) <= eps
                if on_event:
                    system.time_side = -1      # this step ends on the jump: left-limit forcing
                try:
                    ga.step(hs)
                finally:
                    system.time_side = 0
                if on_event:
                    ga.t = ev[0]
                    _restart(system, ga, ev[0])   # right-limit forcing from here on
                    self.crossed.append(float(ev[0]))
        except NewtonFailure as exc:
            raise StepFailure(exc.t, dict(failed=True, t_failed=float(ga.t),
                                          error=str(exc).split("\n")[0]), str(exc), cause=exc)
        ga.t = t_out                                # no drift of the output times

    def record(self, t, recorder):
        S, g = self.S, self.ga
        iB, nn = S.iB, S.el.n_nodes
        q, v = g.q, g.v
        qb = q[iB].reshape(nn, 8)
        phi, rate = twist_in_chart(qb, v[iB].reshape(nn, 8), S.el.psi)   # the paper's chart
        row = dict(t=g.t, conv=q[S.i_conv].copy(), wl=q[S.iL].copy(), wr=q[S.iR].copy(),
                   r=qb[:, 0:3].copy(), phi=phi, rate=rate[[0, -1]],
                   slip=(g.friction_state[:2] != 0).astype(float),      # rope 0's RBRSDs
                   torque=g.lam_T[:2].copy(), s=S.mesh.node_s.copy())
        if len(self.views) > 1:                  # several balance ropes: ropes 1..N-1
            row["others"], row["clear"] = S.rope_set_row(q, v)
            if S.contact is not None:
                row["contact"] = S.contact_state(q, v)
        elif S.contact is not None:
            row["contact"] = S.contact.state(qb[:, 0:3], v[iB].reshape(nn, 8)[:, 0:3])
        Ts, Tc, acc, F = _channels(S, g)
        if hasattr(S, "rope_tensions"):          # separate ropes: each, and the side's sum
            row["rope_T"] = S.rope_tensions(g.q, g.v, g.t)
            Ts, Tc = (x.sum(axis=1) for x in row["rope_T"])
        row.update(T_sheave=Ts, T_conv=Tc, acc_conv=acc, F_att=F)
        recorder.append(**row)

    def adapt(self, t, remesh_due):
        out = []
        if self.chart_following:
            psi = self.forced_chart(self.ga.t)     # once per output: a forced psi for every rope
            for j, V in enumerate(self.views):
                c = switch_chart(V, self.ga, psi=psi)
                if c is not None:
                    c.rope = j if V is not self.S else None
                    out.append(c)
        if self.loop_following and remesh_due:
            for j, V in enumerate(self.views):
                r = remesh_loop_following(V, self.ga, acceleration=self.remesh_acceleration)
                if r is not None:
                    r.rope = j if V is not self.S else None
                    out.append(r)
        return out

    def statistics(self):
        st = self.ga.stats
        return dict(counts=[int(st["newton_iterations"]), int(st["factorizations"])],
                    crossed=list(self.crossed))

    def snapshot(self, state):
        if not self.resumable:
            return None
        eps = 1e-9 * self.ga.h
        return _snapshot(self.S, self.ga, state.t, state.k_out,
                         [e for e in self.ev if e > state.t + eps])

    def checkpoint(self, out_dir, state):
        if self.resumable and state.snapshot is not None:
            write_checkpoint(out_dir, state.snapshot, state.checkpoint_meta())

    def failure_message(self, failure, t_target, t_kept, out_dir):
        kept = f"results up to t = {t_kept:g} s are kept" + (
            "" if out_dir is None else f" in {Path(out_dir) / PARTIAL_NAME}"
            + (f" (with {CHECKPOINT_NAME})" if self.resumable else ""))
        return f"the reference time integration failed: {failure.reason}; {kept}"


# ---------------------------------------------------------------------- checkpoints (resume)
#: GeneralizedAlpha.stats entries a checkpoint carries (the resumed run's totals go on)
_GA_STATS = ("steps", "newton_iterations", "factorizations", "halvings",
             "max_iterations_in_step")
#: the arrays of a checkpoint of this backend (read_checkpoint: without one it is damaged)
_SNAP_ARRAYS = ("q", "v", "acc", "a", "lam", "lam_T", "friction_state", "friction_r", "mscale",
                "ga_stats", "node_s", "element_lengths", "element_part", "part_lengths",
                "part_elements", "psi", "q_C0", "P", "events")
_META_KEYS = ("backend", "t_end", "h", "output_interval", "rho_inf", "reuse_jacobian",
              "loop_following", "remesh_interval", "remesh_acceleration", "chart_following",
              "system_options", "finished", "remeshes", "counts", "next_check", "next_save",
              "wall_integration", "rbrsd_switches")


def _snapshot(S, ga, t, k_out, events):
    """What the next step depends on, at the output k_out (time t; after that output's chart
    switch and remesh), as arrays: the generalized-alpha state (q, v, the true acceleration acc,
    the algorithmic acceleration a, the multipliers lam, the RBRSD torques lam_T and stick/slip
    codes friction_state, the friction parameter r of the semismooth stick test (friction_r,
    empty before the first step) and the mass scale of the convergence test (mscale), the step
    statistics); the balance-rope mesh (after the loop-following remeshes: node_s,
    element_lengths, element_part, part_lengths, part_elements) and its chart psi; the
    attachment offsets q_C0 and loads P of the static state; the acceleration jumps of the
    trip still ahead (events); the contact's broad-phase cache. The factorised iteration
    matrix is not kept: a resumed run assembles a new one, which changes nothing with
    reuse_jacobian=False (Newton assembles at every iteration), and with reuse_jacobian=True
    the iterates only within the Newton tolerance."""
    m = S.mesh
    snap = dict(t=float(t), k_out=int(k_out), q=ga.q.copy(), v=ga.v.copy(), acc=ga.acc.copy(),
                a=ga.a.copy(), lam=np.asarray(ga.lam, float).copy(),
                lam_T=np.asarray(ga.lam_T, float).copy(),
                friction_state=np.asarray(ga.friction_state, int).copy(),
                friction_r=np.zeros(0) if ga._r is None else np.asarray(ga._r, float).copy(),
                mscale=float(ga._mscale),
                ga_stats=np.array([ga.stats[k] for k in _GA_STATS], float),
                node_s=np.asarray(m.node_s, float).copy(),
                element_lengths=np.asarray(m.element_lengths, float).copy(),
                element_part=np.asarray(m.element_part, int).copy(),
                part_lengths=np.asarray(m.part_lengths, float),
                part_elements=np.asarray(m.part_elements, int),
                psi=float(S.el.psi), q_C0=np.asarray(S.q_C0, float).copy(),
                P=np.asarray(S.P, float).copy(), events=np.asarray(events, float))
    if S.contact is not None:
        snap.update(S.contact.broad_phase_state())
    return snap


def _restore(S, ga, snap, state):
    """Put a freshly built system S and its integrator ga (make_integrator) into the state of a
    checkpoint (its arrays ``snap`` and its run_loop.RunState): the mesh (checked against the
    scenario's mesh shifted by the recorded remeshes), the chart, the static offsets, the
    contact's broad-phase cache and the integrator's state."""
    if snap["q"].size != S.n:
        raise ValueError(f"resume: checkpoint has {snap['q'].size} coordinates, the hoist built "
                         f"from its scenario {S.n}")
    mesh = BalanceRopeMesh(element_lengths=np.asarray(snap["element_lengths"], float),
                           node_s=np.asarray(snap["node_s"], float),
                           element_part=np.asarray(snap["element_part"], int),
                           part_lengths=tuple(float(x) for x in snap["part_lengths"]),
                           part_elements=tuple(int(k) for k in snap["part_elements"]))
    replay = S.mesh
    for r in state.remeshes:                 # the shifts of the run, one element at a time
        for _ in range(abs(int(r.k))):
            replay = shifted_mesh(replay, int(np.sign(r.k)))
    if (replay.element_lengths.shape != mesh.element_lengths.shape
            or np.max(np.abs(replay.node_s - mesh.node_s)) > 1e-9):
        raise ValueError("resume: the checkpoint's mesh is not the scenario's mesh shifted by "
                         "the recorded remeshes; was the scenario changed?")
    if not (np.array_equal(mesh.node_s, S.mesh.node_s)
            and np.array_equal(mesh.element_lengths, S.mesh.element_lengths)):
        S.set_balance_rope_mesh(mesh)
    S.set_chart(float(snap["psi"]))
    if np.max(np.abs(np.asarray(snap["q_C0"]) - S.q_C0)) > 1e-9 * max(1.0, np.abs(S.q_C0).max()):
        raise ValueError("resume: the static state of the rebuilt hoist is not the run's "
                         "(conveyance offsets q_C0 differ); was the scenario changed?")
    S.q_C0, S.P = np.array(snap["q_C0"], float), np.array(snap["P"], float)
    if S.contact is not None and "contact_pairs" in snap:
        S.contact.set_broad_phase_state(snap)
    ga.set_state(snap["t"], snap["q"], snap["v"], snap["acc"], a=snap["a"], lam=snap["lam"])
    ga.lam_T = np.array(snap["lam_T"], float)
    ga.friction_state = np.array(snap["friction_state"], int)
    ga._r = np.array(snap["friction_r"], float) if np.size(snap["friction_r"]) else None
    ga._mscale = float(snap["mscale"])
    for k, x in zip(_GA_STATS, np.asarray(snap["ga_stats"], float)):
        ga.stats[k] = int(x)
    ga.reset_factorisation()


def read_checkpoint(run_dir):
    """(snapshot dict, meta dict, partial Solution) of a run folder this backend wrote with
    simulate(out_dir=) (run_loop.read_checkpoint); FileNotFoundError / ValueError with the
    reason when it cannot be resumed."""
    snap, meta, part = _read_checkpoint(run_dir, _SNAP_ARRAYS, _META_KEYS)
    if meta.get("backend") != "numpy" or part.backend != "numpy":
        raise ValueError(f"{run_dir} holds a {part.backend!r} run; resume it with that backend")
    return snap, meta, part


@locked("out_dir")
def simulate(scenario, t_end, progress=True, out_dir=None, output_interval=None, *,
             h=None, rho_inf=None, reuse_jacobian=False, save_every=SAVE_EVERY,
             save_every_wall=None, system=None,
             initial=None, initial_friction="static", start="consistent",
             loop_following=None, remesh_interval=None, remesh_acceleration="remap",
             chart_following=True, state=None, **system_options) -> Solution:
    """Integrate the hoist from the static state at t = 0 to t_end; returns a Solution.

    output_interval defaults to scenario.output.interval; h / rho_inf override scenario.solver;
    reuse_jacobian: modified Newton (keep the LU while it converges); initial_friction, start:
    see make_integrator; out_dir: write ``solution.partial.npz`` there at the first output
    after every ``save_every`` simulated seconds (default 5; 0: at every output; and after
    ``save_every_wall`` wall seconds without a save, if given: progress.SavePolicy, as in the
    Exudyn backend) and when the integration stops with an exception (a KeyboardInterrupt, a
    failed step: info ``interrupted`` / ``failed``), ``solution.npz`` at the end (the folder
    is locked for the run, runfolder.py); with each partial file and at the end
    ``checkpoint.npz`` (_snapshot: the state at the last output), from which resume() continues
    the run as it would have gone on (not written for several balance ropes, separate hoisting
    ropes or a given ``system``, ``initial``, ``trip`` or ``static``, which resume cannot
    rebuild from the stored scenario); Ctrl-C / SIGTERM
    stop after the current output interval (run_loop.StopRequest);
    a Newton failure raises progress.SimulationError with the outputs so far (``partial``);
    system_options go to HoistSystem (e.g. quadratic_velocity=False).
    Solution.conveyance is the total q_C (= w[2n]: static + dynamic, positive down, relative to
    the rigid hoisting motion); info holds q_CL0/q_CR0 (static part), wall time, steps, Newton
    statistics and wall seconds per simulated second.
    loop_following (default: True when the mesh allows it, loop_following_available): at output
    times at least ``remesh_interval`` apart (default: every output interval) the fine part V
    is moved onto the loop (remesh_loop_following, ``remesh_acceleration`` = "remap" or
    "consistent"); once a remesh has happened balance_rope.s is (nt, n) (the node material
    coordinates of each output; (n,) as before while none did) and info holds remesh_count,
    remesh_times, remesh_k, remesh_s_loop, remesh_energy_jump, remesh_force_jump,
    remesh_force_before/after (lists, one entry per remesh), remesh_max_energy_jump,
    remesh_max_force_jump and remesh_wall_time. A given ``system`` is returned to its initial
    mesh and chart at the end.
    chart_following: at every output time switch_chart (as in the Exudyn backend; a list of
    (t, psi) forces switches instead, see plugin.run.simulate); stored phi
    and end twist rates are in the paper's chart (kinematics.twist_in_chart); info
    chart_switches lists the switches.
    state: the run_loop.RunState of a checkpoint to continue from (resume() builds it); None:
    a run from t = 0.
    """
    resumable = (system is None and initial is None and not is_rope_set(scenario)
                 and scenario.hoisting_ropes.tension_balancing
                 and all(isinstance(v, (bool, int, float, str, type(None)))
                         for v in system_options.values()))   # a given trip / static: not
    grid = time_grid(t_end, scenario.solver.h if h is None else h,
                     scenario.output.interval if output_interval is None else output_interval)
    wall0 = time.perf_counter()
    S, ga, ini = make_integrator(scenario, system, initial, h=h, rho_inf=rho_inf,
                                 reuse_jacobian=reuse_jacobian, initial_friction=initial_friction,
                                 start=start,
                                 **system_options)
    t_static = time.perf_counter() - wall0
    dt_out, t_end = grid.output_interval, grid.t_end
    views = getattr(S, "rope_views", None) or [S]     # each rope of a set (reference/rope_set.py)
    if loop_following is None:
        loop_following = all(loop_following_available(V.mesh) for V in views)
    elif loop_following and not all(loop_following_available(V.mesh) for V in views):
        raise ValueError("loop_following needs equal element lengths in parts I and IX")
    loop_following = bool(loop_following)
    remesh_dt = dt_out if remesh_interval is None else float(remesh_interval)
    out_dir = Path(out_dir) if out_dir is not None else None
    resumed = state is not None
    saves = SavePolicy(save_every, save_every_wall,
                       next_save=state.next_save if resumed else None)
    meshes0 = [V.mesh for V in views]
    recorder = Recorder(scenario, "numpy", meshes0[0].node_s,
                        trip=lambda: stored_trip(S.trip, scenario, t_end, ga.h),
                        other_ropes=[(m.node_s, V.el.n_nodes)
                                     for V, m in zip(views[1:], meshes0[1:])])
    times = _output_times(t_end, dt_out, ga.h)
    events = _events(S.trip, t_end)
    if resumed:
        if not resumable:
            raise ValueError("resume: only a run of one balance rope with tension-balanced "
                             "hoisting ropes, built by simulate itself, can be continued")
        set0 = state.settings
        if abs(set0["output_interval"] - dt_out) > 1e-12 or abs(set0["h"] - ga.h) > 1e-15:
            raise ValueError(f"resume: the run used h = {set0['h']:g} s and output interval "
                             f"{set0['output_interval']:g} s; got {ga.h:g} s and {dt_out:g} s")
        if not t_end > state.t + 0.5 * ga.h:
            raise ValueError(f"resume: the run already reached t = {state.t:g} s >= t_end = "
                             f"{t_end:g} s (pass a later t_end to extend it)")
        if state.k_out and abs(times[state.k_out - 1] - state.t) > 1e-9 * ga.h:
            raise ValueError(f"resume: the run ended at t = {state.t:g} s, off its output grid "
                             f"(every {dt_out:g} s); it cannot be extended")
        _restore(S, ga, state.snapshot, state)
        recorder.restore(state.records, S.contact is not None)
        if abs(t_end - set0["t_end"]) <= 1e-12 * max(1.0, t_end):
            events = [float(e) for e in np.atleast_1d(state.snapshot["events"])]
    else:
        state = RunState(next_check=remesh_dt)
    stepper = _ReferenceStepper(S, ga, events, views=views,
                                chart_following=chart_following,
                                forced_chart=chart_schedule(chart_following),
                                loop_following=loop_following,
                                remesh_acceleration=remesh_acceleration,
                                resumable=resumable, crossed=state.crossed)
    state.settings = dict(backend="numpy", t_end=float(t_end), h=float(ga.h),
                          output_interval=float(dt_out), rho_inf=float(ga.rho_inf),
                          reuse_jacobian=bool(reuse_jacobian), loop_following=loop_following,
                          remesh_interval=float(remesh_dt),
                          remesh_acceleration=str(remesh_acceleration),
                          chart_following=(chart_following if isinstance(chart_following, bool)
                                           else [[float(t), float(p)]
                                                 for t, p in chart_following]),
                          system_options=dict(system_options), finished=False,
                          n_coordinates=int(S.n))
    try:
        drive(stepper, recorder, times, state, saves=saves,
              progress=Progress(progress, "numpy", state.t), out_dir=out_dir,
              remesh_every=remesh_dt if loop_following else None, signals=True,
              base_info=dict(resumed_from=float(state.resumed_from)) if resumed else None)
    finally:
        for V, m0 in zip(views, meshes0):  # the system (maybe the caller's) back to its mesh
            if V.mesh is not m0:
                V.set_balance_rope_mesh(m0)
        S.set_chart(0.0)
    wall_int = state.wall_integration
    wall = time.perf_counter() - wall0
    st = dict(ga.stats, wall=wall_int)
    steps = max(st["steps"], 1)
    info = dict(wall_time=wall, wall_time_static=t_static, wall_time_integration=st["wall"],
                wall_per_simulated_second=st["wall"] / max(t_end, 1e-300),
                steps=int(st["steps"]), newton_iterations=int(st["newton_iterations"]),
                newton_iterations_per_step=st["newton_iterations"] / steps,
                factorizations=int(st["factorizations"]), halvings=int(st["halvings"]),
                max_iterations_in_step=int(st["max_iterations_in_step"]),
                h=float(ga.h), rho_inf=float(ga.rho_inf), n_coordinates=int(S.n),
                q_CL0=float(ini.q_C0[0]), q_CR0=float(ini.q_C0[1]),
                balance_load_left=float(ini.P[0]), balance_load_right=float(ini.P[1]),
                static_end_torque_left=float(ini.end_torques[0]),
                static_end_torque_right=float(ini.end_torques[1]),
                formulation=ga.formulation, t_end=float(t_end),
                t_end_requested=grid.t_end_requested)
    info.update(remesh_info(loop_following, state.remeshes))
    info.update(chart_info(state.charts))
    info["acceleration_jumps_crossed"] = list(state.crossed)
    if resumed:
        info.update(resumed_from=float(state.resumed_from))
    sol = recorder.solution(info, charts=state.charts)
    if out_dir is not None:
        sol.save(out_dir / "solution.npz")            # before the partial file goes
        state.settings["finished"] = True
        stepper.checkpoint(out_dir, state)            # a finished run can be extended
        partial = out_dir / PARTIAL_NAME
        if partial.exists():
            partial.unlink()
    return sol


def resume(run_dir, t_end=None, progress=True, **options) -> Solution:
    """Continue an interrupted run of this backend (or extend a finished one) stored by
    simulate(out_dir=run_dir); returns the whole Solution from t = 0.

    The hoist is rebuilt from the stored scenario (the partial solution's; static solve
    again), put into the checkpoint's state (_snapshot: mesh, chart, integrator state, RBRSD
    states, contact cache, the trip's acceleration jumps still ahead) with the outputs so far
    (run_loop.Recorder.restore) and integrated on to t_end (None: the run's) through
    run_loop.drive with the checkpoint's RunState, so that the resumed run repeats the
    uninterrupted one. The run's settings (rho_inf, reuse_jacobian, loop_following,
    remesh_interval, remesh_acceleration, chart_following, the HoistSystem options) are the
    defaults of ``options`` (further simulate keywords, e.g. save_every); its folder, output
    interval and step (out_dir, output_interval, h) and the start (system, initial,
    initial_friction, start, state) cannot be given. Not kept: the factorised iteration matrix
    (with reuse_jacobian=True the resumed run refactorises at once, so it repeats the run only
    to the Newton tolerance); and a finished run whose t_end is not the float k * dt_out of its
    last output (0.3 != 6 * 0.05) ended its last step an ulp away from the longer run's output
    time, so its extension repeats the longer run only to the Newton tolerance too.

    Raises FileNotFoundError when run_dir holds no checkpoint, ValueError for a damaged one, a
    run of the other backend, several balance ropes or separate hoisting ropes (their runs
    write no checkpoint), a t_end the run already reached, a changed scenario, or one of the
    fixed options; progress.SimulationError as simulate."""
    fixed = sorted(set(options) & {"out_dir", "output_interval", "h", "state", "system",
                                   "initial", "initial_friction", "start"})
    if fixed:
        raise ValueError(f"resume: {', '.join(fixed)} are the stored run's (its folder, output "
                         f"interval, step and start) and cannot be changed on resume")
    snap, meta, part = read_checkpoint(run_dir)
    sc = part.scenario
    if is_rope_set(sc):
        raise ValueError(f"{run_dir}: resuming a run with several balance ropes "
                         f"(balance_rope.count > 1) is not built; run it again")
    if not sc.hoisting_ropes.tension_balancing:
        raise ValueError(f"{run_dir}: resuming a run with separate hoisting ropes "
                         f"(hoisting_ropes.tension_balancing = false) is not built; run it again")
    state = RunState.from_meta(meta, snap, records=part)
    t_end = float(meta["t_end"] if t_end is None else t_end)
    for key in ("rho_inf", "reuse_jacobian", "loop_following", "remesh_interval",
                "remesh_acceleration", "chart_following"):
        options.setdefault(key, meta[key])
    for key, value in meta["system_options"].items():
        options.setdefault(key, value)
    return simulate(sc, t_end, progress=progress, out_dir=run_dir,
                    output_interval=meta["output_interval"], h=meta["h"], state=state, **options)
