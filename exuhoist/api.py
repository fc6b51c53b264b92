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
