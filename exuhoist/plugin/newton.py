"""The adaptive choice of the Newton iteration of a run: modified or full Newton, a Jacobian
kept over steps or one per step, full Newton and Exudyn's zero Newton start while the rope
touches itself; a full-Newton solve that does not converge ended early (DivergenceCut)."""
from __future__ import annotations

import numpy as np

from .predictor import add_pre_newton

__all__ = ["NewtonPolicy", "CheaperChoice", "DivergenceCut"]


class CheaperChoice:
    """The cheaper of two variants of the Newton iteration, per output interval, from its
    counts:

        cost = (Newton iterations + steps) / steps + ratio * Jacobians / steps

    (a residual and a back substitution per iteration, one more residual per step; ``ratio``:
    a Jacobian with its factorisation in those units). The variant not in use is probed for
    ``probe_intervals`` intervals, ``wait`` simulated seconds after the last decision; a probe
    that costs more than the variant it left doubles the wait (up to ``max_wait``), else the
    wait starts again from ``wait``. A variant that costs 15 % more than the other's last
    measured cost is left at once. Counts, not timers, decide: a resumed run makes the same
    choices. ``options``: the two variants' names, ``mode`` the one in use."""

    def __init__(self, options, mode, steps_per_interval, ratio=4.0, wait=1.0, max_wait=8.0,
                 probe_intervals=3):
        self.options = tuple(options)
        if mode not in self.options:
            raise ValueError(f"mode {mode!r} is not one of {self.options}")
        self.steps, self.ratio = int(steps_per_interval), float(ratio)
        self.wait0, self.max_wait = float(wait), float(max_wait)
        self.probe_intervals = int(probe_intervals)
        self.mode = mode
        self.wait = self.wait0
        self.cost = {m: None for m in self.options}
        self.next_probe, self.probing, self.probe_costs = None, None, []
        self.switches = 0

    def _other(self):
        return self.options[1 - self.options.index(self.mode)]

    def _switch(self, mode):
        if mode != self.mode:
            self.switches += 1
        self.mode = mode

    def after_interval(self, t, iterations, jacobians):
        """Take one interval's counts at its end time t; returns the mode for the next
        interval."""
        if iterations <= 0:
            return self.mode
        cost = (iterations + self.steps) / self.steps + self.ratio * jacobians / self.steps
        m, other = self.mode, self._other()
        if self.probing is not None:                     # mode m is being probed
            self.probe_costs.append(cost)
            if len(self.probe_costs) < self.probe_intervals:
                return self.mode
            back, self.probing = self.probing, None
            self.cost[m] = sum(self.probe_costs) / len(self.probe_costs)
            if self.cost[back] is not None and self.cost[m] > self.cost[back]:
                self.wait = min(2.0 * self.wait, self.max_wait)
                self._switch(back)
            else:
                self.wait = self.wait0
            self.next_probe = t + self.wait
            return self.mode
        self.cost[m] = cost if self.cost[m] is None else 0.5 * (self.cost[m] + cost)
        if self.next_probe is None:
            self.next_probe = t + self.wait
        if self.cost[other] is not None and self.cost[m] > 1.15 * self.cost[other]:
            self._switch(other)
            self.next_probe = t + self.wait
        elif self.cost[other] is None or t >= self.next_probe - 1e-9:
            self.probing, self.probe_costs = m, []
            self._switch(other)
        return self.mode

    def state(self):
        return dict(mode=self.mode, wait=self.wait, cost=dict(self.cost),
                    next_probe=self.next_probe, probing=self.probing,
                    probe_costs=list(self.probe_costs), switches=self.switches)

    def set_state(self, st):
        self.mode, self.wait = str(st["mode"]), float(st["wait"])
        self.cost = {m: (None if st["cost"].get(m) is None else float(st["cost"][m]))
                     for m in self.options}
        self.next_probe, self.probing = st["next_probe"], st["probing"]
        self.probe_costs = [float(c) for c in st["probe_costs"]]
        self.switches = int(st["switches"])


class NewtonPolicy:
    """The Newton iteration per output interval (simulate(modified_newton="adaptive")).

    * Modified or full Newton: the modified Newton until more than ``share`` of an interval's
      steps fall back to full Newton (Exudyn's it.rejectedModifiedNewtonSteps); then full
      Newton for ``hold`` simulated seconds and a one-interval probe of the modified one: a
      probe in which a step falls back again doubles the hold (up to ``max_hold``), a clean one
      keeps the modified Newton.
    * Rope-rope contact: an interval in which the rope touched itself
      (``after_interval(contact=True)``) switches to full Newton at once and makes no probe
      until an interval without contact (with the penalty stiffness entering and leaving
      between iterates the modified Newton restarts most steps), and the next interval starts
      its steps from Exudyn's zero accelerations (``predict`` False: the accelerations of
      ringing stiff modes are a worse start than zero, plugin/predictor.py).
    * ``jacobian`` (a :class:`CheaperChoice`, while the modified Newton runs): a Jacobian per
      step or one kept over steps (Exudyn's ``modifiedNewtonJacUpdatePerStep``; in quiet
      motion a Jacobian stays good for several steps, where the stiff rope turns quickly at
      the loop one a step old leaves most of the residual).

    A switch is written to the solver's own copy of the Newton settings (taken at
    InitializeSolver; changing ss alone acts only from the next restart) and to ss, which
    carries it over a restart. Reasons: docs/design.md "Generalized-alpha and Newton".
    Disabled: the settings stay as they are and ``predict`` is True."""

    def __init__(self, ss, enabled, steps_per_interval, share=0.3, hold=1.0, max_hold=8.0):
        self.ss, self.enabled = ss, bool(enabled)
        self.steps, self.share = int(steps_per_interval), float(share)
        self.hold0, self.max_hold = float(hold), float(max_hold)
        self.hold = self.hold0
        self._last, self._counts = 0, (0, 0)
        self._until, self._t_full, self._probing = None, None, False
        self.switches, self.full_time = 0, 0.0
        self.touched = False
        per_step = bool(ss.timeIntegration.newton.modifiedNewtonJacUpdatePerStep)
        self.jacobian = (CheaperChoice(("reuse", "per_step"), "per_step" if per_step else "reuse",
                                       steps_per_interval) if self.enabled else None)

    @property
    def predict(self):
        """Whether the next interval's steps start from the predictor's guess."""
        return not (self.enabled and self.touched)

    def restarted(self, solver):
        """A new solver: its counts start from zero."""
        it = solver.it
        self._last = int(it.rejectedModifiedNewtonSteps)
        self._counts = (int(it.newtonStepsCount), int(it.newtonJacobiCount))

    def _set(self, solver, modified):
        self.ss.timeIntegration.newton.useModifiedNewton = modified
        solver.newton.useModifiedNewton = modified

    def _set_per_step(self, solver, mode):
        per_step = mode == "per_step"
        self.ss.timeIntegration.newton.modifiedNewtonJacUpdatePerStep = per_step
        solver.newton.modifiedNewtonJacUpdatePerStep = per_step

    def _full(self, solver, t, hold):
        self._set(solver, False)
        self._until, self._t_full = t + hold, t
        self.switches += 1

    def after_interval(self, solver, t, contact=False):
        """Decide the next interval's Newton iteration at the end time t of an interval
        (contact: the rope touched itself in it)."""
        if not self.enabled:
            return
        it = solver.it
        rejected = int(it.rejectedModifiedNewtonSteps)
        fell_back, self._last = rejected - self._last, rejected
        counts = (int(it.newtonStepsCount), int(it.newtonJacobiCount))
        its, jacs = counts[0] - self._counts[0], counts[1] - self._counts[1]
        self._counts = counts
        modified = bool(solver.newton.useModifiedNewton)
        self.touched = bool(contact)
        if contact:
            if self._until is None:
                self._full(solver, t, 0.0)
            else:
                self._until, self._probing = max(self._until, t), False
            return
        if modified:
            self._set_per_step(solver, self.jacobian.after_interval(t, its, jacs))
        if self._until is not None:                      # full Newton
            if t >= self._until - 1e-9:
                self.full_time += t - self._t_full
                self._until, self._probing = None, True
                self._set(solver, True)
        elif self._probing:
            self._probing = False
            if fell_back > 0:
                self.hold = min(2.0 * self.hold, self.max_hold)
                self._full(solver, t, self.hold)
            else:
                self.hold = self.hold0
        elif fell_back > self.share * self.steps:
            self._full(solver, t, self.hold)

    def state(self):
        """The policy's state (JSON-able), for a checkpoint: a resumed run goes on with the
        Newton variant, hold, probes and choices the uninterrupted run would have."""
        newton = self.ss.timeIntegration.newton
        return dict(modified=bool(newton.useModifiedNewton),
                    per_step=bool(newton.modifiedNewtonJacUpdatePerStep),
                    hold=self.hold, until=self._until, t_full=self._t_full,
                    probing=self._probing, switches=self.switches, full_time=self.full_time,
                    touched=self.touched,
                    jacobian=None if self.jacobian is None else self.jacobian.state())

    def set_state(self, st):
        """Take back ``state()`` before the resumed run's solver is initialised (the solver
        copies the Newton settings from ss at InitializeSolver). A disabled policy (a forced
        Newton variant) keeps the settings it was given."""
        if self.enabled:
            newton = self.ss.timeIntegration.newton
            newton.useModifiedNewton = bool(st["modified"])
            if "per_step" in st:
                newton.modifiedNewtonJacUpdatePerStep = bool(st["per_step"])
            if st.get("jacobian") is not None:
                self.jacobian.set_state(st["jacobian"])
        self.hold, self._until, self._t_full = float(st["hold"]), st["until"], st["t_full"]
        self._probing, self.switches = bool(st["probing"]), int(st["switches"])
        self.full_time = float(st["full_time"])
        self.touched = bool(st.get("touched", False))

    def info(self, t):
        """newton_policy, full_newton_switches, full_newton_time [simulated s] up to t, and
        the switches of the Jacobian choice."""
        ongoing = t - self._t_full if self._until is not None else 0.0
        return dict(newton_policy="adaptive" if self.enabled else
                    ("modified" if self.ss.timeIntegration.newton.useModifiedNewton else "full"),
                    full_newton_switches=self.switches, full_newton_time=self.full_time + ongoing,
                    jacobian_choice_switches=0 if self.jacobian is None
                    else self.jacobian.switches)


class DivergenceCut:
    """Ends a full-Newton solve that is not converging, so that Exudyn halves the step at once
    instead of after newton.maxIterations iterations: before iteration k (Exudyn's PreNewton
    call, the residual of iterate k - 1 at hand) the solve is stopped when that residual is
    ``blowup`` times the solve's first one (k >= 3) or still above the first after
    ``no_progress`` iterations. A stopped solve is a failed attempt (Exudyn repeats the step
    at h/2 and accepts a step only converged), so no result changes but the steps taken.
    Only in full Newton: the modified Newton restarts itself on poor contraction.
    ``attach(solver)`` for every new solver; ``cuts`` counts the stopped solves."""

    def __init__(self, mbs, blowup=1e3, no_progress=6):
        self.mbs, self.blowup, self.no_progress = mbs, float(blowup), int(no_progress)
        self.solver, self.r0, self.cuts = None, None, 0
        add_pre_newton(mbs, self)

    def attach(self, solver):
        """The solver whose solves are watched (None: none)."""
        self.solver, self.r0 = solver, None

    def __call__(self, mbs, t, newton_it, discontinuous_it):
        s = self.solver
        if s is None or mbs is not self.mbs or newton_it < 1 or s.newton.useModifiedNewton:
            return
        if newton_it == 1:
            self.r0 = float(s.conv.residual)         # the solve's first residual
            return
        r0, r = self.r0, float(s.conv.residual)
        if not r0 or not np.isfinite(r0):
            return
        if (newton_it >= 3 and r > self.blowup * r0) or (newton_it >= self.no_progress
                                                          and r > r0):
            s.conv.stopNewton = True
            s.conv.newtonSolutionDiverged = True
            self.cuts += 1
