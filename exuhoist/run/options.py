"""Options of ``simulate`` as objects: the ones both backends take, and each backend's own.

``exuhoist.simulate(sc, solver=SolverOptions(h=0.005), output=OutputOptions(out_dir="run"),
backend_options=ExudynOptions(moving_mesh=False))`` is the same call as
``exuhoist.simulate(sc, h=0.005, out_dir="run", moving_mesh=False)``. A field left at None
takes the backend's default (documented in ``plugin.run.simulate`` and
``reference.run.simulate``); an option given twice, or a backend's options passed to the
other backend, is an error.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

__all__ = ["SolverOptions", "OutputOptions", "ExudynOptions", "NumpyOptions", "merge_options"]


class _Options:
    def keywords(self) -> dict:
        """The keywords of ``simulate`` this object sets (its fields that are not None)."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name == "system_options":
                out.update(v or {})
            elif v is not None:
                out[f.name] = v
        return out


@dataclass(frozen=True)
class SolverOptions(_Options):
    """Time integration, both backends: step h [s] and the generalized-alpha spectral radius
    rho_inf (None: scenario.solver)."""
    h: float | None = None
    rho_inf: float | None = None


@dataclass(frozen=True)
class OutputOptions(_Options):
    """What a run keeps, both backends: output_interval [s] (None: scenario.output.interval),
    out_dir (the run folder: partial solution, checkpoint, solution.npz), save_every
    [simulated s] and save_every_wall [wall s] between partial saves (progress.SavePolicy)."""
    output_interval: float | None = None
    out_dir: object = None
    save_every: float | None = None
    save_every_wall: float | None = None


@dataclass(frozen=True)
class ExudynOptions(_Options):
    """The Exudyn backend's own options (plugin.run.simulate)."""
    newton_rtol: float | None = None
    newton_atol: float | None = None
    modified_newton: object = None
    static: object = None
    verbose: int | None = None
    hoist_options: dict | None = None
    loop_following: bool | None = None
    remesh_interval: float | None = None
    chart_following: object = None
    moving_mesh: bool | None = None
    newton_options: dict | None = None

    backend = "exudyn"


@dataclass(frozen=True)
class NumpyOptions(_Options):
    """The NumPy reference's own options (reference.run.simulate); system_options go to its
    HoistSystem (e.g. quadratic_velocity=False)."""
    reuse_jacobian: bool | None = None
    system: object = None
    initial: object = None
    initial_friction: str | None = None
    start: str | None = None
    loop_following: bool | None = None
    remesh_interval: float | None = None
    remesh_acceleration: str | None = None
    chart_following: object = None
    system_options: dict = field(default_factory=dict)

    backend = "numpy"


def merge_options(backend, keywords, solver=None, output=None, backend_options=None) -> dict:
    """The keywords of simulate from the option objects and the plain keywords; ValueError for
    an object of the wrong kind, another backend's options, or an option given twice."""
    merged = {}
    for name, obj, kind in (("solver", solver, SolverOptions), ("output", output, OutputOptions),
                            ("backend_options", backend_options,
                             (ExudynOptions, NumpyOptions))):
        if obj is None:
            continue
        if not isinstance(obj, kind):
            kinds = kind if isinstance(kind, tuple) else (kind,)
            raise ValueError(f"{name} = {obj!r}: expected "
                             f"{' or '.join(k.__name__ for k in kinds)}")
        if name == "backend_options" and obj.backend != backend:
            raise ValueError(f"backend_options = {type(obj).__name__}(...) is for the {obj.backend} "
                             f"backend, the run uses backend={backend!r}")
        for k, v in obj.keywords().items():
            if k in merged:
                raise ValueError(f"option {k} given twice")
            merged[k] = v
    twice = sorted(set(merged) & set(keywords))
    if twice:
        raise ValueError(f"option {', '.join(twice)} given twice (as a keyword and in an "
                         f"options object)")
    return {**merged, **keywords}
