"""The units of the values the project writes in its summaries (summary.json,
static_summary.json, modes_summary.json: a "units" map beside the values, files.write_json), by
key: times s, lengths m, forces N, moments N m, angles rad, rates rad/s, frequencies Hz,
accelerations m/s^2; "-" dimensionless."""
from __future__ import annotations

__all__ = ["unit_of", "units_of"]

#: keys the name rules below do not tell
_STATIC = {"mu": "-", "k": "-", "lowest_point_s": "m", "lowest_point_x": "m",
           "lowest_point_y": "m", "max_abs_z": "m", "max_abs_phi": "rad", "iterations": "-",
           "wall_time": "s", "end_torque_left": "N m", "end_torque_right": "N m",
           "relative_end_twist_free": "rad", "gauge_torque_free": "N m", "force_calls": "-",
           "jacobian_calls": "-", "steps": "-", "rope_end_torque_left": "N m",
           "rope_end_torque_right": "N m", "rope_rbrsd_slip_left": "-",
           "rope_rbrsd_slip_right": "-", "rope_static_clearance": "m",
           "rope_static_clearance_height": "m", "t_failed": "s"}


def unit_of(key) -> str:
    """The unit of a summary key ("-": dimensionless, "": not a number the project knows)."""
    if key in _STATIC:
        return _STATIC[key]
    if key.startswith(("t_", "predicted_resonance", "resonance_time", "swing_window")) or \
            key == "emergency_stop_time":
        return "s"
    if "tension_spread" in key:
        return "-"
    if key.startswith("s_") and ("_force" in key or "moment" in key or "curvature" in key):
        return "m"
    if "tension" in key or "attachment_force" in key or "axial_force" in key:
        return "N"
    if "bending_moment" in key or "twisting_moment" in key:
        return "N m"
    if "curvature" in key:
        return "1/m"
    if "acceleration" in key or "deceleration" in key:
        return "m/s^2"
    if "margin" in key:
        return "-"
    if key.startswith(("s_", "y_")) or "clearance" in key or "overlap" in key:
        return "m"
    if key == "max_contact_force":
        return "N"
    if key in ("contact_outputs", "chart_switches"):
        return "-"
    for part, unit in (("twist_rate", "rad/s"), ("frequency", "Hz"), ("twist", "rad"),
                       ("amplitude", "m"), ("conveyance", "m"), ("swing", "m"), ("obs_", "m")):
        if part in key:
            return unit
    return ""


def units_of(data) -> dict:
    """{key: unit} of the numbers (and lists of numbers) in a flat summary dict whose unit is
    known (unit_of); booleans and strings have none."""
    out = {}
    for k, v in data.items():
        if isinstance(v, bool) or isinstance(v, str) or v is None:
            continue
        u = unit_of(k)
        if u:
            out[k] = u
    return out
