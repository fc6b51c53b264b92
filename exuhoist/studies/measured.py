"""Measured records: a hoist's recorded channels, read into exuhoist's channel names and units.

A record is a time column and channels named as exuhoist names them
(:func:`exuhoist.results.channels.to_dataframe`: ``conveyance_acceleration_left``,
``sheave_tension_right``, ``end_twist_rate_left``, ...), each with its unit in brackets
(``sheave_tension_right [kN]``). Every unit is converted with pint to the model's unit of that
channel; a channel the model does not produce, a unit that cannot convert and a channel without
a unit are refused (a kN column read as N would be a silent wrong answer). Time is trip time:
t = 0 when the trip starts (the record is aligned by the user).

Sampling may be uneven and channels may have gaps (NaN, or an empty CSV cell): every channel
keeps its own valid samples. Each channel's noise level (one standard deviation, white) is
stated by the user or estimated from the record by :func:`estimate_noise`.
"""
from __future__ import annotations

import functools
import hashlib
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import RecordError

__all__ = ["Record", "read_record", "set_noise", "estimate_noise", "model_channels",
           "to_model_unit", "NOISE_ORDER"]

_UNIT = re.compile(r"^(.*?)\s*\[([^\]]*)\]\s*$")
#: divided-difference order of the noise estimate: it annihilates every cubic in time
NOISE_ORDER = 4
#: MAD -> standard deviation of a normal distribution
_MAD_TO_SIGMA = 1.4826


@functools.lru_cache(maxsize=1)
def _units():
    import pint
    return pint.UnitRegistry()


def model_channels() -> dict:
    """{channel: unit} of every scalar channel a run can give, as ``to_dataframe`` names them
    (``<variable>[_<side>][_<component>]``); some exist only for some scenarios (separate
    hoisting ropes, contact)."""
    from ..results.channels import COMPONENTS, SIDES, VARIABLES
    out = {}
    for name, (dims, unit, _) in VARIABLES.items():
        if dims[0] != "time" or any(d not in ("side", "component") for d in dims[1:]):
            continue
        labels = [()]
        for d in dims[1:]:
            labels = [lab + (x,) for lab in labels for x in (SIDES if d == "side" else COMPONENTS)]
        for lab in labels:
            out["_".join((name,) + lab)] = unit
    return out


def to_model_unit(values, unit, target, what):
    """``values`` in ``unit`` converted to ``target`` (pint); RecordError naming ``what`` when
    the unit is unknown or of another dimension."""
    import pint
    u = _units()
    try:
        q = u.Quantity(np.asarray(values, float), unit)
        return np.asarray(q.to(target).magnitude, float)
    except pint.errors.DimensionalityError as exc:
        hint = (" (pint's 'g' is the gram: write 'g0' for standard gravity)"
                if unit.strip() == "g" else "")
        raise RecordError(f"{what}: [{unit}] cannot convert to [{target}], the model's unit of "
                          f"it ({exc.dim1} is not {exc.dim2}){hint}") from None
    except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError, AssertionError,
            AttributeError, TypeError, ValueError) as exc:
        raise RecordError(f"{what}: unknown unit [{unit}] ({exc})") from None


def estimate_noise(t, y, order=NOISE_ORDER) -> float:
    """The white-noise standard deviation of a sampled channel, from the record itself.

    The high-pass residual of each run of ``order + 1`` consecutive valid samples is their
    divided difference of that order, ``d = sum_j c_j y_j`` with ``c_j = 1 / prod_{k != j}
    (t_j - t_k)``: it vanishes for any polynomial of degree below ``order`` (so the signal's
    smooth part drops out, uneven sampling included) and has the variance ``sigma^2 sum_j
    c_j^2`` for white noise. The estimate is the MAD of ``d / |c|`` times 1.4826 (robust to
    the few residuals a sharp feature of the signal dominates). Windows across a gap longer
    than three median spacings are left out. It needs a sampling rate well above the signal's
    own content (the signal's ``order``-th derivative times the spacing to the ``order`` small
    against sigma); state the noise where that is not so.

    Parameters
    ----------
    t, y : array_like
        Times [s] and values; NaN values are gaps.
    order : int, default NOISE_ORDER
        Order of the divided difference.

    Returns
    -------
    float
        The estimated standard deviation (NaN with fewer than ``order + 2`` usable windows).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    if t.size < order + 2:
        return float("nan")
    from numpy.lib.stride_tricks import sliding_window_view
    T = sliding_window_view(t, order + 1)
    Y = sliding_window_view(y, order + 1)
    dt = np.diff(t)
    keep = sliding_window_view(dt, order).max(axis=1) <= 3.0 * np.median(dt)
    T, Y = T[keep], Y[keep]
    if T.shape[0] < 2:
        return float("nan")
    T = T - T[:, :1]                    # shift each window to its first time: better rounding
    diff = T[:, :, None] - T[:, None, :]
    idx = np.arange(order + 1)
    diff[:, idx, idx] = 1.0
    c = 1.0 / np.prod(diff, axis=2)
    e = np.sum(c * Y, axis=1) / np.linalg.norm(c, axis=1)
    return float(_MAD_TO_SIGMA * np.median(np.abs(e - np.median(e))))


@dataclass
class Record:
    """A measured record in the model's units: times ``t`` [s] (increasing), ``values``
    {channel: array over t, NaN where a channel has no sample}, ``units_given`` {channel: the
    record's unit}, ``noise`` {channel: standard deviation in the model's unit} and
    ``noise_source`` {channel: "stated" or "estimated"}."""
    t: np.ndarray
    values: dict
    units_given: dict
    noise: dict = field(default_factory=dict)
    noise_source: dict = field(default_factory=dict)
    source: str = ""

    @property
    def channels(self) -> list:
        return list(self.values)

    def units(self) -> dict:
        """{channel: the model's unit}."""
        known = model_channels()
        return {c: known[c] for c in self.values}

    def samples(self, channel, window=None):
        """(t, y) of the valid samples of a channel (inside ``window`` = (t0, t1) if given)."""
        y = self.values[channel]
        ok = np.isfinite(y)
        if window is not None:
            ok &= (self.t >= window[0]) & (self.t <= window[1])
        return self.t[ok], y[ok]

    def digest(self) -> str:
        """sha256 of the times, the values (model units) and the noise levels."""
        h = hashlib.sha256(np.ascontiguousarray(self.t).tobytes())
        for c in self.values:
            h.update(c.encode())
            h.update(np.ascontiguousarray(self.values[c]).tobytes())
            h.update(repr(float(self.noise.get(c, np.nan))).encode())
        return h.hexdigest()


def _split(column):
    m = _UNIT.match(str(column))
    return (m.group(1).strip(), m.group(2).strip()) if m else (str(column).strip(), None)


def _table(source):
    """A CSV path or a DataFrame as (column names, 2-D float array) with the time first."""
    import pandas as pd
    if isinstance(source, pd.DataFrame):
        df = source.reset_index() if source.index.name is not None else source
    else:
        path = Path(source)
        if not path.is_file():
            raise RecordError(f"{path}: no such file")
        try:
            df = pd.read_csv(path, comment="#")
        except (OSError, UnicodeDecodeError, pd.errors.ParserError,
                pd.errors.EmptyDataError) as exc:
            raise RecordError(f"{path}: cannot read as CSV: {exc}") from None
    names = [str(c) for c in df.columns]
    data = {}
    for c, name in zip(df.columns, names):
        col = df[c]
        vals = pd.to_numeric(col, errors="coerce").to_numpy(float)
        bad = np.isnan(vals) & col.notna().to_numpy() & (col.astype(str).str.strip().str.lower()
                                                         != "nan").to_numpy()
        if bad.any():
            row = int(np.argmax(bad))
            raise RecordError(f"column {name!r}: non-numeric value {col.iloc[row]!r} in data "
                              f"row {row + 1}")
        data[name] = vals
    return names, data


def _netcdf(path):
    """A netCDF record: 1-D variables over ``time`` named as channels, or exuhoist's own layout
    (variables over time and side / component, flattened as to_dataframe names them); each
    variable's ``units`` attribute is its unit."""
    import xarray as xr
    try:
        ds = xr.load_dataset(path, engine="h5netcdf")
    except (OSError, ValueError) as exc:
        raise RecordError(f"{path}: cannot read as netCDF: {exc}") from None
    if "time" not in ds.coords and "time" not in ds:
        raise RecordError(f"{path}: no 'time' coordinate")
    tunit = ds["time"].attrs.get("units")
    names, data = [f"time [{tunit}]" if tunit else "time"], {}
    data[names[0]] = np.asarray(ds["time"].values, float)
    known = model_channels()
    for var, da in ds.data_vars.items():
        if not da.dims or da.dims[0] != "time":
            continue
        if any(d not in ("side", "component") for d in da.dims[1:]):
            continue
        labels = [()]
        for d in da.dims[1:]:
            labels = [lab + (str(x),) for lab in labels for x in da[d].values]
        flat = np.asarray(da.values, float).reshape(da.shape[0], -1)
        for k, lab in enumerate(labels):
            ch = "_".join((str(var),) + lab)
            if ch not in known:
                continue
            unit = da.attrs.get("units")
            col = f"{ch} [{unit}]" if unit else ch
            names.append(col)
            data[col] = flat[:, k]
    return names, data


def read_record(source, channels=None, noise=None) -> Record:
    """Read a measured record into the model's channel names and units.

    Parameters
    ----------
    source : str, pathlib.Path or pandas.DataFrame
        A CSV file (first column ``time [s]`` or ``time``, in s unless its bracket says
        otherwise; then one column per channel, ``name [unit]``; ``#`` starts a comment line),
        a netCDF file (``.nc``: variables over ``time`` with a ``units`` attribute), or a
        DataFrame laid out as the CSV (or with the time as its named index).
    channels : list of str, default None
        Keep only these channels (None: every channel of the record).
    noise : dict, default None
        {channel: standard deviation}: a number in the model's unit of the channel, or a text
        with its unit (``"0.2 kN"``). Channels not given get :func:`estimate_noise` of their
        whole record.

    Returns
    -------
    Record

    Raises
    ------
    RecordError
        An unreadable file, a channel the model does not produce, a missing or unconvertible
        unit, times that do not increase, a channel without samples, a noise level that is not
        a positive number.
    """
    name = str(source) if not hasattr(source, "columns") else "DataFrame"
    if isinstance(source, (str, Path)) and str(source).lower().endswith((".nc", ".nc4")):
        cols, data = _netcdf(source)
    else:
        cols, data = _table(source)
    if len(cols) < 2:
        raise RecordError(f"{name}: need a time column and at least one channel")
    tname, tunit = _split(cols[0])
    if tname.lower() not in ("time", "t"):
        raise RecordError(f"{name}: the first column must be the time ('time [s]'), not "
                          f"{cols[0]!r}")
    t = to_model_unit(data[cols[0]], tunit or "s", "s", f"{name}: column {cols[0]!r}")
    if not np.all(np.isfinite(t)):
        raise RecordError(f"{name}: the time column has an empty or non-finite value in data "
                          f"row {int(np.argmax(~np.isfinite(t))) + 1}")
    if not np.all(np.diff(t) > 0):
        raise RecordError(f"{name}: the times must increase strictly (data row "
                          f"{int(np.argmax(np.diff(t) <= 0)) + 2})")
    known = model_channels()
    values, given = {}, {}
    for col in cols[1:]:
        ch, unit = _split(col)
        if channels is not None and ch not in channels:
            continue
        if ch not in known:
            raise RecordError(f"{name}: channel {ch!r} is not one the model produces; its "
                              f"channels: {', '.join(known)}")
        if ch in values:
            raise RecordError(f"{name}: channel {ch!r} appears twice")
        if unit is None:
            raise RecordError(f"{name}: column {col!r} has no unit: write it in brackets, e.g. "
                              f"'{ch} [{known[ch]}]'")
        v = to_model_unit(data[col], unit, known[ch], f"{name}: column {col!r}")
        if not np.isfinite(v).any():
            raise RecordError(f"{name}: channel {ch!r} has no sample")
        values[ch], given[ch] = v, unit
    missing = [c for c in (channels or ()) if c not in values]
    if missing:
        raise RecordError(f"{name}: no column for channel(s) {', '.join(missing)}")
    if not values:
        raise RecordError(f"{name}: no channel column")
    rec = Record(t, values, given, source=name)
    set_noise(rec, noise)
    return rec


def set_noise(record, noise=None):
    """Fill ``record.noise``: the stated levels ({channel: number in the model's unit, or text
    with a unit}), the others estimated (:func:`estimate_noise`). RecordError for a level that
    is not positive and finite, or a channel that is not in the record."""
    noise = dict(noise or {})
    unknown = [c for c in noise if c not in record.values]
    if unknown:
        raise RecordError(f"noise given for {', '.join(map(repr, unknown))}, not in the record "
                          f"(its channels: {', '.join(record.values)})")
    units = record.units()
    for ch in record.values:
        if ch in noise:
            s = noise[ch]
            if isinstance(s, str):
                s = _quantity(s, units[ch], f"noise of {ch} {s!r}")
            src = "stated"
        else:
            s = estimate_noise(*record.samples(ch))
            src = "estimated"
        if isinstance(s, bool) or not isinstance(s, (int, float, np.floating)) \
                or not np.isfinite(s) or s <= 0:
            raise RecordError(f"noise of {ch}: {s!r} [{units[ch]}] is not a positive number"
                              + (" (the record is too short or too smooth to estimate it: "
                                 "state it)" if src == "estimated" else ""))
        record.noise[ch], record.noise_source[ch] = float(s), src
    return record


def _quantity(text, target, what) -> float:
    """A number with an optional unit (``"0.2 kN"``; a bare number is in ``target``) in
    ``target``."""
    import pint
    try:
        q = _units().Quantity(text.strip())
    except (pint.errors.PintError, AttributeError, TypeError, ValueError, AssertionError) as exc:
        raise RecordError(f"{what}: not a number with a unit ({exc})") from None
    if not isinstance(q, _units().Quantity):          # a bare number parses as a float
        return float(q)
    unit = target if str(q.units) == "dimensionless" else str(q.units)
    return float(to_model_unit(q.magnitude, unit, target, what))
