"""Parameter studies on Dask: many runs of the public API, one folder and one table row each.

A *sweep* is a base scenario, a run window and a list of cases, each case a set of dotted
scenario updates (``{"trip.v_max": 5.0, "sheave.k": 3.0}``, as ``Scenario.with_updates``):

- ``grid``: dotted keys with lists of values; the cases are their Cartesian product;
- ``cases``: explicit cases, for combinations a grid cannot say (Q_b and Q_c scaled together);
- both: every explicit case is combined with every grid point.

Each case runs through :func:`exuhoist.simulate` (or :func:`exuhoist.resume` from its own
checkpoint) on a Dask worker and is summarised by :func:`exuhoist.results.analysis.summary`: a sweep is
many runs of the one solver, never a second one. Cases of equal static inputs start from one
shared static state, solved once as a task of its own and stored in ``DIR/statics/<key>/``
(statics.py; the keys that do not feed it: model/static_inputs.py). Every case keeps its folder
``DIR/cases/<id>/``: ``scenario.toml``, ``solution.npz`` (``solution.partial.npz`` and
``checkpoint.npz`` while it runs), ``summary.json``, ``log.txt`` and
``case.json`` (status, message, wall time, metrics; written last). A case is named by its own
content: ``<id>`` is a hash of its scenario (TOML), its end time and its backend
(:func:`case_id`), so a sweep *grows*: started again with more grid values or ``[[case]]``
tables it finds every finished case in its folder and runs only the new ones; values left out
keep their folders on disk and out of the table. ``DIR/sweep.json`` holds the last definition.
A start skips the finished cases (``ok``, ``invalid``, ``failed``) and continues the partial
ones from their checkpoint (either backend; a case that wrote none, e.g. a NumPy run of several
balance ropes, starts again); ``force`` reruns the cases it names (ids or unique id
prefixes) or ``"all"`` of them.

Status of a case: ``ok``; ``invalid``: the scenario rejects its updates (ScenarioError) or its
time grid (end time, step, output interval), found before anything runs; ``failed``: the
solver (static solve or time integration) or the summary raised; the message says why, the
other cases go on. A worker that is lost (killed, out of memory) leaves the case unrecorded, so
the next start runs it again.

``DIR/results.csv`` (and ``results.parquet`` when pyarrow is installed) has one row per case
of the definition, in its order (grid points, the last key fastest, each with every explicit
case): ``case`` (the id), one column per swept key, ``status``, ``wall_s`` (wall time of the
attempt that finished the case, the summary included, a shared static solve not; a continued
case counts from its restart), the metrics of :data:`METRICS` (units in the names; a name
without a unit is dimensionless; the line after the header gives the units, metrics.py),
``message``. ``DIR/maps/`` holds one PNG per metric: a heat map over two swept keys, lines
over one, small multiples (one heat map per value of the further keys) over more. Keys that change together one-to-one (Q_b and
Q_c of a coupling scale) count as one axis.

Engine: Dask distributed. By default a ``LocalCluster`` of processes with one thread each
(``workers``, default the core count); ``client=`` (or ``exuhoist sweep --scheduler``) uses an
existing cluster, whose workers need exuhoist installed and ``out_dir`` on a shared file system.
"""
from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import math
import os
import sys
import time
import tomllib
import traceback
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..log import get_logger, is_terminal, progress_line
from ..model.scenario import Scenario, ScenarioError
from .metrics import METRICS, UNITS, case_metrics, column_label, units_of

__all__ = ["sweep", "read_sweep", "make_spec", "run_spec", "SweepSpec", "expand_cases", "Case",
           "case_id", "run_case", "case_metrics", "limit_lines", "map_figure", "UNITS",
           "column_label",
           "load_results", "plot_maps", "parse_set", "METRICS", "STATUSES"]

#: case statuses; "pending" (in case.json and results.csv) only while a case has not finished
STATUSES = ("ok", "invalid", "failed")
MANIFEST = "sweep.json"
CASE_RECORD = "case.json"
#: simulated seconds between checkpoints of a case: a killed sweep loses at
#: most this much of each running case
CHECKPOINT_EVERY = 1.0

@dataclass
class SweepSpec:
    """A sweep's definition: base scenario, run window, grid and explicit cases."""
    scenario: Scenario
    grid: dict = field(default_factory=dict)
    cases: list = field(default_factory=list)
    t_end: float | None = None
    backend: str = "exudyn"
    output_interval: float | None = None
    checkpoint_every: float = CHECKPOINT_EVERY
    limits: dict = field(default_factory=dict)

    def keys(self):
        """The swept keys in order: grid keys, then the keys of the explicit cases."""
        out = list(self.grid)
        for c in self.cases:
            out += [k for k in c if k not in out]
        return out

    def definition(self):
        """Plain data that identifies the sweep (hashed into sweep.json)."""
        return {"scenario": self.scenario.to_toml(),
                "t_end": "each case's trip" if self.t_end is None else self.t_end,
                "backend": self.backend, "output_interval": self.output_interval,
                "cases": [_jsonable(u) for u in _case_updates(self)]}

    def digest(self):
        text = json.dumps(self.definition(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


@dataclass
class Case:
    """One case: its id, its updates and the scenario (None when invalid, with the message)."""
    id: str
    updates: dict
    scenario: Scenario | None
    message: str = ""
    t_end: float = math.nan


# -- reading a sweep file ---------------------------------------------------------------------
def _flatten(table, prefix=""):
    """{"trip": {"v_max": [4]}} and {"trip.v_max": [4]} -> {"trip.v_max": [4]} (TOML's bare
    dotted keys make nested tables)."""
    out = {}
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and key not in _field_paths():   # a table-valued field stays
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _field_paths():
    """The dotted paths of the scenario's fields (``trip.emergency_stop`` takes a table)."""
    from ..model.scenario.sections import iter_fields
    return {p for p, _, _, _ in iter_fields(Scenario())}


def _scenario_arg(scenario, base_dir=None):
    if isinstance(scenario, Scenario):
        return scenario
    if scenario is None or scenario == "paper":
        return Scenario.paper()
    p = Path(scenario)
    if not p.is_absolute() and base_dir is not None:
        p = Path(base_dir) / p
    return Scenario.from_toml(p)


def read_sweep(path, set=None, grid=None, **run) -> SweepSpec:
    """A sweep file (TOML): ``scenario = "paper"`` or a scenario file (relative to the sweep
    file), ``[run]`` (t_end [s], backend, output_interval [s], checkpoint_every [simulated s]),
    ``[grid]`` (dotted keys -> lists of values), ``[[case]]`` tables (dotted keys ->
    values) and ``[maps]`` (``limits = {metric = level}``: contours drawn on the maps).

    Parameters
    ----------
    path : str or pathlib.Path
        The sweep file.
    set : dict, default None
        {dotted key: value} applied to the base scenario (every case), before the grid.
    grid : dict, default None
        {dotted key: [values]} replacing or adding grid entries.
    **run
        Override ``[run]`` entries (e.g. ``t_end=30.0``; None: the file's).

    Returns
    -------
    SweepSpec
        The checked sweep (for run_spec).

    Raises
    ------
    ScenarioError
        A missing file, bad TOML, an unknown entry or a bad value, named.
    """
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"sweep file {str(path)!r} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    allowed = ("scenario", "run", "grid", "case", "maps")
    bad = [k for k in data if k not in allowed]
    if bad:
        raise ScenarioError(f"{path}: unknown entries {', '.join(map(repr, bad))} (a sweep file "
                            f"has {', '.join(allowed)})")
    overrides = {k: v for k, v in run.items() if v is not None}
    run = data.get("run", {})
    if not isinstance(run, dict):
        raise ScenarioError(f"{path}: [run] must be a table")
    run = {**run, **overrides}
    run_keys = ("t_end", "backend", "output_interval", "checkpoint_every")
    bad = [k for k in run if k not in run_keys]
    if bad:
        raise ScenarioError(f"{path}: [run] has unknown entries {', '.join(map(repr, bad))} "
                            f"(allowed: {', '.join(run_keys)})")
    cases = data.get("case", [])
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise ScenarioError(f"{path}: explicit cases are [[case]] tables")
    limits = _read_limits(path, data.get("maps", {}))
    try:
        base = _scenario_arg(data.get("scenario", "paper"), path.parent)
        if set:
            base = base.with_updates(set)
        spec = make_spec(base,
                         grid={**_flatten(data.get("grid", {})), **(grid or {})},
                         cases=[_flatten(c) for c in cases],
                         **run)
    except ScenarioError as exc:
        raise ScenarioError(f"{path}: {exc}") from None
    spec.limits = limits
    return spec


def _read_limits(path, maps):
    """``[maps] limits = {metric = level}`` of a sweep file, checked."""
    if not isinstance(maps, dict) or any(k != "limits" for k in maps):
        raise ScenarioError(f"{path}: [maps] takes one entry, limits = {{metric = level}}")
    limits = maps.get("limits", {})
    if not isinstance(limits, dict):
        raise ScenarioError(f"{path}: [maps] limits must be a table {{metric = level}}")
    for k, v in limits.items():
        if k not in METRICS or isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ScenarioError(f"{path}: [maps] limits {k} = {v!r}: expected a metric of "
                                f"results.csv and a number (e.g. min_sheave_slip_margin = 1.5)")
    return {k: float(v) for k, v in limits.items()}


def make_spec(scenario, grid=None, cases=None, t_end=None, backend="exudyn",
              output_interval=None, checkpoint_every=CHECKPOINT_EVERY) -> SweepSpec:
    """A checked SweepSpec; a case the scenario rejects is not an error here: it becomes an
    ``invalid`` case.

    Parameters
    ----------
    scenario : Scenario or str
        The base scenario, ``"paper"`` or a scenario file.
    grid : dict, default None
        {dotted key: [values]}: the cases are their Cartesian product.
    cases : list of dict, default None
        Explicit cases {dotted key: value}, each combined with every grid point.
    t_end : float, default None
        The window 0..t_end [s] of every case (None: each case's whole trip).
    backend : str, default "exudyn"
        "exudyn" or "numpy".
    output_interval : float, default None
        Output interval [s] (None: the scenario's).
    checkpoint_every : float, default 1.0
        Simulated seconds between a case's checkpoints.

    Returns
    -------
    SweepSpec
        The sweep's definition.

    Raises
    ------
    ScenarioError
        What is wrong with the sweep itself (an empty grid entry or case, a key both in the
        grid and a case, an unknown backend, a non-positive time).
    """
    from ..backends import BACKENDS
    sc = _scenario_arg(scenario)
    grid = dict(grid or {})
    cases = [dict(c) for c in (cases or [])]
    for k, v in grid.items():
        if not isinstance(v, (list, tuple)) or len(v) == 0:
            raise ScenarioError(f"grid {k!r} = {v!r}: expected a non-empty list of values")
    for i, c in enumerate(cases):
        if not c:
            raise ScenarioError(f"case {i + 1}: an empty case table")
        both = [k for k in c if k in grid]
        if both:
            raise ScenarioError(f"case {i + 1}: {', '.join(both)} also in the grid (each case "
                                f"is combined with every grid point: give a key in one place)")
    if backend not in BACKENDS:
        raise ScenarioError(f"run.backend = {backend!r}: allowed values are "
                            f"{', '.join(map(repr, BACKENDS))}")
    for name, v in (("t_end", t_end), ("output_interval", output_interval),
                    ("checkpoint_every", checkpoint_every)):
        if v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                or not v > 0:
            raise ScenarioError(f"run.{name} = {v!r}: expected a positive number of seconds")
    return SweepSpec(sc, {k: list(v) for k, v in grid.items()}, cases,
                     None if t_end is None else float(t_end), backend,
                     None if output_interval is None else float(output_interval),
                     float(checkpoint_every))


def _case_updates(spec):
    """[updates] in order: grid points (itertools.product over the keys in order), each
    combined with every explicit case."""
    keys = list(spec.grid)
    points = [dict(zip(keys, vals)) for vals in itertools.product(*spec.grid.values())]
    extra = spec.cases or [{}]
    return [{**p, **c} for p in points for c in extra]


def case_id(scenario, t_end, backend) -> str:
    """The id of a case: ``c`` and 12 hex digits of the SHA-256 of what decides its run (the
    scenario's TOML, the end time, the backend). Equal content, equal id: a sweep that grows
    finds its finished cases by it.

    Parameters
    ----------
    scenario : Scenario
        The case's scenario.
    t_end : float
        Its end time [s].
    backend : str
        "exudyn" or "numpy".

    Returns
    -------
    str
        The id (the case folder's name).
    """
    text = json.dumps({"scenario": scenario.to_toml(), "t_end": float(t_end).hex(),
                       "backend": str(backend)}, sort_keys=True)
    return "c" + hashlib.sha256(text.encode()).hexdigest()[:12]


def _invalid_id(base, updates):
    """The id of a case the scenario rejects: the base scenario and the updates."""
    text = json.dumps({"base": base.to_toml(), "updates": _jsonable(updates)}, sort_keys=True,
                      default=str)
    return "x" + hashlib.sha256(text.encode()).hexdigest()[:12]


def expand_cases(spec) -> list[Case]:
    """The cases of a sweep with their scenarios; an update the scenario rejects, or a time grid
    it cannot run on (time_grid), makes the case ``invalid`` with the message.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.

    Returns
    -------
    list of Case
        In the definition's order: id (:func:`case_id`; ``x...`` for an invalid case),
        updates, scenario (None when invalid), message, t_end.
    """
    from ..run.timegrid import time_grid
    out = []
    base = spec.scenario
    if spec.output_interval is not None:
        base = base.with_updates({"output.interval": spec.output_interval})
    for upd in _case_updates(spec):
        try:
            sc = base.with_updates(upd)
            t_end = sc.t_end if spec.t_end is None else spec.t_end
            grid = time_grid(t_end, sc.solver.h, sc.output.interval, warn=False)
            out.append(Case(case_id(sc, grid.t_end, spec.backend), upd, sc, t_end=grid.t_end))
        except (ScenarioError, ValueError) as exc:
            out.append(Case(_invalid_id(base, upd), upd, None, str(exc)))
    return out


def _jsonable(u):
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in u.items()}


def parse_set(items):
    """``["rbrsd.mu=0", "mesh.mode=auto"]`` -> ``{"rbrsd.mu": 0, "mesh.mode": "auto"}``: each
    value is read as a TOML value (``0.1``, ``true``, ``[1, 2]``, ``"text"``); a bare word that
    is not one is taken as a string.

    Parameters
    ----------
    items : sequence of str or None
        ``key=value`` items (``exuhoist run --set``).

    Returns
    -------
    dict
        {dotted key: value}, for Scenario.with_updates.

    Raises
    ------
    ScenarioError
        For an item without ``=`` or without a key.
    """
    out = {}
    for item in items or ():
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ScenarioError(f"--set {item!r}: expected key=value (a dotted scenario key, "
                                f"e.g. rbrsd.mu=0.05)")
        text = text.strip()
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        out[key] = value
    return out


# -- one case, on a worker --------------------------------------------------------------------
def _write_json(path, data, units=None):
    """Atomic strict JSON write (files.write_json: a kill never leaves half a record; NaN as
    null)."""
    from ..files import write_json
    write_json(path, data, units=units)


def _num(x):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return float("nan")
    return v


def _finished_solution(case_dir, t_end):
    """The stored solution.npz if it reaches t_end (a run that ended before its record)."""
    from ..results.solution import load
    p = Path(case_dir) / "solution.npz"
    if not p.exists():
        return None
    try:
        sol = load(p)
    except Exception:      # noqa: BLE001 - a damaged file: run again
        return None
    return sol if sol.t.size and sol.t[-1] >= t_end - 1e-9 * max(1.0, t_end) else None


def run_case(case_dir, case_id, updates, t_end, backend,
             checkpoint_every=CHECKPOINT_EVERY, static=None) -> dict:
    """Run one case in its folder (on a Dask worker) and return its results row.

    The scenario is ``case_dir/scenario.toml``. A stored solution that reaches t_end is only
    summarised; a checkpoint (either backend) is continued with :func:`exuhoist.resume`;
    otherwise :func:`exuhoist.simulate` runs from t = 0 with ``out_dir=case_dir``. Its
    progress, warnings and messages go to ``log.txt`` (appended: a continued case keeps the
    story of each attempt). Solver failures (and a failing summary) give status ``failed``
    with the message, a scenario that rejects the case ``invalid``: neither raises; the record
    ``case.json`` is written last.

    Parameters
    ----------
    case_dir : str or pathlib.Path
        The case's folder, holding its scenario.toml.
    case_id : str
        Its id (``c001``, ...).
    updates : dict
        The case's dotted updates (columns of its row).
    t_end : float
        End time [s].
    backend : str
        "exudyn" or "numpy".
    checkpoint_every : float, default 1.0
        Simulated seconds between checkpoints.
    static : dict, default None
        A shared static state (statics.solve_shared_static's result: ``path``, ``message``)
        for a run from t = 0; None: the run solves its own. A failed shared solve fails the
        case with its message.

    Returns
    -------
    dict
        The results row: case, the updates, status, wall_s, the METRICS, message.
    """
    import exuhoist
    from ..results.analysis import summary
    from ..results.units import units_of
    case_dir = Path(case_dir)
    wall0 = time.perf_counter()
    row = {"case": case_id, **updates, "status": "failed", "wall_s": math.nan,
           **{k: math.nan for k in METRICS}, "message": ""}
    record = {"case": case_id, "updates": _jsonable(updates), "status": "failed",
              "message": "", "wall_s": math.nan, "metrics": {}}
    with open(case_dir / "log.txt", "a", buffering=1) as stream:
        def log(text):
            stream.write(f"\n[{time.strftime('%Y-%m-%d %H:%M:%S')}] {text}\n")

        try:
            log(f"case {case_id} on {os.uname().nodename}, pid {os.getpid()}: "
                f"{json.dumps(_jsonable(updates))}; backend {backend}, t_end {t_end:g} s")
            with contextlib.redirect_stdout(stream), contextlib.redirect_stderr(stream), \
                    warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                sc = Scenario.from_toml(case_dir / "scenario.toml")
                sol = _finished_solution(case_dir, t_end)
                if sol is not None:
                    log("solution.npz already reaches t_end: summarising it")
                elif (case_dir / "checkpoint.npz").exists():
                    log("continuing from checkpoint.npz")
                    sol = exuhoist.resume(case_dir, t_end=t_end, progress=True,
                                          save_every=checkpoint_every)
                else:
                    st = _shared_static(static, log)
                    sol = exuhoist.simulate(sc, t_end=t_end, backend=backend, progress=True,
                                            out_dir=case_dir, save_every=checkpoint_every,
                                            static=st)
                    if not (case_dir / "solution.npz").exists():
                        sol.save(case_dir / "solution.npz")
                for w in caught:
                    log(f"warning: {w.category.__name__}: {w.message}")
                info = sol.info
                log("run: " + ", ".join(f"{k} = {info[k]}" for k in (
                    "loop_following", "remesh_count", "chart_switch_count", "steps",
                    "newton_iterations_per_step", "wall_time") if k in info))
                summ = summary(sol)
                metrics = case_metrics(sol, summ)
            _write_json(case_dir / "summary.json", summ, units=units_of(summ))
            row.update(metrics, status="ok")
            record.update(status="ok", metrics=metrics,
                          resumed_from=sol.info.get("resumed_from"))
        except ScenarioError as exc:
            row.update(status="invalid", message=str(exc))
            record.update(status="invalid", message=str(exc))
        except Exception as exc:      # noqa: BLE001 - the case fails, the sweep goes on
            msg = f"{type(exc).__name__}: {exc}"
            row["message"] = record["message"] = msg
            log(traceback.format_exc())
        finally:
            wall = time.perf_counter() - wall0
            row["wall_s"] = record["wall_s"] = wall
            _write_json(case_dir / CASE_RECORD, record)
            log(f"{row['status']} after {wall:.1f} s wall" +
                (f": {row['message']}" if row["message"] else ""))
    return row


def _shared_static(static, log):
    """The StaticSolution of a shared static task's result (None: none given); RuntimeError
    with the solver's message when the shared solve failed or its file is unreadable."""
    from .statics import load_shared_static
    if static is None:
        return None
    if static.get("message"):
        raise RuntimeError(static["message"])
    st = load_shared_static(static["path"])
    if st is None:
        raise RuntimeError(f"the shared static state {static['path']} cannot be read")
    log(f"static state from {static['path']} (shared by the cases of equal static inputs)")
    return st


# -- the sweep folder -------------------------------------------------------------------------
def _submit_statics(client, out, todo, backend, tag):
    """{case id: future of its shared static state} for the cases that run from t = 0 (no
    finished solution, no checkpoint): one solve task per static key (statics.py)."""
    from .statics import solve_shared_static, static_path
    tasks, out_ = {}, {}
    for case, d in todo:
        if (Path(d) / "checkpoint.npz").exists() or (Path(d) / "solution.npz").exists():
            continue
        p = static_path(out, case.scenario, backend)
        if p not in tasks:
            tasks[p] = client.submit(solve_shared_static, str(p), case.scenario.to_toml(),
                                     backend, pure=False,
                                     key=f"exuhoist-static-{p.parent.name}-{tag}")
        out_[case.id] = tasks[p]
    return out_


def _prepare_folder(out, spec):
    """Create or check DIR (a new or empty folder, or one that holds a sweep: its finished
    cases are reused by content) and record the definition in sweep.json."""
    out = Path(out)
    manifest = out / MANIFEST
    if out.exists() and not out.is_dir():
        raise ScenarioError(f"--out {out}: not a folder")
    if out.is_dir() and any(out.iterdir()) and not manifest.exists():
        raise ScenarioError(f"--out {out}: the folder is not empty and holds no sweep "
                            f"({MANIFEST} is missing): choose a new or empty folder")
    out.mkdir(parents=True, exist_ok=True)
    (out / "cases").mkdir(exist_ok=True)
    _write_json(manifest, {"hash": spec.digest(), "keys": spec.keys(),
                           "definition": spec.definition()})
    return out


def _forced(cases, force):
    """The ids ``force`` names among the cases: False/None/[] none, True or "all" every one,
    else ids or unique id prefixes (a str or a list of them)."""
    if force is None or force is False:
        return set()
    if force is True or force == "all":
        return {c.id for c in cases}
    names = [force] if isinstance(force, str) else list(force)
    if "all" in names:
        return {c.id for c in cases}
    ids = list(dict.fromkeys(c.id for c in cases))
    out = set()
    for name in names:
        hit = [i for i in ids if i.startswith(str(name))]
        if len(hit) != 1:
            raise ScenarioError(f"--force {name!r}: " + (
                f"no case of this sweep has that id (its cases: {', '.join(ids)})" if not hit
                else f"names {len(hit)} cases ({', '.join(hit)}): give more of the id"))
        out.add(hit[0])
    return out


def _clear_case(d):
    """Remove a forced case's results (its log stays: the story of each attempt)."""
    for name in ("solution.npz", "solution.partial.npz", "checkpoint.npz", "summary.json",
                 CASE_RECORD):
        (Path(d) / name).unlink(missing_ok=True)


def _setup_case(out, case):
    """The case folder with scenario.toml (or, for an invalid case, its record)."""
    d = Path(out) / "cases" / case.id
    d.mkdir(parents=True, exist_ok=True)
    rec_path = d / CASE_RECORD
    if rec_path.exists():
        try:
            rec = json.loads(rec_path.read_text())
        except json.JSONDecodeError:
            rec = {}
        if rec.get("status") in STATUSES:
            return d, rec, True
    if case.scenario is None:
        rec = {"case": case.id, "updates": _jsonable(case.updates), "status": "invalid",
               "message": case.message, "wall_s": 0.0, "metrics": {}}
        _write_json(rec_path, rec)
        return d, rec, False
    toml = case.scenario.to_toml()
    p = d / "scenario.toml"
    if not p.exists() or p.read_text() != toml:
        p.write_text(toml)
    _write_json(rec_path, {"case": case.id, "updates": _jsonable(case.updates),
                           "status": "pending"})
    return d, None, False


def _row_from_record(case, rec):
    return {"case": case.id, **case.updates, "status": rec["status"],
            "wall_s": _num(rec.get("wall_s")),
            **{k: _num(rec.get("metrics", {}).get(k)) for k in METRICS},
            "message": rec.get("message", "")}


def _table(rows, keys):
    """The results DataFrame: case, swept keys, status, wall_s, metrics, message (rows in the
    order given: the definition's)."""
    import pandas as pd
    cols = ["case", *keys, "status", "wall_s", *METRICS, "message"]
    df = pd.DataFrame([{c: r.get(c) for c in cols} for r in rows], columns=cols)
    for k in keys:       # list and table values as JSON text, so every cell is a scalar
        kinds = (list, tuple, dict)
        if df[k].map(lambda v: isinstance(v, kinds)).any():
            df[k] = df[k].map(lambda v: json.dumps(v, sort_keys=True) if isinstance(v, kinds)
                              else v)
    df.attrs["units"] = units_of(df.columns)
    return df


#: the ``case`` cell of results.csv's units row (the line after the header)
UNITS_ROW = "[unit]"


def _write_results(out, df):
    """results.csv (atomic; the line after the header gives each column's unit, UNITS_ROW in
    the case column) and, when pyarrow is installed, results.parquet (units in df.attrs)."""
    import pandas as pd
    out = Path(out)
    tmp = out / "results.csv.tmp"
    units = units_of(df.columns)
    units["case"] = UNITS_ROW
    pd.concat([pd.DataFrame([units], columns=df.columns), df.astype(object)],
              ignore_index=True).to_csv(tmp, index=False)
    tmp.replace(out / "results.csv")
    import importlib.util
    if importlib.util.find_spec("pyarrow") is None:
        return
    tmp = out / "results.parquet.tmp"
    df.to_parquet(tmp, index=False)
    tmp.replace(out / "results.parquet")


def load_results(out_dir):
    """The results table of a sweep folder (results.csv) as a DataFrame.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The sweep folder.

    Returns
    -------
    pandas.DataFrame
        One row per case (module docstring); ``df.attrs["units"]``: {column: unit} from the
        file's units row.
    """
    import pandas as pd
    path = Path(out_dir) / "results.csv"
    units = pd.read_csv(path, nrows=1, dtype=str, keep_default_na=False)
    has_units = len(units) and units["case"].iloc[0] == UNITS_ROW
    df = pd.read_csv(path, skiprows=[1] if has_units else None)
    df.attrs["units"] = (units.iloc[0].to_dict() if has_units else units_of(df.columns))
    if has_units:
        df.attrs["units"]["case"] = ""
    return df


# -- progress ---------------------------------------------------------------------------------
class _Progress:
    """The progress over the cases through tqdm (log.py): done / total, status counts, wall
    time, ETA; a bar on a terminal, one line per update otherwise."""

    def __init__(self, total, skipped, enabled, width=30):
        self.total, self.skipped, self.enabled, self.width = total, skipped, enabled, width
        self._bar = None
        self.counts = {s: 0 for s in STATUSES}
        self.done, self.t0 = 0, time.perf_counter()
        self.walls, self.workers = [], 1

    def add(self, status, wall_s=math.nan):
        self.counts[status] = self.counts.get(status, 0) + 1
        self.done += 1
        if math.isfinite(wall_s):
            self.walls.append(wall_s)
        self.show()

    def show(self):
        if not self.enabled:
            return
        wall = time.perf_counter() - self.t0
        left = self.total - self.done
        # ETA: the mean wall time of the cases finished so far, spread over the workers
        eta = (f"{np.mean(self.walls) * math.ceil(left / self.workers):7.0f} s"
               if self.walls and left else ("      0 s" if not left else "      ? s"))
        counts = ", ".join(f"{k} {v}" for k, v in self.counts.items() if v)
        skipped = f", {self.skipped} from an earlier start" if self.skipped else ""
        text = (f"{self.done}/{self.total} cases ({counts or 'none yet'}{skipped}) | wall "
                f"{wall:7.0f} s | ETA {eta}")
        if not is_terminal():
            progress_line(f"[sweep] {text}")
            return
        from tqdm import tqdm
        if self._bar is None:
            self._bar = tqdm(total=max(1, self.total), file=sys.stderr, leave=True,
                             dynamic_ncols=True, mininterval=0.0,
                             bar_format="[sweep] |{bar}| {postfix}")
        self._bar.set_postfix_str(text, refresh=False)
        self._bar.n = self.done
        self._bar.refresh()
        if self.done >= self.total:
            self._bar.close()
            self._bar = None


def _default_workers():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:       # pragma: no cover - not Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def _client(client, scheduler, workers):
    """A Dask client: the given one, one connected to ``scheduler``, or a new LocalCluster of
    ``workers`` processes with one thread each (closed at the end)."""
    from distributed import Client, LocalCluster
    if client is not None:
        yield client
        return
    if scheduler is not None:
        with Client(scheduler) as c:
            yield c
        return
    n = _default_workers() if workers is None else int(workers)
    if n < 1:
        raise ValueError(f"workers = {workers!r}: need at least one")
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True) as cluster, \
            Client(cluster) as c:
        yield c


def sweep(scenario, grid=None, cases=None, t_end=None, out_dir=None, client=None, *,
          backend="exudyn", output_interval=None, checkpoint_every=CHECKPOINT_EVERY,
          workers=None, scheduler=None, force=False, progress=True, maps=True, limits=None):
    """Run a parameter study on Dask (module docstring).

    A script that starts a LocalCluster this way must guard its entry point with
    ``if __name__ == "__main__":`` (the workers are new processes that import it).

    Parameters
    ----------
    scenario : Scenario or str
        The base scenario, ``"paper"`` or a scenario file.
    grid : dict, default None
        {dotted key: [values]}: the cases are their Cartesian product.
    cases : list of dict, default None
        Explicit cases {dotted key: value}; with a grid, each is combined with every grid
        point.
    t_end : float, default None
        The window 0..t_end [s] of every case (None: each case's own whole trip).
    out_dir : str or pathlib.Path
        The sweep folder (required).
    client : distributed.Client, default None
        An existing client (not closed here); None: ``scheduler``, else a LocalCluster.
    backend : str, default "exudyn"
        "exudyn" (as ``exuhoist run``; it can continue a killed case from its checkpoint) or
        "numpy".
    output_interval : float, default None
        Output interval [s] (None: the scenario's).
    checkpoint_every : float, default 1.0
        Simulated seconds between a case's checkpoints.
    workers : int, default None
        Processes of the LocalCluster (None: the core count), one thread each.
    scheduler : str, default None
        A scheduler's address (e.g. ``tcp://host:8786``), used when client is None.
    force : bool, str or list of str, default False
        Cases to run again although finished: ``"all"`` (or True) every case of this sweep,
        else case ids or unique id prefixes. Other cases are reused as they are.
    progress : bool, default True
        A progress bar on stderr.
    maps : bool, default True
        Write ``out_dir/maps`` (plot_maps).
    limits : dict, default None
        {metric: level} drawn on that metric's map (plot_maps), e.g.
        ``{"min_sheave_slip_margin": 1.5}``.

    Returns
    -------
    pandas.DataFrame
        One row per case, as ``out_dir/results.csv``.

    Raises
    ------
    ValueError
        Without out_dir, or with fewer than one worker.
    ScenarioError
        A bad sweep (make_spec), an out_dir that is not a folder or is not empty and holds
        no sweep, or a ``force`` that names no case (or several).
    """
    if out_dir is None:
        raise ValueError("out_dir: a sweep keeps every case in a folder under it; give one")
    spec = make_spec(scenario, grid, cases, t_end=t_end, backend=backend,
                     output_interval=output_interval, checkpoint_every=checkpoint_every)
    return run_spec(spec, out_dir, client=client, workers=workers, scheduler=scheduler,
                    force=force, progress=progress, maps=maps, limits=limits)


def run_spec(spec, out_dir, client=None, workers=None, scheduler=None, force=False,
             progress=True, maps=True, limits=None):
    """Run a :class:`SweepSpec` into ``out_dir`` (see :func:`sweep`).

    Parameters
    ----------
    spec : SweepSpec
        The sweep (read_sweep, make_spec).
    out_dir : str or pathlib.Path
        The sweep folder.
    client, workers, scheduler, force, progress, maps, limits
        As in sweep.

    Returns
    -------
    pandas.DataFrame
        One row per case, as ``out_dir/results.csv``.

    Raises
    ------
    ScenarioError, ValueError
        As sweep.
    """
    from ..extras import require
    require("exuhoist sweep", "distributed", "pandas")
    all_cases = expand_cases(spec)      # a bad [run] or base scenario raises before any file
    forced = _forced(all_cases, force)
    out = _prepare_folder(Path(out_dir).resolve(), spec)
    keys = spec.keys()
    records, todo, before = {}, {}, 0
    for case in all_cases:
        if case.id in records or case.id in todo:      # equal content: one case
            continue
        if case.id in forced:
            _clear_case(out / "cases" / case.id)
        d, rec, done_before = _setup_case(out, case)
        before += done_before
        if rec is not None:
            records[case.id] = rec
        else:
            todo[case.id] = (case, d)

    def table(final=False):
        rows = []
        for c in all_cases:
            if c.id in records:
                rows.append(_row_from_record(c, records[c.id]))
            elif not final:
                rows.append(_row_from_record(c, {"status": "pending"}))
        return _table(rows, keys)

    bar = _Progress(len(records) + len(todo), before, progress)
    for r in records.values():
        bar.counts[r["status"]] += 1
    bar.done = len(records)
    _write_results(out, table())
    if todo:
        from distributed import as_completed
        with _client(client, scheduler, workers) as c:
            n_workers = len(c.scheduler_info().get("workers", {}))
            if progress:
                bar.workers = max(1, n_workers)
                get_logger("sweep").info(f"[sweep] {len(all_cases)} cases, {len(todo)} to run "
                                         f"on {n_workers} Dask workers; dashboard: "
                                         f"{c.dashboard_link}")
            bar.t0 = time.perf_counter()
            bar.show()
            tag = f"{spec.digest()[:8]}-{time.time_ns()}"
            statics = _submit_statics(c, out, todo.values(), spec.backend, tag)
            futures = {c.submit(run_case, str(d), case.id, case.updates, case.t_end,
                                spec.backend, spec.checkpoint_every, statics.get(case.id),
                                pure=False, key=f"exuhoist-case-{case.id}-{tag}"): case
                       for case, d in todo.values()}
            try:
                for f in as_completed(list(futures)):
                    case = futures[f]
                    try:
                        row = f.result()
                        rec = {"status": row["status"], "wall_s": row["wall_s"],
                               "message": row["message"],
                               "metrics": {k: row[k] for k in METRICS}}
                    except Exception as exc:   # noqa: BLE001 - a lost worker, a cancel
                        rec = {"status": "failed", "wall_s": math.nan, "metrics": {},
                               "message": f"{type(exc).__name__}: {exc} (not recorded in "
                                          f"the case folder: it runs again on the next start)"}
                    records[case.id] = rec
                    bar.add(rec["status"], _num(rec["wall_s"]))
                    _write_results(out, table())
            except BaseException:
                for f in futures:
                    f.cancel()
                raise
    else:
        bar.show()
    df = table(final=True)
    _write_results(out, df)
    if maps:
        plot_maps(df, keys, out / "maps", limits={**spec.limits, **(limits or {})},
                  title=f"{spec.backend}, 0..{'trip' if spec.t_end is None else f'{spec.t_end:g} s'}")
    return df


# -- maps -------------------------------------------------------------------------------------
def _label(v):
    """A tick label: a number in %g, a table value (JSON text of a table-valued field such as
    trip.emergency_stop) as ``key value, ...``."""
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, str) and v.startswith("{"):
        try:
            table = json.loads(v)
        except json.JSONDecodeError:
            return v
        if isinstance(table, dict):
            return ", ".join(f"{k} {_label(x)}" for k, x in table.items())
    return str(v)


def _axes(df, keys):
    """Map axes: groups of swept keys whose values change together one-to-one over the cases
    (one group = one axis), keeping those with more than one value. Returns [(keys, values)],
    values in order of first appearance."""
    groups = []
    for k in keys:
        col = [json.dumps(v, default=str) for v in df[k]]
        for g in groups:
            ref = g["cols"][0]
            pairs = set(zip(ref, col))
            if len(pairs) == len(set(ref)) == len(set(col)):
                g["keys"].append(k)
                g["cols"].append(col)
                break
        else:
            groups.append({"keys": [k], "cols": [col]})
    out = []
    for g in groups:
        tup = list(zip(*[df[k].tolist() for k in g["keys"]]))
        values = list(dict.fromkeys(tup))
        if all(isinstance(x, (int, float)) and not isinstance(x, bool) for v in values
               for x in v):
            values.sort()
        if len(values) > 1:
            out.append((g["keys"], values, tup))
    return out


def _axis_name(keys):
    """The label of an axis: its key with the unit (``trip.v_max [m/s]``); for keys that
    change together their last parts ("name", a case label, stands for the keys it labels)."""
    keys = [k for k in keys if k != "name" or len(keys) == 1]
    if len(keys) == 1:
        return column_label(keys[0])
    return " / ".join(k.rsplit(".", 1)[-1] for k in keys)


def _tick(keys, value):
    if "name" in keys:
        return str(value[keys.index("name")])
    return " / ".join(_label(v) for v in value)


def _numeric(keys, values):
    """Whether an axis is one numeric key (its values can place a crossing between ticks)."""
    return len(keys) == 1 and all(isinstance(v[0], (int, float)) and not isinstance(v[0], bool)
                                  for v in values)


def _crossings_1d(x, y, level):
    """x where the piecewise-linear y(x) (x increasing, NaN gaps) crosses ``level``."""
    out = []
    for i in range(len(x) - 1):
        a, b = y[i] - level, y[i + 1] - level
        if not (np.isfinite(a) and np.isfinite(b)):
            continue
        if a == 0.0:
            out.append(float(x[i]))
        elif a * b < 0.0:
            out.append(float(x[i] + (x[i + 1] - x[i]) * a / (a - b)))
    if len(y) and np.isfinite(y[-1]) and y[-1] == level:
        out.append(float(x[-1]))
    return np.array(out)


def _contour_index(Z, level):
    """The lines (each (n, 2) of column, row indices) where the grid Z (rows: second axis)
    crosses ``level``: marching squares on the cell centres (contourpy), linear along each
    cell edge; NaN cells are left out."""
    import contourpy
    if np.isfinite(Z).sum() < 2 or min(Z.shape) < 2:
        return []
    gen = contourpy.contour_generator(np.arange(Z.shape[1], dtype=float),
                                      np.arange(Z.shape[0], dtype=float),
                                      np.ma.masked_invalid(Z), line_type="Separate")
    return [np.asarray(line, float) for line in gen.lines(level)]


def _to_values(line, v0, v1, k0, k1):
    """Index coordinates of a contour line -> the axes' values (numeric axes; ticks stay
    indices on a categorical axis)."""
    out = np.array(line, float)
    for j, (keys, vals) in enumerate(((k0, v0), (k1, v1))):
        if _numeric(keys, vals):
            out[:, j] = np.interp(out[:, j], np.arange(len(vals)), [v[0] for v in vals])
    return out


def limit_lines(df, keys, metric, limit):
    """Where a metric crosses a limit over the sweep's axes (what a map draws as its limit
    contour): over one axis the crossing values (linear between neighbouring cases), over two
    the contour lines of the grid of ``ok`` cases, over more one list of lines per panel.

    Parameters
    ----------
    df : pandas.DataFrame
        The results table.
    keys : list of str
        The swept keys.
    metric : str
        The column.
    limit : float
        The level (e.g. 1.5 for ``min_sheave_slip_margin``).

    Returns
    -------
    numpy.ndarray or list
        One axis: (k,) crossing values of the axis (its index where it is not numeric). Two or
        more: [lines per panel], each line (n, 2) of (first axis, second axis) values, linear
        along each cell edge (exact for a metric linear in the axes).

    Raises
    ------
    KeyError
        A metric that is not a column.
    """
    if metric not in df.columns:
        raise KeyError(f"{metric!r} is not a column of the results ({', '.join(df.columns)})")
    layout = _layout(df, keys)
    if layout is None:
        return np.array([])
    axes, index, coords = layout
    y = df[metric].to_numpy(float)
    ok = (df["status"] == "ok").to_numpy()
    if len(axes) == 1:
        keys0, vals0, _ = axes[0]
        xs = _axis_x(keys0, vals0, index[0])
        order = np.argsort(xs, kind="stable")
        sel = order[ok[order]]
        return _crossings_1d(xs[sel], y[sel], float(limit))
    (k0, v0, _), (k1, v1, _) = axes[0], axes[1]
    return [[_to_values(line, v0, v1, k0, k1) for line in _contour_index(Z, float(limit))]
            for Z, _, _ in _panels(df, y, ok, axes, coords)]


def _axis_x(keys0, vals0, index):
    if _numeric(keys0, vals0):
        return np.array([vals0[i][0] for i in index], float)
    return np.array(index, float)


def _layout(df, keys):
    """(axes, index, coords) of a results table, or None when no key takes two values; by case
    when the axes do not identify the cases."""
    axes = _axes(df, keys)
    if not axes:
        return None
    index = [[vals.index(t) for t in tup] for _, vals, tup in axes]
    coords = list(zip(*index))
    if len(set(coords)) != len(coords):
        axes = [(["case"], [(c,) for c in df["case"]], [(c,) for c in df["case"]])]
        index = [list(range(len(df)))]
        coords = [(i,) for i in index[0]]
    return axes, index, coords


def _panels(df, y, ok, axes, coords):
    """[(Z, status, rest values)] of the heat maps: one per combination of the axes after the
    first two."""
    v0, v1 = axes[0][1], axes[1][1]
    rest = axes[2:]
    out = []
    for rv in list(itertools.product(*[range(len(v)) for _, v, _ in rest])) or [()]:
        Z = np.full((len(v1), len(v0)), np.nan)
        status = np.full((len(v1), len(v0)), "", dtype=object)
        for i, cidx in enumerate(coords):
            if tuple(cidx[2:]) != tuple(rv):
                continue
            status[cidx[1], cidx[0]] = df["status"].iloc[i]
            if ok[i]:
                Z[cidx[1], cidx[0]] = y[i]
        out.append((Z, status, rv))
    return out


def _line_map(df, metric, y, ok, axis, index, limit=None):
    """The figure of a metric over one swept axis: a line through the ``ok`` cases, the others
    marked by a dotted line with their status; a limit as a dashed line with its crossings."""
    from matplotlib.figure import Figure
    keys0, vals0, _ = axis
    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.add_subplot()
    numeric = _numeric(keys0, vals0)
    xs = _axis_x(keys0, vals0, index)
    order = np.argsort(xs, kind="stable")
    sel = order[ok[order]]
    ax.plot(xs[sel], y[sel], "o-", color="C0")
    for i in np.flatnonzero(~ok):
        ax.axvline(xs[i], color="0.7", ls=":")
        ax.annotate(df["status"].iloc[i], (xs[i], ax.get_ylim()[0]), rotation=90,
                    va="bottom", ha="right", fontsize=8, color="0.4")
    if limit is not None:
        ax.axhline(limit, color="C3", ls="--", lw=1.2, gid="limit",
                   label=f"limit {limit:g}")
        for xc in _crossings_1d(xs[sel], y[sel], float(limit)):
            ax.axvline(xc, color="C3", ls=":", lw=1.0, gid="limit_crossing")
            ax.annotate(f"{xc:.4g}", (xc, limit), xytext=(3, 3), textcoords="offset points",
                        fontsize=8, color="C3")
        ax.legend(fontsize=8, loc="best")
    if not numeric:
        ax.set_xticks(range(len(vals0)), [_tick(keys0, v) for v in vals0],
                      rotation=30, ha="right")
    ax.set_xlabel(_axis_name(keys0))
    ax.set_ylabel(column_label(metric))
    ax.grid(alpha=0.3)
    fig.subplots_adjust(left=0.16, right=0.96, bottom=0.2, top=0.9)
    return fig


def _heat_map(df, metric, y, ok, axes, coords, limit=None):
    """Heat maps over the first two axes, one panel per combination of the others; a limit as
    a red contour line (with its level)."""
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure
    grey = ListedColormap(["0.88"])
    (k0, v0, _), (k1, v1, _) = axes[0], axes[1]
    rest = axes[2:]
    panels_data = _panels(df, y, ok, axes, coords)
    n = len(panels_data)
    ncol = min(n, 3)
    nrow = int(math.ceil(n / ncol))
    fig = Figure(figsize=(1.6 + (1.0 + 0.9 * len(v0)) * ncol + 1.2,
                          max(3.4, 0.9 + (0.9 + 0.5 * len(v1)) * nrow)))
    vmin, vmax = (np.nanmin(y[ok]), np.nanmax(y[ok])) if np.isfinite(y[ok]).any() \
        else (0.0, 1.0)
    panels = fig.subplots(nrow, ncol, squeeze=False)
    im = None
    for p, (Z, status, rv) in enumerate(panels_data):
        ax = panels.flat[p]
        ax.imshow(np.where(status == "", np.nan, 0.0), cmap=grey, vmin=0, vmax=1,
                  origin="lower", aspect="auto")
        im = ax.imshow(Z, cmap="viridis", vmin=vmin, vmax=vmax, origin="lower", aspect="auto")
        for (r, c), s in np.ndenumerate(status):
            if s == "":
                continue
            if s == "ok" and np.isfinite(Z[r, c]):
                light = (Z[r, c] - vmin) < 0.5 * (vmax - vmin)
                ax.text(c, r, f"{Z[r, c]:.3g}", ha="center", va="center", fontsize=8,
                        color="w" if light else "k")
            else:
                ax.text(c, r, s if s != "ok" else "nan", ha="center", va="center",
                        fontsize=8, color="0.2")
        if limit is not None:
            for line in _contour_index(Z, float(limit)):
                ax.plot(line[:, 0], line[:, 1], color="C3", lw=2.0, gid="limit")
            ax.set_xlim(-0.5, len(v0) - 0.5)
            ax.set_ylim(-0.5, len(v1) - 0.5)
        ax.set_xticks(range(len(v0)), [_tick(k0, v) for v in v0])
        ax.set_yticks(range(len(v1)), [_tick(k1, v) for v in v1])
        ax.set_xlabel(_axis_name(k0))
        if p % ncol == 0:
            ax.set_ylabel(_axis_name(k1))
        if rest:
            ax.set_title(", ".join(f"{_axis_name(k)} = {_tick(k, v[j])}"
                                   for (k, v, _), j in zip(rest, rv)), fontsize=9)
    for ax in list(panels.flat)[n:]:
        ax.set_visible(False)
    ticks = max(len(_tick(k1, v)) for v in v1)
    fig.subplots_adjust(left=min(0.4, (0.5 + 0.09 * ticks) / fig.get_figwidth()),
                        right=0.82, bottom=0.16, top=0.88,
                        wspace=min(0.9, 0.15 + 0.06 * ticks), hspace=0.55)
    cb = fig.colorbar(im, cax=fig.add_axes([0.86, 0.16, 0.025, 0.72]),
                      label=column_label(metric))
    if limit is not None and vmin <= limit <= vmax:
        cb.ax.axhline(limit, color="C3", lw=2.0)
    return fig


def map_figure(df, keys, metric, limit=None, title=""):
    """The map of one metric (see plot_maps) as a matplotlib Figure, or None when no key takes
    two values.

    Parameters
    ----------
    df : pandas.DataFrame
        The results table.
    keys : list of str
        The swept keys.
    metric : str
        The column to draw.
    limit : float, default None
        Draw where the metric crosses this level (limit_lines): a contour on a heat map, a
        dashed line and its crossings on a line map.
    title : str, default ''
        Added to the figure's title.

    Returns
    -------
    matplotlib.figure.Figure or None
    """
    layout = _layout(df, keys)
    if layout is None:
        return None
    axes, index, coords = layout
    y = df[metric].to_numpy(float)
    ok = (df["status"] == "ok").to_numpy()
    if len(axes) == 1:
        fig = _line_map(df, metric, y, ok, axes[0], index[0], limit)
    else:
        fig = _heat_map(df, metric, y, ok, axes, coords, limit)
    head = column_label(metric) + (f", limit {limit:g}" if limit is not None else "")
    fig.suptitle(head + (f" ({title})" if title else ""), fontsize=10)
    return fig


def plot_maps(df, keys, out_dir, metrics=None, title="", limits=None):
    """One PNG per metric in ``out_dir``: a heat map over two swept axes, lines over one, small
    multiples over more (a heat map of the first two axes per combination of the others).
    Cases that are not ``ok`` show as grey cells with their status. Axis and colour-bar
    labels are readable names with units (metrics.column_label).

    Parameters
    ----------
    df : pandas.DataFrame
        The results table (load_results).
    keys : list of str
        The swept keys (keys changing together make one axis).
    out_dir : str or pathlib.Path
        Folder of the PNGs (created).
    metrics : list of str, default None
        The columns to draw (None: every METRICS column but t_reached_s).
    title : str, default ''
        Added to every figure's title.
    limits : dict, default None
        {metric: level}: the map of that metric also shows where it crosses the level
        (e.g. ``{"min_sheave_slip_margin": 1.5}``); a metric named here is drawn even when
        ``metrics`` leaves it out.

    Returns
    -------
    list of pathlib.Path
        The PNGs written ([] when no key takes more than one value).

    Raises
    ------
    KeyError
        A limit on a column the table does not have.
    """
    limits = dict(limits or {})
    bad = [m for m in limits if m not in df.columns]
    if bad:
        raise KeyError(f"limits on {', '.join(map(repr, bad))}: not columns of the results")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if _layout(df, keys) is None:
        return []
    if metrics is None:
        metrics = [k for k in METRICS if k != "t_reached_s"]
    metrics = [m for m in metrics if m in df.columns]
    metrics += [m for m in limits if m not in metrics]
    paths = []
    for metric in metrics:
        fig = map_figure(df, keys, metric, limits.get(metric), title)
        path = out_dir / f"{metric}.png"
        fig.savefig(path, dpi=100)
        paths.append(path)
    return paths
