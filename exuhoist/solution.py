"""Result types shared by both backends: one static and one dynamic solution.

Both store plain NumPy arrays in the frame of MODEL.md s.1 (origin at the left attachment at
t = 0, Y up) and the scenario that produced them, and save to / load from a single ``.npz`` file:

===========================  ==========  =================================================
key                          shape       meaning
===========================  ==========  =================================================
``kind``                     ()          "static" or "dynamic"
``scenario_toml``            ()          the scenario, as TOML text
``backend``                  ()          "numpy" or "exudyn"
``balance_rope/s``           (n,) or (nt,n)  node material coordinates from the left end [m]
                                         ((nt,n): loop-following remesh, per output)
``balance_rope/r``           (n,3) or (nt,n,3)  node positions [m]
``balance_rope/phi``         (n,) or (nt,n)     node twist angles [rad]
``balance_rope/q``           (8n,)       full static coordinate vector (static only)
``balance_rope/axial_force`` (n,)        N = Q_a eps + (Q_b+Q_c)/2 tau at the nodes [N]
``balance_rope/twisting_moment`` (n,)    M_t = (Q_b+Q_c)/2 eps + Q_d tau [N m]
``t``                        (nt,)       output times [s] (dynamic)
``conveyance``               (nt,2)      dynamic displacements q_CL, q_CR, positive down [m]
``hoisting_left``/``hoisting_right`` (nt,2n+1)  rope nodal displacements w [m]
``end_twist_rate``           (nt,2)      phi_dot at the left and right ends [rad/s]
``rbrsd_slip``               (nt,2)      1 where the RBRSD slips, 0 where it sticks
``rbrsd_torque``             (nt,2)      friction torque on the rope end [N m]
``static/<name>``            (n,) ...    optional: the static equilibrium the run started from
                                         (same names as ``balance_rope/``; dynamic only)
``info/<key>``               () or (k,..)  solver statistics (floats, ints, strings; lists of
                                         numbers, e.g. the remesh times, as arrays)
``format_version``           ()          file format (FORMAT_VERSION); absent in format 1
``versions/<package>``       ()          exuhoist, exudyn, numpy versions that made the run
``sheave_tension``           (nt,2)      hoisting-rope tension at the sheave, left/right [N]
``conveyance_tension``       (nt,2)      hoisting-rope tension at the conveyance [N]
``conveyance_acceleration``  (nt,2)      conveyance vertical acceleration, positive up [m/s^2]
``attachment_force``         (nt,2,3)    force of the balance rope on each conveyance, X Y Z [N]
``rope_sheave_tension``      (nt,2,N)    separate hoisting ropes (hoisting_ropes.tension_balancing
                                         = false): each rope's tension at the sheave [N]
``rope_conveyance_tension``  (nt,2,N)    the same at the conveyance [N]
``balance_ropes/k/<name>``   as above    rope k = 1..N-1 of a set (balance_rope.count = N),
                                         the names and shapes of ``balance_rope/``
``trip/breaks`` ...          (m+1,) ...  the Trip the run used (trip.Trip.to_arrays)
===========================  ==========  =================================================

Format 1 files (no ``format_version``) still load: they have none of the channels above and
their trip is the scenario's (the only kind they could have), rebuilt on loading. A file of a
newer format than this exuhoist reads is refused with a message that says so. Named channels
with units, netCDF and CSV: :mod:`exuhoist.channels` (``Solution.to_xarray``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["BalanceRopeState", "StaticSolution", "BalanceRopeHistory", "Solution", "load",
           "FORMAT_VERSION", "versions", "SolutionFileError"]

FORMAT_VERSION = 2
"""Version of the ``.npz`` layout written by ``save`` (1: before the version key)."""


def versions() -> dict:
    """{"exuhoist", "exudyn", "numpy"}: the installed versions (without importing exudyn)."""
    from importlib.metadata import PackageNotFoundError, version
    from . import __version__
    out = {"exuhoist": __version__, "numpy": np.__version__}
    try:
        out["exudyn"] = version("exudyn")
    except PackageNotFoundError:                    # pragma: no cover
        out["exudyn"] = "not installed"
    return out


class SolutionFileError(ValueError):
    """A file that is not a readable exuhoist solution (truncated, empty, not an .npz of
    ``save``); the message names the file and the reason."""


@dataclass
class BalanceRopeState:
    """The balance rope in one configuration (static equilibrium)."""
    s: np.ndarray
    r: np.ndarray
    phi: np.ndarray
    q: np.ndarray | None = None
    axial_force: np.ndarray | None = None
    twisting_moment: np.ndarray | None = None

    def lowest_point(self):
        """(s, r) of the lowest node."""
        i = int(np.argmin(self.r[:, 1]))
        return float(self.s[i]), self.r[i].copy()


@dataclass
class StaticSolution:
    """Static equilibrium of the hoist at t = 0 (the paper's initial configuration, Fig. 2)."""
    scenario: object
    balance_rope: BalanceRopeState
    backend: str
    info: dict = field(default_factory=dict)
    other_balance_ropes: list = field(default_factory=list)   # ropes 1..N-1 of the set

    kind = "static"

    @property
    def balance_ropes(self) -> list:
        """Every balance rope of the set (scenario balance_rope.count); [0] is balance_rope."""
        return [self.balance_rope, *self.other_balance_ropes]

    def plot(self, path=None, others=(), labels=None):
        """X-Y, Z-Y and phi-Y projections of the rope near the loop (like the paper's Fig. 2)."""
        from .plots import plot_static
        return plot_static([self, *others], path=path, labels=labels)

    def save(self, path):
        _save(path, self)

    def summary(self) -> dict:
        br = self.balance_rope
        s_low, r_low = br.lowest_point()
        out = {"backend": self.backend, "lowest_point_s": s_low, "lowest_point_y": float(r_low[1]),
               "lowest_point_x": float(r_low[0]),
               "max_abs_z": float(np.max(np.abs(br.r[:, 2]))),
               "max_abs_phi": float(np.max(np.abs(br.phi)))}
        if br.axial_force is not None:
            out["axial_force_min"] = float(np.min(br.axial_force))
            out["axial_force_max"] = float(np.max(br.axial_force))
        if br.twisting_moment is not None:
            out["max_abs_twisting_moment"] = float(np.max(np.abs(br.twisting_moment)))
        out.update({k: v for k, v in self.info.items() if isinstance(v, (int, float, str))})
        return out


@dataclass
class BalanceRopeHistory:
    """The balance rope over time: ``r`` (nt, n, 3), ``phi`` (nt, n); ``s`` (n,), or (nt, n)
    when the mesh follows the loop (node material coordinates of each output)."""
    s: np.ndarray
    r: np.ndarray
    phi: np.ndarray

    def node_s(self, i=None):
        """(n,) node material coordinates of output i (any i when s is (n,))."""
        s = np.asarray(self.s)
        if s.ndim == 1:
            return s
        return s[-1 if i is None else i]


@dataclass
class Solution:
    """A simulated trip (or part of one), sampled at the output interval."""
    scenario: object
    t: np.ndarray
    conveyance: np.ndarray
    balance_rope: BalanceRopeHistory
    end_twist_rate: np.ndarray
    rbrsd_slip: np.ndarray
    rbrsd_torque: np.ndarray
    hoisting_left: np.ndarray | None = None
    hoisting_right: np.ndarray | None = None
    backend: str = ""
    info: dict = field(default_factory=dict)
    static: BalanceRopeState | None = None  # optional: static equilibrium at the start
    sheave_tension: np.ndarray | None = None           # (nt, 2) [N]
    conveyance_tension: np.ndarray | None = None       # (nt, 2) [N]
    conveyance_acceleration: np.ndarray | None = None  # (nt, 2) [m/s^2], positive up
    attachment_force: np.ndarray | None = None         # (nt, 2, 3) [N], rope on conveyance
    trip: object = None                                # the trip.Trip the run used
    versions: dict = field(default_factory=versions)   # packages that made the run
    other_balance_ropes: list = field(default_factory=list)   # BalanceRopeHistory, ropes 1..N-1
    rope_sheave_tension: np.ndarray | None = None      # (nt, 2, N) [N], separate hoisting ropes
    rope_conveyance_tension: np.ndarray | None = None  # (nt, 2, N) [N]

    kind = "dynamic"

    @property
    def balance_ropes(self) -> list:
        """BalanceRopeHistory of every balance rope of the set (scenario balance_rope.count);
        [0] is balance_rope."""
        return [self.balance_rope, *self.other_balance_ropes]

    def __post_init__(self):
        if self.trip is None:          # a Solution made by hand: its scenario's own trip
            from .trip import Trip
            self.trip = Trip(self.scenario)

    def save(self, path):
        _save(path, self)

    @property
    def sheave_slip_margin(self):
        """(nt,) exp(mu alpha) / (T_max / T_min) of the sheave tensions (exuhoist/tension.py;
        mu = sheave.mu_lining, alpha = sheave.wrap_angle); None without sheave tensions."""
        if self.sheave_tension is None:
            return None
        from .tension import slip_margin
        sh = self.scenario.sheave
        T = np.asarray(self.sheave_tension, float)
        return slip_margin(T[:, 0], T[:, 1], sh.mu_lining, sh.wrap_angle)

    @property
    def rope_slip_margin(self):
        """(nt, N) slip margin of each hoisting rope in its own groove (hoisting_rope_set.py;
        the equivalent rope's shared equally with tension balancing); None without tensions."""
        from .hoisting_rope_set import rope_slip_margins
        return rope_slip_margins(self)

    def to_xarray(self):
        """The run as an xarray.Dataset with named variables, units and long names
        (exuhoist/channels.py)."""
        from .channels import to_xarray
        return to_xarray(self)

    def to_dataframe(self):
        """The scalar channels (one value per time and side) as a pandas.DataFrame indexed by
        time (exuhoist/channels.py)."""
        from .channels import to_dataframe
        return to_dataframe(self)

    def summary(self) -> dict:
        """Key results of the run (analysis.summary): resonances, swing, tensions, slip margin."""
        from .analysis import summary
        return summary(self)

    def plot(self, path=None):
        """The hoist loads over the trip: speed, sheave and conveyance tensions, slip margin,
        conveyance accelerations, balance-rope attachment forces (plots.plot_loads)."""
        from .plots import plot_loads
        return plot_loads(self, path=path)


def _save(path, sol):
    path = Path(path)
    data = {"kind": np.array(sol.kind), "backend": np.array(sol.backend),
            "scenario_toml": np.array(sol.scenario.to_toml())}
    br = sol.balance_rope
    for name in ("s", "r", "phi", "q", "axial_force", "twisting_moment"):
        v = getattr(br, name, None)
        if v is not None:
            data[f"balance_rope/{name}"] = np.asarray(v)
    for k, rope in enumerate(getattr(sol, "other_balance_ropes", None) or [], start=1):
        for name in ("s", "r", "phi", "q", "axial_force", "twisting_moment"):
            v = getattr(rope, name, None)
            if v is not None:
                data[f"balance_ropes/{k}/{name}"] = np.asarray(v)
    if sol.kind == "dynamic":
        for name in ("t", "conveyance", "end_twist_rate", "rbrsd_slip", "rbrsd_torque",
                     "hoisting_left", "hoisting_right"):
            v = getattr(sol, name)
            if v is not None:
                data[name] = np.asarray(v)
        st = getattr(sol, "static", None)
        if st is not None:
            for name in ("s", "r", "phi", "q", "axial_force", "twisting_moment"):
                v = getattr(st, name, None)
                if v is not None:
                    data[f"static/{name}"] = np.asarray(v)
    for k, v in sol.info.items():
        if isinstance(v, (int, float, str, bool)):
            data[f"info/{k}"] = np.array(v)
        elif isinstance(v, (list, tuple, np.ndarray)):
            a = np.asarray(v)
            if a.dtype.kind in "biuf":             # numeric lists (e.g. remesh times)
                data[f"info/{k}"] = a
    data.update(_format_data(sol))
    from .runfolder import atomic_write
    # a uniquely named temporary file, then os.replace: a crash never leaves half a file and
    # two writers never share a temporary file
    atomic_write(path, lambda f: np.savez_compressed(f, **data))


_REQUIRED = {"static": ("balance_rope/s", "balance_rope/r", "balance_rope/phi"),
             "dynamic": ("t", "conveyance", "end_twist_rate", "rbrsd_slip", "rbrsd_torque",
                         "balance_rope/s", "balance_rope/r", "balance_rope/phi")}


def _read_npz(path) -> dict:
    """All arrays of an .npz written by exuhoist; SolutionFileError when it cannot be read."""
    import zipfile
    import zlib
    path = Path(path)
    if path.is_dir():
        raise SolutionFileError(f"{path} is a folder, not a solution file")
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file")
    try:
        z = np.load(path, allow_pickle=False)
        if not hasattr(z, "files"):
            raise ValueError("a single .npy array, not an .npz archive")
        with z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        if isinstance(exc, OSError) and exc.errno is not None:
            raise SolutionFileError(f"{path}: cannot read it ({exc.strerror})") from None
        if path.stat().st_size == 0:
            raise SolutionFileError(f"{path}: an empty file, not an exuhoist result") from None
        why = str(exc).split(". ")[0].strip() or type(exc).__name__
        raise SolutionFileError(f"{path}: not a readable exuhoist file (truncated, or not written "
                                f"by exuhoist: {why})") from None


def run_solution_file(path) -> Path:
    """The solution file of a run folder (solution.npz, else solution.partial.npz), or
    ``path`` itself when it is a file; FileNotFoundError naming what is missing."""
    p = Path(path)
    if p.is_dir():
        for name in ("solution.npz", "solution.partial.npz"):
            if (p / name).exists():
                return p / name
        raise FileNotFoundError(f"{path}: no solution.npz or solution.partial.npz")
    if not p.exists():
        raise FileNotFoundError(f"{path}: no such run folder or solution file")
    return p


def load(path):
    """Read a solution written by ``save`` (static or dynamic). A file that is not one
    (truncated, empty, another format) raises SolutionFileError naming it."""
    from .scenario import Scenario, ScenarioError
    import tomllib
    d = _read_npz(path)
    kind = str(d["kind"]) if "kind" in d else None
    missing = [k for k in ("kind", "backend", "scenario_toml") + _REQUIRED.get(kind, ())
               if k not in d]
    if missing or kind not in _REQUIRED:
        raise SolutionFileError(f"{path}: not an exuhoist solution file (missing "
                                f"{', '.join(missing) or 'a known kind'})")
    try:
        scenario = Scenario.from_stored(tomllib.loads(str(d["scenario_toml"])))
    except (tomllib.TOMLDecodeError, ScenarioError) as exc:
        raise SolutionFileError(f"{path}: its stored scenario cannot be read: {exc}") from None
    info = {k[5:]: (d[k].item() if d[k].ndim == 0 else d[k].tolist())
            for k in d if k.startswith("info/")}
    br = {k[13:]: d[k] for k in d if k.startswith("balance_rope/")}
    st = {k[7:]: d[k] for k in d if k.startswith("static/")}
    backend = str(d["backend"])
    extra = {}
    for k in d:
        if k.startswith("balance_ropes/"):
            _, i, name = k.split("/")
            extra.setdefault(int(i), {})[name] = d[k]
    if str(d["kind"]) == "static":
        return StaticSolution(scenario, BalanceRopeState(**br), backend, info,
                              [BalanceRopeState(**extra[i]) for i in sorted(extra)])
    return Solution(scenario=scenario, t=d["t"], conveyance=d["conveyance"],
                    balance_rope=BalanceRopeHistory(**br), end_twist_rate=d["end_twist_rate"],
                    other_balance_ropes=[BalanceRopeHistory(**extra[i]) for i in sorted(extra)],
                    rbrsd_slip=d["rbrsd_slip"], rbrsd_torque=d["rbrsd_torque"],
                    hoisting_left=d.get("hoisting_left"), hoisting_right=d.get("hoisting_right"),
                    backend=backend, info=info,
                    static=BalanceRopeState(**st) if st else None,
                    **_load_format_data(d, scenario, path))


_CHANNELS = ("sheave_tension", "conveyance_tension", "conveyance_acceleration", "attachment_force",
             "rope_sheave_tension", "rope_conveyance_tension")


def _format_data(sol) -> dict:
    """The npz entries of format 2: version keys, the engineer's channels, the trip."""
    data = {"format_version": np.array(FORMAT_VERSION)}
    for k, v in (getattr(sol, "versions", None) or versions()).items():
        data[f"versions/{k}"] = np.array(str(v))
    if sol.kind == "dynamic":
        for name in _CHANNELS:
            v = getattr(sol, name, None)
            if v is not None:
                data[name] = np.asarray(v, float)
        if getattr(sol, "trip", None) is not None and hasattr(sol.trip, "to_arrays"):
            data.update({f"trip/{k}": v for k, v in sol.trip.to_arrays().items()})
    return data


def _load_format_data(d, scenario, path) -> dict:
    """Solution keywords of the format-2 entries (module docstring: format 1 loads without
    them, a newer format is refused)."""
    from .trip import Trip
    version = int(d["format_version"]) if "format_version" in d else 1
    if version > FORMAT_VERSION:
        raise ValueError(f"{path}: solution file format {version}, but this exuhoist reads "
                         f"formats 1..{FORMAT_VERSION}: load it with a newer exuhoist")
    out = {name: d[name] for name in _CHANNELS if name in d}
    tr = {k[5:]: d[k] for k in d if k.startswith("trip/")}
    # format 1 had only the scenario's own trapezoid: rebuilding it from the scenario is exact
    out["trip"] = Trip.from_arrays(scenario, tr) if tr else Trip(scenario)
    out["versions"] = {k[9:]: str(d[k]) for k in d if k.startswith("versions/")}
    return out


def node_s_history(rows, current):
    """Solution.balance_rope.s: (nt, n) when the node material coordinates changed during the
    run (a loop-following remesh), else (n,) as without remeshing (backward compatible)."""
    if rows and any(not np.array_equal(r, rows[0]) for r in rows[1:]):
        return np.array(rows)
    return np.asarray(rows[0] if rows else current, float).copy()


def remesh_info(active, remeshes):
    """Solution.info entries of the loop-following remeshes (lists: one entry per remesh) from
    records.RemeshRecord (or their dict form)."""
    from .records import RemeshRecord
    out = dict(loop_following=bool(active), remesh_count=len(remeshes))
    if not active:
        return out
    rs = [RemeshRecord.from_dict(r) for r in remeshes]
    out.update(remesh_times=[r.t for r in rs], remesh_k=[r.k for r in rs],
               remesh_s_loop=[r.s_loop for r in rs],
               remesh_energy_jump=[r.energy_jump for r in rs],
               remesh_force_jump=[r.force_jump for r in rs],
               remesh_force_before=[list(map(float, r.attachment_force_before)) for r in rs],
               remesh_force_after=[list(map(float, r.attachment_force_after)) for r in rs],
               remesh_max_energy_jump=max((abs(r.energy_jump) for r in rs), default=0.0),
               remesh_max_force_jump=max((r.force_jump for r in rs), default=0.0),
               remesh_wall_time=float(sum(r.wall or 0.0 for r in rs)))
    return out


def chart_info(charts):
    """Solution.info entries of the frame's chart switches (kinematics.py "Charts"; lists,
    one entry per switch; psi in degrees) from records.ChartSwitch (or their dict form)."""
    from .records import ChartSwitch
    cs = [ChartSwitch.from_dict(c) for c in charts]
    return dict(chart_switch_count=len(cs),
                chart_switch_times=[float(c.t) for c in cs],
                chart_switch_psi_deg=[float(np.degrees(c.psi_to)) for c in cs],
                chart_switch_distance_before=[float(c.distance_before) for c in cs],
                chart_switch_energy_jump=[float(c.energy_jump) for c in cs],
                chart_switch_force_jump=[float(c.force_jump) for c in cs])


def contact_info(rows):
    """Solution.info entries of the rope-rope contact from per-output rows (count, largest
    overlap [m], total normal force [N]) (exuhoist/contact.py); empty when contact is off."""
    if not rows:
        return {}
    a = np.asarray(rows, float).reshape(-1, 3)
    return dict(contact_count=a[:, 0].tolist(), contact_overlap=a[:, 1].tolist(),
                contact_force=a[:, 2].tolist())
