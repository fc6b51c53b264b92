"""The time grid of a run: every step is exactly h, every output lies on a step.

Generalized-alpha carries algorithmic accelerations from one step to the next, and the RBRSD's
stick/slip iteration (MODEL.md s.5) judges a step by its velocity change. A step much shorter
than h (a sliver left before an end time that is not a whole number of steps) gives both a
spurious jump. So a run never makes one: its end time is moved up to the next whole step, with
a :class:`TimeGridWarning` that says so, and an output interval must be a whole number of steps
(one longer than the run stores only its start and end: a warning says so too). At most
MAX_STEPS (model/scenario/limits.py) steps are made.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from ..errors import TimeGridWarning

__all__ = ["TimeGrid", "TimeGridWarning", "time_grid"]

#: relative tolerance for "already on the grid" (floating-point round-off of t_end / h)
GRID_RTOL = 1e-9


@dataclass(frozen=True)
class TimeGrid:
    """t_end = n_steps h; output_interval = steps_per_output h; t_end_requested as given."""
    t_end: float
    h: float
    n_steps: int
    output_interval: float
    steps_per_output: int
    t_end_requested: float

    @property
    def snapped(self) -> bool:
        return self.t_end != self.t_end_requested

    def output_times(self, t_start: float = 0.0):
        """The output times after t_start up to t_end, both backends': output k at
        k * output_interval however long the run is (min(k dt, t_end) would end the interval
        1e-16 s earlier in a run that stops there: not the same steps); the last is t_end
        where it closes a shorter interval."""
        dt, t_end = self.output_interval, self.t_end
        k0 = int(round(t_start / dt))
        n_out = int(math.ceil(t_end / dt - GRID_RTOL))
        return [k * dt if k * dt <= t_end * (1 + 1e-12) else t_end
                for k in range(k0 + 1, n_out + 1)]


def _positive_finite(name, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: expected a number of seconds") from None
    if not math.isfinite(v) or not v > 0:
        raise ValueError(f"{name} = {value!r}: must be a positive, finite number of seconds")
    return v


def time_grid(t_end, h, output_interval, warn: bool = True) -> TimeGrid:
    """The run's grid of whole steps of h from t = 0.

    t_end is moved up to the next multiple of h (a :class:`TimeGridWarning` when it moves by
    more than round-off); t_end below h and an output interval that is not a whole number of
    steps are refused with ValueError.
    """
    from ..model.scenario.limits import MAX_STEPS
    h = _positive_finite("h", h)
    t_req = _positive_finite("t_end", t_end)
    dt = _positive_finite("output interval", output_interval)
    if t_req < h * (1 - GRID_RTOL):
        raise ValueError(f"t_end = {t_req:g} s is shorter than one time step (h = {h:g} s)")
    if not t_req / h <= MAX_STEPS:
        raise ValueError(f"t_end = {t_req:g} s with h = {h:g} s: {t_req / h:.3g} time steps, at "
                         f"most {MAX_STEPS:.3g} (at milliseconds per step, more than a day): "
                         f"use a longer step or a shorter t_end")
    if not dt / h <= MAX_STEPS:
        raise ValueError(f"output interval {dt:g} s: {dt / h:.3g} time steps of h = {h:g} s, at "
                         f"most {MAX_STEPS:.3g}")
    n_per = max(1, int(round(dt / h)))
    if abs(n_per * h - dt) > GRID_RTOL * dt:
        lo, hi = max(1, int(dt // h)) * h, (int(dt // h) + 1) * h
        raise ValueError(f"output interval {dt:g} s is not a whole number of time steps "
                         f"(h = {h:g} s): use {lo:g} s or {hi:g} s")
    n = int(math.ceil(t_req / h - GRID_RTOL))
    t_grid = n * h
    if abs(t_grid - t_req) <= GRID_RTOL * max(1.0, t_req):
        t_grid = t_req
    elif warn:
        warnings.warn(f"t_end = {t_req:.10g} s is not a whole number of time steps (h = {h:g} s): "
                      f"the run ends at t = {t_grid:.10g} s ({n} steps)", TimeGridWarning,
                      stacklevel=3)
    if warn and n_per * h > t_grid * (1 + GRID_RTOL):
        warnings.warn(f"output interval {n_per * h:g} s is longer than the run (t_end = "
                      f"{t_grid:g} s): only its start and its end are stored", TimeGridWarning,
                      stacklevel=3)
    return TimeGrid(t_end=t_grid, h=h, n_steps=n, output_interval=n_per * h,
                    steps_per_output=n_per, t_end_requested=t_req)
