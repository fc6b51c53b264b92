"""Identify scenario parameters (the sheave's A0, damping, the swivels' friction, ...) from a
measured record: a least-squares fit whose every evaluation is a run of the public API.

The fit (``scipy.optimize.least_squares``, trust-region reflective, with bounds) works on the
parameters scaled by their ranges, ``z = (p - lo) / (hi - lo)`` in [0, 1], and on the weighted
residual ``r = (measured - simulated) / sigma_c`` over the record's valid samples in the window
(the run's outputs resampled onto the measured times by a cubic spline; sigma_c the noise of
the channel, studies/measured.py). The Jacobian is a forward difference of ``DIFF_STEP`` of the
range per parameter (backward at the upper bound), its columns run in parallel on Dask: each
evaluation is :func:`exuhoist.studies.sweeps.run_case`, i.e. :func:`exuhoist.simulate` (or
:func:`exuhoist.resume` of the same case) from the static equilibrium at t = 0 to the end of the
window. There is no second solver. With more Dask workers than parameters, a point's
Jacobian runs start with the point itself (speculatively), so that an accepted step costs one
round of runs instead of two.

A run that fails (static solve, time integration, NaN channels) counts as a residual of
``FAILED_RESIDUAL`` noise levels per sample, with a note: the trust region shrinks away from
it; a failed Jacobian run is replaced by the backward one. Every parameter value is rounded to
``SIGNIFICANT`` digits before its run (far below the difference step and the solver's
accuracy), so that fits of the same data repeat the same runs.

The folder ``DIR`` (as a sweep's): ``identify.json`` (the definition and its hash; a folder of
another fit is refused unless ``force``), ``cases/<id>/`` one folder per run, named by the
hash of its scenario and backend (any fit reuses a run it needs: a finished one is read, a
shorter one continued from its checkpoint, a killed one resumed), ``evaluations.csv`` (every
evaluation: role, values, cost, status), ``measured.csv`` (the record used, in the model's
units), ``result.json`` / ``result.txt`` (:class:`~exuhoist.studies.identification.Identification`),
``jacobian.npz``, ``fit.png`` and ``fitted_scenario.toml`` (the scenario with the estimates,
for ``exuhoist run``). Started again, the same fit replays its finished runs from the folder.
"""
from __future__ import annotations

import hashlib
import json
import math
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import IdentifiabilityWarning, IdentificationError, RecordError
from ..log import progress_line
from ..model.scenario import ScenarioError, iter_fields
from .identification import Identification, covariance, identifiability, plot_fit
from .measured import Record, read_record, set_noise
from .sweeps import (CHECKPOINT_EVERY, Case, _client, _finished_solution, _scenario_arg,
                     _setup_case, _write_json, run_case)

__all__ = ["identify", "run_folder", "parse_params", "parse_bounds", "DIFF_STEP", "STOP_CHI2",
           "FAILED_RESIDUAL", "SIGNIFICANT", "MANIFEST"]

#: forward-difference step of the Jacobian, a fraction of each parameter's range
DIFF_STEP = 1e-3
#: stop when a Gauss-Newton step would lower chi-square by less than this (the estimates are
#: then within about a tenth of a standard error of the optimum)
STOP_CHI2 = 0.01
#: weighted residual of every sample of a failed run (in noise levels)
FAILED_RESIDUAL = 1e3
#: significant digits of a run's parameter values
SIGNIFICANT = 12
MANIFEST = "identify.json"
RUN_COST = "run_cost.json"
#: default upper bound: this many times the scenario's value (lower: the field's minimum)
DEFAULT_SPAN = 4.0
_RESULTS = ("result.json", "result.txt", "evaluations.csv", "measured.csv", "jacobian.npz",
            "fit.png", "fitted_scenario.toml")


# -- parameters -------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Param:
    key: str
    lo: float
    hi: float
    unit: str

    @property
    def range(self):
        return self.hi - self.lo

    def value(self, z):
        """The run's value at scaled z, rounded to SIGNIFICANT digits."""
        v = self.lo + float(z) * self.range
        return float(f"{v:.{SIGNIFICANT}g}")

    def scaled(self, v):
        return (float(v) - self.lo) / self.range


def parse_params(params) -> list:
    """``"sheave.A0,rbrsd.mu"`` or a list of dotted keys -> the list (no repeats)."""
    keys = [k.strip() for k in (params.split(",") if isinstance(params, str) else params)]
    keys = [k for k in keys if k]
    if not keys:
        raise ScenarioError("--params: name at least one scenario field, e.g. sheave.A0")
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        raise ScenarioError(f"--params: {', '.join(twice)} given twice")
    return keys


def parse_bounds(items) -> dict:
    """``["sheave.A0=0:0.05", "rbrsd.mu=0:0.5,balance_rope.zeta_B=0:0.02"]`` ->
    {key: (lo, hi)}; ScenarioError for an item that is not ``key=lo:hi``."""
    out = {}
    for item in items or ():
        for part in (p for p in str(item).split(",") if p.strip()):
            key, sep, rng = part.partition("=")
            lo, colon, hi = rng.partition(":")
            try:
                if not (sep and colon and key.strip()):
                    raise ValueError
                out[key.strip()] = (float(lo), float(hi))
            except ValueError:
                raise ScenarioError(f"--bounds {part!r}: expected key=lo:hi, e.g. "
                                    f"sheave.A0=0:0.05") from None
    return out


def _parameters(sc, keys, bounds):
    """The checked parameters: numeric scenario fields, lo < hi finite, both accepted by the
    scenario. Default bounds: the field's minimum (0 when it has none) to DEFAULT_SPAN times
    its value."""
    fields = {p: (v, f) for p, v, f, _ in iter_fields(sc)}
    bounds = dict(bounds or {})
    extra = [k for k in bounds if k not in keys]
    if extra:
        raise ScenarioError(f"--bounds for {', '.join(extra)}, which is not in --params")
    out, problems = [], []
    for k in keys:
        if k not in fields:
            problems.append(f"{k!r}: not a scenario field (e.g. sheave.A0, "
                            f"hoisting_ropes.zeta_v, balance_rope.zeta_B, rbrsd.mu)")
            continue
        v, f = fields[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            problems.append(f"{k} = {v!r}: only numeric fields can be fitted")
            continue
        if k in bounds:
            lo, hi = bounds[k]
        else:
            lo = f.metadata.get("min") or f.metadata.get("min_open") or 0.0
            hi = DEFAULT_SPAN * float(v)
            if not hi > lo:
                problems.append(f"{k} = {v!r}: give its bounds (--bounds {k}=lo:hi)")
                continue
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            problems.append(f"{k}: bounds {lo!r}:{hi!r} must be finite with lo < hi")
            continue
        for b in (lo, hi):
            try:
                sc.with_updates({k: b})
            except ScenarioError as exc:
                problems.append(f"bound {k} = {b:g} is not a valid scenario: {exc}")
        out.append(_Param(k, float(lo), float(hi), str(f.metadata.get("unit", ""))))
    if problems:
        raise ScenarioError("cannot fit: " + "; ".join(problems))
    return out


# -- the residual -----------------------------------------------------------------------------
class _Residual:
    """The weighted residual over the record's valid samples in the window, channel by
    channel (record order), each in time order."""

    def __init__(self, record, window):
        self.channels = record.channels
        self.parts = []
        for c in self.channels:
            t, y = record.samples(c, window)
            if t.size == 0:
                raise RecordError(f"channel {c!r} has no sample in the window "
                                  f"{window[0]:g}..{window[1]:g} s")
            self.parts.append((c, t, y, record.noise[c]))
        self.times = np.concatenate([p[1] for p in self.parts])
        self.index = np.concatenate([np.full(p[1].size, i) for i, p in enumerate(self.parts)])
        self.m = self.times.size

    def simulated(self, run):
        """The run's channels on the measured times (cubic spline through its outputs)."""
        from scipy.interpolate import CubicSpline
        return np.concatenate([CubicSpline(run.t, run.y[c])(t) for c, t, _, _ in self.parts])

    def __call__(self, run):
        if run.status != "ok":
            return np.full(self.m, FAILED_RESIDUAL)
        y = np.concatenate([p[2] for p in self.parts])
        s = np.concatenate([np.full(p[1].size, p[3]) for p in self.parts])
        return (y - self.simulated(run)) / s


# -- the runs, on Dask ------------------------------------------------------------------------
@dataclass
class _Run:
    case: str
    status: str
    message: str = ""
    t: np.ndarray | None = None
    y: dict | None = None
    wall_s: float = math.nan
    cpu_s: float = math.nan
    reused: bool = False


def _run_point(case_dir, case_id, updates, t_end, backend, checkpoint_every):
    """One run on a Dask worker (:func:`run_case`), its CPU time and end time recorded in the
    case folder (``run_cost.json``) so that a later fit knows what the run cost and how far a
    failure got."""
    cpu0 = time.process_time()
    row = run_case(case_dir, case_id, updates, t_end, backend, checkpoint_every)
    cost = {"t_end": t_end, "status": row["status"], "message": row["message"],
            "wall_s": row["wall_s"], "cpu_s": time.process_time() - cpu0}
    _write_json(Path(case_dir) / RUN_COST, cost)
    return cost


def _channels_of(sol, channels, t_end):
    """(t, {channel: y}) of a Solution up to t_end; RecordError for a channel this scenario's
    runs do not produce."""
    df = sol.to_dataframe()
    missing = [c for c in channels if c not in df.columns]
    if missing:
        raise RecordError(f"the runs of this scenario do not produce {', '.join(missing)} "
                          f"(they give {', '.join(df.columns)})")
    t = np.asarray(df.index, float)
    keep = t <= t_end * (1 + 1e-12)
    return t[keep], {c: df[c].to_numpy(float)[keep] for c in channels}


class _Runs:
    """The runs of a fit: one case folder each (named by content), submitted to Dask once,
    read back from the folder when finished there before."""

    def __init__(self, client, out, scenario, params, t_end, backend, checkpoint_every,
                 channels):
        self.client, self.out, self.sc, self.params = client, Path(out), scenario, params
        self.t_end, self.backend, self.every, self.channels = t_end, backend, checkpoint_every, \
            channels
        self.futures, self.done = {}, {}
        self.tag = f"{time.time_ns()}"

    def updates(self, z):
        return {p.key: p.value(zi) for p, zi in zip(self.params, z)}

    def case_id(self, updates):
        sc = self.sc.with_updates(updates)
        return run_folder(self.out, sc, self.backend).name, sc

    def submit(self, z) -> str:
        upd = self.updates(z)
        cid, sc = self.case_id(upd)
        if cid in self.done or cid in self.futures:
            return cid
        d = self.out / "cases" / cid
        sol = _finished_solution(d, self.t_end)
        cost = _read_cost(d)
        if sol is not None:
            t, y = _channels_of(sol, self.channels, self.t_end)
            self.done[cid] = _Run(cid, "ok", t=t, y=y, wall_s=cost.get("wall_s", math.nan),
                                  cpu_s=cost.get("cpu_s", math.nan), reused=True)
        elif cost.get("status") == "failed" and cost.get("t_end", 0.0) >= self.t_end:
            self.done[cid] = _Run(cid, "failed", cost.get("message", ""),
                                  wall_s=cost.get("wall_s", math.nan),
                                  cpu_s=cost.get("cpu_s", math.nan), reused=True)
        else:
            _setup_case(self.out, Case(cid, upd, sc, t_end=self.t_end))
            self.futures[cid] = self.client.submit(
                _run_point, str(d), cid, upd, self.t_end, self.backend, self.every,
                pure=False, key=f"exuhoist-identify-{cid}-{self.tag}")
        return cid

    def get(self, z) -> _Run:
        cid = self.submit(z)
        if cid in self.done:
            return self.done[cid]
        fut = self.futures.pop(cid)
        try:
            cost = fut.result()
        except Exception as exc:     # noqa: BLE001 - a lost worker: the case is not recorded
            cost = {"status": "failed", "message": f"{type(exc).__name__}: {exc}"}
        run = _Run(cid, "failed", cost.get("message", ""), wall_s=cost.get("wall_s", math.nan),
                   cpu_s=cost.get("cpu_s", math.nan))
        sol = _finished_solution(self.out / "cases" / cid, self.t_end)
        if sol is not None:
            run.t, run.y = _channels_of(sol, self.channels, self.t_end)
            bad = [c for c, v in run.y.items() if not np.all(np.isfinite(v))]
            run.status = "failed" if bad else "ok"
            run.message = f"non-finite values in {', '.join(bad)}" if bad else ""
        elif not run.message:
            run.message = "the run did not reach the end of the window"
        self.done[cid] = run
        return run

    def cancel(self):
        for f in self.futures.values():
            f.cancel()
        self.futures.clear()


def run_folder(out_dir, scenario, backend="exudyn") -> Path:
    """The folder ``out_dir/cases/<id>`` of a scenario's run in a fit's folder, ``<id>`` the
    hash of the scenario and the backend: a run of that scenario made elsewhere (say, the run
    behind a synthetic record, by ``exuhoist.simulate(..., out_dir=run_folder(...))``) is
    reused by every fit in ``out_dir`` that needs it.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The fit's folder (``identify(..., out_dir=...)``).
    scenario : Scenario
        The scenario of the run.
    backend : str, default 'exudyn'
        The backend the run uses.

    Returns
    -------
    pathlib.Path
        The run's folder (not created here).
    """
    text = json.dumps({"scenario": scenario.to_toml(), "backend": str(backend)}, sort_keys=True)
    return Path(out_dir) / "cases" / ("r" + hashlib.sha256(text.encode()).hexdigest()[:16])


def _read_cost(d):
    try:
        return json.loads((Path(d) / RUN_COST).read_text())
    except (OSError, json.JSONDecodeError):
        return {}


# -- one least-squares problem ----------------------------------------------------------------
class _StartFailed(Exception):
    pass


class _Converged(Exception):
    """Raised from jac: a Gauss-Newton step from here would lower chi-square by less than
    ``stop_chi2`` (the estimates lie within a small fraction of a standard error of the
    optimum)."""

    def __init__(self, z, J, r):
        super().__init__("converged")
        self.z, self.J, self.r = z, J, r


class _Problem:
    """fun and jac of least_squares over scaled parameters, with the log of evaluations."""

    def __init__(self, runs, residual, params, diff_step, speculate, log, start_index,
                 stop_chi2):
        self.runs, self.residual, self.params = runs, residual, params
        self.h, self.speculate, self.log, self.start = diff_step, speculate, log, start_index
        self.stop_chi2, self.first, self.nfev = stop_chi2, True, 0

    def neighbour(self, z, j):
        zn = np.array(z, float)
        zn[j] = z[j] + self.h if z[j] + self.h <= 1.0 else z[j] - self.h
        return zn

    def fun(self, z):
        if self.speculate:
            self.runs.submit(z)
            for j in range(len(z)):
                self.runs.submit(self.neighbour(z, j))
        run = self.runs.get(z)
        r = self.residual(run)
        self.nfev += 1
        self.log(self.start, "point", z, run, r)
        if self.first and run.status != "ok":
            raise _StartFailed(run.message)
        self.first = False
        return r

    def jac(self, z):
        r0 = self.residual(self.runs.get(z))
        p0 = np.array([p.value(zi) for p, zi in zip(self.params, z)])
        for j in range(len(z)):
            self.runs.submit(self.neighbour(z, j))
        J = np.zeros((r0.size, len(z)))
        for j, p in enumerate(self.params):
            zn = self.neighbour(z, j)
            run = self.runs.get(zn)
            self.log(self.start, f"jacobian {p.key}", zn, run, None)
            if run.status != "ok":
                zn = np.array(z, float)
                zn[j] = 2 * z[j] - self.neighbour(z, j)[j]
                if 0.0 <= zn[j] <= 1.0:
                    run = self.runs.get(zn)
                    self.log(self.start, f"jacobian {p.key} (other side)", zn, run, None)
            if run.status != "ok":
                self.log.note(f"start {self.start + 1}: the Jacobian column of {p.key} at "
                              f"{p.value(z[j]):.6g} is zero: its runs failed ({run.message})")
                continue
            dz = (p.value(zn[j]) - p0[j]) / p.range
            J[:, j] = (self.residual(run) - r0) / dz
        if self.stop_chi2 > 0 and _gauss_newton_gain(J, r0, z) < self.stop_chi2:
            raise _Converged(np.array(z, float), J, r0)
        return J


def _gauss_newton_gain(J, r, z):
    """The chi-square a Gauss-Newton step (kept inside the box [0, 1]) would remove, by the
    linear model: ``|r|^2 - |r + J dz|^2``."""
    dz = np.linalg.lstsq(J, -r, rcond=None)[0]
    lo, hi = -np.asarray(z), 1.0 - np.asarray(z)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(dz > 0, hi / dz, np.where(dz < 0, lo / dz, np.inf))
    dz = dz * min(1.0, float(np.min(f))) if dz.size else dz
    return float(r @ r - np.sum((r + J @ dz) ** 2))


class _Log:
    """evaluations.csv and the progress lines."""

    def __init__(self, out, params, progress):
        self.path, self.params, self.progress = Path(out) / "evaluations.csv", params, progress
        self.rows, self.notes, self.seen = [], [], set()

    def __call__(self, start, role, z, run, r):
        cost = float(0.5 * np.sum(r * r)) if r is not None else math.nan
        row = {"evaluation": len(self.rows) + 1, "start": start + 1, "role": role,
               **{p.key: p.value(zi) for p, zi in zip(self.params, z)},
               "case": run.case, "status": run.status, "cost": cost,
               "reused": run.reused, "wall_s": run.wall_s, "cpu_s": run.cpu_s,
               "message": run.message}
        self.rows.append(row)
        vals = ", ".join(f"{p.key} = {p.value(zi):.6g}" for p, zi in zip(self.params, z))
        if run.status != "ok" and run.case not in self.seen:
            self.note(f"run {run.case} ({vals}) failed and counts as a residual of "
                      f"{FAILED_RESIDUAL:g} noise levels per sample: {run.message}")
        self.seen.add(run.case)
        import pandas as pd
        tmp = self.path.with_name(self.path.name + ".tmp")
        pd.DataFrame(self.rows).to_csv(tmp, index=False)
        tmp.replace(self.path)
        if self.progress:
            what = f"cost {cost:.6g}" if r is not None else run.status
            progress_line(f"[identify] {row['evaluation']:3d} start {start + 1} {role}: "
                          f"{vals}: {what}{' (reused)' if run.reused else ''}")

    def note(self, text):
        if text not in self.notes:
            self.notes.append(text)


# -- the folder -------------------------------------------------------------------------------
def _prepare(out, definition, force):
    """Create or check DIR (module docstring); force replaces another fit's results and keeps
    the runs (named by content, valid for any fit)."""
    out = Path(out).resolve()
    digest = hashlib.sha256(json.dumps(definition, sort_keys=True, default=str)
                            .encode()).hexdigest()
    manifest = out / MANIFEST
    if out.exists() and not out.is_dir():
        raise RecordError(f"--out {out}: not a folder")
    if out.is_dir() and any(p.name != "cases" for p in out.iterdir()):   # cases/ alone: runs
        if not manifest.exists():                                          # put in (run_folder)
            raise RecordError(f"--out {out}: the folder is not empty and holds no "
                              f"identification ({MANIFEST} is missing): choose a new or empty "
                              f"folder")
        try:
            old = json.loads(manifest.read_text()).get("hash")
        except (OSError, json.JSONDecodeError):
            old = None
        if old != digest:
            if not force:
                raise RecordError(f"--out {out}: the folder holds another identification "
                                  f"(definition hash {str(old)[:12]}, this one {digest[:12]}): "
                                  f"choose another folder, or --force to replace its results "
                                  f"(its runs are kept and reused)")
            for name in _RESULTS:
                (out / name).unlink(missing_ok=True)
    (out / "cases").mkdir(parents=True, exist_ok=True)
    _write_json(manifest, {"hash": digest, "definition": definition})
    return out


def _window(record, sc, window):
    """The fit window (t0, t1), checked against the trip (0..scenario.t_end)."""
    t_trip = float(sc.t_end)
    if window is None:
        t0, t1 = float(record.t[0]), float(record.t[-1])
        if t0 < 0 or t1 > t_trip * (1 + 1e-12):
            raise RecordError(f"the record covers {t0:g}..{t1:g} s, the trip (run) "
                              f"0..{t_trip:g} s: give a window inside the trip")
    else:
        t0, t1 = (float(x) for x in window)
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise RecordError(f"--window {t0:g}:{t1:g}: expected T0 < T1")
        if t0 < 0 or t1 > t_trip * (1 + 1e-12):
            raise RecordError(f"--window {t0:g}:{t1:g} s: the trip (run) covers 0..{t_trip:g} s")
        if t1 < record.t[0] or t0 > record.t[-1]:
            raise RecordError(f"--window {t0:g}:{t1:g} s: the record covers "
                              f"{record.t[0]:g}..{record.t[-1]:g} s")
    return t0, t1


def _run_end(sc, t_last):
    """The runs' end time: the first output time at or after the last sample used."""
    from ..run.timegrid import time_grid
    dt = sc.output.interval
    n = max(1, math.ceil(t_last / dt - 1e-9))
    return time_grid(n * dt, sc.solver.h, dt, warn=False).t_end


def _starts(params, sc, start, starts, seed):
    """Scaled starting points: the scenario's values (or ``start``), clipped into the bounds,
    then Halton points of the box."""
    values = {p: v for p, v, _, _ in iter_fields(sc)}
    start = dict(start or {})
    bad = [k for k in start if k not in [p.key for p in params]]
    if bad:
        raise ScenarioError(f"start for {', '.join(bad)}, which is not in --params")
    z0 = np.clip([p.scaled(start.get(p.key, values[p.key])) for p in params], 0.0, 1.0)
    out = [z0]
    if starts > 1:
        from scipy.stats import qmc
        out += list(qmc.Halton(len(params), scramble=True, seed=seed).random(starts - 1))
    return out


def _channel_table(record, residual, r, run):
    units = record.units()
    sim = residual.simulated(run) if run.status == "ok" else None
    out = {}
    for i, (c, t, y, s) in enumerate(residual.parts):
        sel = residual.index == i
        rw = r[sel]
        out[c] = {"samples": int(t.size), "noise": s, "noise_source": record.noise_source[c],
                  "unit": units[c], "unit_given": record.units_given[c],
                  "rms_residual": float(np.sqrt(np.mean((y - sim[sel]) ** 2)))
                  if sim is not None else math.nan,
                  "rms_weighted": float(np.sqrt(np.mean(rw ** 2)))}
    return out


def _write_record(record, window, path):
    import pandas as pd
    sel = (record.t >= window[0]) & (record.t <= window[1])
    units = record.units()
    df = pd.DataFrame({f"{c} [{units[c]}]": record.values[c][sel] for c in record.channels},
                      index=pd.Index(record.t[sel], name="time [s]"))
    tmp = Path(str(path) + ".tmp")
    with open(tmp, "w") as f:
        for c in record.channels:
            f.write(f"# noise {c}: {record.noise[c]!r} {units[c]} ({record.noise_source[c]})\n")
        df.to_csv(f, float_format="%.17g")
    tmp.replace(path)


@dataclass
class _Solved:
    x: np.ndarray
    jac: np.ndarray
    fun: np.ndarray
    success: bool
    message: str
    nfev: int

    @property
    def cost(self):
        return float(0.5 * self.fun @ self.fun)


def _solve(problem, z0, xtol, ftol, gtol, max_runs):
    """least_squares (trust-region reflective in the box [0, 1]) from z0, stopped early by
    the problem's chi-square criterion."""
    from scipy.optimize import least_squares
    try:
        res = least_squares(problem.fun, z0, jac=problem.jac, bounds=(0.0, 1.0), method="trf",
                            x_scale=1.0, xtol=xtol, ftol=ftol, gtol=gtol, max_nfev=max_runs)
    except _Converged as c:
        return _Solved(c.z, c.J, c.r, True, f"a Gauss-Newton step would lower chi-square by "
                       f"less than {problem.stop_chi2:g}", problem.nfev)
    return _Solved(res.x, res.jac, res.fun, bool(res.success), str(res.message), int(res.nfev))


def identify(scenario, measured, params, *, bounds=None, window=None, noise=None, start=None,
             starts=1, out_dir=None, backend="exudyn", client=None, scheduler=None,
             workers=None, diff_step=DIFF_STEP, stop_chi2=STOP_CHI2, xtol=1e-5, ftol=1e-6,
             gtol=1e-8, max_runs=40, seed=0, checkpoint_every=CHECKPOINT_EVERY, force=False,
             progress=True, plot=True) -> Identification:
    """Fit scenario parameters to a measured record (module docstring).

    Parameters
    ----------
    scenario : Scenario, str or pathlib.Path
        The hoist and its trip (a Scenario, ``"paper"`` or a scenario file).
    measured : str, pathlib.Path, pandas.DataFrame or Record
        The record (:func:`exuhoist.studies.measured.read_record`): a CSV or netCDF of a time
        column and channels named as exuhoist's, with units in brackets.
    params : str or list of str
        Dotted scenario keys to fit, e.g. ``"sheave.A0,hoisting_ropes.zeta_v"``.
    bounds : dict, default None
        {key: (lo, hi)} in the scenario's units (default: the field's minimum to
        DEFAULT_SPAN times the scenario's value).
    window : (float, float), default None
        (T0, T1) [s] of trip time: the samples fitted (default: the whole record); the runs go
        from 0 to the first output at or after the last sample used.
    noise : dict, default None
        {channel: standard deviation} (a number in the model's unit or a text with its unit,
        ``"0.2 kN"``); the others are estimated from the record
        (:func:`~exuhoist.studies.measured.estimate_noise`).
    start : dict, default None
        {key: value} of the first starting point (default: the scenario's values).
    starts : int, default 1
        Starting points (multi-start): the first, then Halton points of the bounds' box; the
        fit of the lowest cost is the result.
    out_dir : str or pathlib.Path
        The fit's folder (required; module docstring).
    backend : str, default "exudyn"
        "exudyn" or "numpy".
    client, scheduler, workers
        The Dask cluster, as :func:`exuhoist.sweep`: a ``distributed.Client``, else a
        scheduler address, else a LocalCluster of ``workers`` processes (default: the cores).
    diff_step : float, default DIFF_STEP
        Forward-difference step, a fraction of each range.
    stop_chi2 : float, default STOP_CHI2
        Stop when a Gauss-Newton step from an accepted point would lower chi-square by less
        than this (0: least_squares' own tests only).
    xtol, ftol, gtol : float
        least_squares' tolerances (xtol on the scaled parameters).
    max_runs : int, default 40
        Evaluations of the residual per start (the Jacobian's runs come on top).
    seed : int, default 0
        Seed of the Halton points.
    checkpoint_every : float, default 1
        Simulated seconds between a run's checkpoints.
    force : bool, default False
        Replace the results of another fit in out_dir (its runs are kept and reused).
    progress : bool, default True
        One line per evaluation on stderr.
    plot : bool, default True
        Write ``fit.png``.

    Returns
    -------
    Identification

    Raises
    ------
    ScenarioError
        Unknown or non-numeric parameters, bounds the scenario rejects.
    RecordError
        A record that cannot be used (a channel the model does not produce, a unit that
        cannot convert, a window the trip or the record does not cover), a folder of another
        fit.
    IdentificationError
        The runs at every starting point failed.

    Warns
    -----
    IdentifiabilityWarning
        For each combination of parameters the data cannot separate.
    """
    from ..extras import require
    require("exuhoist identify", "distributed", "pandas")
    wall0 = time.perf_counter()
    if out_dir is None:
        raise ValueError("out_dir: a fit keeps every run in a folder under it; give one")
    if not (0.0 < float(diff_step) < 0.5):
        raise ValueError(f"diff_step = {diff_step!r}: expected a fraction of the range in (0, 0.5)")
    sc, plist, record, win, residual, t_end, z_starts = _inputs(
        scenario, measured, params, bounds, window, noise, start, starts, seed)
    definition = {"scenario": sc.to_toml(), "params": [[p.key, p.lo, p.hi] for p in plist],
                  "starts": [[float(x) for x in z] for z in z_starts], "window": list(win),
                  "t_end": t_end, "backend": backend, "record": record.digest(),
                  "channels": record.channels, "diff_step": float(diff_step),
                  "tolerances": [stop_chi2, xtol, ftol, gtol], "max_runs": max_runs,
                  "significant": SIGNIFICANT}
    out = _prepare(out_dir, definition, force)
    _write_record(record, win, out / "measured.csv")
    log = _Log(out, plist, progress)
    with _client(client, scheduler, workers) as c:
        n_workers = len(c.scheduler_info().get("workers", {}))
        runs = _Runs(c, out, sc, plist, t_end, backend, checkpoint_every, record.channels)
        try:
            best, rows, first = _fit_starts(runs, residual, plist, z_starts, log, diff_step,
                                            n_workers > len(plist), stop_chi2,
                                            (xtol, ftol, gtol, max_runs))
        finally:
            runs.cancel()
    result = _result(sc, record, residual, plist, best, rows, first, runs, log, win, out,
                     time.perf_counter() - wall0)
    for w in result.identifiability:
        warnings.warn(w["message"], IdentifiabilityWarning, stacklevel=2)
    _write_outputs(result, out, record, win, runs, best, first, plot)
    return result


def _inputs(scenario, measured, params, bounds, window, noise, start, starts, seed):
    """The checked inputs of a fit, before any run: the scenario, parameters, record, window,
    residual, the runs' end time and the scaled starting points."""
    if isinstance(starts, bool) or not isinstance(starts, int) or starts < 1:
        raise ValueError(f"starts = {starts!r}: expected a positive whole number")
    sc = _scenario_arg(scenario)
    plist = _parameters(sc, parse_params(params), bounds)
    if isinstance(measured, Record):        # its stated noise kept unless given again
        stated = {c: v for c, v in measured.noise.items()
                  if measured.noise_source.get(c) == "stated"}
        record = set_noise(measured, {**stated, **(noise or {})})
    else:
        record = read_record(measured, noise=noise)
    win = _window(record, sc, window)
    residual = _Residual(record, win)
    if residual.m <= len(plist):
        raise RecordError(f"{residual.m} samples in the window for {len(plist)} parameters")
    t_end = _run_end(sc, float(residual.times.max()))
    return sc, plist, record, win, residual, t_end, _starts(plist, sc, start, starts, seed)


def _fit_starts(runs, residual, plist, z_starts, log, diff_step, speculate, stop_chi2,
                tolerances):
    """least_squares from every start; returns (best OptimizeResult with its start index,
    a table row per start, the run at the first start that ran)."""
    best, rows, first = None, [], None
    messages = []
    for k, z0 in enumerate(z_starts):
        problem = _Problem(runs, residual, plist, diff_step, speculate, log, k, stop_chi2)
        row = {"start": k + 1, **{f"start {p.key}": p.value(z) for p, z in zip(plist, z0)}}
        try:
            res = _solve(problem, z0, *tolerances)
        except _StartFailed as exc:
            log.note(f"start {k + 1}: its run failed ({exc}); the start is left out")
            messages.append(str(exc))
            rows.append({**row, "status": "failed", "message": str(exc)})
            continue
        if first is None:
            first = runs.get(z0)
        rows.append({**row, **{p.key: p.value(z) for p, z in zip(plist, res.x)},
                     "cost": float(res.cost), "status": "ok" if res.success else "stopped",
                     "evaluations": int(res.nfev), "message": res.message})
        if best is None or res.cost < best[0].cost:
            best = (res, k)
    if best is None:
        raise IdentificationError("no starting point could be run: " + "; ".join(messages))
    return best, rows, first


def _result(sc, record, residual, plist, best, rows, first, runs, log, win, out, wall):
    """The Identification of the best start."""
    res, _ = best
    z = res.x
    run = runs.get(z)
    r = residual(run)
    J = np.asarray(res.jac, float) / np.array([p.range for p in plist])
    m, n = r.size, len(plist)
    s2 = float(np.sum(r * r) / (m - n))
    ranges = [p.range for p in plist]
    cov, se, corr = covariance(J, s2, ranges)
    names = [p.key for p in plist]
    est = {p.key: p.value(zi) for p, zi in zip(plist, z)}
    used = list(runs.done.values())
    cost = {"evaluations": len(log.rows), "runs": len(used),
            "new": sum(not u.reused for u in used), "reused": sum(u.reused for u in used),
            "failed": sum(u.status != "ok" for u in used),
            "cpu_s": float(np.nansum([u.cpu_s for u in used])),
            "cpu_s_new": float(np.nansum([u.cpu_s for u in used if not u.reused])),
            "run_wall_s": float(np.nansum([u.wall_s for u in used])), "wall_s": wall,
            "t_end": runs.t_end}
    at_bound = [p.key for p, zi in zip(plist, z) if zi <= 1e-6 or zi >= 1 - 1e-6]
    if at_bound:
        log.note(f"{', '.join(at_bound)} ended on a bound: the standard errors assume an "
                 f"interior optimum; widen the bounds if the physics allows")
    fitted = sc.with_updates({**est, "name": f"{sc.name} (identified)"})
    return Identification(
        params=names, units=[p.unit for p in plist], estimates=est,
        start={p.key: rows[0][f"start {p.key}"] for p in plist},
        bounds={p.key: (p.lo, p.hi) for p in plist},
        standard_errors=dict(zip(names, map(float, se))), covariance=cov, correlation=corr,
        reduced_chi2=s2, chi2=float(np.sum(r * r)), samples=m,
        channels=_channel_table(record, residual, r, run),
        identifiability=identifiability(J, s2, ranges, names), notes=list(log.notes),
        runs=cost, starts=rows, status=res.message, success=bool(res.success), window=win,
        scenario=fitted, out_dir=out, jacobian=J, row_times=residual.times, residual=r)


def _write_outputs(result, out, record, win, runs, best, first, plot):
    result.save(out / "result.json")
    (out / "result.txt").write_text(result.table() + "\n")
    np.savez(out / "jacobian.npz", jacobian=result.jacobian, times=result.row_times,
             residual=result.residual, params=np.array(result.params),
             channels=np.array(record.channels), channel_index=_index(record, win))
    text = result.scenario.to_toml()
    tmp = out / "fitted_scenario.toml.tmp"
    tmp.write_text(text)
    tmp.replace(out / "fitted_scenario.toml")
    if plot:
        run = runs.get(best[0].x)
        plot_fit(record, win, (run.t, run.y) if run.status == "ok" else None,
                 (first.t, first.y) if first is not None and first.status == "ok" else None,
                 out / "fit.png", title=f"{result.scenario.name}: " + ", ".join(
                     f"{k} = {v:.4g} +- {result.standard_errors[k]:.2g}"
                     for k, v in result.estimates.items()))


def _index(record, win):
    return np.concatenate([np.full(record.samples(c, win)[0].size, i)
                           for i, c in enumerate(record.channels)])
