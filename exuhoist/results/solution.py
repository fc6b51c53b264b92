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
``balance_rope/velocity``    (nt,n,3)    material velocity of the rope at the nodes [m/s]
                                         (dynamic; results/sections.py material_node_velocity)
``balance_rope/axial_force`` (n,) or (nt,n)  tension N at the nodes [N], recovered from the
                                         element equilibrium (results/sections.py)
``balance_rope/bending_moment`` (n,) or (nt,n)  |bending moment| at the nodes [N m]
``balance_rope/twisting_moment`` (n,) or (nt,n)  twisting moment at the nodes [N m]
``balance_rope/curvature``   (n,) or (nt,n)  curvature |M_b| / EI [1/m]
``balance_rope/shear_force`` (n,) or (nt,n)  |shear force| at the nodes [N]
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
their trip is the scenario's (the only kind they could have), rebuilt on loading. Files of
formats 1 and 2 held no velocities and, for static states, an axial force and twisting moment
read from the strain at the nodes (wrong by hundreds of newtons in the loop,
docs/section_forces.md): on loading, a static state with its ``q`` gets the recovered section
forces instead, and one without ``q`` none. A file of a newer format than this exuhoist reads
is refused with a message that says so. Named channels with units, netCDF and CSV:
:mod:`exuhoist.results.channels` (``Solution.to_xarray``); ``load`` also reads the netCDF file
that ``exuhoist export`` writes (results/netcdf.py).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from ..errors import SolutionFileError
from .format import CHANNELS, FORMAT_VERSION, REQUIRED, read_npz, versions, write
from .sections import FIELDS as SECTION_FIELDS

__all__ = ["BalanceRopeState", "StaticSolution", "BalanceRopeHistory", "Solution", "load",
           "shape_problem"]

@dataclass
class BalanceRopeState:
    """The balance rope in one configuration (static equilibrium): node material coordinates
    s, positions r, twist phi, the full coordinate vector q (8 per node), and the section
    forces at the nodes recovered from the element equilibrium (results/sections.py): tension
    ``axial_force`` [N], |bending moment| [N m], twisting moment [N m], curvature |M_b| / EI
    [1/m], |shear force| [N]."""
    s: np.ndarray
    r: np.ndarray
    phi: np.ndarray
    q: np.ndarray | None = None
    axial_force: np.ndarray | None = None
    twisting_moment: np.ndarray | None = None
    bending_moment: np.ndarray | None = None
    curvature: np.ndarray | None = None
    shear_force: np.ndarray | None = None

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
        write(path, self)

    def summary(self) -> dict:
        br = self.balance_rope
        s_low, r_low = br.lowest_point()
        out = {"backend": self.backend, "lowest_point_s": s_low, "lowest_point_y": float(r_low[1]),
               "lowest_point_x": float(r_low[0]),
               "max_abs_z": float(np.max(np.abs(br.r[:, 2]))),
               "max_abs_phi": float(np.max(np.abs(br.phi)))}
        # section forces recovered from the element equilibrium (results/sections.py)
        if br.axial_force is not None:
            out["axial_force_min"] = float(np.min(br.axial_force))
            out["s_axial_force_min"] = float(br.s[int(np.argmin(br.axial_force))])
            out["axial_force_max"] = float(np.max(br.axial_force))
        if br.bending_moment is not None:
            i = int(np.argmax(br.bending_moment))
            out["max_bending_moment"] = float(br.bending_moment[i])
            out["s_max_bending_moment"] = float(br.s[i])
        if br.curvature is not None:
            out["max_curvature"] = float(np.max(br.curvature))
        if br.twisting_moment is not None:
            out["max_abs_twisting_moment"] = float(np.max(np.abs(br.twisting_moment)))
        out.update({k: v for k, v in self.info.items() if isinstance(v, (int, float, str))})
        return out


@dataclass
class BalanceRopeHistory:
    """The balance rope over time: ``r`` (nt, n, 3), ``phi`` (nt, n); ``s`` (n,), or (nt, n)
    when the mesh follows the loop (node material coordinates of each output); optional, per
    output and node: ``velocity`` (nt, n, 3) the material velocity [m/s] and the section forces
    recovered from the element equilibrium (results/sections.py), each (nt, n): tension
    ``axial_force`` [N], ``bending_moment`` |M_b| [N m], ``twisting_moment`` [N m],
    ``curvature`` |M_b| / EI [1/m], ``shear_force`` [N]."""
    s: np.ndarray
    r: np.ndarray
    phi: np.ndarray
    velocity: np.ndarray | None = None
    axial_force: np.ndarray | None = None
    bending_moment: np.ndarray | None = None
    twisting_moment: np.ndarray | None = None
    curvature: np.ndarray | None = None
    shear_force: np.ndarray | None = None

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
            from ..model.trip import Trip
            self.trip = Trip(self.scenario)

    def save(self, path):
        write(path, self)

    @property
    def sheave_slip_margin(self):
        """(nt,) exp(mu alpha) / (T_max / T_min) of the sheave tensions (exuhoist/model/tension.py;
        mu = sheave.mu_lining, alpha = sheave.wrap_angle); None without sheave tensions."""
        if self.sheave_tension is None:
            return None
        from ..model.tension import slip_margin
        sh = self.scenario.sheave
        T = np.asarray(self.sheave_tension, float)
        return slip_margin(T[:, 0], T[:, 1], sh.mu_lining, sh.wrap_angle)

    @property
    def rope_slip_margin(self):
        """(nt, N) slip margin of each hoisting rope in its own groove (hoisting_rope_set.py;
        the equivalent rope's shared equally with tension balancing); None without tensions."""
        from ..model.hoisting_rope_set import rope_slip_margins
        return rope_slip_margins(self)

    def to_xarray(self):
        """The run as an xarray.Dataset with named variables, units and long names
        (exuhoist/results/channels.py)."""
        from .channels import to_xarray
        return to_xarray(self)

    def to_dataframe(self):
        """The scalar channels (one value per time and side) as a pandas.DataFrame indexed by
        time (exuhoist/results/channels.py)."""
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


def load(path):
    """Read a solution written by ``save`` (static or dynamic, ``.npz``) or by ``exuhoist
    export --format netcdf`` (``.nc``: the same Solution, results/netcdf.py).

    Parameters
    ----------
    path : str or Path
        The solution file.

    Returns
    -------
    Solution or StaticSolution

    Raises
    ------
    SolutionFileError
        A file that is not one (truncated, empty, another format, a netCDF file exuhoist did
        not write), naming it.
    FileNotFoundError
        No such file.
    """
    from pathlib import Path
    if Path(path).suffix.lower() == ".nc":
        from .netcdf import read_netcdf
        return _from_entries(read_netcdf(path), path)
    return _from_entries(read_npz(path), path)


def _from_entries(d, path):
    """The Solution / StaticSolution of the file entries ``d`` (format.write's keys)."""
    from ..model.scenario import Scenario, ScenarioError
    import tomllib
    kind = str(d["kind"]) if "kind" in d else None
    missing = [k for k in ("kind", "backend", "scenario_toml") + REQUIRED.get(kind, ())
               if k not in d]
    if missing or kind not in REQUIRED:
        raise SolutionFileError(f"{path}: not an exuhoist solution file (missing "
                                f"{', '.join(missing) or 'a known kind'})")
    why = shape_problem(d, kind)
    if why:
        raise SolutionFileError(f"{path}: damaged: {why}")
    try:
        from pathlib import Path as _P
        scenario = Scenario.from_stored(tomllib.loads(str(d["scenario_toml"])),
                                        base=_P(path).parent)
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
    version = int(d["format_version"]) if "format_version" in d else 1
    if version > FORMAT_VERSION:
        raise ValueError(f"{path}: solution file format {version}, but this exuhoist reads "
                         f"formats 1..{FORMAT_VERSION}: load it with a newer exuhoist")
    state = lambda e: _static_state(e, version, scenario, backend, info)   # noqa: E731
    if str(d["kind"]) == "static":
        return StaticSolution(scenario, state(br), backend, info,
                              [state(extra[i]) for i in sorted(extra)])
    return Solution(scenario=scenario, t=d["t"], conveyance=d["conveyance"],
                    balance_rope=BalanceRopeHistory(**br), end_twist_rate=d["end_twist_rate"],
                    other_balance_ropes=[BalanceRopeHistory(**extra[i]) for i in sorted(extra)],
                    rbrsd_slip=d["rbrsd_slip"], rbrsd_torque=d["rbrsd_torque"],
                    hoisting_left=d.get("hoisting_left"), hoisting_right=d.get("hoisting_right"),
                    backend=backend, info=info,
                    static=state(st) if st else None,
                    **_load_format_data(d, scenario, path))


def _static_state(entries, version, scenario, backend, info):
    """A BalanceRopeState of stored entries; formats 1-2 stored the section forces read from
    the strain at the nodes: they are replaced by the recovered ones (from q), or dropped."""
    st = BalanceRopeState(**entries)
    if version >= 3:
        return st
    for name in SECTION_FIELDS:
        setattr(st, name, None)
    if st.q is not None and backend in ("numpy", "exudyn"):
        from .sections import state_section_forces
        axial = info.get("axial_strain") if backend == "numpy" else None
        try:
            fields = state_section_forces(st, scenario, backend, axial=axial).fields()
        except ValueError:          # a state the recovery cannot read: no section forces
            return st
        for name, v in fields.items():
            setattr(st, name, v)
    return st


def _load_format_data(d, scenario, path) -> dict:
    """Solution keywords of the format-2 entries (module docstring: format 1 loads without
    them, a newer format is refused)."""
    from ..model.trip import Trip
    version = int(d["format_version"]) if "format_version" in d else 1
    if version > FORMAT_VERSION:
        raise ValueError(f"{path}: solution file format {version}, but this exuhoist reads "
                         f"formats 1..{FORMAT_VERSION}: load it with a newer exuhoist")
    out = {name: d[name] for name in CHANNELS if name in d}
    tr = {k[5:]: d[k] for k in d if k.startswith("trip/")}
    # format 1 had only the scenario's own trapezoid: rebuilding it from the scenario is exact
    out["trip"] = Trip.from_arrays(scenario, tr) if tr else Trip(scenario)
    out["versions"] = {k[9:]: str(d[k]) for k in d if k.startswith("versions/")}
    return out




#: the shapes of a solution file's arrays (module docstring's table): "nt" outputs, "n" nodes
#: of the rope, None any length; a key given twice may have either shape
_DYNAMIC_SHAPES = (("t", ("nt",)), ("conveyance", ("nt", 2)), ("end_twist_rate", ("nt", 2)),
                   ("rbrsd_slip", ("nt", 2)), ("rbrsd_torque", ("nt", 2)),
                   ("hoisting_left", ("nt", None)), ("hoisting_right", ("nt", None)),
                   ("sheave_tension", ("nt", 2)), ("conveyance_tension", ("nt", 2)),
                   ("conveyance_acceleration", ("nt", 2)), ("attachment_force", ("nt", 2, 3)),
                   ("rope_sheave_tension", ("nt", 2, None)),
                   ("rope_conveyance_tension", ("nt", 2, None)),
                   ("info/contact_count", ("nt",)), ("info/contact_overlap", ("nt",)),
                   ("info/contact_force", ("nt",)))
_ROPE_SHAPES = {"dynamic": (("r", ("nt", "n", 3)), ("phi", ("nt", "n")), ("s", ("n",)),
                            ("s", ("nt", "n"))),
                "static": (("r", ("n", 3)), ("phi", ("n",)), ("s", ("n",)), ("q", ("8n",)),
                           ("axial_force", ("n",)), ("twisting_moment", ("n",)))}


def _fits(shape, pattern, sizes) -> bool:
    """Does ``shape`` match ``pattern`` with the sizes of ``sizes`` (names fixed on first use)?"""
    if len(shape) != len(pattern):
        return False
    for dim, want in zip(shape, pattern):
        if want is None:
            continue
        if isinstance(want, str):
            if want == "8n":
                if "n" in sizes and dim != 8 * sizes["n"]:
                    return False
                continue
            if sizes.setdefault(want, dim) != dim:
                return False
        elif dim != want:
            return False
    return True


def _rope_problem(d, prefix, kind, nt):
    """Why the arrays under ``prefix`` (a balance rope's) do not fit one rope of nt outputs."""
    sizes = {} if nt is None else {"nt": nt}
    r = d.get(prefix + "r")
    if r is not None and r.ndim >= 2:
        sizes["n"] = r.shape[-2]
    for name in dict.fromkeys(k for k, _ in _ROPE_SHAPES[kind]):
        key = prefix + name
        if key not in d:
            continue
        pats = [p for k, p in _ROPE_SHAPES[kind] if k == name]
        if not any(_fits(d[key].shape, p, dict(sizes)) for p in pats):
            return (f"{key} has shape {d[key].shape}, expected "
                    + " or ".join(str(tuple(_named(p, sizes))) for p in pats))
    return None


def _named(pattern, sizes):
    return [sizes.get(p, p) if isinstance(p, str) else ("any" if p is None else p)
            for p in pattern]


def shape_problem(d, kind):
    """Why the arrays ``d`` of a solution file of ``kind`` do not fit together (None: they
    do): the output times finite and increasing, every per-output channel one row per output
    time, each balance rope's nodes consistent (r, phi, s; the static state's q 8 per node).
    Only the keys of the module docstring's table are checked (others may follow)."""
    nt = None
    if kind == "dynamic":
        t = d["t"]
        if t.ndim != 1 or t.dtype.kind not in "fiu":
            return f"t has shape {t.shape} ({t.dtype}), expected one time per output"
        if not np.all(np.isfinite(t)):
            return f"t holds {int(np.count_nonzero(~np.isfinite(t)))} times that are not finite"
        if t.size > 1 and not np.all(np.diff(t) > 0):
            return "the output times t do not increase"
        nt = t.size
        sizes = {"nt": nt}
        for key, pattern in _DYNAMIC_SHAPES:
            if key in d and not _fits(d[key].shape, pattern, dict(sizes)):
                return (f"{key} has shape {d[key].shape}, expected "
                        f"{tuple(_named(pattern, sizes))} ({nt} output times)")
    prefixes = ["balance_rope/"] + sorted({k.rsplit("/", 1)[0] + "/" for k in d
                                           if k.startswith("balance_ropes/")})
    for prefix in prefixes:
        why = _rope_problem(d, prefix, kind, nt)
        if why:
            return why
    if kind == "dynamic" and any(k.startswith("static/") for k in d):
        return _rope_problem(d, "static/", "static", None)
    return None
