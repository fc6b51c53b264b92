"""The study metrics of one run: the numbers of ``analysis.summary`` a hoist engineer reads,
one results-table column each, with their units and readable labels.

A column name carries its unit as a suffix (``_m``, ``_s``, ``_N``, ``_rad_per_s``,
``_m_per_s2``); a name without one is dimensionless (:data:`UNITS` says which).
"""
from __future__ import annotations

import numpy as np

__all__ = ["METRICS", "UNITS", "case_metrics", "metric_unit", "metric_label", "key_unit",
           "column_label", "units_of"]

_SIDES = ("left", "right")


def _sided(name, meaning, unit_suffix, when=True):
    out = {}
    for side in _SIDES:
        out[f"{name}_{side}{unit_suffix}"] = meaning if side == "left" else "as left"
        if when:
            out[f"t_{name}_{side}_s"] = "when"
    return out


#: results.csv metric columns (after case, swept keys, status, wall_s), with their meaning
METRICS = {
    "t_reached_s": "last output time of the run",
    "resonance_time_left_s": "peak of the conveyance envelope in the searched cruise window "
                             "(analysis.summary: resonance_time_left)",
    "resonance_peak_left_m": "that envelope peak (resonance_amplitude_left)",
    "predicted_resonance_time_left_s": "first-mode crossing of k v / R in the cruise phase, "
                                       "conveyance plus the hanging branch mass",
    "resonance_time_right_s": "as left",
    "resonance_peak_right_m": "as left",
    "predicted_resonance_time_right_s": "as left",
    "peak_conveyance_left_m": "largest |dynamic (8 s high-passed) conveyance displacement|",
    "t_peak_conveyance_left_s": "when",
    "peak_conveyance_right_m": "as left",
    "t_peak_conveyance_right_s": "when",
    "max_swing_in_plane_m": "largest |X displacement| of the loop region from the static shape",
    "t_max_swing_in_plane_s": "when",
    "max_swing_out_of_plane_m": "largest |Z displacement| of the loop region",
    "t_max_swing_out_of_plane_s": "when",
    "min_clearance_m": "smallest distance of the loop to itself (analysis.branch_clearance)",
    "t_min_clearance_s": "when",
    "t_first_contact_s": "first output with a rope-rope contact (contact on), else the first "
                         "clearance below the rope diameter; NaN: none",
    "max_twist_rate_left_rad_per_s": "largest |end twist rate| at the left end",
    "t_max_twist_rate_left_s": "when",
    "max_twist_rate_right_rad_per_s": "as left",
    "t_max_twist_rate_right_s": "when",
    "rbrsd_slip_fraction_left": "share of the outputs (after t = 0) at which the left RBRSD slips "
                                "(1 for a frictionless one: the end turns freely)",
    "rbrsd_slip_fraction_right": "as left",
    "min_sheave_slip_margin": "smallest sheave slip margin exp(mu alpha) / (T_tight / T_slack) "
                              "over the run (Solution.sheave_slip_margin; 1: the rope slips)",
    "t_min_sheave_slip_margin_s": "when",
    **_sided("max_sheave_tension", "largest hoisting-rope tension at the sheave", "_N"),
    **_sided("min_sheave_tension", "smallest hoisting-rope tension at the sheave", "_N",
             when=False),
    **_sided("max_conveyance_tension", "largest hoisting-rope tension at the conveyance", "_N"),
    **_sided("min_conveyance_tension", "smallest hoisting-rope tension at the conveyance", "_N",
             when=False),
    **_sided("max_conveyance_acceleration", "largest |conveyance acceleration| (what the "
             "payload feels)", "_m_per_s2"),
    **_sided("max_attachment_force", "largest |pull of the balance rope on the conveyance|",
             "_N"),
}

#: unit suffixes of the column names, longest first, and the unit each stands for
_SUFFIXES = (("_rad_per_s", "rad/s"), ("_m_per_s2", "m/s^2"), ("_N", "N"), ("_m", "m"),
             ("_s", "s"))

#: summary keys of the load metrics (load_summary), by column
_LOADS = {"min_sheave_slip_margin": "min_sheave_slip_margin",
          "t_min_sheave_slip_margin_s": "t_min_sheave_slip_margin"}
for _side in _SIDES:
    for _n in ("max_sheave_tension", "min_sheave_tension", "max_conveyance_tension",
               "min_conveyance_tension", "max_attachment_force"):
        _LOADS[f"{_n}_{_side}_N"] = f"{_n}_{_side}"
    for _n in ("max_sheave_tension", "max_conveyance_tension", "max_attachment_force",
               "max_conveyance_acceleration"):
        _LOADS[f"t_{_n}_{_side}_s"] = f"t_{_n}_{_side}"
    _LOADS[f"max_conveyance_acceleration_{_side}_m_per_s2"] = \
        f"max_conveyance_acceleration_{_side}"


def _split(name):
    for suffix, unit in _SUFFIXES:
        if name.endswith(suffix):
            return name[:-len(suffix)], unit
    return name, "1"


def metric_unit(name) -> str:
    """The unit of a metric column (from its name's suffix; ``"1"``: dimensionless).

    Parameters
    ----------
    name : str
        A column of :data:`METRICS` (or ``wall_s``).

    Returns
    -------
    str
        The unit (``"m"``, ``"s"``, ``"N"``, ``"rad/s"``, ``"m/s^2"``, ``"1"``).
    """
    return _split(name)[1]


#: {metric column: unit}
UNITS = {name: metric_unit(name) for name in METRICS}


def key_unit(key) -> str:
    """The unit of a dotted scenario key (its field's metadata); "" for an unknown key.

    Parameters
    ----------
    key : str
        A dotted scenario key (``trip.v_max``).

    Returns
    -------
    str
        The unit (``"m/s"``; ``"1"`` for a dimensionless field), "" when the key is no field.
    """
    from ..model.scenario.sections import iter_fields
    from ..model.scenario import Scenario
    for path, _, f, _ in iter_fields(Scenario()):
        if path == key:
            unit = f.metadata.get("unit", "")
            return "1" if unit in ("-", "") else unit
    return ""


def metric_label(name) -> str:
    """A readable axis label of a metric column: words and the unit in brackets
    (``max_twist_rate_right_rad_per_s`` -> ``max twist rate right [rad/s]``).

    Parameters
    ----------
    name : str
        A metric column.

    Returns
    -------
    str
        The label (no bracket for a dimensionless metric).
    """
    base, unit = _split(name)
    words = base.replace("_", " ")
    return words if unit == "1" else f"{words} [{unit}]"


def column_label(name) -> str:
    """The axis label of a results-table column: a metric's (metric_label) or a swept key with
    its unit (``trip.v_max [m/s]``).

    Parameters
    ----------
    name : str
        A column of the results table.

    Returns
    -------
    str
        The label.
    """
    if name in METRICS or name == "wall_s":
        return metric_label(name)
    unit = key_unit(name)
    return name if unit in ("", "1") else f"{name} [{unit}]"


def units_of(columns) -> dict:
    """{column: unit} of a results table's columns ("" for case, status and message).

    Parameters
    ----------
    columns : iterable of str
        The columns.

    Returns
    -------
    dict
        The unit of each column.
    """
    out = {}
    for c in columns:
        if c in METRICS or c == "wall_s":
            out[c] = metric_unit(c)
        elif c in ("case", "status", "message"):
            out[c] = ""
        else:
            out[c] = key_unit(c)
    return out


def _num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def case_metrics(solution, summ=None) -> dict:
    """The study metrics of one run (:data:`METRICS`), from ``analysis.summary`` and the
    Solution: magnitudes of the largest swings, conveyance peaks and end twist rates with their
    times, resonance envelope peaks, the smallest clearance, the first contact, the RBRSD slip
    fractions and the hoist loads (load_summary: slip margin, tensions, accelerations,
    attachment forces).

    Parameters
    ----------
    solution : Solution
        The run.
    summ : dict, default None
        Its ``analysis.summary`` if already computed (None: computed here).

    Returns
    -------
    dict
        {metric: float} in the order of METRICS (NaN where the summary has no value).
    """
    from ..results.analysis import rbrsd_slip_fraction, summary
    s = summary(solution) if summ is None else summ
    t = np.asarray(solution.t, float)
    m = {"t_reached_s": float(t[-1])}
    for side in _SIDES:
        m[f"resonance_time_{side}_s"] = _num(s.get(f"resonance_time_{side}"))
        m[f"resonance_peak_{side}_m"] = _num(s.get(f"resonance_amplitude_{side}"))
        m[f"predicted_resonance_time_{side}_s"] = _num(s.get(f"predicted_resonance_{side}_branch"))
    for side in _SIDES:
        m[f"peak_conveyance_{side}_m"] = abs(_num(s.get(f"peak_conveyance_{side}")))
        m[f"t_peak_conveyance_{side}_s"] = _num(s.get(f"t_peak_conveyance_{side}"))
    for name, key in (("in_plane", "inplane"), ("out_of_plane", "outofplane")):
        m[f"max_swing_{name}_m"] = abs(_num(s.get(f"max_{key}_swing")))
        m[f"t_max_swing_{name}_s"] = _num(s.get(f"t_max_{key}_swing"))
    m["min_clearance_m"] = _num(s.get("min_branch_clearance"))
    m["t_min_clearance_s"] = _num(s.get("t_min_branch_clearance"))
    m["t_first_contact_s"] = _num(s.get("t_first_contact", s.get("t_first_branch_contact")))
    for side in _SIDES:
        m[f"max_twist_rate_{side}_rad_per_s"] = abs(_num(s.get(f"peak_twist_rate_{side}")))
        m[f"t_max_twist_rate_{side}_s"] = _num(s.get(f"t_peak_twist_rate_{side}"))
    left, right = rbrsd_slip_fraction(solution)
    m["rbrsd_slip_fraction_left"], m["rbrsd_slip_fraction_right"] = left, right
    for col, key in _LOADS.items():
        m[col] = _num(s.get(key))
    for side in _SIDES:
        col = f"max_conveyance_acceleration_{side}_m_per_s2"
        m[col] = abs(m[col])
    m = {k: m[k] for k in METRICS}
    return m
