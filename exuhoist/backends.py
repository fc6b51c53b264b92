"""The backend registry: a backend's name or object -> the backend. Nothing else dispatches
on a backend's name.

"exudyn": the Exudyn plugin (exuhoist/plugin/, ``ExudynBackend``), "numpy": the NumPy
reference (exuhoist/reference/, ``NumpyBackend``). Each supplies the modules ``static``
(solve_static), ``run`` (its Backend class) and ``linearise`` (linear_system)."""
from __future__ import annotations

import importlib

from .errors import NotBuiltError

__all__ = ["BACKENDS", "check_backend", "backend_module", "backend_class", "get_backend",
           "backend_name"]

BACKENDS = ("numpy", "exudyn")
_PACKAGES = {"numpy": "reference", "exudyn": "plugin"}
_CLASSES = {"numpy": "NumpyBackend", "exudyn": "ExudynBackend"}


def check_backend(backend) -> str:
    """``backend`` if it names a backend, else ValueError listing the names."""
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: allowed values are "
                         f"{', '.join(map(repr, BACKENDS))}, or an ExudynBackend / "
                         f"NumpyBackend object")
    return backend


def backend_module(backend: str, name: str):
    """The backend's module ``name`` (static, run, linearise); NotBuiltError when the backend
    has none."""
    package = _PACKAGES[check_backend(backend)]
    try:
        return importlib.import_module(f"exuhoist.{package}.{name}")
    except ModuleNotFoundError as exc:
        if exc.name == f"exuhoist.{package}.{name}":
            raise NotBuiltError(f"the {backend} backend's {name.replace('_', ' ')} is not built yet "
                                f"(module exuhoist.{package}.{name} is missing)") from None
        raise


def backend_class(name: str):
    """The Backend class (run/trip_run.py) of the backend ``name``."""
    return getattr(backend_module(name, "run"), _CLASSES[name])


def get_backend(backend):
    """A Backend object: ``backend`` itself, or the named backend with its default options."""
    if isinstance(backend, str):
        return backend_class(backend)()
    from .run.trip_run import Backend
    if isinstance(backend, Backend):
        return backend
    return backend_class(check_backend(backend))()


def backend_name(backend) -> str:
    """The name of a backend given by name or object."""
    return backend if isinstance(backend, str) and check_backend(backend) else get_backend(backend).name
