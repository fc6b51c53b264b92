"""Agreement of a run with a reference: another run, or external results (a CSV of channels).

The measures are the quantities the paper's trip is judged by (MODEL.md s.8), each with the
tolerance within which two descriptions of the same model count as agreeing:

==========================  ================================================  ===========
measure                     definition                                        tolerance
==========================  ================================================  ===========
resonance time              time of the peak of the conveyance-displacement   0.5 s
                            (and end twist-rate) envelope, searched in the
                            reference's cruise phase less 8 s at each end
                            (:func:`analysis.resonance_time`)
envelope peak               that envelope's peak value, relative              2 %
twist-rate peak             the largest end twist rate in magnitude,          5 %
                            relative
loop extreme                the loop's largest in-plane and out-of-plane      0.05 m
                            swings in each direction
                            (:func:`analysis.lateral_extremes`), absolute
==========================  ================================================  ===========

Every channel also gets its largest difference over the common times, relative to the
reference's largest magnitude. Between two runs that row is informative (after a chaotic
event two valid runs part; their measures above carry the tolerances). Against external
results (a CSV, :func:`compare_table`) it is the channel's test, with a relative tolerance
by kind (:data:`CHANNEL_TOLERANCES`, overridable per channel):

==========================================  ==================================  =========
channel                                     test                                tolerance
==========================================  ==================================  =========
tensions and forces [N] (sheave, conveyance largest |difference| / the reference's   2 %
tension, attachment force)                  largest |value|
``rbrsd_slip`` (stick 0 / slip 1)           share of the outputs whose states   5 %
                                            differ
every other channel                         largest |difference| / largest      5 %
                                            |value|
==========================================  ==================================  =========

A channel that is zero throughout the reference cannot be judged relatively: its row stays
informative. A CSV column's unit in brackets (``sheave_tension_left [kN]``) is converted to
exuhoist's with pint; a unit that cannot be (another dimension, an unknown unit) is refused,
naming the column. The run is interpolated linearly onto the reference's output times within
the common window.
"""
from __future__ import annotations

import functools
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .analysis import LOOP_SPACING

__all__ = ["TOLERANCES", "CHANNEL_TOLERANCES", "channel_tolerance", "Comparison", "compare",
           "compare_table", "read_channels", "load_run", "plot"]

TOLERANCES = {"resonance_time": 0.5, "envelope_peak": 0.02, "twist_rate_peak": 0.05,
              "loop_extreme": 0.05}
#: the channel tests of compare_table (module docstring): relative tolerance of tensions and
#: forces (channels in N), the share of differing stick/slip states, and of every other channel
CHANNEL_TOLERANCES = {"force": 0.02, "slip": 0.05, "other": 0.05}
#: units exuhoist writes that pint spells otherwise
_PINT_NAMES = {"1": "dimensionless", "-": "dimensionless", "": "dimensionless"}
_SIDES = ("left", "right")
_EXTREMES = (("x_right", max, "in plane, +X"), ("x_left", min, "in plane, -X"),
             ("z_front", max, "out of plane, +Z"), ("z_back", min, "out of plane, -Z"))


@dataclass
class Comparison:
    """Rows of (quantity, run value, reference value, difference, unit, tolerance, within).

    ``difference`` is absolute for times and lengths, relative (run / reference - 1) for
    peaks; ``tolerance`` is None for the informative rows, which never fail; the rows of
    largest differences over time have no reference value (NaN)."""
    window: tuple
    rows: list = field(default_factory=list)

    def add(self, quantity, value, reference, unit, kind, tolerance=None):
        """One row; ``reference`` None for a row that is itself a difference."""
        value = float(value)
        if reference is None:
            diff, reference = value, float("nan")
        elif kind == "relative":
            reference = float(reference)
            diff = value / reference - 1.0 if reference != 0 else (0.0 if value == 0 else np.inf)
        else:
            reference = float(reference)
            diff = value - reference
        within = None if tolerance is None else bool(abs(diff) <= tolerance)
        self.rows.append(dict(quantity=quantity, run=value, reference=reference,
                              difference=float(diff), kind=kind, unit=unit,
                              tolerance=tolerance, within=within))

    @property
    def passed(self) -> bool:
        """True when every row with a tolerance is within it (NaN differences fail)."""
        return all(r["within"] for r in self.rows if r["tolerance"] is not None)

    def failures(self) -> list:
        return [r for r in self.rows if r["within"] is False]

    def table(self) -> str:
        """The rows as a fixed-width text table."""
        head = (f"window {self.window[0]:g}-{self.window[1]:g} s\n"
                f"{'quantity':60s} {'run':>12s} {'reference':>12s} {'difference':>12s} "
                f"{'tolerance':>10s}  ok")
        lines = [head]
        for r in self.rows:
            if r["kind"] == "relative":
                d = f"{100 * r['difference']:+.3g} %"
                tol = "" if r["tolerance"] is None else f"{100 * r['tolerance']:g} %"
            else:
                d = f"{r['difference']:+.4g} {r['unit']}"
                tol = "" if r["tolerance"] is None else f"{r['tolerance']:g} {r['unit']}"
            ok = {None: "", True: "yes", False: "NO"}[r["within"]]
            ref = "" if np.isnan(r["reference"]) else f"{r['reference']:12.5g}"
            lines.append(f"{r['quantity']:60s} {r['run']:12.5g} {ref:>12s} "
                         f"{d:>12s} {tol:>10s}  {ok}")
        lines.append("agree within the tolerances" if self.passed else
                     f"{len(self.failures())} measure(s) outside their tolerance")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        return dict(window=list(self.window), passed=self.passed, rows=self.rows)

    def save(self, path):
        from ..files import write_json
        write_json(path, self.to_dict())


def _common(t_run, t_ref, t_max):
    t0 = max(float(t_run[0]), float(t_ref[0]))
    t1 = min(float(t_run[-1]), float(t_ref[-1]))
    if t_max is not None:
        t1 = min(t1, float(t_max))
    if not t1 > t0:
        raise ValueError(f"the run ({t_run[0]:g}-{t_run[-1]:g} s) and the reference "
                         f"({t_ref[0]:g}-{t_ref[-1]:g} s) share no time window"
                         + ("" if t_max is None else f" before t_max = {t_max:g} s"))
    sel = (t_ref >= t0 - 1e-9) & (t_ref <= t1 + 1e-9)
    if sel.sum() < 8:
        raise ValueError(f"only {int(sel.sum())} reference samples in {t0:g}-{t1:g} s: too few "
                         "to compare")
    return (t0, t1), sel


def _on(t, t_run, x_run):
    """The run's samples at times t (linear interpolation, exact on a shared grid)."""
    x_run = np.asarray(x_run, float)
    ok = np.isfinite(x_run)
    if ok.sum() < 2:
        return np.full(np.shape(t), np.nan)
    return np.interp(t, np.asarray(t_run, float)[ok], x_run[ok])


def _window(solution, window):
    from .analysis import _cruise_window
    w = _cruise_window(solution)
    w = (max(w[0], window[0]), min(w[1], window[1]))
    return w if w[1] - w[0] > 10.0 else window


def channel_tolerance(channel, unit, tolerances=None) -> tuple:
    """(test, tolerance) of a compared channel in compare_table: ("slip", share) for the
    RBRSD stick/slip flags, else ("relative", tol) with tol the "force" tolerance for a channel
    in N and the "other" one otherwise; ``tolerances``: {"force"|"slip"|"other": value,
    channel name: value} overriding :data:`CHANNEL_TOLERANCES`."""
    tol = dict(CHANNEL_TOLERANCES, **(tolerances or {}))
    if channel in tol:
        return ("slip" if channel.startswith("rbrsd_slip") else "relative"), float(tol[channel])
    if channel.startswith("rbrsd_slip"):
        return "slip", float(tol["slip"])
    return "relative", float(tol["force"] if unit == "N" else tol["other"])


def _channel_rows(cmp, name, unit, t, x, x_ref, kind, search, test=None):
    """Rows of one channel: its measures (``kind`` "conveyance" or "twist_rate") and its
    largest difference over time; ``test`` (channel_tolerance's pair, or None: informative)
    gives that row its tolerance."""
    from .analysis import resonance_time
    if kind == "conveyance":
        tr, a = resonance_time(t, x, window=search)
        tr0, a0 = resonance_time(t, x_ref, window=search)
        cmp.add(f"{name}: resonance time", tr, tr0, "s", "absolute", TOLERANCES["resonance_time"])
        cmp.add(f"{name}: envelope peak", a, a0, unit, "relative", TOLERANCES["envelope_peak"])
    elif kind == "twist_rate":
        cmp.add(f"{name}: peak |value|", np.nanmax(np.abs(x)), np.nanmax(np.abs(x_ref)), unit,
                "relative", TOLERANCES["twist_rate_peak"])
        tr, _ = resonance_time(t, x, window=search)
        tr0, _ = resonance_time(t, x_ref, window=search)
        cmp.add(f"{name}: envelope peak time", tr, tr0, "s", "absolute")
    if test is not None and test[0] == "slip":
        differ = np.abs(np.round(x) - np.round(x_ref)) > 0.5
        cmp.add(f"{name}: share of outputs with another stick/slip state",
                float(np.mean(differ | ~np.isfinite(x))), None, "1", "absolute", test[1])
        return
    scale = np.nanmax(np.abs(x_ref))
    d = np.nanmax(np.abs(x - x_ref)) if np.isfinite(x).all() else np.inf
    if scale > 0:
        cmp.add(f"{name}: largest difference / peak", d / scale, None, "1", "absolute",
                None if test is None else test[1])
    else:                                           # a channel that is zero in the reference
        cmp.add(f"{name}: largest difference", d, None, unit, "absolute")


def compare(solution, reference, t_max=None, loop_spacing=LOOP_SPACING) -> Comparison:
    """Compare two runs of the same scenario (e.g. two meshes, descriptions or backends) over
    their common time window (up to ``t_max``): the measures of the module docstring for both
    conveyances and both end twist rates, and the loop's four extremes (read every
    ``loop_spacing`` m of arc, or at the nodes with None: analysis.lateral_extremes)."""
    from .analysis import lateral_extremes
    t_ref = np.asarray(reference.t, float)
    t_run = np.asarray(solution.t, float)
    window, sel = _common(t_run, t_ref, t_max)
    t = t_ref[sel]
    cmp = Comparison(window=window)
    search = _window(reference, window)
    for j, side in enumerate(_SIDES):
        _channel_rows(cmp, f"conveyance {side} [m]", "m", t,
                      _on(t, t_run, solution.conveyance[:, j]),
                      np.asarray(reference.conveyance, float)[sel, j], "conveyance", search)
    for j, side in enumerate(_SIDES):
        _channel_rows(cmp, f"end twist rate {side} [rad/s]", "rad/s", t,
                      _on(t, t_run, solution.end_twist_rate[:, j]),
                      np.asarray(reference.end_twist_rate, float)[sel, j], "twist_rate", search)
    ea, eb = (lateral_extremes(x, spacing=loop_spacing) for x in (solution, reference))
    run_sel = (t_run >= window[0] - 1e-9) & (t_run <= window[1] + 1e-9)
    for f, fn, label in _EXTREMES:
        a = np.asarray(getattr(ea, f))[run_sel]
        b = np.asarray(getattr(eb, f))[sel]
        if np.all(np.isnan(a)) or np.all(np.isnan(b)):
            continue
        pick = np.nanmax if fn is max else np.nanmin
        cmp.add(f"loop extreme {label} [m]", pick(a), pick(b), "m", "absolute",
                TOLERANCES["loop_extreme"])
        cmp.add(f"loop extreme {label}: largest difference over time [m]",
                np.nanmax(np.abs(_on(t, t_run[run_sel], a) - b)), None, "m", "absolute")
    return cmp


_UNIT = re.compile(r"^(.*?)\s*\[([^\]]*)\]\s*$")


def _unit_factor(unit, ours, column, path):
    """The factor that takes a column in [unit] to exuhoist's [ours] (pint); ValueError naming
    the column when it cannot."""
    import pint
    try:
        return float(_registry().Quantity(1.0, _PINT_NAMES.get(unit, unit)).to(
            _PINT_NAMES.get(ours, ours)).magnitude)
    except (pint.errors.PintError, ValueError, TypeError, AttributeError) as exc:
        raise ValueError(f"{path}: column {column!r} is in [{unit}], which cannot be converted "
                         f"to exuhoist's [{ours}] ({type(exc).__name__}: {exc})") from None


@functools.lru_cache(maxsize=1)
def _registry():
    """pint's unit registry (built once: it reads pint's unit definitions)."""
    import pint
    return pint.UnitRegistry()


def read_channels(path):
    """A CSV of external results as {"time": (n,), channel: (n,)} and {channel: unit or None}.

    The first column is the time (a header ``time`` or ``t``, in seconds unless a unit in
    brackets says otherwise, ``time [ms]``); the others are channels named as
    :func:`channels.to_dataframe` names them (``conveyance_displacement_left``,
    ``end_twist_rate_right``, ...), optionally with the unit in brackets (converted in
    :func:`compare_table`). Comment lines start with ``#``. A column of another name, a time
    unit that is not one, non-numeric values or times that do not increase raise
    ValueError."""
    from ..extras import require
    require("reading a CSV of channels", "pandas")
    import pandas as pd
    path = Path(path)
    try:
        df = pd.read_csv(path, comment="#")
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise ValueError(f"{path}: cannot read as CSV: {exc}") from None
    if df.shape[1] < 2:
        raise ValueError(f"{path}: need a time column and at least one channel column")
    cols, units = {}, {}
    for i, c in enumerate(df.columns):
        m = _UNIT.match(str(c))
        name, unit = (m.group(1).strip(), m.group(2).strip()) if m else (str(c).strip(), None)
        if i == 0 and name.lower() not in ("time", "t"):
            raise ValueError(f"{path}: the first column must be the time ('time' or "
                             f"'time [s]'), not {c!r}")
        vals = pd.to_numeric(df[c], errors="coerce").to_numpy(float)
        if np.isnan(vals).any() and not df[c].isna().all():
            bad = int(np.flatnonzero(np.isnan(vals))[0])
            raise ValueError(f"{path}: column {c!r} has a non-numeric value in data row {bad + 1}")
        if i == 0:
            name = "time"
            if unit not in (None, "s"):
                vals = vals * _unit_factor(unit, "s", name, path)
                unit = "s"
        cols[name], units[name] = vals, unit
    t = cols["time"]
    if not np.all(np.diff(t) > 0):
        raise ValueError(f"{path}: the times must increase strictly")
    return cols, units


def compare_table(solution, path_or_columns, t_max=None, tolerances=None) -> Comparison:
    """Compare a run with external results over the common window: the conveyance and
    twist-rate measures for those channels, and every channel's test (module docstring).

    Parameters
    ----------
    solution : Solution
        The run.
    path_or_columns : str, Path or (dict, dict)
        A CSV (:func:`read_channels`), or its ``(columns, units)``.
    t_max : float, default None
        Compare up to this time [s].
    tolerances : dict, default None
        Overrides of :data:`CHANNEL_TOLERANCES` ("force", "slip", "other") or of one channel's
        tolerance (its column name).

    Returns
    -------
    Comparison

    Raises
    ------
    ValueError
        An unknown channel, a unit that cannot be converted (naming the column), an unknown
        tolerance key, no common time window.
    """
    from .channels import to_dataframe
    where = path_or_columns if isinstance(path_or_columns, (str, Path)) else "the table"
    cols, units = (read_channels(path_or_columns) if isinstance(path_or_columns, (str, Path))
                   else path_or_columns)
    df = to_dataframe(solution)
    ours = df.attrs["units"]
    unknown = [c for c in cols if c != "time" and c not in ours]
    if unknown:
        raise ValueError(f"unknown channel(s) {', '.join(map(repr, unknown))}; this run has: "
                         f"{', '.join(ours)}")
    bad = [k for k in (tolerances or {}) if k not in CHANNEL_TOLERANCES and k not in ours]
    if bad:
        raise ValueError(f"tolerance for {', '.join(map(repr, bad))}: not a channel of this run "
                         f"nor one of {', '.join(CHANNEL_TOLERANCES)}")
    cols = dict(cols)
    for c, u in units.items():
        if c != "time" and u is not None and u != ours[c]:
            cols[c] = np.asarray(cols[c], float) * _unit_factor(u, ours[c], c, where)
    t_ref = cols["time"]
    t_run = np.asarray(solution.t, float)
    window, sel = _common(t_run, t_ref, t_max)
    t = t_ref[sel]
    cmp = Comparison(window=window)
    search = _window(solution, window)
    for c, x_ref in cols.items():
        if c == "time":
            continue
        kind = ("conveyance" if c.startswith("conveyance_displacement_") else
                "twist_rate" if c.startswith("end_twist_rate_") else None)
        _channel_rows(cmp, f"{c} [{ours[c]}]", ours[c], t, _on(t, t_run, df[c].to_numpy()),
                      x_ref[sel], kind, search, channel_tolerance(c, ours[c], tolerances))
    return cmp


def load_run(path):
    """The Solution stored in a run folder (solution.npz, else solution.partial.npz) or file."""
    from .format import run_solution_file
    from .solution import load
    return load(run_solution_file(path))


def plot(solution, reference, path, t_max=None, labels=("run", "reference")):
    """Overlay of the two runs' compared channels (conveyances, end twist rates, the loop's
    in-plane and out-of-plane extremes) over their common window, saved to ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .analysis import lateral_extremes
    t_ref = np.asarray(reference.t, float)
    t_run = np.asarray(solution.t, float)
    window, sel = _common(t_run, t_ref, t_max)
    rs = (t_run >= window[0] - 1e-9) & (t_run <= window[1] + 1e-9)
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    ea, eb = lateral_extremes(solution), lateral_extremes(reference)
    for sol, s, e, ls, lab in ((reference, sel, eb, "-", labels[1]),
                               (solution, rs, ea, "--", labels[0])):
        t = np.asarray(sol.t, float)[s]
        for j, side in enumerate(_SIDES):
            ax[0].plot(t, np.asarray(sol.conveyance)[s, j], ls, color=f"C{j}", lw=0.8,
                       label=f"{side}, {lab}")
            ax[1].plot(t, np.asarray(sol.end_twist_rate)[s, j], ls, color=f"C{j}", lw=0.8,
                       label=f"{side}, {lab}")
        for i, (f, _fn, name) in enumerate(_EXTREMES):
            k = 2 if f.startswith("x") else 3
            ax[k].plot(t, np.asarray(getattr(e, f))[s], ls, color=f"C{i % 2}", lw=0.8,
                       label=f"{name}, {lab}")
    for a, y in zip(ax, ("conveyance q_C [m]", "end twist rate [rad/s]",
                         "loop in plane [m]", "loop out of plane [m]")):
        a.set_ylabel(y)
        a.grid(alpha=0.3)
        a.legend(fontsize=7, ncol=2)
    ax[-1].set_xlabel("t [s]")
    fig.suptitle(f"{labels[0]} vs {labels[1]}, {window[0]:g}-{window[1]:g} s")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
