"""The NumPy reference's side of the run driver (run/driver.py ``drive``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import NewtonFailure, StepFailure
from ..model.kinematics import twist_in_chart
from ..results.records import chart_info, remesh_info
from ..run.driver import Stepper, write_checkpoint
from ..run.progress import CHECKPOINT_NAME, PARTIAL_NAME
from .adapt import cross_acceleration_jump, remesh_loop_following, switch_chart
from .checkpoint import restore_state, snapshot_state
from .measure import rope_channels, section_channels

__all__ = ["ReferenceStepper"]


class ReferenceStepper(Stepper):
    """The NumPy reference's side of run_loop.drive: ga stepped with steps of at most ga.h that
    end exactly on every output time and on the events (the trip's acceleration jumps: the step
    ending on one sees the left limit of the trip acceleration, and the integrator is carried
    across it with the right limit, cross_acceleration_jump); the outputs read from ga's state; at an output
    the chart switch and the loop-following remesh (remapped state, no restart), of each rope
    of a set on its own (views: the set's RopeViews, else [S])."""

    label = "numpy"

    def __init__(self, S, ga, events, *, views, chart_following, forced_chart, loop_following,
                 remesh_acceleration, recorder, base_info, settings, t_end, resumable=False):
        self.S, self.ga, self.ev, self.views = S, ga, list(events), list(views)
        self.chart_following, self.forced_chart = chart_following, forced_chart
        self.loop_following, self.remesh_acceleration = loop_following, remesh_acceleration
        self.recorder, self.base_info, self._settings = recorder, base_info, settings
        self.t_end = float(t_end)
        self.resumable = bool(resumable)       # checkpoints: one balance rope, built here
        self.crossed = []
        self._meshes0 = [V.mesh for V in self.views]

    # ---------------------------------------------------------------- the run's start and end
    def settings(self):
        return dict(self._settings)

    def restore(self, state):
        """Put the freshly built system into the state of a checkpoint (checkpoint.restore_state)
        with the outputs so far and the trip's acceleration jumps still ahead."""
        if not self.resumable:
            raise ValueError("resume: only a run of one balance rope with tension-balanced "
                             "hoisting ropes, built by simulate itself, can be continued")
        restore_state(self.S, self.ga, state.snapshot, state)
        self.recorder.restore(state.records, self.S.contact is not None)
        t_end = self.t_end
        if abs(t_end - state.settings["t_end"]) <= 1e-12 * max(1.0, t_end):
            self.ev = [float(e) for e in np.atleast_1d(state.snapshot["events"])]

    def begin(self, state):
        self.crossed = list(state.crossed)

    def close(self):
        """The system (maybe the caller's) back to its initial mesh and chart."""
        for V, m0 in zip(self.views, self._meshes0):
            if V.mesh is not m0:
                V.set_balance_rope_mesh(m0)
        self.S.set_chart(0.0)

    def info(self, state):
        """The Solution info entries of this backend."""
        st = self.ga.stats
        return dict(steps=int(st["steps"]), halvings=int(st["halvings"]),
                    max_iterations_in_step=int(st["max_iterations_in_step"]),
                    formulation=self.ga.formulation,
                    **remesh_info(self.loop_following, state.remeshes),
                    **chart_info(state.charts))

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
                    cross_acceleration_jump(system, ga, ev[0])   # right-limit forcing from here on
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
        row = dict(t=g.t, conveyance=q[S.i_conv].copy(), hoisting_left=q[S.iL].copy(),
                   hoisting_right=q[S.iR].copy(),
                   r=qb[:, 0:3].copy(), phi=phi, end_twist_rate=rate[[0, -1]],
                   rbrsd_slip=(g.friction_state[:2] != 0).astype(float),      # rope 0's RBRSDs
                   rbrsd_torque=g.lam_T[:2].copy(), s=S.mesh.node_s.copy())
        if len(self.views) > 1:                  # several balance ropes: ropes 1..N-1
            row["other_balance_ropes"], row["clearance"] = S.rope_set_row(q, v)
            if S.contact is not None:
                row["contact"] = S.contact_state(q, v)
        elif S.contact is not None:
            row["contact"] = S.contact.state(qb[:, 0:3], v[iB].reshape(nn, 8)[:, 0:3])
        Ts, Tc, acc, F = rope_channels(S, g)
        if hasattr(S, "rope_tensions"):          # separate ropes: each, and the side's sum
            row["rope_tensions"] = S.rope_tensions(g.q, g.v, g.t)
            Ts, Tc = (x.sum(axis=1) for x in row["rope_tensions"])
        row.update(sheave_tension=Ts, conveyance_tension=Tc, conveyance_acceleration=acc, attachment_force=F)
        row.update(section_channels(S, g))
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
        return snapshot_state(self.S, self.ga, state.t, state.k_out,
                         [e for e in self.ev if e > state.t + eps])

    def checkpoint(self, out_dir, state):
        if self.resumable and state.snapshot is not None:
            write_checkpoint(out_dir, state.snapshot, state.checkpoint_meta())

    def failure_message(self, failure, t_target, t_kept, out_dir):
        kept = f"results up to t = {t_kept:g} s are kept" + (
            "" if out_dir is None else f" in {Path(out_dir) / PARTIAL_NAME}"
            + (f" (with {CHECKPOINT_NAME})" if self.resumable else ""))
        return f"the reference time integration failed: {failure.reason}; {kept}"
