"""The adaptive choice between the modified and the full Newton iteration of a run."""
from __future__ import annotations

__all__ = ["NewtonPolicy"]


class NewtonPolicy:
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
