"""solve_static / simulate: choose a backend, return a Solution."""
from __future__ import annotations

from pathlib import Path
from .backends import BACKENDS, backend_module as _backend_module
from .errors import NotBuiltError

def _backend_options(backend):
    """The keywords ``simulate(backend=...)`` passes on: the backend's own, and for the
    reference those of its HoistSystem."""
    import inspect
    params = inspect.signature(_backend_module(backend, "run").simulate).parameters
    names = {n for n, p in params.items() if p.kind is not p.VAR_KEYWORD and not n.startswith("_")}
    var = [n for n, p in params.items() if p.kind is p.VAR_KEYWORD]
    if var == ["system_options"]:       # the reference passes them to its HoistSystem
        from .reference.system import HoistSystem
        names |= set(inspect.signature(HoistSystem.__init__).parameters) - {"self"}
    elif var:
        return None                     # a backend that takes any keyword
    return names - {"scenario", "t_end", "progress", "state"}   # state: resume's run state


def _check_options(backend, options):
    """Every keyword of ``simulate`` is one the chosen backend takes: a keyword of the other
    backend, or a misspelt one, is refused before any work instead of being ignored."""
    names = _backend_options(backend)
    unknown = [] if names is None else sorted(set(options) - names)
    if unknown:
        other = "exudyn" if backend == "numpy" else "numpy"
        theirs = [n for n in unknown if n in (_backend_options(other) or ())]
        hint = f" ({', '.join(theirs)}: an option of the {other} backend)" if theirs else ""
        raise ValueError(f"simulate(backend={backend!r}) takes no option "
                         f"{', '.join(unknown)}{hint}; its options: {', '.join(sorted(names))}")


def _check_rope_set(scenario, backend):
    """Several balance ropes (or per-rope overrides) in the NumPy reference: static and
    dynamic solves are built (reference/rope_set.py); with separate hoisting ropes
    (hoisting_ropes.tension_balancing = false) they are not (the linearisation of a set is
    refused in both backends: linearise)."""
    from .model.rope_set import is_rope_set
    if backend != "numpy" or not is_rope_set(scenario):
        return
    if not scenario.hoisting_ropes.tension_balancing:
        raise NotBuiltError("several balance ropes (balance_rope.count > 1 or "
                            "balance_rope.ropes) together with separate hoisting ropes "
                            "(hoisting_ropes.tension_balancing = false) are not built in the "
                            "numpy backend: use backend=\"exudyn\"")


def solve_static(scenario, backend: str = "exudyn", **options):
    """Static equilibrium of the hoist at t = 0; returns a :class:`~exuhoist.results.solution.StaticSolution`.
    backend: "exudyn" (default, the plugin) or "numpy" (the reference).
    Refused (resources.ResourceError) when the mesh would not fit in memory."""
    from .run.resources import check_run
    _check_rope_set(scenario, backend)
    if backend in BACKENDS:
        check_run(scenario, dynamic=False)
    return _backend_module(backend, "static").solve_static(scenario, **options)


def simulate(scenario, t_end=None, backend: str = "exudyn", progress: bool = True, *,
             force: bool = False, solver=None, output=None, backend_options=None, **options):
    """Integrate the hoist over a trip from its static equilibrium; returns a
    :class:`~exuhoist.results.solution.Solution`. ``t_end`` defaults to ``scenario.t_end``; backend:
    "exudyn" (default, the plugin) or "numpy" (the reference).

    Checked before any work: the time grid (timegrid.py), the memory the run needs
    (resources.py), and with ``out_dir`` the output folder (runfolder.py: writable, not holding
    another scenario's results unless ``force``, locked for the run; the checkpoint and partial
    solution of an earlier run there are removed, as this one starts again from t = 0). With
    ``out_dir`` the Solution is written there as ``solution.npz`` at the end.

    The options may also be given as objects (exuhoist/run/options.py): ``solver``
    (SolverOptions: h, rho_inf), ``output`` (OutputOptions: output_interval, out_dir,
    save_every, save_every_wall) and ``backend_options`` (ExudynOptions or NumpyOptions, the
    backend's own); an option given twice is an error, as is one the backend does not take."""
    from . import files
    from .run import runfolder
    from .run.resources import check_run
    from .run.timegrid import time_grid
    if t_end is None:
        t_end = scenario.t_end
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: allowed values are {', '.join(map(repr, BACKENDS))}")
    from .run.options import merge_options
    options = merge_options(backend, options, solver, output, backend_options)
    _check_rope_set(scenario, backend)
    sv = scenario.solver
    grid = time_grid(t_end, options.get("h") or sv.h,
                     options.get("output_interval") or scenario.output.interval, warn=False)
    check_run(scenario, grid.t_end, grid.output_interval)
    out_dir = options.get("out_dir")
    if out_dir is None:
        _check_options(backend, options)
        return _backend_module(backend, "run").simulate(scenario, t_end=t_end, progress=progress, **options)
    from .run.resources import output_bytes
    runfolder.prepare(out_dir, need_bytes=2 * output_bytes(scenario, grid.t_end,
                                                            grid.output_interval))
    _check_options(backend, options)
    with files.run_lock(out_dir):
        runfolder.claim(out_dir, scenario, force=force)
        for name in ("checkpoint.npz", "solution.partial.npz"):   # of an earlier run: this
            stale = Path(out_dir) / name                           # one starts again from t = 0
            if stale.is_file():
                stale.unlink()
        return _backend_module(backend, "run").simulate(scenario, t_end=t_end, progress=progress, **options)


def resume(run_dir, t_end=None, progress: bool = True, **options):
    """Continue the interrupted run stored in ``run_dir`` (``simulate(..., out_dir=run_dir)``),
    or extend a finished one to a later ``t_end``; returns the whole Solution from t = 0.
    The backend is the one that wrote the run (the checkpoint's meta, else the stored
    solution's ``backend``): plugin.run.resume or reference.run.resume."""
    from pathlib import Path
    from . import files
    from .run import runfolder
    from .run.driver import checkpoint_backend
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FileNotFoundError(f"{run_dir}: no such run folder")
    if not (run_dir / "checkpoint.npz").exists():
        raise FileNotFoundError(_no_checkpoint(run_dir))
    backend = checkpoint_backend(run_dir)
    module = _backend_module(backend if backend in BACKENDS else "exudyn", "run")
    runfolder.prepare(run_dir)
    with files.run_lock(run_dir):
        return module.resume(run_dir, t_end=t_end, progress=progress, **options)


def _no_checkpoint(run_dir) -> str:
    """Why a run folder without checkpoint.npz cannot be resumed."""
    import numpy as np
    for name in ("solution.partial.npz", "solution.npz"):
        f = run_dir / name
        if f.is_file():
            try:
                with np.load(f, allow_pickle=False) as z:
                    backend = str(z["backend"])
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
            f"before its first checkpoint (written every save_every simulated seconds, 5 by "
            f"default, and on Ctrl-C or SIGTERM); run it again")
