"""The shared half of a trip run: what ``simulate`` and ``resume`` do the same way on both
backends (PyBaMM's ``BaseSolver.solve`` is the model: one solve, the integration per backend).

A backend (plugin/run.py ``ExudynBackend``, reference/run.py ``NumpyBackend``) is a frozen
dataclass of its options; those both backends take (``loop_following``, ``remesh_interval``,
``chart_following``) are declared here once. It supplies only what differs:

- ``check(scenario)``: refuse before any work what it cannot run (NotBuiltError);
- ``build(scenario, grid, rho_inf, static)``: build the system from its static state and
  return a run/driver.py Stepper that can also ``restore`` a checkpoint's state, ``begin`` the
  integration, report its ``info`` and ``close``;
- ``read_checkpoint(run_dir)`` and ``from_meta(meta)`` for a resume.

:meth:`Backend.simulate` owns the rest: the time grid and the output times
(run/timegrid.py), the save periods, the trip's profile (a trip table is read and checked),
the memory and disk checks (run/resources.py), the run folder (run/runfolder.py: checked,
claimed, locked), the settings a checkpoint keeps (with the scenario's identity and the static
state, run/checkpoint_content.py), the output loop (run/driver.py ``drive``), the Solution's
info and the final save. :meth:`Backend.resume` checks a checkpoint before any work: its
identity, its integrity, the step, output interval and end time; and builds the hoist from the
static state it holds, without a static solve.
"""
from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from ..errors import NotBuiltError
from . import checkpoint_content
from .driver import RunState, drive
from .progress import (CHECKPOINT_NAME, PARTIAL_NAME, SAVE_EVERY, SAVE_EVERY_WALL, Progress,
                       SavePolicy, check_save_every)
from .timegrid import time_grid

__all__ = ["Backend", "check_resume"]


@dataclass(frozen=True)
class Backend:
    """Options both backends take.

    loop_following : bool or None
        True: move the balance rope's fine part V onto the loop at output times at least
        ``remesh_interval`` apart (MODEL.md s.4, "time-varying multi-segments"); None: where
        the mesh allows it (equal elements in parts I and IX) and no other mesh description is
        chosen; False: a fixed mesh.
    remesh_interval : float or None
        Least simulated time [s] between loop-following remeshes (None: every output interval).
    chart_following : bool or sequence of (t, psi)
        True: switch the frame's chart at an output when a tangent comes within 37 degrees of
        the chart's singular axis (kinematics.py "Charts"); a sequence of (t [s], psi [rad])
        forces those switches (at the first output at or after each t) and no others.
    """
    loop_following: bool | None = None
    remesh_interval: float | None = None
    chart_following: object = True

    #: the backend's name in run folders and messages ("exudyn" / "numpy")
    name: ClassVar[str] = ""
    #: the options that shape the state a checkpoint holds (the built system and how its
    #: discretisation adapts); a resume with other values is refused
    state_options: ClassVar[tuple] = ("loop_following", "remesh_interval", "chart_following")

    def __post_init__(self):
        cf = self.chart_following
        if not isinstance(cf, bool):
            try:
                pairs = [(float(t), float(p)) for t, p in cf]
            except (TypeError, ValueError):
                raise ValueError(f"chart_following = {cf!r}: True, False or a list of "
                                 f"(t, psi) pairs") from None
            object.__setattr__(self, "chart_following", pairs)
        if self.remesh_interval is not None and not float(self.remesh_interval) > 0:
            raise ValueError(f"remesh_interval = {self.remesh_interval!r}: a positive number "
                             f"of seconds or None")

    # ------------------------------------------------------------------ what a backend supplies
    def check(self, scenario):
        """Refuse, before any work, a scenario this backend cannot run (NotBuiltError)."""

    def build(self, scenario, grid, *, rho_inf=None, static=None):
        """The backend's Stepper for a run of ``scenario`` on ``grid`` from its static state."""
        raise NotBuiltError(f"backend {self.name!r} cannot integrate a trip")

    @classmethod
    def read_checkpoint(cls, run_dir):
        """(snapshot, meta, partial Solution) of a run folder this backend wrote."""
        raise NotBuiltError(f"backend {cls.name!r} writes no checkpoints")

    @classmethod
    def from_meta(cls, meta) -> "Backend":
        """The backend with the options stored in a checkpoint's meta."""
        stored = meta.get("backend_options")
        if stored is None:                      # a checkpoint written before they were stored
            stored = {k: meta[k] for k in ("loop_following", "remesh_interval",
                                           "chart_following") if k in meta}
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in stored.items() if k in names})

    def options(self) -> dict:
        """The options that differ from the defaults, JSON-able values only (a checkpoint keeps
        them; ``complete`` is False when one could not be kept)."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, list):
                v = [list(x) for x in v]
            try:
                json.dumps(v)
            except TypeError:
                continue
            out[f.name] = v
        return out

    def options_complete(self) -> bool:
        """Every option is kept by ``options`` (a resume rebuilds this backend exactly)."""
        return len(self.options()) == len(dataclasses.fields(self))

    # ------------------------------------------------------------------ the shared half
    def simulate(self, scenario, t_end=None, *, progress=True, out_dir=None, force=False,
                 h=None, rho_inf=None, output_interval=None, save_every=SAVE_EVERY,
                 save_every_wall=SAVE_EVERY_WALL, static=None):
        """Integrate the hoist from its static equilibrium at t = 0 to ``t_end``; see
        exuhoist.simulate for the parameters. Returns a Solution."""
        from ..files import run_lock
        from ..model.trip import plan_profile
        from . import runfolder
        from .resources import check_run, disk_bytes
        if t_end is None:
            t_end = scenario.t_end
        self.check(scenario)
        sv = scenario.solver
        grid = time_grid(t_end, sv.h if h is None else h,
                         scenario.output.interval if output_interval is None else output_interval)
        check_save_every(save_every, grid.h)
        plan_profile(scenario.trip)         # a trip table read and checked before any work
        check_run(scenario, grid.t_end, grid.output_interval)
        run = dict(progress=progress, save_every=save_every, save_every_wall=save_every_wall,
                   rho_inf=rho_inf, static=static)
        if out_dir is None:
            return self._run(scenario, grid, **run)
        runfolder.prepare(out_dir, need_bytes=disk_bytes(scenario, grid.t_end,
                                                          grid.output_interval))
        with run_lock(out_dir):
            scenario = runfolder.keep_table(out_dir, scenario)
            runfolder.claim(out_dir, scenario, force=force)
            for name in (CHECKPOINT_NAME, PARTIAL_NAME):   # of an earlier run: this one
                stale = Path(out_dir) / name                # starts again from t = 0
                if stale.is_file():
                    stale.unlink()
            return self._run(scenario, grid, out_dir=Path(out_dir), **run)

    @classmethod
    def resume(cls, run_dir, t_end=None, *, backend=None, progress=True, save_every=SAVE_EVERY,
               save_every_wall=SAVE_EVERY_WALL, static=None):
        """Continue the interrupted run in ``run_dir`` (or extend a finished one) to ``t_end``
        (None: the run's), with the run's step and output interval, on ``backend`` (None: this
        backend with the options the run stored); returns the whole Solution from t = 0.
        Everything is checked before any work (the module docstring); the hoist is built from
        the checkpoint's static state (``static``: the caller's instead)."""
        snap, meta, part = cls.read_checkpoint(run_dir)
        sc = part.scenario
        if sc.balance_rope.count > 1 or sc.balance_rope.ropes:
            raise ValueError(f"{run_dir}: resuming a run with several balance ropes "
                             f"(balance_rope.count > 1) is not built; run it again")
        if not sc.hoisting_ropes.tension_balancing:
            raise ValueError(f"{run_dir}: resuming a run with separate hoisting ropes "
                             f"(hoisting_ropes.tension_balancing = false) is not built; run it "
                             f"again")
        if part.backend != cls.name:
            raise ValueError(f"{run_dir} holds a {part.backend!r} run; resume it with that "
                             f"backend")
        given = backend
        if backend is None:
            if not meta.get("backend_options_complete", True):
                raise ValueError(f"{run_dir}: the run's {cls.name} options could not all be "
                                 f"stored (an object among them); pass the backend to resume "
                                 f"with")
            backend = cls.from_meta(meta)
        elif type(backend) is not cls:
            raise ValueError(f"{run_dir} holds a {cls.name!r} run; resume it with that backend "
                             f"(got {type(backend).__name__})")
        if given is not None:
            checkpoint_content.check_options(meta, given, Path(run_dir) / CHECKPOINT_NAME)
        state = RunState.from_meta(meta, snap, records=part)
        t_end = float(meta["t_end"] if t_end is None else t_end)
        grid = time_grid(t_end, meta["h"], meta["output_interval"])
        check_save_every(save_every, grid.h)
        check_resume(state, grid, grid.output_times())
        if static is None:
            static = checkpoint_content.static_from_checkpoint(snap, meta, sc)
        return backend._run(sc, grid, progress=progress, out_dir=Path(run_dir),
                            save_every=save_every, save_every_wall=save_every_wall,
                            rho_inf=meta.get("rho_inf"), static=static, state=state)

    def _run(self, scenario, grid, *, progress, save_every, save_every_wall, rho_inf, static,
             out_dir=None, state=None):
        wall0 = time.perf_counter()
        stepper = self.build(scenario, grid, rho_inf=rho_inf, static=static)
        wall_start = time.perf_counter() - wall0
        remesh_dt = (grid.output_interval if self.remesh_interval is None
                     else float(self.remesh_interval))
        times = grid.output_times()
        saves = SavePolicy(save_every, save_every_wall,
                           next_save=None if state is None else state.next_save)
        resumed = state is not None
        if resumed:
            stepper.restore(state)
        else:
            state = RunState(next_check=remesh_dt)
        static_used = getattr(stepper, "static", None)
        state.extra_arrays = checkpoint_content.static_arrays(static_used)
        state.settings = dict(t_end=float(grid.t_end), h=float(grid.h),
                              output_interval=float(grid.output_interval),
                              loop_following=stepper.loop_following,
                              remesh_interval=float(remesh_dt),
                              chart_following=self.chart_following,
                              backend_options=self.options(),
                              backend_options_complete=self.options_complete(),
                              **checkpoint_content.identity(scenario, self, out_dir),
                              **checkpoint_content.static_meta(static_used),
                              **stepper.settings())
        stepper.begin(state)
        base_info = dict(stepper.base_info, wall_time_build=wall_start,
                         h=float(grid.h), output_interval=float(grid.output_interval),
                         t_end=float(grid.t_end), t_end_requested=grid.t_end_requested)
        if resumed:
            base_info.update(resumed_from=float(state.resumed_from))
        try:
            drive(stepper, stepper.recorder, times, state, saves=saves,
                  progress=Progress(progress, stepper.label, state.t), out_dir=out_dir,
                  base_info=base_info,
                  remesh_every=remesh_dt if stepper.loop_following else None, signals=True)
        finally:
            stepper.close()
        wall_int = state.wall_integration
        info = dict(base_info, **stepper.info(state))
        steps = int(info["steps"])
        newton, jac = state.counts
        info.update(wall_time=time.perf_counter() - wall0, wall_time_integration=wall_int,
                    wall_per_simulated_second=wall_int / max(grid.t_end, 1e-300),
                    newton_iterations=int(newton), newton_iterations_per_step=newton / max(steps, 1),
                    jacobians=int(jac), acceleration_jumps_crossed=list(state.crossed))
        sol = stepper.recorder.solution(info, charts=state.charts)
        if out_dir is not None:
            out_dir.mkdir(parents=True, exist_ok=True)
            sol.save(out_dir / "solution.npz")          # before the partial file goes
            state.settings["finished"] = True
            stepper.checkpoint(out_dir, state)          # a finished run can be extended
            partial = out_dir / PARTIAL_NAME
            if partial.exists():
                partial.unlink()
        return sol


def check_resume(state, grid, times):
    """A checkpoint's state continues on ``grid``: the same step and output interval, an end
    time after the checkpoint's, and the checkpoint on the output grid."""
    set0 = state.settings
    if (abs(set0["output_interval"] - grid.output_interval) > 1e-12
            or abs(set0["h"] - grid.h) > 1e-15):
        raise ValueError(f"resume: the run used h = {set0['h']:g} s and output interval "
                         f"{set0['output_interval']:g} s; got {grid.h:g} s and "
                         f"{grid.output_interval:g} s")
    if not grid.t_end > state.t + 0.5 * grid.h:
        raise ValueError(f"resume: the run already reached t = {state.t:g} s >= t_end = "
                         f"{grid.t_end:g} s (pass a later t_end to extend it)")
    if state.k_out and abs(times[state.k_out - 1] - state.t) > 1e-9 * grid.h:
        raise ValueError(f"resume: the run ended at t = {state.t:g} s, off its output grid "
                         f"(every {grid.output_interval:g} s); it cannot be extended")
