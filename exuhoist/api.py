"""The public entry points of a hoist computation: solve_static, simulate and resume.

Each takes its backend by name ("exudyn": the Exudyn plugin, the default; "numpy": the NumPy
reference) or as a backend object carrying its own options (``ExudynBackend(moving_mesh=False)``,
``NumpyBackend(reuse_jacobian=True)``); backends.py resolves either.
"""
from __future__ import annotations

from pathlib import Path

from .backends import backend_class, backend_module, backend_name, get_backend
from .run.progress import SAVE_EVERY, SAVE_EVERY_WALL

__all__ = ["solve_static", "simulate", "resume"]


def solve_static(scenario, backend="exudyn", **options):
    """Static equilibrium of the hoist at t = 0.

    Parameters
    ----------
    scenario : Scenario
        The hoist.
    backend : str or Backend, default "exudyn"
        "exudyn" (the plugin), "numpy" (the reference), or a backend object (its name is used).
    **options
        Keywords of the backend's static solve (plugin.static.solve_static:
        ``load_steps``, ...; reference.static.solve_static: ``max_iterations``, ...).

    Returns
    -------
    StaticSolution
        The balance rope's static state with the solve's info.

    Raises
    ------
    ValueError
        An unknown backend.
    ResourceError
        When the mesh would not fit in memory.
    NotBuiltError
        A scenario the backend cannot solve (several balance ropes with separate hoisting
        ropes on the numpy backend).
    StaticSolveError
        When the static iteration does not converge (the message says what to try).
    """
    from .run.resources import check_run
    name = backend_name(backend)
    backend_class(name)().check(scenario)
    check_run(scenario, dynamic=False)
    return backend_module(name, "static").solve_static(scenario, **options)


def simulate(scenario, t_end=None, backend="exudyn", progress=True, *, out_dir=None,
             force=False, h=None, rho_inf=None, output_interval=None, save_every=SAVE_EVERY,
             save_every_wall=SAVE_EVERY_WALL, static=None):
    """Integrate the hoist over a trip from its static equilibrium at t = 0.

    Checked before any work: the time grid (run/timegrid.py), the memory the run needs
    (run/resources.py), and with ``out_dir`` the run folder (run/runfolder.py: writable, not
    holding another scenario's results unless ``force``, locked for the run; the checkpoint and
    partial solution of an earlier run there are removed, as this one starts again from t = 0).

    Parameters
    ----------
    scenario : Scenario
        The hoist, its trip, solver and output settings.
    t_end : float, default None
        End time [s] (None: scenario.t_end), moved up to a whole number of steps.
    backend : str or Backend, default "exudyn"
        "exudyn" or "numpy" with their default options, or a backend object carrying its
        options: ``ExudynBackend(...)`` (plugin/run.py), ``NumpyBackend(...)``
        (reference/run.py).
    progress : bool, default True
        A progress line on stderr.
    out_dir : str or pathlib.Path, default None
        Run folder: ``solution.partial.npz`` and ``checkpoint.npz`` at the first output, then
        at the first output after every ``save_every`` simulated seconds or after
        ``save_every_wall`` wall seconds without a save, whichever comes first, on Ctrl-C /
        SIGTERM and on a failure; ``solution.npz`` at the end. None: nothing is written.
    force : bool, default False
        Replace the results of another scenario in ``out_dir``.
    h : float, default None
        Time step [s] (None: scenario.solver.h).
    rho_inf : float, default None
        Generalized-alpha spectral radius at infinity (None: scenario.solver.rho_inf).
    output_interval : float, default None
        Output interval [s] (None: scenario.output.interval); a whole number of steps.
    save_every : float, default 5
        Simulated seconds between saves to out_dir: 0 (at every output) or at least the step.
    save_every_wall : float, default 300
        Wall seconds without a save after which out_dir is saved too (None: no such saves).
    static : StaticSolution, default None
        The static state to start from (None: solved here); the checkpoints keep it, so a
        resume needs no static solve.

    Returns
    -------
    Solution
        The outputs at every output time; ``info`` holds the static offsets and loads, the
        solver statistics (steps, Newton iterations, Jacobians, wall times) and the records
        of remeshes and chart switches.

    Raises
    ------
    ValueError
        Bad settings (the time grid, a save period below the step, a backend option), a trip
        table that cannot be read or leaves the ropes (ScenarioError), or a run folder in use,
        holding another scenario or short of disk space (RunFolderError).
    ResourceError
        When the run would not fit in memory.
    NotBuiltError
        A scenario the backend cannot run.
    SimulationError
        When the integration stops before t_end; its ``partial`` holds the Solution up to the
        last output kept (also in out_dir).
    """
    return get_backend(backend).simulate(
        scenario, t_end, progress=progress, out_dir=out_dir, force=force, h=h, rho_inf=rho_inf,
        output_interval=output_interval, save_every=save_every, save_every_wall=save_every_wall,
        static=static)


def resume(run_dir, t_end=None, progress=True, *, backend=None, save_every=SAVE_EVERY,
           save_every_wall=SAVE_EVERY_WALL, static=None):
    """Continue the interrupted run stored in ``run_dir``, or extend a finished one.

    The backend is the one that wrote the run (the checkpoint's meta, else the stored
    solution's); the hoist is rebuilt from the stored scenario and the checkpoint's static
    state (no static solve), put into the checkpoint's state and integrated on with the run's
    step and output interval. Before any work the checkpoint is checked: it must be the stored
    solution's run (the scenario's SHA-256), whole (state vectors of the run's size, finite),
    and not already at t_end.

    Parameters
    ----------
    run_dir : str or pathlib.Path
        The folder ``simulate(..., out_dir=run_dir)`` wrote.
    t_end : float, default None
        End time [s] (None: the run's own).
    progress : bool, default True
        A progress line on stderr.
    backend : Backend, default None
        The backend object to continue with (of the run's backend, with the run's
        state-shaping options; None: the options the run stored).
    save_every, save_every_wall : float
        As in simulate.
    static : StaticSolution, default None
        The run's static state, if the caller has it (None: the checkpoint's; solved again
        only for a checkpoint without one).

    Returns
    -------
    Solution
        The whole Solution from t = 0.

    Raises
    ------
    FileNotFoundError
        When run_dir holds no resumable run.
    ValueError
        A damaged checkpoint, one of another run (another scenario than the stored
        solution's), a run of another backend or other state-shaping options than
        ``backend``, a t_end the run already reached, a save period below the step, or a
        scenario whose rebuilt hoist does not fit the checkpoint.
    SimulationError
        As simulate.
    """
    from . import files
    from .run import runfolder
    from .run.driver import checkpoint_backend
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FileNotFoundError(f"{run_dir}: no such run folder")
    if not (run_dir / "checkpoint.npz").exists():
        raise FileNotFoundError(_no_checkpoint(run_dir))
    name = checkpoint_backend(run_dir)
    cls = backend_class(name if name in ("exudyn", "numpy") else "exudyn")
    runfolder.prepare(run_dir)
    with files.run_lock(run_dir):
        return cls.resume(run_dir, t_end, backend=backend, progress=progress,
                          save_every=save_every, save_every_wall=save_every_wall, static=static)


def _no_checkpoint(run_dir) -> str:
    """Why a run folder without checkpoint.npz cannot be resumed."""
    from .results.format import read_member
    for name in ("solution.partial.npz", "solution.npz"):
        f = run_dir / name
        if f.is_file():
            try:
                backend = str(read_member(f, "backend"))
            except Exception:          # noqa: BLE001 - only for the message
                backend = "?"
            if backend == "numpy":
                return (f"{run_dir} holds a run of the numpy backend ({name}) but no "
                        f"checkpoint.npz: runs of several balance ropes, of separate hoisting "
                        f"ropes or with a given system, initial state, trip or static solution "
                        f"write none, or the checkpoint was "
                        f"removed; run it again")
            return (f"{run_dir} has {name} but no checkpoint.npz: the checkpoint was removed or "
                    f"the run was written by an older exuhoist; run it again")
    return (f"{run_dir} holds no checkpoint.npz: no run was made here, or it was stopped (killed) "
            f"before its first checkpoint (written at the first output, then every "
            f"save_every simulated seconds, 5 by default, and on Ctrl-C or SIGTERM); run it "
            f"again")
