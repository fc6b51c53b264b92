"""Raw values read into typed ones: each value of a dict or TOML table checked against its
field's annotation and returned as a plain Python value (ints for floats, NumPy scalars for
Python numbers accepted), the sections built from their tables, and back (``_plain``)."""
from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import fields
from typing import Optional

from ...errors import ScenarioError
from .construction import ROPE_COEFFICIENTS, _both, _same
from .limits import MAX_LENGTH_OFFSET, UPPER_BOUNDS
from .messages import _short, _unknown
from .sections import (HOISTING_ROPE_OVERRIDE_KEYS, ROPE_OVERRIDE_KEYS, _OPTIONAL_HOISTING_KEYS,
                       BalanceRope, EmergencyStop, HoistingRopeOverride, RopeOverride,
                       get_type_hints)


def _is_bool(x) -> bool:
    """bool or numpy.bool_ (which is not a numbers.Integral)."""
    return isinstance(x, bool) or (type(x).__module__ == "numpy"
                                   and type(x).__name__ in ("bool_", "bool"))


def _is_real(x) -> bool:
    """A real number: Python int/float or a NumPy scalar (np.float64, np.int64, ...), no bool."""
    return isinstance(x, numbers.Real) and not _is_bool(x)


def _as_float(path, value, problems):
    """``float(value)``, or ``value`` and a problem when it is too large for a float."""
    try:
        return float(value)
    except OverflowError:
        problems.append(f"{path} = {_short(value)}: too large for a floating-point number")
        return value


def _coerce(path, value, hint, problems):
    """Type-check one value against its annotation and return it as a plain Python value; ints
    are accepted for floats, NumPy scalars for Python numbers."""
    if hint is float:
        if not _is_real(value):
            problems.append(f"{path} = {_short(value)}: expected a number")
            return value
        return _as_float(path, value, problems)
    if hint is int:
        if not isinstance(value, numbers.Integral) or _is_bool(value):
            if _is_real(value) and math.isfinite(value) and float(value).is_integer():
                problems.append(f"{path} = {_short(value)}: expected an integer "
                                f"(write {int(value)})")
            else:
                problems.append(f"{path} = {_short(value)}: expected an integer")
            return value
        return int(value)
    if hint is bool:
        if not _is_bool(value):
            problems.append(f"{path} = {_short(value)}: expected true or false")
            return value
        return bool(value)
    if hint is str:
        if not isinstance(value, str):
            problems.append(f"{path} = {_short(value)}: expected a string")
            return value
        return str(value)
    if hint == Optional[EmergencyStop]:
        return _coerce_stop(path, value, problems)
    if hint == tuple[RopeOverride, ...]:
        return _coerce_ropes(path, value, problems)
    if hint == tuple[HoistingRopeOverride, ...]:
        return _coerce_hoisting_ropes(path, value, problems)
    if getattr(hint, "__origin__", None) is tuple:
        if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__") \
                or hasattr(value, "ndim") and value.ndim != 1:
            problems.append(f"{path} = {_short(value)}: expected a list of numbers")
            return value
        value = list(value)
        if any(not _is_real(x) for x in value):
            problems.append(f"{path} = {_short(value)}: expected a list of numbers")
            return value
        out = [_as_float(path, x, problems) for x in value]
        return tuple(out)
    if path == "solver.t_end" and _is_real(value):    # Any: a number of seconds or "trip"
        return _as_float(path, value, problems)
    return value  # Any: checked by the field's own rule


def _coerce_stop(path, value, problems):
    """trip.emergency_stop: an inline table {time = ..., deceleration = ...} (or {} / none)."""
    if value is None or isinstance(value, EmergencyStop):
        return value
    if not isinstance(value, dict):
        problems.append(f"{path} = {value!r}: expected a table {{time = ..., deceleration = ...}}")
        return None
    if not value:
        return None
    keys = {"time", "deceleration"}
    bad = [k for k in value if k not in keys]
    if bad or set(value) != keys:
        problems.append(f"{path} = {value!r}: expected exactly the keys time [s] and "
                        f"deceleration [m/s^2]")
        return None
    t, d = value["time"], value["deceleration"]
    for name, x in (("time", t), ("deceleration", d)):
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            problems.append(f"{path}.{name} = {x!r}: expected a finite number")
            return None
    if t < 0:
        problems.append(f"{path}.time = {t!r}: must not be negative (trip time in s)")
    if not d > 0:
        problems.append(f"{path}.deceleration = {d!r}: must be positive (the braking "
                        f"deceleration's magnitude in m/s^2, e.g. 3.0)")
    return EmergencyStop(float(t), float(d))


def _coerce_ropes(path, value, problems):
    """balance_rope.ropes: a list of tables {length_offset, lay, mu} (``[[balance_rope.ropes]]``
    in TOML), or RopeOverride objects; each value checked here (its count against
    balance_rope.count in _check_consistency)."""
    if value is None:
        return ()
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__") \
            or hasattr(value, "ndim") and value.ndim != 1:
        problems.append(f"{path} = {_short(value)}: expected a list of tables "
                        f"{{length_offset = ..., lay = 1 or -1, mu = ...}}, one per rope")
        return value
    out = []
    for k, item in enumerate(value):
        where = f"{path}[{k}]"
        if isinstance(item, RopeOverride):
            item = {n: getattr(item, n) for n in ROPE_OVERRIDE_KEYS}
        if not isinstance(item, Mapping):
            problems.append(f"{where} = {_short(item)}: expected a table {{length_offset = ..., "
                            f"lay = 1 or -1, mu = ...}}")
            return value
        bad = [key for key in item if key not in ROPE_OVERRIDE_KEYS]
        if bad:
            problems.append(_unknown(f"{where}.{bad[0]}", {f"{where}.{n}": None
                                                           for n in ROPE_OVERRIDE_KEYS}))
            return value
        kw = {}
        off = item.get("length_offset", 0.0)
        if not _is_real(off) or not math.isfinite(off):
            problems.append(f"{where}.length_offset = {_short(off)}: expected a finite number "
                            f"of metres")
        elif abs(off) > MAX_LENGTH_OFFSET:
            problems.append(f"{where}.length_offset = {_short(off)}: at most "
                            f"{MAX_LENGTH_OFFSET:g} m either way (the ropes of a set are cut "
                            f"to about the same length)")
        else:
            kw["length_offset"] = float(off)
        lay = item.get("lay", 1)
        if _is_bool(lay) or not _is_real(lay) or lay not in (1, -1):
            problems.append(f"{where}.lay = {_short(lay)}: allowed values are 1 (the lay of "
                            f"balance_rope.Q_b, Q_c) and -1 (the opposite lay: Q_b, Q_c negated)")
        else:
            kw["lay"] = int(lay)
        mu = item.get("mu")
        if mu is not None:
            top = UPPER_BOUNDS["rbrsd.mu"]
            if not _is_real(mu) or not math.isfinite(mu) or mu < 0:
                problems.append(f"{where}.mu = {_short(mu)}: expected a friction coefficient "
                                f">= 0 (or leave it out: rbrsd.mu)")
            elif mu > top[0]:
                problems.append(f"{where}.mu = {_short(mu)}: at most {top[0]:g} ({top[1]})")
            else:
                kw["mu"] = float(mu)
        if len(kw) < len({"length_offset", "lay"} | ({"mu"} if mu is not None else set())):
            return value
        out.append(RopeOverride(**kw))
    return tuple(out)


def _coerce_hoisting_ropes(path, value, problems):
    """hoisting_ropes.ropes: a list of tables {length_offset (or length_offset_left /
    length_offset_right), groove_radius_offset}
    (``[[hoisting_ropes.ropes]]`` in TOML), or HoistingRopeOverride objects; each value checked
    here (their number and the ropes' tautness in _check_hoisting_rope_set)."""
    if value is None:
        return ()
    form = "{length_offset = ..., groove_radius_offset = ...}"
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__") \
            or hasattr(value, "ndim") and value.ndim != 1:
        problems.append(f"{path} = {_short(value)}: expected a list of tables {form}, one per "
                        f"rope")
        return value
    out = []
    for k, item in enumerate(value):
        where = f"{path}[{k}]"
        if isinstance(item, HoistingRopeOverride):
            item = {n: getattr(item, n) for n in HOISTING_ROPE_OVERRIDE_KEYS}
        if not isinstance(item, Mapping):
            problems.append(f"{where} = {_short(item)}: expected a table {form}")
            return value
        bad = [key for key in item if key not in HOISTING_ROPE_OVERRIDE_KEYS]
        if bad:
            problems.append(_unknown(f"{where}.{bad[0]}", {f"{where}.{n}": None
                                                           for n in HOISTING_ROPE_OVERRIDE_KEYS}))
            return value
        kw = {}
        names = [n for n in HOISTING_ROPE_OVERRIDE_KEYS
                 if n not in _OPTIONAL_HOISTING_KEYS or item.get(n) is not None]
        for name in names:
            x = item.get(name, 0.0)
            if not _is_real(x) or not math.isfinite(x):
                problems.append(f"{where}.{name} = {_short(x)}: expected a finite number of "
                                f"metres")
            elif name.startswith("length_offset") and abs(x) > MAX_LENGTH_OFFSET:
                problems.append(f"{where}.{name} = {_short(x)}: at most "
                                f"{MAX_LENGTH_OFFSET:g} m either way (the ropes of a set are "
                                f"cut to about the same length)")
            else:
                kw[name] = float(x)
        if len(kw) < len(names):
            return value
        if kw.get("length_offset", 0.0) != 0.0 and any(n in kw for n in _OPTIONAL_HOISTING_KEYS):
            problems.append(f"{where}: give length_offset (both sides) or length_offset_left / "
                            f"length_offset_right (one side each), not both")
            return value
        out.append(HoistingRopeOverride(**kw))
    return tuple(out)


def _build_section(name: str, cls, values: dict):
    """The section ``cls`` from its table ``values``: (section, []) or (None, problems)."""
    problems, kwargs = [], {}
    hints = get_type_hints(cls)
    known = {f.name: f for f in fields(cls)}
    for key, value in values.items():
        if key not in known:
            problems.append(_unknown(f"{name}.{key}", {f"{name}.{k}": None for k in known}))
            continue
        kwargs[key] = _coerce(f"{name}.{key}", value, hints[key], problems)
    if problems:
        return None, problems
    given = {}
    if cls is BalanceRope and kwargs.get("construction"):    # checked against the derived ones
        given = {k: kwargs.pop(k) for k in ROPE_COEFFICIENTS if k in kwargs}
    try:
        sec = cls(**kwargs)
    except ScenarioError as exc:  # the balance rope's construction
        return None, [str(exc)]
    both = [k for k, v in given.items() if not _same(v, getattr(sec, k))]
    if both:
        return None, [_both(sec.construction, both, given)]
    return sec, []


def _plain(v):
    """A typed field value as the plain value ``to_dict`` holds and TOML writes: tuples as
    lists, the emergency stop and the per-rope overrides as tables (unset optionals left out)."""
    if isinstance(v, EmergencyStop):
        return {"time": v.time, "deceleration": v.deceleration}
    if isinstance(v, tuple) and v and isinstance(v[0], RopeOverride):
        return [{k: getattr(o, k) for k in ROPE_OVERRIDE_KEYS if getattr(o, k) is not None}
                for o in v]
    if isinstance(v, tuple) and v and isinstance(v[0], HoistingRopeOverride):
        return [{k: getattr(o, k) for k in HOISTING_ROPE_OVERRIDE_KEYS
                 if getattr(o, k) is not None} for o in v]
    return list(v) if isinstance(v, tuple) else v
