"""Hoisting kinematics of a trip (MODEL.md s.1-3): the speed profile and what follows from it.

``s(t)`` is the rope travel: the left conveyance rises by s, the right descends by s, so
l_left = l_left_0 - s and l_right = l_right_0 + s. The sheave excitation is locked to the
sheave angle s/R: e(t) = A0 sin(k s(t) / R), which is the paper's A0 sin(k v t / R) at constant
speed. Everything is vectorised over t.

Profiles (``scenario.trip.profile``):

- ``"trapezoid"`` (the paper): constant acceleration a_max to v_max, cruise, constant
  deceleration (triangular when the travel is too short to reach v_max). The acceleration
  jumps at the phase boundaries.
- ``"s_curve"``: jerk-limited: every change of speed ramps the acceleration at the constant
  jerk ``trip.jerk`` up to a_max (or less, for a small change of speed) and back, so the
  acceleration is continuous and piecewise linear.
- ``"table"``: a drive's record, a CSV of time and speed or time and position
  (:func:`read_table`). A speed table is interpolated by the monotone piecewise-cubic Hermite
  interpolant of the speed (PCHIP, Fritsch-Carlson): the speed is C1 and never overshoots the
  recorded samples (a speed that is >= 0 in the record stays >= 0; no invented peaks), the
  acceleration is continuous, and the travel is its exact integral. A position table is
  interpolated by the C2 cubic spline of the travel with zero end speeds: the positions are
  met exactly and the acceleration is continuous (a C2 spline is not monotone in general, so
  a speed that would come out negative where the record does not move backwards is refused:
  give the speed instead). Both are C2 in the travel: the acceleration that loads the ropes
  (M_C (g - a), rho (g - a)) has no jumps between the samples, so no solver step straddles a
  jump of the forcing, and the jerk is bounded by the data. The table must start and end at
  rest; before its first and after its last time the hoist stands still.

Events on top of any profile:

- a creep phase at each end (``trip.creep_speed``, ``trip.creep_distance``; trapezoid and
  s-curve): the conveyances leave and approach the landings at the creep speed over the creep
  distance (accelerate to the creep speed, creep, accelerate to v_max, ..., decelerate to the
  creep speed, creep, stop);
- an emergency stop (``trip.emergency_stop = {time, deceleration}``): from that time on the
  hoist brakes at the constant deceleration until it stands still (a mechanical brake: the
  deceleration is applied as a step, whatever the profile did before).

A trip is a piecewise polynomial of s(t) (in scipy's PPoly layout, one piece per phase or
table interval) with named phases; :meth:`Trip.acceleration_jumps` lists where
a(t) jumps (the reference backend ends steps there). One Trip travels with a run and is
stored with its Solution (:meth:`Trip.to_arrays` / :meth:`Trip.from_arrays`), so post-processing
uses exactly the trip that was simulated.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..files import input_file_problem

__all__ = ["Trip", "TripPhases", "trip_phases", "trip_duration", "read_table", "plan_profile",
           "check_trip", "stored_trip", "PROFILES"]

PROFILES = ("trapezoid", "s_curve", "table")
#: largest trip table read [bytes]: about two million rows of time and speed
MAX_TABLE_BYTES = 64_000_000


@dataclass(frozen=True)
class TripPhases:
    """Durations of acceleration (up to the cruise), cruise and deceleration (from the cruise
    to rest), the peak speed and the total."""
    t_acc: float
    t_cruise: float
    t_dec: float
    v_peak: float

    @property
    def duration(self) -> float:
        return self.t_acc + self.t_cruise + self.t_dec


def trip_phases(spec) -> TripPhases:
    """Phases of the profile of a :class:`~exuhoist.model.scenario.TripSpec` (see
    :attr:`Trip.phases`)."""
    return _phases_of(plan_profile(spec))


def trip_duration(spec) -> float:
    """Time [s] at which the trip of the spec comes to rest."""
    return plan_profile(spec).duration


# -------------------------------------------------------------------- the profile as pieces
class _Pieces:
    """Piecewise polynomial (scipy.interpolate.PPoly layout: c[k-1-p, i] multiplies (t - x_i)^p
    on [x_i, x_i+1)) and its derivatives; t outside is clipped to the end pieces. Own small
    evaluator: importing scipy.interpolate costs more than a whole trip's evaluations."""

    def __init__(self, x, c):
        self.x = np.asarray(x, float)
        c = np.asarray(c, float)
        k = c.shape[0]
        self.c = [c]
        for _ in range(2):                          # first and second derivative
            d = self.c[-1]
            kk = d.shape[0]
            p = np.arange(kk - 1, 0, -1, dtype=float)[:, None]    # powers of the rows
            self.c.append(d[:-1] * p if kk > 1 else np.zeros((1, d.shape[1])))
        self.k = k

    def scalar(self, t, nu=0):
        """The same for one float t, in plain Python (the backends' user functions call the
        trip with one time at a time, many times per Newton iteration)."""
        import bisect
        if not hasattr(self, "_xl"):
            self._xl = self.x.tolist()
            self._cl = [d.T.tolist() for d in self.c]
        i = min(max(bisect.bisect_right(self._xl, t) - 1, 0), len(self._xl) - 2)
        dt = t - self._xl[i]
        row = self._cl[nu][i]
        out = row[0]
        for r in row[1:]:
            out = out * dt + r
        return out

    def __call__(self, t, nu=0):
        t = np.asarray(t, float)
        i = np.clip(np.searchsorted(self.x, t, side="right") - 1, 0, self.x.size - 2)
        dt = t - self.x[i]
        c = self.c[nu]
        out = np.zeros_like(dt) + c[0, i]
        for r in range(1, c.shape[0]):
            out = out * dt + c[r, i]
        return out


@dataclass
class Profile:
    """s(t) as a piecewise polynomial on [0, duration] plus named phases [(name, t0, t1)];
    ``source``: what it was built from (profile name, table file)."""
    breaks: np.ndarray          # (m + 1,)
    coefficients: np.ndarray    # (k, m): PPoly coefficients, highest power first
    phases: list
    source: dict

    @property
    def duration(self) -> float:
        return float(self.breaks[-1])


def _pieces_to_profile(pieces, phases, source):
    """pieces: list of (duration, a0, jerk); integrated from rest at s = 0, t = 0."""
    t, s, v = 0.0, 0.0, 0.0
    breaks, cols = [0.0], []
    for T, a0, j in pieces:
        if T <= 0:
            continue
        cols.append([j / 6.0, 0.5 * a0, v, s])
        s, v = s + v * T + 0.5 * a0 * T * T + j * T ** 3 / 6.0, v + a0 * T + 0.5 * j * T * T
        t += T
        breaks.append(t)
    if not cols:                                    # no motion at all
        return Profile(np.array([0.0, 1.0]), np.zeros((4, 1)), [("rest", 0.0, 0.0)], source)
    return Profile(np.array(breaks), np.array(cols, float).T, phases, source)


def _ramp(v0, v1, a_max, jerk):
    """Pieces (duration, a0, jerk) that change the speed from v0 to v1: constant acceleration
    (jerk None) or jerk-limited (constant jerk up to a_max, hold, back to zero)."""
    dv = v1 - v0
    if dv == 0:
        return []
    sg = 1.0 if dv > 0 else -1.0
    dv = abs(dv)
    if jerk is None:
        return [(dv / a_max, sg * a_max, 0.0)]
    if dv >= a_max * a_max / jerk:
        tj = a_max / jerk
        return [(tj, 0.0, sg * jerk), (dv / a_max - tj, sg * a_max, 0.0), (tj, sg * a_max, -sg * jerk)]
    ap = np.sqrt(dv * jerk)
    tj = ap / jerk
    return [(tj, 0.0, sg * jerk), (tj, sg * ap, -sg * jerk)]


def _distance(pieces):
    s, v = 0.0, 0.0
    for T, a0, j in pieces:
        s += v * T + 0.5 * a0 * T * T + j * T ** 3 / 6.0
        v += a0 * T + 0.5 * j * T * T
    return s


def _duration(pieces):
    return float(sum(T for T, _, _ in pieces))


def _plan_analytic(spec):
    """Trapezoid or s-curve with optional creep phases: (pieces, phases), or raise ValueError."""
    jerk = float(spec.jerk) if spec.profile == "s_curve" else None
    D, vmax, amax = float(spec.travel), float(spec.v_max), float(spec.a_max)
    vc, dc = float(spec.creep_speed), float(spec.creep_distance)
    creep = vc > 0 and dc > 0
    if D <= 0:
        return [], [("rest", 0.0, 0.0)]

    def legs(vp):
        """(start ramp(s), end ramp(s)) for the peak speed vp."""
        if creep:
            up = [_ramp(0.0, vc, amax, jerk), [(dc / vc, 0.0, 0.0)], _ramp(vc, vp, amax, jerk)]
            down = [_ramp(vp, vc, amax, jerk), [(dc / vc, 0.0, 0.0)], _ramp(vc, 0.0, amax, jerk)]
        else:
            up, down = [_ramp(0.0, vp, amax, jerk)], [_ramp(vp, 0.0, amax, jerk)]
        return up, down

    def dist(vp):
        """Travel of the legs without a cruise (they join at the peak speed vp)."""
        up, down = legs(vp)
        return _distance([x for p in up + down for x in p])

    v_floor = vc if creep else 0.0
    if dist(v_floor) > D + 1e-9 * max(D, 1.0):
        raise ValueError(f"trip.creep_distance = {dc!r}: the creep phases ({dist(v_floor):.6g} m "
                         f"with their ramps) do not fit in trip.travel = {D!r} m")
    if dist(vmax) <= D:
        vp = vmax
    elif jerk is None and not creep:
        vp = float(np.sqrt(D * amax))              # triangular: never reaches v_max
    else:
        from scipy.optimize import brentq
        vp = float(brentq(lambda x: dist(x) - D, v_floor, vmax, xtol=1e-14, rtol=1e-15))
    up, down = legs(vp)
    cruise = D - dist(vp)
    seq, phases, t = [], [], 0.0
    names_up = ["accelerate to creep", "creep", "accelerate"] if creep else ["accelerate"]
    names_down = ["decelerate", "creep", "decelerate to rest"] if creep else ["decelerate"]
    for name, p in zip(names_up, up):
        seq += p
        phases.append((name, t, t + _duration(p)))
        t += _duration(p)
    if cruise > 1e-12 * max(D, 1.0):
        seq.append((cruise / vp, 0.0, 0.0))
        phases.append(("cruise", t, t + cruise / vp))
        t += cruise / vp
    for name, p in zip(names_down, down):
        seq += p
        phases.append((name, t, t + _duration(p)))
        t += _duration(p)
    return seq, [(n, float(a), float(b)) for n, a, b in phases if b > a]


def plan_profile(spec, table=None) -> Profile:
    """The speed profile of a TripSpec as a :class:`Profile` (module docstring); ``table``:
    (kind, t, values) instead of reading ``spec.table``. Raises ScenarioError on bad input."""
    from ..errors import ScenarioError
    profile = getattr(spec, "profile", "trapezoid")
    source = {"profile": profile}
    if profile == "table":
        kind, tt, vals = read_table(spec.table) if table is None else table
        source.update(table=str(getattr(spec, "table", "")), table_kind=kind)
        prof = _table_profile(kind, np.asarray(tt, float), np.asarray(vals, float), source)
    elif profile in ("trapezoid", "s_curve"):
        try:
            with np.errstate(all="ignore"):
                pieces, phases = _plan_analytic(spec)
        except ArithmeticError:             # a phase of 1e300 s cubed
            raise ScenarioError(f"invalid scenario: the trip cannot be planned: its phases "
                                f"overflow (trip.v_max = {spec.v_max!r}, trip.a_max = "
                                f"{spec.a_max!r}, trip.creep_speed = {spec.creep_speed!r}"
                                + (f", trip.jerk = {spec.jerk!r}" if profile == "s_curve" else "")
                                + ")") from None
        except ValueError as exc:
            raise ScenarioError(f"invalid scenario: {exc}") from None
        prof = _pieces_to_profile(pieces, phases, source)
    else:
        raise ScenarioError(f"invalid scenario: trip.profile = {profile!r}: allowed values are "
                            f"{', '.join(map(repr, PROFILES))}")
    planned = prof
    stop = getattr(spec, "emergency_stop", None)
    if stop is not None:
        prof = _with_emergency_stop(prof, float(stop.time), float(stop.deceleration))
    if profile == "table":
        _check_table_travel(prof, spec)
    _check_duration(prof, profile)
    if profile == "table":
        _check_table_matches_travel(planned, spec)
    return prof


def _check_duration(prof, profile):
    """A trip that ends: a finite duration of at most MAX_TRIP_DURATION (a tiny v_max, a_max
    or jerk plans one of 1e300 s, whose phases print as inf and nan)."""
    from ..errors import ScenarioError
    from .scenario.limits import MAX_TRIP_DURATION
    T = prof.duration
    if not T <= MAX_TRIP_DURATION:
        what = ("trip.table" if profile == "table"
                else "trip.v_max, trip.a_max" + (", trip.jerk" if profile == "s_curve" else "")
                + " (and the creep phases)")
        raise ScenarioError(f"invalid scenario: the trip takes {T:.4g} s, at most "
                            f"{MAX_TRIP_DURATION:g} s (a trip of a 3 km shaft takes minutes): "
                            f"check {what}")


def _travel_range(prof):
    """(s_min, s_max) [m] of a profile, from its pieces sampled at 17 points each (vectorised
    over the pieces): where an extreme lies between two samples it exceeds them by at most
    max|a| (dx/16)^2 / 8, millimetres for a table's rows seconds apart."""
    x, c = np.asarray(prof.breaks, float), np.asarray(prof.coefficients, float)
    u = np.diff(x)[None, :] * np.linspace(0.0, 1.0, 17)[:, None]      # (17, pieces)
    s = np.zeros_like(u)
    for row in c:                                   # Horner over the powers, highest first
        s = s * u + row[None, :]
    return float(s.min()), float(s.max())


#: how far a table's travel may differ from trip.travel: 0.1 % (at least 1 cm), the size of a
#: record's sampling error, far below what changes the rope lengths
TABLE_TRAVEL_RTOL, TABLE_TRAVEL_ATOL = 1e-3, 0.01


def _check_table_matches_travel(prof, spec):
    """A table travels trip.travel (within TABLE_TRAVEL_RTOL / _ATOL): the scenario's checks
    (rope lengths, the balance rope reaching the attachments) use trip.travel, so a table that
    travels otherwise is refused, naming the value to set."""
    from ..errors import ScenarioError
    s_end = float(_evaluate(prof, prof.duration)[0])
    D = float(spec.travel)
    if abs(s_end - D) > max(TABLE_TRAVEL_RTOL * abs(D), TABLE_TRAVEL_ATOL):
        raise ScenarioError(f"invalid scenario: trip.table = {str(getattr(spec, 'table', ''))!r} "
                            f"travels {s_end:.6g} m, but trip.travel = {D:g} m: the scenario's "
                            f"rope-length and attachment checks use trip.travel, so they must "
                            f"agree (set trip.travel = {s_end:.6g}, or correct the table)")


def _check_table_travel(prof, spec):
    """A table's travel keeps both hoisting ropes at least trip.l_min long: the left rope
    l_left_0 - s and the right one l_right_0 + s (a table that runs backwards lengthens the
    left rope and shortens the right)."""
    from ..errors import ScenarioError
    s_min, s_max = _travel_range(prof)
    where = f"trip.table = {str(getattr(spec, 'table', ''))!r}"
    l_min, lL, lR = float(spec.l_min), float(spec.l_left_0), float(spec.l_right_0)
    if lL - s_max < l_min - 1e-9:
        raise ScenarioError(f"invalid scenario: {where}: the table travels up to {s_max:.6g} m, "
                            f"but the left rope allows {lL - l_min:g} m (trip.l_left_0 = {lL:g} "
                            f"m less trip.l_min = {l_min:g} m): the conveyance would hit the "
                            f"sheave")
    if lR + s_min < l_min - 1e-9:
        raise ScenarioError(f"invalid scenario: {where}: the table travels back to {s_min:.6g} "
                            f"m, but the right rope allows {lR - l_min:g} m backwards "
                            f"(trip.l_right_0 = {lR:g} m less trip.l_min = {l_min:g} m)")


def _with_emergency_stop(prof, t_e, dec):
    """The profile cut at t_e and continued by constant braking at ``dec`` until v = 0; a stop
    at or after the trip's end changes nothing (a ScenarioNote says so)."""
    if not 0.0 <= t_e < prof.duration:
        if t_e >= prof.duration:
            import warnings
            from ..errors import ScenarioNote
            warnings.warn(f"trip.emergency_stop.time = {t_e:g} s is at or after the end of the "
                          f"trip ({prof.duration:g} s): the hoist is at rest then, the stop "
                          f"does nothing", ScenarioNote, stacklevel=3)
        return prof                                  # the hoist is at rest then anyway
    pp = _Pieces(prof.breaks, prof.coefficients)
    s_e, v_e = float(pp(t_e)), float(pp(t_e, 1))
    if abs(v_e) <= 1e-12:
        return prof
    i = int(np.searchsorted(prof.breaks, t_e, side="right") - 1)
    keep = i if prof.breaks[i] == t_e else i + 1      # pieces fully before t_e (+ the cut one)
    breaks = list(prof.breaks[:keep]) + [t_e]
    c = prof.coefficients[:, :keep]
    k = max(c.shape[0], 3)
    c = np.vstack([np.zeros((k - c.shape[0], c.shape[1])), c]) if c.shape[0] < k else c
    sg = 1.0 if v_e > 0 else -1.0
    T = abs(v_e) / dec
    brake = np.zeros(k)
    brake[-3:] = [-0.5 * sg * dec, v_e, s_e]
    c = np.column_stack([c, brake]) if c.size else brake[:, None]
    breaks.append(t_e + T)
    phases = [(n, float(a), float(min(b, t_e))) for n, a, b in prof.phases if a < t_e]
    phases.append(("emergency stop", t_e, t_e + T))
    src = dict(prof.source, emergency_stop_time=t_e, emergency_stop_deceleration=dec)
    return Profile(np.array(breaks), c, phases, src)


# -------------------------------------------------------------------------------- tables
_TIME = ("time", "t")
_KINDS = {"speed": ("speed", "v", "velocity"), "position": ("position", "s", "travel")}
_UNITS = {"time": ("s",), "speed": ("m/s",), "position": ("m",)}


def read_table(path):
    """(kind, t, values) of a trip table: a CSV file with a header row naming the columns,
    time first (``time``/``t``, [s]) and then ``speed``/``v``/``velocity`` [m/s] or
    ``position``/``s``/``travel`` [m]; units in square brackets are optional and checked
    (``time [s],speed [m/s]``). Lines starting with # are comments. Raises ScenarioError
    naming ``trip.table`` and what is wrong."""
    import csv
    from ..errors import ScenarioError
    p = Path(path)
    where = f"trip.table = {str(path)!r}"
    if not str(path):
        raise ScenarioError("invalid scenario: trip.profile = \"table\" needs trip.table (a CSV "
                            "file of time and speed, or time and position)")
    why = input_file_problem(p, MAX_TABLE_BYTES)
    if why == "does not exist":
        raise ScenarioError(f"invalid scenario: {where}: no such file")
    if why:                                  # a FIFO would block the read, a device not end
        raise ScenarioError(f"invalid scenario: {where} {why}")
    try:
        text = p.read_bytes().decode("utf-8-sig")
    except OSError as exc:
        raise ScenarioError(f"invalid scenario: {where}: cannot read it "
                            f"({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"invalid scenario: {where}: not a UTF-8 text file (byte "
                            f"{exc.start}); save the table as UTF-8") from None
    try:
        rows = [r for r in csv.reader(ln for ln in text.splitlines()
                                      if ln.strip() and not ln.lstrip().startswith("#"))]
    except csv.Error as exc:
        raise ScenarioError(f"invalid scenario: {where}: not a CSV table ({exc})") from None
    if len(rows) < 2:
        raise ScenarioError(f"invalid scenario: {where}: needs a header row and data rows")
    head = [h.strip() for h in rows[0]]
    if len(head) != 2:
        raise ScenarioError(f"invalid scenario: {where}: needs exactly two columns (time and "
                            f"speed, or time and position), got header {rows[0]!r}")

    def parse(h):
        name, _, unit = h.partition("[")
        return name.strip().lower(), unit.rstrip("]").strip()

    (n0, u0), (n1, u1) = parse(head[0]), parse(head[1])
    kind = next((k for k, names in _KINDS.items() if n1 in names), None)
    if n0 not in _TIME or kind is None:
        raise ScenarioError(f"invalid scenario: {where}: the header must name time, then speed "
                            f"or position (e.g. 'time [s],speed [m/s]'), got {rows[0]!r}")
    for unit, q in ((u0, "time"), (u1, kind)):
        if unit and unit not in _UNITS[q]:
            raise ScenarioError(f"invalid scenario: {where}: {q} must be in "
                                f"{_UNITS[q][0]}, got [{unit}]")
    try:
        data = np.array([[float(x) for x in r] for r in rows[1:]], float)
    except ValueError as exc:
        raise ScenarioError(f"invalid scenario: {where}: not a number: {exc}") from None
    if data.ndim != 2 or data.shape[1] != 2:
        raise ScenarioError(f"invalid scenario: {where}: every row needs two numbers")
    return kind, data[:, 0], data[:, 1]


def _table_profile(kind, t, x, source):
    """Profile of a speed or position table (module docstring: PCHIP of the speed, or the
    clamped C2 cubic spline of the position)."""
    from scipy.interpolate import CubicSpline, PchipInterpolator
    from ..errors import ScenarioError
    where = f"trip.table = {source.get('table', '')!r}"
    if t.size < 3 or not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise ScenarioError(f"invalid scenario: {where}: needs at least 3 finite rows")
    if not np.all(np.diff(t) > 0):
        raise ScenarioError(f"invalid scenario: {where}: the times must increase strictly")
    if t[0] < 0:
        raise ScenarioError(f"invalid scenario: {where}: the first time is {t[0]:g} s; the trip "
                            f"starts at t = 0 (times must be >= 0)")
    if kind == "speed":
        scale = max(float(np.max(np.abs(x))), 1e-12)
        if abs(x[0]) > 1e-6 * scale or abs(x[-1]) > 1e-6 * scale:
            raise ScenarioError(f"invalid scenario: {where}: the speed must be 0 at the first and "
                                f"last rows (the hoist starts and ends at rest), got {x[0]:g} and "
                                f"{x[-1]:g} m/s")
        v = PchipInterpolator(t, x, extrapolate=False)
        pp = v.antiderivative()
        c = pp.c
    else:
        s = x - x[0]
        pp = CubicSpline(t, s, bc_type="clamped", extrapolate=False)
        c = pp.c
        tt = np.linspace(t[0], t[-1], 20 * t.size + 1)
        vv = pp.derivative()(tt)
        backwards = np.any(np.diff(s) < 0)
        scale = max(float(np.max(np.abs(np.diff(s) / np.diff(t)))), 1e-12)
        if not backwards and np.min(vv) < -1e-3 * scale:
            i = int(np.argmin(vv))
            raise ScenarioError(
                f"invalid scenario: {where}: the C2 spline through the positions runs backwards "
                f"(speed {vv[i]:.3g} m/s at t = {tt[i]:.3g} s) where the record does not: give "
                f"the speed (time, speed) instead, or denser positions")
    breaks = np.asarray(pp.x, float)
    coef = np.asarray(c, float)
    if t[0] > 0:                                   # at rest before the first row
        breaks = np.concatenate([[0.0], breaks])
        coef = np.column_stack([np.zeros(coef.shape[0]), coef])
    phases = [("rest", 0.0, float(t[0]))] if t[0] > 0 else []
    phases.append(("table", float(t[0]), float(t[-1])))
    src = dict(source, table_rows=int(t.size))
    return Profile(breaks, coef, phases, src)


# ---------------------------------------------------------------------------------- checks
def check_trip(spec) -> list[str]:
    """Problems of the trip section that need the planned profile (creep fitting in the
    travel, the emergency stop within the rope lengths), for scenario validation. A table is
    not read here (a stored scenario must load without its CSV): the Trip reads it."""
    out = []
    if spec.profile == "table":
        if not spec.table:
            out.append("trip.profile = \"table\" needs trip.table (a CSV of time and speed, or "
                       "time and position)")
        if spec.creep_speed > 0 or spec.creep_distance > 0:
            out.append("trip.creep_speed / trip.creep_distance: not used with trip.profile = "
                       "\"table\" (the table holds the whole speed record)")
        return out
    if spec.table:
        out.append(f"trip.table = {spec.table!r}: only read with trip.profile = \"table\" "
                   f"(trip.profile = {spec.profile!r})")
    if (spec.creep_speed > 0) != (spec.creep_distance > 0):
        out.append(f"trip.creep_speed = {spec.creep_speed!r}, trip.creep_distance = "
                   f"{spec.creep_distance!r}: give both (a creep phase) or neither")
    if spec.creep_speed >= spec.v_max:
        out.append(f"trip.creep_speed = {spec.creep_speed!r}: must be below trip.v_max = "
                   f"{spec.v_max!r} m/s")
    if out:
        return out
    try:
        prof = plan_profile(spec)
    except Exception as exc:        # noqa: BLE001 - reported as a scenario problem
        return [str(exc).replace("invalid scenario: ", "")]
    stop = spec.emergency_stop
    if stop is not None:
        s_end = float(_evaluate(prof, prof.duration)[0])
        if s_end > spec.l_left_0 - spec.l_min + 1e-9:
            out.append(f"trip.emergency_stop = {{time = {stop.time!r}, deceleration = "
                       f"{stop.deceleration!r}}}: the hoist stops after {s_end:.6g} m, beyond "
                       f"what the left rope allows (l_left_0 - l_min = "
                       f"{spec.l_left_0 - spec.l_min:g} m)")
    return out


def _evaluate(prof, t, nu=0):
    pp = _Pieces(prof.breaks, prof.coefficients)
    return pp(np.atleast_1d(np.clip(t, prof.breaks[0], prof.breaks[-1])), nu)


def longest_cruise(tt, v, a):
    """(t0, t1) of the longest span of the times ``tt`` where |a| < 1 mm/s^2 at more than half
    the peak speed (``v``, ``a``: t -> speed, acceleration): a table's cruise; None if none."""
    v, a = np.abs(v(tt)), np.abs(a(tt))
    ok = (a < 1e-3) & (v > 0.5 * v.max())
    if not ok.any():
        return None
    d = np.diff(np.concatenate([[0], ok.astype(int), [0]]))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1
    k = int(np.argmax(tt[ends] - tt[starts]))
    return float(tt[starts[k]]), float(tt[ends[k]])


def _phases_of(prof) -> TripPhases:
    """TripPhases: t_acc = start of the cruise, t_cruise its length, t_dec = the rest (a table's
    cruise read from it: longest_cruise); for a profile without a cruise phase the time of the
    peak speed splits it."""
    T = prof.duration
    cr = [(a, b) for n, a, b in prof.phases if n == "cruise"]
    tt = np.linspace(0.0, T, 4001)
    v = _evaluate(prof, tt, 1) if T > 0 else np.zeros(1)
    vp = float(np.max(np.abs(v))) if v.size else 0.0
    if not cr and prof.source.get("profile") == "table" and T > 0:
        w = longest_cruise(np.linspace(0.0, T, 20001), lambda t: _evaluate(prof, t, 1),
                           lambda t: _evaluate(prof, t, 2))
        cr = [w] if w is not None else []
    if cr:
        a, b = cr[0]
        vp = float(abs(_evaluate(prof, 0.5 * (a + b), 1)[0]))
        return TripPhases(a, b - a, T - b, vp)
    if T <= 0 or vp == 0:
        return TripPhases(0.0, 0.0, 0.0, 0.0)
    tp = float(tt[int(np.argmax(np.abs(v)))])
    return TripPhases(tp, 0.0, T - tp, vp)


# ------------------------------------------------------------------------------- the Trip
class Trip:
    """Kinematics of the scenario's trip: ``s, v, a`` of the travel, rope lengths, attachments
    and the sheave excitation, all as functions of time (scalars or arrays).

    ``Trip(scenario)`` plans the profile of ``scenario.trip`` (module docstring; a table is read
    from ``scenario.trip.table``); ``Trip(scenario, profile=...)`` uses a given
    :class:`Profile` (:meth:`from_arrays`, :meth:`from_table`)."""

    def __init__(self, scenario, profile: Profile | None = None):
        self.scenario = scenario
        self.spec = scenario.trip
        self.profile = plan_profile(self.spec) if profile is None else profile
        pp = _Pieces(self.profile.breaks, self.profile.coefficients)
        self._pp = pp
        self._pv = lambda t: pp(t, 1)
        self._pa = lambda t: pp(t, 2)
        self._T = self.profile.duration
        self._s_end = float(self._pp(self._T)) if self._T > 0 else 0.0
        self.phases = _phases_of(self.profile)

    @classmethod
    def from_table(cls, scenario, t, speed=None, position=None):
        """A trip from arrays instead of a CSV file: time [s] and speed [m/s] or position [m]
        (interpolated as a table, module docstring)."""
        if (speed is None) == (position is None):
            raise ValueError("give exactly one of speed and position")
        kind, x = ("speed", speed) if speed is not None else ("position", position)
        spec = scenario.trip
        prof = _table_profile(kind, np.asarray(t, float), np.asarray(x, float),
                              {"profile": "table", "table": "(arrays)", "table_kind": kind})
        stop = getattr(spec, "emergency_stop", None)
        if stop is not None:
            prof = _with_emergency_stop(prof, float(stop.time), float(stop.deceleration))
        return cls(scenario, prof)

    # storage --------------------------------------------------------------------------------
    def to_arrays(self) -> dict:
        """{"breaks", "coefficients", "meta"}: the stored form (Solution files, ``trip/``)."""
        meta = dict(self.profile.source, phases=[list(p) for p in self.profile.phases])
        return {"breaks": np.asarray(self.profile.breaks, float),
                "coefficients": np.asarray(self.profile.coefficients, float),
                "meta": np.array(json.dumps(meta, default=float))}

    @classmethod
    def from_arrays(cls, scenario, arrays):
        """The Trip stored by :meth:`to_arrays` (no table file is read)."""
        meta = json.loads(str(arrays["meta"]))
        phases = [tuple(p) for p in meta.pop("phases", [])]
        prof = Profile(np.asarray(arrays["breaks"], float),
                       np.asarray(arrays["coefficients"], float), phases, meta)
        return cls(scenario, prof)

    # phases ----------------------------------------------------------------------------------
    @property
    def duration(self) -> float:
        """Time [s] at which the hoist comes to rest."""
        return self._T

    @property
    def segments(self) -> list:
        """Named phases [(name, t0, t1)], e.g. accelerate, cruise, decelerate, creep,
        emergency stop, table."""
        return list(self.profile.phases)

    def cruise_window(self):
        """(t0, t1) of the cruise at constant speed: the cruise phase, or for a table the
        longest span where |a| < 1 mm/s^2 at more than half the peak speed; None if none."""
        cr = [(a, b) for n, a, b in self.profile.phases if n == "cruise"]
        if cr:
            return cr[0]
        if self.profile.source.get("profile") != "table" or self._T <= 0:
            return None
        return longest_cruise(np.linspace(0.0, self._T, 20001), self.v, self.a)

    def acceleration_jumps(self, t_end=None, tol=1e-9):
        """Times in (0, t_end) where a(t) jumps (phase boundaries of a trapezoid, the start of
        an emergency stop, the ends of a table), sorted."""
        x, c = self.profile.breaks, self.profile.coefficients
        k = c.shape[0]
        p2 = np.array([np.polyder(c[:, i], 2) if k > 2 else np.zeros(1) for i in range(c.shape[1])],
                      dtype=object)
        right = np.array([float(np.polyval(p, 0.0)) for p in p2])
        left = np.array([float(np.polyval(p, x[i + 1] - x[i])) for i, p in enumerate(p2)])
        a_l = np.concatenate([[0.0], left])            # left limits at breaks 0..m
        a_r = np.concatenate([right, [0.0]])           # right limits
        scale = max(1.0, float(np.max(np.abs(np.concatenate([a_l, a_r])))))
        jumps = x[np.abs(a_r - a_l) > tol * scale]
        t_end = np.inf if t_end is None else float(t_end)
        return sorted(float(t) for t in jumps if 0.0 < t < t_end)

    @property
    def profile_name(self) -> str:
        """What the trip is, for reports: the planned profile ("trapezoid", "s_curve", "speed
        table", "position table", "arrays" for a Trip of no scenario's), and "emergency_stop"
        when a stop cuts it (the planned one: ``planned_profile``)."""
        if "emergency_stop_time" in self.profile.source:
            return "emergency_stop"
        return self.planned_profile

    @property
    def planned_profile(self) -> str:
        """The profile the trip was planned with (trip.profile; a table's kind)."""
        src = self.profile.source
        name = str(src.get("profile", ""))
        if name == "table" and src.get("table_kind"):
            return f"{src['table_kind']} table"
        return name

    @property
    def stop(self) -> str:
        """How the trip ends: "emergency stop at T s, D m/s^2, at rest at T1 s", or "at rest
        at T1 s (end of the profile)"."""
        src = self.profile.source
        if "emergency_stop_time" in src:
            return (f"emergency stop at {src['emergency_stop_time']:g} s, "
                    f"{src['emergency_stop_deceleration']:g} m/s^2, at rest at {self._T:g} s")
        return f"at rest at {self._T:g} s (end of the profile)"

    def speed_table(self, n=12):
        """[(t, s, v, a)] at the phase boundaries (and ``n`` evenly spaced times for a table):
        what ``exuhoist info`` prints."""
        ts = {0.0, self._T}
        for _, a, b in self.profile.phases:
            ts.update((a, b))
        if self.profile.source.get("profile") == "table":
            ts.update(np.linspace(0.0, self._T, n).tolist())
        ts = np.array(sorted(ts))
        return [(float(t), float(self.s(t)), float(self.v(t)), float(self.a(t))) for t in ts]

    # travel ---------------------------------------------------------------------------------
    def _eval(self, f, t, outside, nu=None):
        if nu is not None and isinstance(t, (float, int)) and not isinstance(t, bool):
            if self._T == 0 or t < 0.0:
                return 0.0
            if t >= self._T:
                return self._s_end if nu == 0 else 0.0
            return self._pp.scalar(float(t), nu)
        t = np.asarray(t, dtype=float)
        if self._T == 0:
            return np.zeros_like(t)
        inside = (t >= 0.0) & (t < self._T)
        val = f(np.clip(t, 0.0, self._T))
        return np.where(inside, val, outside(t))

    def s(self, t):
        """Rope travel s(t) [m]."""
        return self._eval(self._pp, t, lambda t: np.where(t < 0, 0.0, self._s_end), 0)

    def v(self, t):
        """Travel speed ds/dt [m/s]."""
        return self._eval(self._pv, t, lambda t: np.zeros_like(t), 1)

    def a(self, t):
        """Travel acceleration d2s/dt2 [m/s^2] (right-continuous where it jumps)."""
        return self._eval(self._pa, t, lambda t: np.zeros_like(t), 2)

    # ropes and attachments ------------------------------------------------------------------
    def l_left(self, t):
        """Left hoisting-rope length l2(t) = l_left_0 - s(t) (the left conveyance rises)."""
        return self.spec.l_left_0 - self.s(t)

    def l_right(self, t):
        """Right hoisting-rope length l3(t) = l_right_0 + s(t)."""
        return self.spec.l_right_0 + self.s(t)

    def attachments(self, t, q_left=0.0, q_right=0.0):
        """Balance-rope attachment positions (MODEL.md s.5), shape (..., 2, 3).

        Left (0, s - q_CL, 0), right (S_c, H - s - q_CR, 0); q_C are the conveyances' dynamic
        displacements, positive downward.
        """
        s = self.s(t)
        g = self.scenario.geometry
        out = np.zeros(np.shape(s) + (2, 3))
        out[..., 0, 1] = s - q_left
        out[..., 1, 0] = g.S_c
        out[..., 1, 1] = g.H - s - q_right
        return out

    # sheave excitation ----------------------------------------------------------------------
    def excitation(self, t):
        """e(t) = A0 sin(k s(t) / R) [m], positive downward along both ropes (Eq. 17)."""
        sh = self.scenario.sheave
        return sh.A0 * np.sin(sh.k * self.s(t) / sh.R)

    def excitation_rate(self, t):
        """de/dt = A0 (k v / R) cos(k s / R)."""
        sh = self.scenario.sheave
        w = sh.k / sh.R
        return sh.A0 * w * self.v(t) * np.cos(w * self.s(t))

    def excitation_acceleration(self, t):
        """d2e/dt2 = A0 [(k a / R) cos(k s / R) - (k v / R)^2 sin(k s / R)]."""
        sh = self.scenario.sheave
        w = sh.k / sh.R
        phase = w * self.s(t)
        return sh.A0 * (w * self.a(t) * np.cos(phase) - (w * self.v(t)) ** 2 * np.sin(phase))

    def excitation_frequency(self, t):
        """Instantaneous excitation circular frequency omega = k v / R [rad/s]."""
        sh = self.scenario.sheave
        return sh.k * self.v(t) / sh.R


def stored_trip(trip, scenario, t_end, h):
    """The Trip to store with a run: ``trip`` itself if it is a :class:`Trip`, else (any object
    with s, v, ...) its travel sampled at every time step h over [0, t_end] as a cubic Hermite
    table of s and v (exact s and v at the steps)."""
    if isinstance(trip, Trip):
        return trip
    n = max(2, int(np.ceil(t_end / h - 1e-9)) + 1)
    t = np.linspace(0.0, n * h if n * h >= t_end else t_end, n + 1)
    s, v = np.asarray(trip.s(t), float), np.asarray(trip.v(t), float)
    from scipy.interpolate import CubicHermiteSpline
    pp = CubicHermiteSpline(t, s, v)
    prof = Profile(np.asarray(pp.x, float), np.asarray(pp.c, float),
                   [("custom", 0.0, float(t[-1]))],
                   {"profile": "custom", "sampled_every": float(h)})
    return Trip(scenario, prof)
