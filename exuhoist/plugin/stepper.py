"""The Exudyn backend's side of the run driver (run/driver.py ``drive``): one
generalized-alpha solver advanced output by output, the outputs read from the system's state,
the discretisation adapted at outputs with a solver restart."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..errors import StepFailure
from ..model.clearance import set_clearance, set_linking
from ..model.kinematics import twist_in_chart
from ..results.records import remesh_info
from ..run.driver import Stepper, write_checkpoint
from ..run.progress import CHECKPOINT_NAME, PARTIAL_NAME
from .adapt import remesh_loop_following, resplit_moving_mesh, switch_chart
from .checkpoint import restore_state, snapshot_state
from .hoisting_rope import rope_coordinates
from .measure import attachment_force_vectors, attachment_forces, rope_channels, section_channels
from .rbrsd import attach_solver
from .solver import TIMER_FIELDS, cross_acceleration_jump, start_solver

__all__ = ["ExudynStepper"]


def first_line(text):
    lines = [ln.strip() for ln in str(text).splitlines() if ln.strip()]
    for ln in lines:
        if ln.startswith(("ValueError", "RuntimeError", "FloatingPointError")):
            return ln
    return lines[0] if lines else str(text)


def _failure_message(t_failed, t_target, reason, t_kept, out_dir):
    why = first_line(reason)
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


class ExudynStepper(Stepper):
    """The Exudyn backend's side of run_loop.drive: one generalized-alpha solver advanced by
    SolveSteps from output to output (crossing the trip's acceleration jumps with
    cross_acceleration_jump), the outputs read from the system's state, and at an output the
    moving mesh's re-split, chart switches and loop-following remeshes followed by a solver
    restart. ``state``: the RunState the run starts from (its counts, switches and crossed
    jumps are carried on); ``timers``: Exudyn's timers of the solvers closed so far;
    ``predictor``: the AccelerationPredictor of the steps' Newton start (plugin/predictor.py)
    or None; ``cut``: the DivergenceCut of full-Newton solves (plugin/newton.py) or None;
    ``cpu``: CPU seconds of the integration so far (advance and adapt: the solver's steps and
    restarts)."""

    label = "exudyn"
    resumable = True

    def __init__(self, mbs, items, ss, h, t_end, newton_policy, *, moving_mesh,
                 chart_following, forced_chart, loop_following, recorder, base_info, settings,
                 SC=None, predictor=None, cut=None):
        self.SC, self.mbs, self.items, self.ss, self.h, self.t_end = SC, mbs, items, ss, h, t_end
        self.solver, self.newton_policy = None, newton_policy
        self.moving_mesh, self.chart_following = moving_mesh, chart_following
        self.forced_chart, self.loop_following = forced_chart, loop_following
        self.recorder, self.base_info, self._settings = recorder, base_info, settings
        self.br = items.balance_rope
        self.devs = (items.rbrsd_left, items.rbrsd_right)
        self.others = items.views[1:]          # ropes 1..N-1 of a set (balance_rope.count)
        self.predictor = predictor
        self.cut = cut
        self.timers = [0.0] * len(TIMER_FIELDS)
        self.cpu = 0.0
        self.wall_at_output = []   # (t, integration wall s, Newton its, Jacobians, timers, cpu)
        self._resumed = None

    # ---------------------------------------------------------------- the run's start and end
    def settings(self):
        """The backend's settings a checkpoint keeps beside the shared ones."""
        return dict(self._settings)

    def restore(self, state):
        """Put the freshly built hoist into the state of a checkpoint (checkpoint.restore_state)
        with the outputs so far and the Newton policy's state; the solver starts at its time."""
        import json
        snap = state.snapshot
        restore_state(self.mbs, self.items, snap, state)
        self.recorder.restore(state.records, self.items.contact is not None)
        if "newton_policy" in snap:
            self.newton_policy.set_state(json.loads(str(snap["newton_policy"])))
        self.cpu = float(snap.get("cpu_integration", 0.0))
        # the solver's own clock (steps of h added up), not the output time it ends near
        self.ss.timeIntegration.startTime = float(snap.get("t_solver", state.t))
        self.ss.timeIntegration.numberOfSteps = max(1, int(round((self.t_end - state.t) / self.h)))
        self._resumed = snap

    def begin(self, state):
        """Start the solver at the state's time (a resumed run: with the checkpoint's
        integrator state) and take over the run's counts so far."""
        self._started(start_solver(self.mbs, self.items, self.ss, state.t, state=self._resumed,
                                   h=self.h))
        if self._resumed is not None and self.predictor is not None:
            self.predictor.restore(self._resumed)   # the step starts it keeps, as uninterrupted
        self._forget_touches()
        self.t_now = float(state.t)
        self.closed = [int(c) for c in state.counts]  # Newton iterations / Jacobians so far
        self.switches_before = int(state.rbrsd_switches)
        self.crossed = list(state.crossed)
        # jumps of the trip's acceleration still ahead (Trip.acceleration_jumps)
        find_jumps = getattr(self.items.trip, "acceleration_jumps", None)
        self.jumps = [float(x) for x in (find_jumps(self.t_end) if find_jumps else ())
                      if x > self.t_now]

    def close(self):
        attach_solver(self.mbs, None)        # a later solve of this mbs brings its own solver
        if self.predictor is not None:
            self.predictor.attach(None)
        if self.cut is not None:
            self.cut.attach(None)

    def _forget_touches(self):
        """The contact seen by a solver start (its initial accelerations) is no interval's:
        the next interval's Newton choice counts its steps' evaluations only, in a resumed run
        as in the uninterrupted one."""
        if self.items.contact is not None:
            self.items.contact.touched(reset=True)

    def _started(self, solver):
        """A new solver runs the steps from here on: the Newton policy's counts and the
        predictor follow it."""
        self.solver = solver
        self.newton_policy.restarted(solver)
        if self.predictor is not None:
            self.predictor.attach(solver)
            self.predictor.enabled = self.newton_policy.predict
        if self.cut is not None:
            self.cut.attach(solver)

    def info(self, state):
        """The Solution info entries of this backend (the solver finalised)."""
        solver, br = self.solver, self.br
        steps = int(round(self.t_now / self.h))
        solver.FinalizeSolver(self.mbs, self.ss)
        info = dict(steps=steps, rbrsd_switches=state.rbrsd_switches,
                    force_calls_torsion=int(br.coupling.stats["force"]),
                    jacobian_calls_torsion=int(br.coupling.stats["jacobian"]))
        info.update(self.newton_policy.info(self.t_now))
        info.update(remesh_info(self.loop_following or self.moving_mesh, state.remeshes))
        info["moving_mesh"] = self.moving_mesh
        info["wall_at_output"] = np.array(self.wall_at_output).reshape(-1, 5 + len(TIMER_FIELDS))
        info["wall_at_output_columns"] = ("t wall newton_iterations jacobians "
                                          + " ".join(TIMER_FIELDS) + " cpu")
        info["cpu_time_integration"] = self.cpu
        if self.items.contact is not None:      # broad phases of this process's integration
            info["contact_broad_phases"] = int(self.items.contact.contact.stats["broad_phases"])
        if self.predictor is not None:
            info["predicted_steps"] = int(self.predictor.steps)
        if self.cut is not None:
            info["newton_cuts"] = int(self.cut.cuts)
        return info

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
        cpu0 = time.process_time()
        try:
            self._advance(t_target)
        finally:
            self.cpu += time.process_time() - cpu0

    def _advance(self, t_target):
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
            self._started(cross_acceleration_jump(mbs, items, ss, self.solver, t_seg, hh))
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
                                               error=first_line(reason)), reason)
        contact = items.contact is not None and items.contact.touched()
        self.newton_policy.after_interval(self.solver, t_target, contact=contact)
        if self.predictor is not None:
            self.predictor.enabled = self.newton_policy.predict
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
        row = dict(t=float(t), conveyance=[wl[-1], wr[-1]], hoisting_left=wl, hoisting_right=wr,
                   r=X[:, 0:3].copy(), phi=phi,
                   end_twist_rate=[rate[0], rate[-1]],
                   rbrsd_slip=[0.0 if (d is None or d.stick) else 1.0 for d in devs],
                   rbrsd_torque=[0.0 if d is None else d.friction_torque(mbs, t) for d in devs],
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
            row["clearance"] = set_clearance(Rs) + (set_linking(Rs),)
        Ts, Tc, acc = rope_channels(mbs, items, t, wl, wr)
        if items.hoisting_rope_set is not None:    # ropes per side: each, and the side's sum
            row["rope_tensions"] = items.rope_tensions(mbs, t)
            Ts, Tc = (x.sum(axis=1) for x in row["rope_tensions"])
        row.update(sheave_tension=Ts, conveyance_tension=Tc, conveyance_acceleration=acc,
                   attachment_force=attachment_force_vectors(mbs, items),
                   other_balance_ropes=[(o[0][:, 0:3].copy(), o[2], o[3]) for o in ropes])
        row.update(section_channels(mbs, items, t, X, V, row["s"]))
        recorder.append(**row)

    def adapt(self, t_target, remesh_due):
        cpu0 = time.process_time()
        try:
            return self._adapt(t_target, remesh_due)
        finally:
            self.cpu += time.process_time() - cpu0

    def _adapt(self, t_target, remesh_due):
        """Re-splits of the moving mesh and chart switches carry the solver's accelerations,
        algorithmic accelerations and multipliers over to the restart (remapped with the
        state: adapt.resplit_moving_mesh, adapt.switch_chart); a loop-following remesh
        restarts from consistent accelerations."""
        mbs, items, ss, hh = self.mbs, self.items, self.ss, self.h
        changed = []
        wall_r = time.perf_counter()
        acc = None
        if self.moving_mesh or self.chart_following:
            sd = mbs.systemData
            acc = (np.array(sd.GetODE2Coordinates_tt(), float),
                   np.asarray(self.solver.GetAAlgorithmic(), float).copy(),
                   np.array(sd.GetAECoordinates(), float))
        for j, v in enumerate(items.views if self.moving_mesh else ()):   # each rope's own
            r = resplit_moving_mesh(mbs, v, t_target, accelerations=acc[:2])
            if r is not None:
                r.rope = j
                changed.append(r)
        if self.chart_following:
            psi = self.forced_chart(t_target)      # once per output: for every rope
            for j, v in enumerate(items.views):
                c = switch_chart(mbs, v, t_target, psi=psi, accelerations=acc[:2])
                if c is not None:
                    c.rope = j
                    changed.append(c)
        carried = bool(changed)
        if self.loop_following and remesh_due:
            for j, v in enumerate(items.views):        # each rope of a set on its own
                r = remesh_loop_following(mbs, v, t_target)
                if r is not None:
                    r.rope = j
                    changed.append(r)
                    carried = False
        if changed:
            self._close()
            self.solver.FinalizeSolver(mbs, ss)
            ss.timeIntegration.startTime = t_target
            ss.timeIntegration.numberOfSteps = max(1, int(round((self.t_end - t_target) / hh)))
            self._started(start_solver(mbs, items, ss, t_target, h=hh,
                                       accelerations=acc if carried else None))
            self._forget_touches()
            F1 = attachment_forces(mbs, items)
            for r in changed:
                # a restart that carries the multipliers over does not measure them;
                # wall: remap + Assemble + restart
                r.restarted(F1, wall=time.perf_counter() - wall_r, measured=not carried)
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
                                           for j, f in enumerate(TIMER_FIELDS)) + (self.cpu,))

    def snapshot(self, state):
        snap = snapshot_state(self.mbs, self.items, state.t, state.k_out, self.solver,
                              self.newton_policy)
        snap["cpu_integration"] = float(self.cpu)
        if self.predictor is not None:
            snap.update(self.predictor.state())
        return snap

    def checkpoint(self, out_dir, state):
        write_checkpoint(out_dir, state.snapshot, state.checkpoint_meta())

    def failure_message(self, failure, t_target, t_kept, out_dir):
        return _failure_message(failure.t_failed, t_target, failure.reason, t_kept, out_dir)
