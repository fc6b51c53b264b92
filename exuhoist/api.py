"""solve_static / simulate: choose a backend, return a Solution."""
from __future__ import annotations

import importlib

BACKENDS = ("numpy", "exudyn")


class NotBuiltError(NotImplementedError):
    """A backend (or a part of one) that does not exist yet."""


def _backend_module(backend: str, name: str):
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: allowed values are {', '.join(map(repr, BACKENDS))}")
    package = "reference" if backend == "numpy" else "plugin"
    try:
        return importlib.import_module(f"exuhoist.{package}.{name}")
    except ModuleNotFoundError as exc:
        if exc.name == f"exuhoist.{package}.{name}":
            raise NotBuiltError(f"the {backend} backend's {name.replace('_', ' ')} is not built yet "
                                f"(module exuhoist.{package}.{name} is missing)") from None
        raise


def solve_static(scenario, backend: str = "numpy", **options):
    """Static equilibrium of the hoist at t = 0; returns a :class:`~exuhoist.solution.StaticSolution`."""
    return _backend_module(backend, "static").solve_static(scenario, **options)


def simulate(scenario, t_end=None, backend: str = "numpy", progress: bool = True, **options):
    """Integrate the hoist over a trip from its static equilibrium; returns a
    :class:`~exuhoist.solution.Solution`. ``t_end`` defaults to ``scenario.t_end``."""
    if t_end is None:
        t_end = scenario.t_end
    if not t_end > 0:
        raise ValueError(f"t_end = {t_end!r}: must be positive")
    return _backend_module(backend, "run").simulate(scenario, t_end=t_end, progress=progress, **options)


def resume(run_dir, t_end=None, progress: bool = True, **options):
    """Continue the interrupted run stored in ``run_dir`` (``simulate(..., out_dir=run_dir)``),
    or extend a finished one to a later ``t_end``; returns the whole Solution from t = 0.
    Exudyn backend (the run folder records which backend wrote it)."""
    from pathlib import Path
    if not Path(run_dir).is_dir():
        raise FileNotFoundError(f"{run_dir}: no such run folder")
    if not (Path(run_dir) / "checkpoint.npz").exists():
        raise FileNotFoundError(f"{run_dir}/checkpoint.npz not found: only runs of the exudyn "
                                f"backend with an output folder can be resumed")
    return _backend_module("exudyn", "run").resume(run_dir, t_end=t_end, progress=progress,
                                                   **options)
