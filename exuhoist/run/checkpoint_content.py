"""What the shared half of a run adds to every backend's checkpoint, and what a resume checks
of it before any work.

- **Identity**: the SHA-256 of the scenario's TOML (``Scenario.to_toml``, with the text
  itself) and of the backend options that shape the state (the built system and how its
  discretisation adapts: ``Backend.state_options``). A resume refuses a checkpoint whose
  scenario is not the one of the run's stored solution (a checkpoint copied in from another
  run) or whose options are not the backend's it continues with, naming both.
- **Integrity**: every array of the shape and dtype the writer recorded in the meta; the
  state vectors a step starts from (coordinates, velocities, accelerations) of the run's
  coordinate count and finite; the time and output index in range. A checkpoint that fails
  is damaged: it is refused, never taken for a fresh start.
- **The static state**: the StaticSolution the run started from (its balance rope's arrays as
  ``static/<name>``, its info and backend in the meta), so that a resume builds the hoist from
  it and needs no static solve.
"""
from __future__ import annotations

import hashlib
import json

import numpy as np
from pathlib import Path

__all__ = ["identity", "options_sha256", "check_identity", "check_options", "check_integrity",
           "array_shapes", "static_arrays",
           "static_meta", "static_from_checkpoint", "STATIC_PREFIX"]

#: prefix of the static state's arrays in a checkpoint
STATIC_PREFIX = "static/"
#: checkpoint arrays that may hold +inf (the contact's gap and clearance bound before its
#: first broad phase, or with no candidate pair)
_MAY_BE_INFINITE = ("contact_gap", "contact_clearance")
_STATIC_FIELDS = ("s", "r", "phi", "q", "axial_force", "twisting_moment")


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def options_sha256(backend) -> str:
    """SHA-256 of the backend's state-shaping options (``backend.state_options``) as JSON; an
    option that is not JSON-able counts by its type's name."""
    opts = {k: getattr(backend, k) for k in getattr(backend, "state_options", ())}
    return _sha256(json.dumps(opts, sort_keys=True, default=lambda o: type(o).__name__))


def identity(scenario, backend, folder=None) -> dict:
    """The checkpoint meta entries naming the run: scenario_sha256, scenario_toml,
    options_sha256 and state_options (the option values hashed, for the message); ``folder``:
    the run folder (a trip table in it named relative to it: Scenario.to_toml)."""
    text = scenario.to_toml(relative_to=folder)
    return dict(scenario_sha256=_sha256(text), scenario_toml=text,
                options_sha256=options_sha256(backend),
                state_options={k: getattr(backend, k) for k in backend.state_options
                               if _jsonable(getattr(backend, k))})


def _jsonable(v) -> bool:
    try:
        json.dumps(v)
    except TypeError:
        return False
    return True


def _differences(a, b, most=3) -> str:
    """'field = x (checkpoint) / y (solution)' for the first ``most`` fields that differ."""
    from ..model.scenario import iter_fields
    va = {p: v for p, v, _, _ in iter_fields(a)}
    out = [f"{p} = {va[p]!r} / {v!r}" for p, v, _, _ in iter_fields(b) if va.get(p) != v]
    more = f" and {len(out) - most} more" if len(out) > most else ""
    return ", ".join(out[:most]) + more


def check_identity(meta, scenario, path, solution_name):
    """Refuse (ValueError) a checkpoint that is not the run's: its scenario is not
    ``scenario``, the one stored in the run's solution file ``solution_name`` (compared as
    scenarios, so that two writings of one scenario agree). A checkpoint without the identity
    keys cannot be checked and is refused."""
    import tomllib
    from ..model.scenario import Scenario
    if "scenario_sha256" not in meta or "scenario_toml" not in meta:
        raise ValueError(f"{path} does not record which scenario wrote it, so it cannot be "
                         f"checked against {solution_name}: start the run again")
    folder = Path(path).parent
    if meta["scenario_sha256"] != _sha256(scenario.to_toml(relative_to=folder)):
        try:
            theirs = Scenario.from_stored(tomllib.loads(str(meta["scenario_toml"])), base=folder)
        except (tomllib.TOMLDecodeError, ValueError) as exc:
            raise ValueError(f"{path} is damaged (its scenario cannot be read: {exc})") from None
        if theirs != scenario:
            raise ValueError(f"{path} belongs to another run than {solution_name}: scenario "
                             f"{theirs.name!r} (sha256 {meta['scenario_sha256'][:12]}) against "
                             f"{scenario.name!r} (sha256 {_sha256(scenario.to_toml())[:12]}): "
                             f"{_differences(theirs, scenario)} (checkpoint / solution); this "
                             f"checkpoint cannot continue that run")


def check_options(meta, backend, path):
    """Refuse (ValueError) to continue a checkpoint with a ``backend`` whose state-shaping
    options (``backend.state_options``) are not the run's, naming both."""
    if "options_sha256" in meta:
        mine = options_sha256(backend)
        if meta["options_sha256"] != mine:
            theirs = meta.get("state_options", {})
            given = {k: json.loads(json.dumps(getattr(backend, k), default=lambda o: type(o).__name__))
                     for k in backend.state_options}
            diff = ", ".join(f"{k} = {theirs.get(k)!r} / {given[k]!r}" for k in given
                             if theirs.get(k) != given[k]) or "options that are not JSON-able"
            raise ValueError(f"{path}: the run was made with other {backend.name} options than "
                             f"the backend given to resume it: {diff} (checkpoint / given); "
                             f"resume without a backend to use the run's own")


def array_shapes(arrays) -> dict:
    """{name: [shape, dtype]} of a checkpoint's arrays (its meta records them)."""
    return {k: [list(np.shape(v)), np.asarray(v).dtype.str] for k, v in arrays.items()}


def check_integrity(snap, meta, same_size=()):
    """Raise ValueError with the reason when a checkpoint's state is inconsistent (and take
    its t and k_out as numbers): an array missing, or not of the shape and dtype its meta
    records (``array_shapes``); t and k_out out of range; the arrays ``same_size`` (the state vectors) not of the run's coordinate
    count (meta n_coordinates); a floating-point array that is not finite (NaN, inf)."""
    recorded = meta.get("arrays")
    if recorded is not None:
        if not isinstance(recorded, dict):
            raise ValueError("its record of the arrays is not a table")
        for name, (shape, dtype) in recorded.items():
            if name not in snap:
                raise ValueError(f"missing {name}")
            a = np.asarray(snap[name])
            got = [list(a.shape), a.dtype.str]
            if got != [list(shape), str(dtype)]:
                raise ValueError(f"{name} has shape {tuple(got[0])} ({got[1]}), written as "
                                 f"{tuple(shape)} ({dtype})")
    snap["t"], snap["k_out"] = float(snap["t"]), int(snap["k_out"])
    t, k = snap["t"], snap["k_out"]
    if not (np.isfinite(t) and t >= 0.0) or k < 0:
        raise ValueError(f"time t = {t!r} s, output index {k!r}")
    n = meta.get("n_coordinates")
    for name in same_size:
        if name not in snap:
            continue
        a = np.asarray(snap[name])
        if a.dtype.kind not in "fiu" or a.ndim != 1:
            raise ValueError(f"{name} is not a vector of numbers ({a.dtype}, shape {a.shape})")
        if n is not None and a.size != int(n):
            raise ValueError(f"{name} has {a.size} values, the run {int(n)} coordinates")
    for name, v in snap.items():
        a = np.asarray(v)
        if a.dtype.kind == "f":
            _finite(name, np.where(a == np.inf, 0.0, a) if name in _MAY_BE_INFINITE else a)
    static = {k: np.asarray(v) for k, v in snap.items() if k.startswith(STATIC_PREFIX)}
    if static:
        for name, a in static.items():
            if a.dtype.kind not in "fiu":
                raise ValueError(f"{name} is not an array of numbers ({a.dtype})")
        n_nodes = static.get(STATIC_PREFIX + "s", np.zeros(0)).size
        q = static.get(STATIC_PREFIX + "q")
        if q is not None and q.size != 8 * n_nodes:
            raise ValueError(f"{STATIC_PREFIX}q has {q.size} values for {n_nodes} nodes (8 each)")


def _finite(name, a):
    if not np.all(np.isfinite(a)):
        bad = int(np.count_nonzero(~np.isfinite(a)))
        raise ValueError(f"{name} holds {bad} values that are not finite (NaN or inf)")


def static_arrays(static) -> dict:
    """The balance rope's arrays of a StaticSolution as checkpoint arrays (``static/<name>``);
    empty for None or a set of several ropes (whose runs are not resumed)."""
    if static is None or getattr(static, "other_balance_ropes", None):
        return {}
    br = static.balance_rope
    return {STATIC_PREFIX + name: np.asarray(getattr(br, name))
            for name in _STATIC_FIELDS if getattr(br, name, None) is not None}


def static_meta(static) -> dict:
    """The meta entries of a StaticSolution beside its arrays: static_backend, static_info
    (its JSON-able info entries)."""
    if static is None or getattr(static, "other_balance_ropes", None):
        return {}
    info = {k: v for k, v in static.info.items() if _jsonable(v)}
    return dict(static_backend=str(static.backend), static_info=info)


def static_from_checkpoint(snap, meta, scenario):
    """The StaticSolution stored in a checkpoint (None: it holds none, e.g. written by an
    exuhoist that did not store it)."""
    from ..results.solution import BalanceRopeState, StaticSolution
    arrays = {k[len(STATIC_PREFIX):]: np.asarray(v) for k, v in snap.items()
              if k.startswith(STATIC_PREFIX)}
    if not {"s", "r", "phi", "q"} <= set(arrays) or "static_info" not in meta:
        return None
    br = BalanceRopeState(**{k: arrays.get(k) for k in _STATIC_FIELDS})
    return StaticSolution(scenario, br, str(meta.get("static_backend", "")),
                          dict(meta["static_info"]))
