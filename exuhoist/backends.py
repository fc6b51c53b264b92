"""The backend registry: a backend's name -> its modules. Nothing else dispatches on a
backend's name.

"exudyn": the Exudyn plugin (exuhoist/plugin/), "numpy": the NumPy reference
(exuhoist/reference/). Each supplies the modules ``static`` (solve_static), ``run``
(simulate, resume) and ``linearise`` (linear_system)."""
from __future__ import annotations

import importlib

from .errors import NotBuiltError

__all__ = ["BACKENDS", "check_backend", "backend_module"]

BACKENDS = ("numpy", "exudyn")
_PACKAGES = {"numpy": "reference", "exudyn": "plugin"}


def check_backend(backend) -> str:
    """``backend`` if it names a backend, else ValueError listing the names."""
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: allowed values are "
                         f"{', '.join(map(repr, BACKENDS))}")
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
