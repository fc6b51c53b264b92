"""What a long run shows and keeps while it runs, the same for both backends.

- :class:`Progress`: one line on stderr with the simulated time, the wall time and the ETA,
  redrawn at most once per ``interval`` wall seconds (and always at the end).
- :class:`SavePolicy`: when the partial solution (``solution.partial.npz``) and, for the
  Exudyn backend, the checkpoint (``checkpoint.npz``) are written. The cadence is in
  SIMULATED seconds: at the first output at or after every ``every`` simulated seconds
  (default :data:`SAVE_EVERY` = 5 s; 0: at every output), so that where a run saves does not
  depend on the machine's speed or load; ``wall_every`` wall seconds since the last save
  (default None: off) add saves on a slow stretch.
- :class:`SimulationError`: the integration stopped before t_end; its ``partial`` is the
  Solution up to the last output kept.
"""
from __future__ import annotations

import sys
import time
from ..errors import SimulationError

__all__ = ["Progress", "SavePolicy", "SimulationError", "SAVE_EVERY", "PARTIAL_NAME",
           "CHECKPOINT_NAME"]

#: default simulated seconds between partial saves / checkpoints
SAVE_EVERY = 5.0
#: file name of the partial solution in a run folder
PARTIAL_NAME = "solution.partial.npz"
#: file name of the checkpoint in a run folder (Exudyn backend)
CHECKPOINT_NAME = "checkpoint.npz"


class Progress:
    """One line on stderr: ``[label] t = ... / t_end s | wall ... s | ETA ... s``.

    t_start: the simulated time the run starts from (a resumed run's ETA counts from where
    it resumed); interval: wall seconds between redraws (the last time, t >= t_end, is always
    drawn and ends the line)."""

    def __init__(self, enabled=True, label="exuhoist", t_start=0.0, interval=1.0):
        self.enabled, self.label = bool(enabled), str(label)
        self.t_start, self.interval = float(t_start), float(interval)
        self._last = None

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
        sys.stderr.write(f"\r[{self.label}] t = {t:8.3f} / {t_end:g} s | wall {wall:8.1f} s | "
                         f"ETA {eta:8.1f} s {extra}")
        if frac >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()


class SavePolicy:
    """When a run writes its partial solution / checkpoint (see the module docstring).

    every: simulated seconds between saves (>= 0; 0: at every output); wall_every: wall
    seconds since the last save that also make one due (None: off). ``due(t)`` at an output
    time t says whether to save there, ``saved(t)`` books a save made at t. The state
    (``next_save``) goes into a checkpoint, so that a resumed run saves where the
    uninterrupted one would have."""

    def __init__(self, every=SAVE_EVERY, wall_every=None, next_save=None):
        every = float(every)
        if not every >= 0.0:
            raise ValueError(f"save_every must be >= 0 simulated seconds, got {every!r}")
        if wall_every is not None and not float(wall_every) >= 0.0:
            raise ValueError(f"save_every_wall must be >= 0 wall seconds or None, got "
                             f"{wall_every!r}")
        self.every = every
        self.wall_every = None if wall_every is None else float(wall_every)
        self.next_save = every if next_save is None else float(next_save)
        self._last_wall = time.perf_counter()

    def due(self, t) -> bool:
        """Is a save due at the output time t?"""
        if t >= self.next_save - 1e-9 * max(1.0, abs(t)):
            return True
        return (self.wall_every is not None
                and time.perf_counter() - self._last_wall >= self.wall_every)

    def saved(self, t):
        """A save was made at time t: the next one is due at the first multiple of ``every``
        after t (or the next output when every = 0)."""
        self._last_wall = time.perf_counter()
        tol = 1e-9 * max(1.0, abs(t))
        while self.every > 0 and self.next_save <= t + tol:
            self.next_save += self.every


