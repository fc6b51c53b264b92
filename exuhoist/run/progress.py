"""What a long run shows and keeps while it runs, the same for both backends.

- :class:`Progress`: the simulated time, the wall time and the ETA through tqdm, updated at
  most once per ``interval`` wall seconds (and always at the end): a bar on a terminal, one
  line per update otherwise (a log file).
- :class:`SavePolicy`: when the partial solution (``solution.partial.npz``) and the
  checkpoint (``checkpoint.npz``) are written: at the first output (so that a run killed
  early keeps its static state and its start), then at the first output at or after every
  ``every`` simulated seconds (default :data:`SAVE_EVERY` = 5 s; 0: at every output) and at
  the first output after ``wall_every`` wall seconds without a save (default
  :data:`SAVE_EVERY_WALL` = 300 s; None: off), whichever comes first. The simulated cadence
  does not depend on the machine; the wall cadence bounds what a kill can cost on a slow
  stretch. The next save time is computed, never counted up to, so a tiny ``every`` costs
  nothing (the run refuses one below its step, run/trip_run.py).
- :class:`SimulationError`: the integration stopped before t_end; its ``partial`` is the
  Solution up to the last output kept.
"""
from __future__ import annotations

import math
import sys
import time
from ..errors import SimulationError
from ..log import is_terminal, progress_line

__all__ = ["Progress", "SavePolicy", "SimulationError", "SAVE_EVERY", "SAVE_EVERY_WALL",
           "PARTIAL_NAME", "CHECKPOINT_NAME", "check_save_every"]

#: default simulated seconds between partial saves / checkpoints
SAVE_EVERY = 5.0
#: default wall seconds without a save after which the next output saves
SAVE_EVERY_WALL = 300.0
#: file name of the partial solution in a run folder
PARTIAL_NAME = "solution.partial.npz"
#: file name of the checkpoint in a run folder (Exudyn backend)
CHECKPOINT_NAME = "checkpoint.npz"


class Progress:
    """The run's progress: ``[label] t = ... / t_end s | wall ... s | ETA ... s``, through tqdm
    (log.py): on a terminal one bar redrawn in place, otherwise one line per update.

    t_start: the simulated time the run starts from (a resumed run's ETA counts from where
    it resumed); interval: wall seconds between updates (the last time, t >= t_end, is always
    shown and ends the bar)."""

    def __init__(self, enabled=True, label="exuhoist", t_start=0.0, interval=1.0):
        self.enabled, self.label = bool(enabled), str(label)
        self.t_start, self.interval = float(t_start), float(interval)
        self._last = None
        self._bar = None                # the open tqdm bar (a terminal)

    def end_line(self):
        """Close an open bar (the run stopped before t_end: what follows gets its own line)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __call__(self, t, t_end, wall, extra=""):
        """Report simulated time t of t_end after ``wall`` seconds since t_start."""
        if not self.enabled:
            return
        span = t_end - self.t_start
        frac = min(1.0, (t - self.t_start) / span) if span > 0 else 1.0
        now = time.perf_counter()
        if frac < 1.0 and self._last is not None and now - self._last < self.interval:
            return
        self._last = now
        eta = wall * (1 - frac) / frac if frac > 0 else float("nan")
        head = f"[{self.label}] t = {t:8.3f} / {t_end:g} s"
        tail = f"wall {wall:8.1f} s | ETA {eta:8.1f} s {extra}".rstrip()
        if not is_terminal():
            progress_line(f"{head} | {tail}")
            return
        from tqdm import tqdm
        if self._bar is None:
            self._bar = tqdm(total=1000, file=sys.stderr, leave=True, dynamic_ncols=True,
                             mininterval=0.0, bar_format="{desc} |{bar}| {postfix}")
        self._bar.set_description_str(head, refresh=False)
        self._bar.set_postfix_str(tail, refresh=False)
        self._bar.n = int(round(1000 * frac))
        self._bar.refresh()
        if frac >= 1.0:
            self.end_line()


class SavePolicy:
    """When a run writes its partial solution / checkpoint (see the module docstring).

    every: simulated seconds between saves (>= 0; 0: at every output); wall_every: wall
    seconds since the last save that also make one due (None: off); first: the first output
    saves too. ``due(t)`` at an output time t says whether to save there, ``saved(t)`` books a
    save made at t. The state (``next_save``) goes into a checkpoint, so that a resumed run
    saves where the uninterrupted one would have."""

    def __init__(self, every=SAVE_EVERY, wall_every=SAVE_EVERY_WALL, next_save=None, first=True):
        every = float(every)
        if not every >= 0.0:
            raise ValueError(f"save_every must be >= 0 simulated seconds, got {every!r}")
        if wall_every is not None and not float(wall_every) >= 0.0:
            raise ValueError(f"save_every_wall must be >= 0 wall seconds or None, got "
                             f"{wall_every!r}")
        self.every = every
        self.wall_every = None if wall_every is None else float(wall_every)
        if next_save is None:
            next_save = 0.0 if first else every
        self.next_save = float(next_save)
        self._last_wall = time.perf_counter()

    def due(self, t) -> bool:
        """Is a save due at the output time t?"""
        if t >= self.next_save - 1e-9 * max(1.0, abs(t)):
            return True
        return (self.wall_every is not None
                and time.perf_counter() - self._last_wall >= self.wall_every)

    def saved(self, t):
        """A save was made at time t: the next one is due at the first multiple of ``every``
        after t (or the next output when every = 0), computed in one step: an ``every`` far
        below t's resolution saves at every output instead of counting up."""
        self._last_wall = time.perf_counter()
        tol = 1e-9 * max(1.0, abs(t))
        if self.every <= 0 or self.next_save > t + tol:
            return
        q = (t + tol) / self.every
        nxt = (math.floor(q) + 1) * self.every if math.isfinite(q) else t
        self.next_save = nxt if nxt > t + tol else math.nextafter(t + tol, math.inf)


def check_save_every(save_every, h, where="save_every"):
    """Refuse (ValueError) a simulated save period that is neither 0 (every output) nor at
    least one time step h: saves are made at outputs, so a shorter period only asks for a
    save at every output in a slower way."""
    v = float(save_every)
    if v != 0.0 and not v >= float(h):
        raise ValueError(f"{where} = {save_every!r} s: below the time step h = {float(h):g} s; "
                         f"give 0 (a save at every output) or at least h")
