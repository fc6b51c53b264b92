"""A Solution as named channels with units: an xarray Dataset, a pandas DataFrame, netCDF, CSV.

Reads Solutions only (never a backend). Dimensions of the Dataset:

==============  =====================================================================
``time``        output times [s]
``side``        "left", "right": the left conveyance rises during the trip, the right one
                descends (MODEL.md s.1-2)
``node``        balance-rope nodes, from the left attachment (index; their material
                coordinates are the variable ``balance_rope_arc_length``)
``rope``        hoisting-rope nodes from the sheave (0) to the conveyance (2n); coordinate
                ``rope_fraction`` = x / l(t), the nodes' fixed fractions of the length
``component``   "X", "Y", "Z" of vectors (X from the left to the right attachment, Y up)
==============  =====================================================================

Every variable carries ``units`` and ``long_name``; the Dataset's attributes hold the scenario
as TOML (``scenario_toml``), the versions of exuhoist, Exudyn and numpy that made the run, the
backend, the file format and the run's scalar statistics (``info_<key>``). Files: netCDF-4
(HDF5) through xarray's h5netcdf engine, the format the tools of this field read (MATLAB,
Python, ParaView, ncdump), with the rest of the solution file in the group ``FILE_GROUP``
(``exuhoist.load`` reads the file back as the same Solution: results/netcdf.py); CSV of the
scalar channels with the unit in each column name.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .format import FORMAT_VERSION

__all__ = ["VARIABLES", "ENTRIES", "to_xarray", "to_dataframe", "write_netcdf", "write_csv",
           "entry_name", "NETCDF_ENGINE", "FILE_GROUP", "ROPE_NODE_FIELDS"]

NETCDF_ENGINE = "h5netcdf"
#: the netCDF group that holds the solution-file entries no variable holds (results/netcdf.py)
FILE_GROUP = "exuhoist_solution"
SIDES = ("left", "right")
COMPONENTS = ("X", "Y", "Z")
#: the balance rope's per-node fields of a Solution (velocity, then the section forces)
ROPE_NODE_FIELDS = ("velocity", "axial_force", "bending_moment", "twisting_moment", "curvature",
                    "shear_force")

# name: (dims, units, long name)
VARIABLES = {
    "conveyance_displacement": (("time", "side"), "m",
                                "conveyance displacement q_C from the rigid hoisting motion "
                                "(static + dynamic), positive down"),
    "conveyance_acceleration": (("time", "side"), "m/s^2",
                                "conveyance vertical acceleration (absolute), positive up"),
    "sheave_tension": (("time", "side"), "N", "hoisting-rope tension at the sheave"),
    "conveyance_tension": (("time", "side"), "N", "hoisting-rope tension at the conveyance"),
    "sheave_slip_margin": (("time",), "1", "sheave traction margin exp(mu alpha) / (T_max / "
                                           "T_min); the ropes slip below 1"),
    "balance_rope_attachment_force": (("time", "side", "component"), "N",
                                      "force of the balance rope on the conveyance at its "
                                      "attachment"),
    "end_twist_rate": (("time", "side"), "rad/s",
                       "torsional angular velocity of the balance-rope end (RBRSD)"),
    "rbrsd_torque": (("time", "side"), "N m", "RBRSD friction torque on the balance-rope end"),
    "rbrsd_slip": (("time", "side"), "1", "RBRSD state: 1 slipping, 0 sticking"),
    "travel": (("time",), "m", "rope travel s(t) of the trip"),
    "speed": (("time",), "m/s", "travel speed v(t) of the trip"),
    "acceleration": (("time",), "m/s^2", "travel acceleration a(t) of the trip"),
    "excitation": (("time",), "m", "sheave excitation e(t) = A0 sin(k s / R), positive down"),
    "hoisting_rope_displacement": (("time", "side", "rope"), "m",
                                   "hoisting-rope nodal displacement w from the rigid hoisting "
                                   "motion, positive down"),
    "balance_rope_position": (("time", "node", "component"), "m", "balance-rope node position"),
    "balance_rope_twist": (("time", "node"), "rad",
                           "balance-rope twist angle phi (the paper's frame chart)"),
    "balance_rope_arc_length": (("time", "node"), "m",
                                "balance-rope node material coordinate from the left end"),
    "balance_rope_velocity": (("time", "node", "component"), "m/s",
                              "velocity of the balance rope's material at the node (on the "
                              "axially moving mesh: of the rope, not of the node)"),
    "balance_rope_axial_force": (("time", "node"), "N",
                                 "balance-rope tension N at the node, recovered from the "
                                 "element equilibrium (positive in tension)"),
    "balance_rope_bending_moment": (("time", "node"), "N m",
                                    "magnitude of the balance-rope bending moment at the node, "
                                    "recovered from the element equilibrium"),
    "balance_rope_twisting_moment": (("time", "node"), "N m",
                                     "balance-rope twisting moment at the node, recovered from "
                                     "the element equilibrium"),
    "balance_rope_curvature": (("time", "node"), "1/m",
                               "balance-rope curvature at the node, |bending moment| / EI"),
    "balance_rope_shear_force": (("time", "node"), "N",
                                 "magnitude of the balance-rope shear force at the node, "
                                 "recovered from the element equilibrium"),
    "static_balance_rope_position": (("node", "component"), "m",
                                     "balance-rope node position in the static state at t = 0"),
    "static_balance_rope_twist": (("node",), "rad", "balance-rope twist in the static state"),
    "static_balance_rope_axial_force": (("node",), "N",
                                        "balance-rope tension in the static state"),
    "static_balance_rope_bending_moment": (("node",), "N m", "magnitude of the balance-rope "
                                           "bending moment in the static state"),
    "static_balance_rope_twisting_moment": (("node",), "N m", "balance-rope twisting moment "
                                            "in the static state"),
    "static_balance_rope_curvature": (("node",), "1/m",
                                      "balance-rope curvature in the static state"),
    "static_balance_rope_shear_force": (("node",), "N", "magnitude of the balance-rope shear "
                                        "force in the static state"),
    "contact_pairs": (("time",), "1", "number of touching balance-rope segment pairs"),
    "contact_overlap": (("time",), "m", "largest overlap of touching rope segments"),
    "contact_force": (("time",), "N", "total rope-rope contact normal force"),
    "hoisting_rope_sheave_tension": (("time", "side", "hoisting_rope"), "N",
                                     "tension of each separate hoisting rope at the sheave"),
    "hoisting_rope_conveyance_tension": (("time", "side", "hoisting_rope"), "N",
                                         "tension of each separate hoisting rope at the "
                                         "conveyance"),
    "hoisting_rope_slip_margin": (("time", "hoisting_rope"), "1",
                                  "traction margin of each hoisting rope in its own groove"),
}


#: the variables that are a solution-file entry as they stand (results/format.py keys): the
#: netCDF file keeps the others beside them, so that it holds the whole Solution
ENTRIES = {"conveyance_displacement": "conveyance",
           "conveyance_acceleration": "conveyance_acceleration",
           "sheave_tension": "sheave_tension", "conveyance_tension": "conveyance_tension",
           "balance_rope_attachment_force": "attachment_force",
           "end_twist_rate": "end_twist_rate", "rbrsd_torque": "rbrsd_torque",
           "rbrsd_slip": "rbrsd_slip", "balance_rope_position": "balance_rope/r",
           "balance_rope_twist": "balance_rope/phi",
           "static_balance_rope_position": "static/r", "static_balance_rope_twist": "static/phi",
           "hoisting_rope_sheave_tension": "rope_sheave_tension",
           "hoisting_rope_conveyance_tension": "rope_conveyance_tension",
           **{f"balance_rope_{k}": f"balance_rope/{k}" for k in ROPE_NODE_FIELDS},
           **{f"static_balance_rope_{k}": f"static/{k}" for k in ROPE_NODE_FIELDS[1:]}}


def _arrays(sol) -> dict:
    """{name: array} of every variable the solution has (VARIABLES order)."""
    t = np.asarray(sol.t, float)
    nt = t.size
    tr = sol.trip
    br = sol.balance_rope
    s = np.asarray(br.s, float)
    out = {"conveyance_displacement": np.asarray(sol.conveyance, float)}
    for name, src in (("conveyance_acceleration", "conveyance_acceleration"),
                      ("sheave_tension", "sheave_tension"),
                      ("conveyance_tension", "conveyance_tension")):
        v = getattr(sol, src, None)
        if v is not None:
            out[name] = np.asarray(v, float)
    if getattr(sol, "sheave_tension", None) is not None:
        out["sheave_slip_margin"] = np.asarray(sol.sheave_slip_margin, float)
    if getattr(sol, "attachment_force", None) is not None:
        out["balance_rope_attachment_force"] = np.asarray(sol.attachment_force, float)
    out.update(end_twist_rate=np.asarray(sol.end_twist_rate, float),
               rbrsd_torque=np.asarray(sol.rbrsd_torque, float),
               rbrsd_slip=np.asarray(sol.rbrsd_slip, float),
               travel=np.asarray(tr.s(t), float), speed=np.asarray(tr.v(t), float),
               acceleration=np.asarray(tr.a(t), float),
               excitation=np.asarray(tr.excitation(t), float))
    if sol.hoisting_left is not None and sol.hoisting_right is not None:
        out["hoisting_rope_displacement"] = np.stack([np.asarray(sol.hoisting_left, float),
                                                      np.asarray(sol.hoisting_right, float)], 1)
    out["balance_rope_position"] = np.asarray(br.r, float)
    out["balance_rope_twist"] = np.asarray(br.phi, float)
    out["balance_rope_arc_length"] = s if s.ndim == 2 else np.broadcast_to(s, (nt, s.size)).copy()
    for k in ROPE_NODE_FIELDS:                  # velocities and recovered section forces
        v = getattr(br, k, None)
        if v is not None:
            out[f"balance_rope_{k}"] = np.asarray(v, float)
    st = getattr(sol, "static", None)
    if st is not None and np.shape(st.r) == np.shape(br.r)[1:]:
        out["static_balance_rope_position"] = np.asarray(st.r, float)
        out["static_balance_rope_twist"] = np.asarray(st.phi, float)
        for k in ROPE_NODE_FIELDS[1:]:
            v = getattr(st, k, None)
            if v is not None:
                out[f"static_balance_rope_{k}"] = np.asarray(v, float)
    inf = sol.info
    if "contact_count" in inf and len(inf["contact_count"]) == nt:
        out["contact_pairs"] = np.asarray(inf["contact_count"], float)
        out["contact_overlap"] = np.asarray(inf["contact_overlap"], float)
        out["contact_force"] = np.asarray(inf["contact_force"], float)
    if getattr(sol, "rope_sheave_tension", None) is not None:    # separate hoisting ropes
        out["hoisting_rope_sheave_tension"] = np.asarray(sol.rope_sheave_tension, float)
        out["hoisting_rope_conveyance_tension"] = np.asarray(sol.rope_conveyance_tension, float)
        out["hoisting_rope_slip_margin"] = np.asarray(sol.rope_slip_margin, float)
    return out


def _attrs(sol) -> dict:
    ver = dict(getattr(sol, "versions", None) or {})
    attrs = {"title": f"exuhoist run ({sol.scenario.name})", "backend": str(sol.backend),
             "scenario_toml": sol.scenario.to_toml(),
             "exuhoist_version": str(ver.get("exuhoist", "unknown")),
             "exudyn_version": str(ver.get("exudyn", "unknown")),
             "numpy_version": str(ver.get("numpy", "unknown")),
             "exuhoist_format_version": int(FORMAT_VERSION),
             "trip_profile": str(getattr(sol.trip, "profile_name", "")),
             "conventions": "SI units; X horizontal from the left to the right balance-rope "
                            "attachment, Y up, Z = X x Y, origin at the left attachment at t = 0 "
                            "(docs/CONVENTIONS.md); hoisting-rope and conveyance displacements "
                            "positive down"}
    for k, v in sol.info.items():
        if isinstance(v, bool):
            attrs[f"info_{k}"] = int(v)
        elif isinstance(v, (int, float, str)):
            attrs[f"info_{k}"] = v
        elif isinstance(v, (list, tuple, np.ndarray)):
            a = np.asarray(v)
            if a.ndim == 1 and a.size and a.dtype.kind in "iuf" and a.size != np.size(sol.t):
                attrs[f"info_{k}"] = a                 # e.g. remesh times (per-output lists
    return attrs                                       # are variables, or left out)


def to_xarray(sol):
    """xarray.Dataset of a Solution (module docstring): every variable with ``units`` and
    ``long_name``, the scenario TOML and the versions in the attributes."""
    from ..extras import require
    require("the netCDF channels", "xarray")
    import xarray as xr
    arrays = _arrays(sol)
    t = np.asarray(sol.t, float)
    nn = np.shape(sol.balance_rope.r)[1]
    coords = {"time": ("time", t, {"units": "s", "long_name": "time"}),
              "side": ("side", np.array(SIDES), {"long_name": "conveyance / rope side"}),
              "node": ("node", np.arange(nn), {"long_name": "balance-rope node index"}),
              "component": ("component", np.array(COMPONENTS),
                            {"long_name": "vector component (X right, Y up, Z = X x Y)"})}
    if "hoisting_rope_displacement" in arrays:
        nr = arrays["hoisting_rope_displacement"].shape[-1]
        coords["rope"] = ("rope", np.arange(nr), {"long_name": "hoisting-rope node index, "
                                                               "0 at the sheave"})
        coords["rope_fraction"] = ("rope", np.linspace(0.0, 1.0, nr),
                                   {"units": "1", "long_name": "node position x / l(t) along "
                                                               "the hoisting rope"})
    if "hoisting_rope_sheave_tension" in arrays:
        coords["hoisting_rope"] = ("hoisting_rope",
                                   np.arange(arrays["hoisting_rope_sheave_tension"].shape[-1]),
                                   {"long_name": "hoisting rope of the set (groove) index"})
    data = {}
    for name, a in arrays.items():
        dims, units, long_name = VARIABLES[name]
        data[name] = (dims, a, {"units": units, "long_name": long_name})
    return xr.Dataset(data, coords=coords, attrs=_attrs(sol))


def to_dataframe(sol):
    """pandas.DataFrame of the scalar channels (one value per time, side and component),
    indexed by time [s]; columns ``<variable>[_<side>][_<component>]``; ``df.attrs["units"]``
    and ``df.attrs["long_names"]`` map each column to its unit and meaning."""
    from ..extras import require
    require("the CSV channels", "pandas")
    import pandas as pd
    arrays = _arrays(sol)
    cols, units, names = {}, {}, {}
    for name, a in arrays.items():
        dims, unit, long_name = VARIABLES[name]
        if dims[0] != "time" or any(d not in ("side", "component") for d in dims[1:]):
            continue
        labels = [()]
        for d in dims[1:]:
            labels = [lab + (x,) for lab in labels for x in (SIDES if d == "side" else COMPONENTS)]
        flat = a.reshape(a.shape[0], -1)
        for k, lab in enumerate(labels):
            col = "_".join((name,) + lab)
            cols[col] = flat[:, k]
            units[col] = unit
            names[col] = long_name + (f" ({', '.join(lab)})" if lab else "")
    df = pd.DataFrame(cols, index=pd.Index(np.asarray(sol.t, float), name="time"))
    df.attrs.update(units=units, long_names=names, time_units="s")
    return df


def write_netcdf(sol, path):
    """Write ``to_xarray(sol)`` as netCDF-4 (engine h5netcdf) to ``path`` (atomically), with
    the solution-file entries that no variable holds as they stand (results/format.py
    ``entries``: the scenario, info, trip, hoisting-rope coordinates, ...) in the group
    :data:`FILE_GROUP`, so that ``exuhoist.load(path)`` gives the same Solution as the .npz
    (results/netcdf.py). The root group reads with ``xarray.load_dataset(path,
    engine="h5netcdf")``.

    Parameters
    ----------
    sol : Solution
        A dynamic solution.
    path : str or Path
        The file to write.

    Returns
    -------
    Path
        ``path``.
    """
    from ..extras import require
    require("the netCDF export", "xarray", "h5netcdf")
    import xarray as xr
    from .format import entries
    path = Path(path)
    ds = to_xarray(sol)
    data = entries(sol)
    held = {"t": np.asarray(ds["time"].values)}
    held.update({key: np.asarray(ds[name].values) for name, key in ENTRIES.items() if name in ds})
    rest = {}
    for key, v in data.items():
        v = np.asarray(v)
        h = held.get(key)
        if h is not None and h.dtype == v.dtype and h.shape == v.shape and \
                h.tobytes() == v.tobytes():
            continue
        rest[entry_name(key)] = ([f"{entry_name(key)}_{i}" for i in range(v.ndim)], v)
    tmp = path.with_name(path.name + ".tmp")
    ds.to_netcdf(tmp, engine=NETCDF_ENGINE)
    xr.Dataset(rest, attrs={"entries": "exuhoist solution-file entries (results/format.py) "
                                       "that the variables of the root group do not hold"}
               ).to_netcdf(tmp, mode="a", group=FILE_GROUP, engine=NETCDF_ENGINE)
    tmp.replace(path)
    return path


def entry_name(key) -> str:
    """The netCDF variable name of a solution-file entry key ('/' is the group separator:
    written as '.', which no key holds)."""
    return key.replace("/", ".")


def write_csv(sol, path):
    """The scalar channels (to_dataframe) as CSV; each column name carries its unit, e.g.
    ``time [s]``, ``sheave_tension_left [N]``; floats written to round trip exactly."""
    path = Path(path)
    df = to_dataframe(sol)
    units = df.attrs["units"]
    out = df.rename(columns={c: f"{c} [{units[c]}]" for c in df.columns})
    out.index.name = "time [s]"
    tmp = path.with_name(path.name + ".tmp")
    out.to_csv(tmp, float_format="%.17g")
    tmp.replace(path)
    return path


