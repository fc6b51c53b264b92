"""The whole input of a simulation as plain, typed data.

A :class:`Scenario` is a tree of frozen dataclasses holding numbers, strings and tuples only
(no solver objects), so it can be written to TOML, compared, hashed and copied with changes.
Every field carries its unit and where its default comes from (``field_source``); the paper's
values are Table 1 and Table 2 of the paper, the rest are documented choices (MODEL.md s.7).

Bad input raises :class:`ScenarioError`, whose message names the field, the value and what is
allowed; a scenario that exists is valid.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import tomllib
import unicodedata
from dataclasses import dataclass, field, fields
from pathlib import Path
from collections.abc import Mapping
from functools import lru_cache
from typing import Any, Optional, get_type_hints as _get_type_hints
from ..errors import ScenarioError

__all__ = [
    "Scenario", "ScenarioError", "HoistingRopes", "HoistingRopeOverride", "Conveyances", "Sheave", "TripSpec", "EmergencyStop",
    "Geometry", "BalanceRope", "RopeOverride", "RBRSD", "Contact", "MeshSpec", "SolverSettings", "OutputSettings",
    "field_source", "iter_fields", "derived_sources", "UPPER_BOUNDS", "MAX_BALANCE_ROPE_ELEMENTS",
    "MIN_ELEMENT_LENGTH",
]


@lru_cache(maxsize=None)
def get_type_hints(cls):
    """typing.get_type_hints of a scenario class, cached (they are evaluated from strings)."""
    return _get_type_hints(cls)


def _f(default, unit: str, source: str, doc: str = "", *, min=None, min_open=None, choices=None):
    """A field with its unit, its source and the allowed range (checked in validation)."""
    return field(default=default, metadata=dict(unit=unit, source=source, doc=doc, min=min,
                                                min_open=min_open, choices=choices))


PAPER = "paper Table 1"
CHOICE = "choice (not in the paper)"


@dataclass(frozen=True)
class HoistingRopeOverride:
    """One hoisting rope of a set (``[[hoisting_ropes.ropes]]``, one table per rope, with
    ``tension_balancing = false``) where it differs from the others, on both sides of the
    sheave (exuhoist/model/hoisting_rope_set.py): ``length_offset`` [m] added to the rope's
    unstretched hanging length on each side, or ``length_offset_left`` / ``length_offset_right``
    [m] on one side each (a rope installed with more of its length on one side); ``groove_radius_offset`` [m] dR of its sheave
    groove: the groove of radius R + dR moves rope at (R + dR)/R times the sheave speed."""
    length_offset: float = 0.0
    groove_radius_offset: float = 0.0
    length_offset_left: float | None = None
    length_offset_right: float | None = None

    def side_offset(self, side) -> float:
        """The length offset [m] on ``side`` ("left" / "right")."""
        v = getattr(self, f"length_offset_{side}")
        return self.length_offset if v is None else v


HOISTING_ROPE_OVERRIDE_KEYS = ("length_offset", "groove_radius_offset", "length_offset_left",
                               "length_offset_right")
_OPTIONAL_HOISTING_KEYS = ("length_offset_left", "length_offset_right")


@dataclass(frozen=True)
class HoistingRopes:
    """The two equivalent hoisting ropes (MODEL.md s.3)."""
    Q_a_left: float = _f(1.097e8, "N", PAPER + " (Q_a2)", "axial stiffness EA, left rope", min_open=0)
    Q_a_right: float = _f(1.097e8, "N", PAPER + " (Q_a3)", "axial stiffness EA, right rope", min_open=0)
    rho_left: float = _f(6.42, "kg/m", PAPER + " (rho2)", "mass per length, left rope", min_open=0)
    rho_right: float = _f(6.42, "kg/m", PAPER + " (rho3)", "mass per length, right rope", min_open=0)
    zeta_v: float = _f(0.005, "s", CHOICE + ": stiffness-proportional, about 1.2 % of critical "
                       "at the k=2 excitation 4.8 rad/s", "Kelvin-Voigt damping coefficient", min=0)
    n_elements: int = _f(10, "-", "paper s.4 (10 elements, 21 nodes per rope)",
                         "3-node elements per rope", min_open=0)
    count: int = _f(1, "-", "paper s.2 (one equivalent rope per side for the set)",
                    "hoisting ropes per side; Q_a and rho above are the whole set's, each rope "
                    "has Q_a/count and rho/count (exuhoist/model/hoisting_rope_set.py)", min_open=0)
    tension_balancing: bool = _f(True, "-", "paper s.2 (equal tensions: the equivalent rope)",
                                 "true: the ropes share the load equally (one equivalent rope); "
                                 "false: each rope its own rod on the same conveyance, with "
                                 "the per-rope overrides")
    ropes: tuple[HoistingRopeOverride, ...] = _f((), "m, m", CHOICE + ": none (all ropes alike)",
                                                 "per-rope overrides (tension_balancing = "
                                                 "false), one table per rope: {length_offset "
                                                 "[m] (or length_offset_left / _right [m], "
                                                 "one side each), groove_radius_offset [m]}")


@dataclass(frozen=True)
class Conveyances:
    """The two conveyances: rigid masses on rigid guides (MODEL.md s.1)."""
    M_left: float = _f(10000.0, "kg", PAPER + " (M_CL)", "left conveyance mass", min_open=0)
    M_right: float = _f(10000.0, "kg", PAPER + " (M_CR)", "right conveyance mass", min_open=0)


@dataclass(frozen=True)
class Sheave:
    """Traction sheave and its worn-groove excitation e(t) = A0 sin(k s(t) / R) (MODEL.md s.1)."""
    R: float = _f(2.5, "m", PAPER + " (R)", "sheave radius", min_open=0)
    A0: float = _f(0.01, "m", CHOICE + ": the amplitude of the paper's tensioned-rope check (Fig. 4)",
                   "excitation amplitude", min=0)
    k: float = _f(2.0, "-", PAPER + " (k = 2, double-frequency groove wear)",
                  "excitation multiple per sheave turn", min=0)
    mu_lining: float = _f(0.25, "-", CHOICE + ": the design friction coefficient of the usual "
                          "polymer Koepe lining (K25, named after mu = 0.25; Eksploatacja i "
                          "Niezawodnosc 23(2):338-345, 2021, compares linings against it)",
                          "rope-lining friction coefficient (Euler-Eytelwein slip margin)",
                          min_open=0)
    wrap_angle: float = _f(math.pi, "rad", CHOICE + ": 180 degrees, the ropes leave the sheave "
                           "vertically on both sides (tower-mounted Koepe without deflection "
                           "sheave, as MODEL.md s.1)", "angle of wrap of the ropes on the sheave",
                           min_open=0)


@dataclass(frozen=True)
class EmergencyStop:
    """An emergency stop of the trip: from ``time`` [s] on the hoist brakes at the constant
    ``deceleration`` [m/s^2, a magnitude] until it stands still (exuhoist/model/trip.py)."""
    time: float
    deceleration: float


@dataclass(frozen=True)
class TripSpec:
    """Trapezoidal hoisting trip: the left conveyance rises by the travel (MODEL.md s.2)."""
    l_left_0: float = _f(910.0, "m", PAPER + " (l2 at t = 0)", "left hoisting-rope length at t = 0",
                         min_open=0)
    l_right_0: float = _f(10.0, "m", PAPER + " (l3 at t = 0)", "right hoisting-rope length at t = 0",
                          min_open=0)
    travel: float = _f(900.0, "m", "MODEL.md s.2 (910 m -> 10 m)", "rope travel of the trip", min=0)
    v_max: float = _f(6.0, "m/s", PAPER + " (v_max)", "cruise speed", min_open=0)
    a_max: float = _f(0.75, "m/s^2", PAPER + " (a_max)", "acceleration and deceleration", min_open=0)
    l_min: float = _f(1.0, "m", CHOICE, "shortest hoisting rope a trip may leave", min_open=0)
    profile: str = _f("trapezoid", "-", "MODEL.md s.2 (the paper: trapezoidal speed)",
                      "trapezoid | s_curve | table (exuhoist/model/trip.py)",
                      choices=("trapezoid", "s_curve", "table"))
    jerk: float = _f(0.5, "m/s^3", CHOICE + ": a_max reached in 1.5 s", "jerk limit of the "
                     "s-curve profile", min_open=0)
    table: str = _f("", "-", CHOICE + ": none (profile = \"table\" reads it)", "CSV of time "
                    "and speed, or time and position (relative to the scenario file)")
    creep_speed: float = _f(0.0, "m/s", CHOICE + ": no creep (the paper); 0.5 m/s is typical",
                            "speed of the creep phase at each end (0: none)", min=0)
    creep_distance: float = _f(0.0, "m", CHOICE + ": no creep (the paper)",
                               "distance travelled at the creep speed at each end", min=0)
    emergency_stop: Optional[EmergencyStop] = _f(None, "s, m/s^2", CHOICE + ": none (the paper)",
                                                 "{time = ..., deceleration = ...}: brake at the "
                                                 "constant deceleration from that time to rest")


@dataclass(frozen=True)
class Geometry:
    """Positions of the balance-rope attachments at t = 0 (MODEL.md s.1, s.5)."""
    S_c: float = _f(2.5, "m", PAPER + " (S_c)", "horizontal distance between the attachments",
                    min_open=0)
    H: float = _f(899.2, "m", PAPER + " (H)", "height of the right attachment above the left at t = 0")


@dataclass(frozen=True)
class RopeOverride:
    """One rope of a set of balance ropes (``[[balance_rope.ropes]]``, one table per rope in the
    order of their Z offsets, most negative first) where it differs from the others:
    ``length_offset`` [m] added to balance_rope.length; ``lay`` +1 (the coefficients as given)
    or -1 (the opposite lay direction: Q_b and Q_c change sign, MODEL.md s.4); ``mu`` the
    friction coefficient of this rope's two RBRSDs (None: rbrsd.mu)."""
    length_offset: float = 0.0
    lay: int = 1
    mu: Optional[float] = None


ROPE_OVERRIDE_KEYS = ("length_offset", "lay", "mu")
#: largest |length_offset| [m]: a rope of a set is cut to the same length within a few metres
MAX_LENGTH_OFFSET = 50.0


@dataclass(frozen=True)
class BalanceRope:
    """The round balance rope, ANCF16LC (MODEL.md s.4)."""
    length: float = _f(966.4, "m", PAPER + " (l_B)", "rope length", min_open=0)
    Q_a: float = _f(1.097e8, "N", PAPER + " (Q_a1)", "axial stiffness", min_open=0)
    Q_b: float = _f(2.371e5, "N m", PAPER + " (Q_b1)", "axial-torsional coupling (force per twist)")
    Q_c: float = _f(2.301e5, "N m", PAPER + " (Q_c1)", "torsional-axial coupling (torque per strain)")
    Q_d: float = _f(2.751e3, "N m^2", PAPER + " (Q_d1)", "torsional stiffness", min_open=0)
    EI: float = _f(52.12, "N m^2", PAPER + " (EI)", "bending stiffness", min_open=0)
    rho: float = _f(6.42, "kg/m", PAPER + " (rho1)", "mass per length", min_open=0)
    J_m: float = _f(6.42 * 0.04 ** 2 / 16, "kg m", CHOICE + ": rho d^2/16 of a 40 mm solid "
                    "equivalent section (MODEL.md s.4)", "rotary inertia per length, per axis", min=0)
    zeta_B: float = _f(0.005, "s", CHOICE + ": same as the hoisting ropes' zeta_v",
                       "strain-rate damping coefficient (Eq. 13)", min=0)
    construction: str = _f("", "-", CHOICE + ": none (the coefficients above are used)",
                           "rope construction, a catalogue name or a construction file "
                           "(exuhoist.model.ropes): Q_a, Q_b, Q_c, Q_d, EI and rho then come from it")
    count: int = _f(1, "-", "paper s.2 (one equivalent rope for the set)",
                    "number of identical balance ropes side by side, each with its own two "
                    "RBRSDs on the same two conveyances", min_open=0)
    spacing: float = _f(0.6, "m", "paper s.5, Fig. 9 discussion (adjacent round balance ropes "
                        "hang about 0.6 m apart)", "offset along Z between neighbouring "
                        "attachment points, centred on Z = 0 (used when count > 1)", min_open=0)
    ropes: tuple[RopeOverride, ...] = _f((), "m, -, -", CHOICE + ": none (all ropes alike)",
                                         "per-rope overrides, one table per rope: "
                                         "{length_offset [m], lay = +1 | -1, mu}")

    def __post_init__(self):
        if self.construction:
            _derive_from_construction(self)


ROPE_COEFFICIENTS = ("Q_a", "Q_b", "Q_c", "Q_d", "EI", "rho")


def _same(a, b) -> bool:
    return abs(a - b) <= 1e-9 * max(abs(a), abs(b))


def _both(construction, names, values) -> str:
    given = ", ".join(f"balance_rope.{k} = {values[k]!r}" for k in names)
    return (f"balance_rope.construction = {construction!r} and {given}: give the balance rope "
            f"either by its construction or by its coefficients, not both (a construction sets "
            f"{', '.join(ROPE_COEFFICIENTS)})")


def _derive_from_construction(br) -> None:
    """Q_a..rho of a BalanceRope from its construction by Costello's theory (exuhoist.model.ropes).

    "Giving both": a coefficient counts as given when it differs from the paper's default (and
    from the derived value): an error naming both. Scenario.from_dict / from_toml and
    with_updates also refuse a coefficient written next to a construction that disagrees with
    the derived value, even when it equals the paper's default; one that agrees (what to_toml
    writes) is accepted."""
    from .ropes import ConstructionError, costello
    try:
        derived = costello(br.construction).coefficients()
    except ConstructionError as exc:
        raise ScenarioError(f"balance_rope.construction = {br.construction!r}: {exc}") from None
    defaults = {f.name: f.default for f in fields(BalanceRope)}
    values = {k: getattr(br, k) for k in ROPE_COEFFICIENTS}
    both = [k for k in ROPE_COEFFICIENTS
            if values[k] != defaults[k] and not _same(values[k], derived[k])]
    if both:
        raise ScenarioError(_both(br.construction, both, values))
    for k, v in derived.items():
        object.__setattr__(br, k, float(v))


def derived_sources(sc) -> dict:
    """{dotted field: source} of the values a scenario derives rather than takes (the balance
    rope's coefficients from its construction)."""
    c = sc.balance_rope.construction
    if not c:
        return {}
    return {f"balance_rope.{k}": f"Costello's theory from the construction {c!r} "
            f"(exuhoist.model.ropes)" for k in ROPE_COEFFICIENTS}


@dataclass(frozen=True)
class RBRSD:
    """Round-balance-rope suspension device: Coulomb torsional friction (MODEL.md s.5)."""
    mu: float = _f(0.1, "-", "paper s.5 (mu = 0 and mu = 0.1; 0.1 for the trip)",
                   "friction coefficient", min=0)
    T_m: float = _f(40.0, "N m", PAPER + " (T_m)", "torque scale: static limit mu |T_m|", min=0)


@dataclass(frozen=True)
class Contact:
    """Rope-rope contact of the balance rope with itself (exuhoist/model/contact.py; not in the
    paper): frictionless penalty contact of the node chords of rope parts far apart along it."""
    enabled: bool = _f(True, "-", CHOICE + ": the paper case's branches meet at about 117 s",
                       "rope-rope contact on (Exudyn backend and reference)")
    diameter: float = _f(0.04, "m", CHOICE + " (the 40 mm section behind the J_m default)",
                         "rope diameter: centrelines closer than this touch", min_open=0)
    stiffness: float = _f(1.0e6, "N/m", CHOICE + ": 5 mm overlap under 5 kN",
                          "penalty stiffness per contact pair", min_open=0)
    damping: float = _f(5.0e3, "N s/m", CHOICE + ": about twice critical for a 0.2 m loop element",
                        "contact damping (never pulls)", min=0)
    min_arc: float = _f(1.0, "m", CHOICE + ": the loop folds (points 3-8 m apart along the rope "
                        "meet on the paper trip)", "only rope points farther apart than this "
                        "along the rope can touch", min_open=0)
    smoothing: float = _f(0.002, "m", CHOICE + ": below the 5 mm working overlap",
                          "overlap over which the penalty force and its damping rise from "
                          "zero (C1 at first touch; 0: the plain penalty law)", min=0)


TABLE2_LENGTHS = (6.4, 6.4, 6.4, 6.4, 16.0, 6.4, 6.4, 6.4, 905.6)
TABLE2_ELEMENT_LENGTHS = (3.2, 1.6, 0.8, 0.4, 0.2, 0.4, 0.8, 1.6, 3.2)


@dataclass(frozen=True)
class MeshSpec:
    """Multi-segment non-equal-length division of the balance rope (paper Table 2).

    Nine parts I..IX from the left attachment; part V (index 4) is the fine part on the loop.
    ``mode = "explicit"`` uses ``part_lengths`` as given (they must add up to the rope length);
    ``mode = "auto"`` keeps parts II-VIII, centres part V on the loop estimate of the static
    configuration and derives parts I and IX. Each part gets ceil(length / target) elements.
    """
    mode: str = _f("explicit", "-", "paper Table 2", "explicit | auto", choices=("explicit", "auto"))
    part_lengths: tuple[float, ...] = _f(TABLE2_LENGTHS, "m", "paper Table 2", "lengths of parts I..IX")
    element_lengths: tuple[float, ...] = _f(TABLE2_ELEMENT_LENGTHS, "m", "paper Table 2",
                                            "target (largest) element length in parts I..IX")


@dataclass(frozen=True)
class SolverSettings:
    """Time integration and Newton settings (plain data; the backends interpret them)."""
    h: float = _f(0.01, "s", CHOICE + ": resolves 0.38-1.5 Hz rope motion with >60 steps/period",
                  "time step", min_open=0)
    rho_inf: float = _f(0.8, "-", CHOICE, "generalized-alpha spectral radius at infinity", min=0)
    newton_rtol: float = _f(1e-6, "-", CHOICE + ": 1e-8 is below round-off for EA = 1.1e8 over 900 m",
                            "relative Newton tolerance", min_open=0)
    newton_atol: float = _f(1e-6, "-", CHOICE, "absolute Newton tolerance (scaled residual)", min_open=0)
    newton_max_iterations: int = _f(25, "-", CHOICE, "Newton iterations per step", min_open=0)
    static_load_steps: int = _f(20, "-", CHOICE, "load steps of the static continuation", min_open=0)
    t_end: Any = _f("trip", "s", "MODEL.md s.2: the whole trip (158 s)",
                    "end time: a number of seconds, or \"trip\" for the whole trip")


@dataclass(frozen=True)
class OutputSettings:
    """What is stored and drawn."""
    interval: float = _f(0.05, "s", CHOICE + ": 20 samples/s, above twice the 1.5 Hz content",
                         "output interval", min_open=0)
    observation_depth: float = _f(20.0, "m", "paper s.5 (20 m below the left attachment at t = 0)",
                                  "depth of the left observation point", min_open=0)
    configuration_times: tuple[float, ...] = _f((117.0, 120.0), "s", "paper Fig. 9",
                                                "times of the rope-configuration figure")


SECTIONS = {
    "hoisting_ropes": HoistingRopes, "conveyances": Conveyances, "sheave": Sheave,
    "trip": TripSpec, "geometry": Geometry, "balance_rope": BalanceRope, "rbrsd": RBRSD,
    "contact": Contact, "mesh": MeshSpec, "solver": SolverSettings, "output": OutputSettings,
}


@dataclass(frozen=True)
class Scenario:
    """The whole input of a hoist simulation (see the section classes for the fields)."""
    name: str = _f("paper", "-", "label", "scenario name")
    g: float = _f(9.81, "m/s^2", CHOICE + " (standard gravity 9.81)", "gravity", min_open=0)
    hoisting_ropes: HoistingRopes = field(default_factory=HoistingRopes)
    conveyances: Conveyances = field(default_factory=Conveyances)
    sheave: Sheave = field(default_factory=Sheave)
    trip: TripSpec = field(default_factory=TripSpec)
    geometry: Geometry = field(default_factory=Geometry)
    balance_rope: BalanceRope = field(default_factory=BalanceRope)
    rbrsd: RBRSD = field(default_factory=RBRSD)
    contact: Contact = field(default_factory=Contact)
    mesh: MeshSpec = field(default_factory=MeshSpec)
    solver: SolverSettings = field(default_factory=SolverSettings)
    output: OutputSettings = field(default_factory=OutputSettings)

    def __post_init__(self):
        problems = _check_types(self)      # also turns NumPy scalars into Python numbers
        if problems:
            raise ScenarioError(_message(problems))
        for path, value, f, _ in iter_fields(self):
            problems += _check_field(path, value, f)
        if problems:
            raise ScenarioError(_message(problems))
        problems = _check_consistency(self)
        if not problems:
            problems = _check_mesh_size(self)
        if not problems:
            problems = _check_trip_profile(self)
        if not problems:
            problems = _check_rope_set(self)
        if not problems:
            problems = _check_hoisting_rope_set(self)
        if problems:
            raise ScenarioError(_message(problems))

    # -- construction -----------------------------------------------------------------------
    @classmethod
    def paper(cls) -> "Scenario":
        """The paper's hoisting case: Tables 1-2 plus the documented choices (MODEL.md s.7)."""
        return cls()

    @classmethod
    def from_dict(cls, data: dict) -> "Scenario":
        """Build from nested dicts; missing fields take the paper's defaults."""
        if not isinstance(data, Mapping):
            raise ScenarioError(f"a scenario must be a table of sections, got {type(data).__name__}")
        kwargs, problems = {}, []
        hints = get_type_hints(cls)
        top = {f.name: f for f in fields(cls)}
        for key, value in data.items():
            if not isinstance(key, str):
                problems.append(f"{key!r}: a field name must be a string")
            elif key not in top:
                problems.append(_unknown(key, top))
            elif key in SECTIONS:
                if not isinstance(value, Mapping):
                    problems.append(f"{key}: expected a table (section), got {value!r}")
                    continue
                sub, p = _build_section(key, SECTIONS[key], value)
                problems += p
                kwargs[key] = sub
            else:
                kwargs[key] = _coerce(key, value, hints[key], problems)
        if problems:
            raise ScenarioError(_message(problems))
        return cls(**kwargs)

    @classmethod
    def from_stored(cls, data: dict) -> "Scenario":
        """``from_dict`` for a scenario stored with results: when its balance rope's
        construction no longer gives the stored coefficients (the file moved or changed), the
        stored coefficients, which the run used, are kept (construction cleared, a warning)."""
        try:
            return cls.from_dict(data)
        except ScenarioError as exc:
            br = data.get("balance_rope") if isinstance(data, dict) else None
            if not (isinstance(br, dict) and br.get("construction")):
                raise
            import warnings
            warnings.warn(f"{exc}; keeping the stored coefficients", stacklevel=2)
            return cls.from_dict({**data, "balance_rope": {**br, "construction": ""}})

    @classmethod
    def from_toml(cls, path) -> "Scenario":
        """Read a TOML scenario file (sections as tables; missing fields: paper defaults).
        UTF-8, with or without a byte-order mark."""
        data = _read_toml(path)
        path = Path(path)
        br = data.get("balance_rope")
        if isinstance(br, dict) and isinstance(br.get("construction"), str):
            br["construction"] = _construction_path(br["construction"], path.parent)
        table = data.get("trip", {}).get("table") if isinstance(data.get("trip"), dict) else None
        if isinstance(table, str) and table and not Path(table).is_absolute():
            data["trip"]["table"] = str((path.parent / table).resolve())   # next to the file
        try:
            return cls.from_dict(data)
        except ScenarioError as exc:
            raise ScenarioError(f"{path}: {exc}") from None

    def to_dict(self) -> dict:
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = ({g.name: _plain(getattr(v, g.name)) for g in fields(v)}
                           if dataclasses.is_dataclass(v) else _plain(v))
        return out

    def to_toml(self, path=None) -> str:
        """Write (if ``path``) and return the TOML text; ``from_toml`` reads it back exactly."""
        lines = ["# exuhoist scenario (units SI; see `exuhoist info` for where defaults come from)"]
        d = self.to_dict()
        for k, v in d.items():
            if k not in SECTIONS:
                lines.append(f"{k} = {_toml_value(v)}")
        for k, v in d.items():
            if k in SECTIONS:
                lines.append(f"\n[{k}]")
                for name, value in v.items():
                    if value is None:
                        continue                    # an optional table left out (default)
                    lines.append(f"{name} = {_toml_value(value)}")
        text = "\n".join(lines) + "\n"
        if path is not None:
            Path(path).write_text(text)
        return text

    def with_updates(self, updates: dict) -> "Scenario":
        """A modified copy: ``{"balance_rope.EI": 100.0, "rbrsd.mu": 0.0}`` (dotted keys)."""
        if not isinstance(updates, Mapping):
            raise ScenarioError(f"with_updates expects a mapping of dotted field names to values, "
                                f"e.g. {{\"rbrsd.mu\": 0.0}}; got {type(updates).__name__}")
        data = self.to_dict()
        problems = []
        for key, value in updates.items():
            if not isinstance(key, str):
                problems.append(f"{key!r}: a field name must be a string such as \"rbrsd.mu\"")
                continue
            parts = key.split(".")
            if len(parts) == 1:
                if parts[0] in SECTIONS or parts[0] not in data:
                    problems.append(_unknown(key, {k: None for k in data if k not in SECTIONS}
                                             | {f"{s}.{n}": None for s in SECTIONS for n in data[s]}))
                    continue
                data[parts[0]] = value
            elif len(parts) == 2 and parts[0] in SECTIONS:
                if parts[1] not in data[parts[0]]:
                    problems.append(_unknown(key, {f"{parts[0]}.{n}": None for n in data[parts[0]]}))
                    continue
                data[parts[0]][parts[1]] = value
            else:
                problems.append(_unknown(key, {f"{s}.{n}": None for s in SECTIONS for n in data[s]}))
        if problems:
            raise ScenarioError(_message(problems))
        if data["balance_rope"].get("construction"):        # derived, unless given explicitly
            for k in ROPE_COEFFICIENTS:
                if f"balance_rope.{k}" not in updates:
                    data["balance_rope"].pop(k, None)
        return Scenario.from_dict(data)

    # -- derived ----------------------------------------------------------------------------
    @property
    def t_end(self) -> float:
        """End time in seconds (the whole trip when ``solver.t_end = "trip"``)."""
        if self.solver.t_end == "trip":
            from .trip import trip_duration
            return trip_duration(self.trip)
        return float(self.solver.t_end)


# -- helpers ----------------------------------------------------------------------------------
def iter_fields(scenario: Scenario):
    """Yield (dotted path, value, dataclass field, section object) for every leaf field."""
    for f in fields(scenario):
        v = getattr(scenario, f.name)
        if dataclasses.is_dataclass(v):
            for g in fields(v):
                yield f"{f.name}.{g.name}", getattr(v, g.name), g, v
        else:
            yield f.name, v, f, scenario


def field_source(path: str) -> str:
    """Where the default of a dotted field comes from."""
    for p, _, f, _ in iter_fields(Scenario()):
        if p == path:
            return f.metadata.get("source", "")
    raise KeyError(path)


def _construction_path(c: str, base: Path) -> str:
    """A construction file named relative to a scenario file, made absolute (catalogue names
    and other paths are left as they are)."""
    from .ropes import _catalogue_tables
    p = Path(c).expanduser()
    if c in _catalogue_tables() or p.is_absolute() or not (base / p).is_file():
        return c
    return str((base / p).resolve())


def _plain(v):
    if isinstance(v, EmergencyStop):
        return {"time": v.time, "deceleration": v.deceleration}
    if isinstance(v, tuple) and v and isinstance(v[0], RopeOverride):
        return [{k: getattr(o, k) for k in ROPE_OVERRIDE_KEYS if getattr(o, k) is not None}
                for o in v]
    if isinstance(v, tuple) and v and isinstance(v[0], HoistingRopeOverride):
        return [{k: getattr(o, k) for k in HOISTING_ROPE_OVERRIDE_KEYS
                 if getattr(o, k) is not None} for o in v]
    return list(v) if isinstance(v, tuple) else v


_TOML_ESCAPES = {"\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r", '"': '\\"',
                 "\\": "\\\\"}


def _toml_string(v: str) -> str:
    """A TOML basic string: quote, backslash and the control characters U+0000-U+001F and
    U+007F escaped (TOML 1.0 "String"; the short escapes where TOML has one, else \\uXXXX)."""
    out = []
    for ch in v:
        if ch in _TOML_ESCAPES:
            out.append(_TOML_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(float(v))
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {v!r} to TOML")


def _unknown(key: str, known) -> str:
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.5)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"{key}: unknown key{hint}"


def _build_section(name: str, cls, values: dict):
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


def _is_bool(x) -> bool:
    """bool or numpy.bool_ (which is not a numbers.Integral)."""
    return isinstance(x, bool) or (type(x).__module__ == "numpy"
                                   and type(x).__name__ in ("bool_", "bool"))


def _is_real(x) -> bool:
    """A real number: Python int/float or a NumPy scalar (np.float64, np.int64, ...), no bool."""
    return isinstance(x, numbers.Real) and not _is_bool(x)


def _as_float(path, value, problems):
    try:
        return float(value)
    except OverflowError:
        problems.append(f"{path} = {_short(value)}: too large for a floating-point number")
        return value


def _short(value, limit=80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 5] + " ...)"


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


def _check_hoisting_rope_set(sc) -> list[str]:
    """Several hoisting ropes per side: one override table per rope, overrides only without
    tension balancing, every rope long and taut over the trip (hoisting_rope_set.py)."""
    hr = sc.hoisting_ropes
    if hr.ropes and len(hr.ropes) != hr.count:
        return [f"hoisting_ropes.ropes: {len(hr.ropes)} tables but hoisting_ropes.count = "
                f"{hr.count}: give one per rope (or none)"]
    if hr.ropes and hr.tension_balancing:
        return ["hoisting_ropes.ropes: per-rope overrides need hoisting_ropes.tension_balancing "
                "= false (with balancing the ropes share the load equally: one equivalent rope)"]
    if hr.tension_balancing:
        return []
    from .hoisting_rope_set import check_rope_set
    return check_rope_set(sc)


def _check_rope_set(sc) -> list[str]:
    """A set of balance ropes with per-rope overrides: one table per rope, and each rope's own
    single-rope scenario valid (its length reaches the attachments, its mesh fits it)."""
    br = sc.balance_rope
    if not br.ropes:
        return []
    if len(br.ropes) != br.count:
        return [f"balance_rope.ropes: {len(br.ropes)} tables but balance_rope.count = "
                f"{br.count}: give one per rope (or none)"]
    from .rope_set import rope_scenario
    out = []
    for k in range(br.count):
        try:
            rope_scenario(sc, k)
        except ScenarioError as exc:
            why = str(exc).removeprefix("invalid scenario: ")
            out.append(f"balance_rope.ropes[{k}]: rope {k} on its own is not a valid scenario: "
                       f"{why}")
    return out


def _check_trip_profile(sc) -> list[str]:
    """Trip rules that need the planned profile (exuhoist/model/trip.py check_trip)."""
    from .trip import check_trip
    return check_trip(sc.trip)


def _check_types(sc) -> list[str]:
    """Every field of a directly constructed Scenario has its annotated type (the sections are
    the section classes); NumPy scalars and lists are turned into the plain values to_toml
    writes (the frozen dataclasses are updated in place)."""
    problems = []
    for f in fields(sc):
        value = getattr(sc, f.name)
        if f.name in SECTIONS:
            cls = SECTIONS[f.name]
            if not isinstance(value, cls):
                problems.append(f"{f.name} = {_short(value)}: expected a {cls.__name__} section "
                                f"(exuhoist.model.scenario.{cls.__name__}); in a dict or TOML file: "
                                f"a table")
                continue
            hints = get_type_hints(cls)
            for g in fields(value):
                v = getattr(value, g.name)
                n = len(problems)
                c = _coerce(f"{f.name}.{g.name}", v, hints[g.name], problems)
                if len(problems) == n and c is not v:
                    object.__setattr__(value, g.name, c)
        else:
            n = len(problems)
            c = _coerce(f.name, value, get_type_hints(type(sc))[f.name], problems)
            if len(problems) == n and c is not value:
                object.__setattr__(sc, f.name, c)
    return problems


def _read_toml(path) -> dict:
    """The parsed TOML of a scenario file; every reading problem as one ScenarioError."""
    if not isinstance(path, (str, Path)) and not hasattr(path, "__fspath__"):
        raise ScenarioError(f"from_toml expects the path of a TOML file, got {_short(path)}")
    path = Path(path)
    try:
        is_dir, exists = path.is_dir(), path.exists()
    except (OSError, ValueError) as exc:          # e.g. a NUL character in the path
        raise ScenarioError(f"scenario file {str(path)!r}: not a usable path ({exc})") from None
    if is_dir:
        raise ScenarioError(f"scenario {str(path)!r} is a folder, not a TOML file")
    if not exists:
        raise ScenarioError(f"scenario file {str(path)!r} does not exist")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"cannot read the scenario file {str(path)!r}: "
                            f"{exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")            # a byte-order mark is skipped
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not a UTF-8 text file (byte {exc.start}: "
                            f"{raw[exc.start:exc.start + 1]!r}); save it as UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{path}: not a scenario: its arrays or tables nest too deeply "
                            f"(a scenario has one level of tables)") from None


_STEEL_EA = "the axial stiffness of a solid steel bar of 4.8 m^2 (E = 2.1e11 Pa); the paper's ropes: 1.1e8 N"
_STEEL_RHO = "a solid steel bar of 1.3 m^2; the paper's ropes: 6.42 kg/m"
_DAMPING = ("stiffness-proportional damping: zeta = zeta_v omega / 2 is 2.4 times critical at the "
            "paper's 4.8 rad/s excitation with 1 s, and more at every higher mode")
_SHAFT = "ten kilometres; the deepest single-lift shafts are about 3 km"

#: Upper bounds of single fields, inclusive: generous, each physical or a plain resource limit;
#: the reason is part of the message. Cross-field limits are in _check_consistency.
UPPER_BOUNDS = {
    "g": (100.0, "ten times standard gravity"),
    "hoisting_ropes.Q_a_left": (1e12, _STEEL_EA),
    "hoisting_ropes.Q_a_right": (1e12, _STEEL_EA),
    "hoisting_ropes.rho_left": (1e4, _STEEL_RHO),
    "hoisting_ropes.rho_right": (1e4, _STEEL_RHO),
    "hoisting_ropes.zeta_v": (1.0, _DAMPING),
    "hoisting_ropes.count": (12, "real Koepe hoists hang 4-6 ropes per side, the largest "
                             "up to 10"),
    "hoisting_ropes.n_elements": (1000, "1000 elements are 1 mm long on a 1 m rope (the "
                                  "shortest trip.l_min allows); 10 give the first two "
                                  "frequencies to 1e-7 and 1e-5"),
    "conveyances.M_left": (1e6, "1000 t; the heaviest skips carry about 50 t"),
    "conveyances.M_right": (1e6, "1000 t; the heaviest skips carry about 50 t"),
    "sheave.R": (20.0, "a sheave 40 m across; Koepe sheaves are up to about 8 m"),
    "sheave.k": (100.0, "groove wear repeats a few times per turn (the paper: k = 2)"),
    "trip.l_left_0": (1e4, _SHAFT),
    "trip.l_right_0": (1e4, _SHAFT),
    "trip.v_max": (100.0, "hoisting speeds reach about 20 m/s"),
    "geometry.S_c": (100.0, "the attachments hang below the two sides of one sheave (the "
                     "paper: 2.5 m)"),
    "balance_rope.length": (2e4, "twice the longest hoisting rope (trip lengths up to 1e4 m)"),
    "balance_rope.Q_a": (1e12, _STEEL_EA),
    "balance_rope.Q_d": (1e10, "GJ of a solid steel bar 1 m across is 8e9 N m^2"),
    "balance_rope.EI": (1e10, "EI of a solid steel bar 1 m across is 1.0e10 N m^2"),
    "balance_rope.rho": (1e4, _STEEL_RHO),
    "balance_rope.zeta_B": (1.0, _DAMPING),
    "balance_rope.count": (8, "real Koepe hoists hang 2-4 round balance ropes"),
    "balance_rope.spacing": (20.0, "the attachments sit under one conveyance, a few metres "
                             "wide (the paper: 0.6 m)"),
    "rbrsd.mu": (10.0, "Coulomb friction coefficients of metal pairs are below about 1.5"),
    "contact.diameter": (1.0, "a rope a metre thick"),
    "solver.h": (1.0, "the rope motion of interest (0.38-1.5 Hz, the 4.8 rad/s excitation) "
                 "needs steps far below 1 s"),
    "solver.newton_rtol": (0.1, "a relative tolerance above 0.1 accepts an unconverged iterate"),
    "solver.newton_max_iterations": (1000, "a Newton iteration that has not converged in 1000 "
                                     "iterations will not; the step is halved instead"),
    "solver.static_load_steps": (1000, "each load step is a Newton solve of the whole hoist "
                                 "(0.3-1.5 s on the paper mesh): 1000 are up to 25 min"),
    "output.interval": (1000.0, "longer than six whole trips"),
}

#: shortest balance-rope element: the ANCF cable is a slender-beam model, and an element of
#: 1 mm is a fortieth of the paper rope's 40 mm diameter
MIN_ELEMENT_LENGTH = 1e-3
#: most balance-rope elements (memory: about 0.1-0.2 MB each in a run, resources.py)
MAX_BALANCE_ROPE_ELEMENTS = 100_000
#: largest difference of the attachments' depths below their conveyances' rope ends [m]
ATTACHMENT_OFFSET = 30.0


def _check_name(value) -> list[str]:
    """The scenario name is a one-line label (printed in messages, figure titles, run folders):
    no control characters, line or paragraph separators or unpaired surrogates; 200 characters
    at most."""
    bad = [ch for ch in value if unicodedata.category(ch) in ("Cc", "Cs", "Zl", "Zp")]
    if bad:
        return [f"name = {_short(value)}: contains the control character {bad[0]!r} "
                f"(U+{ord(bad[0]):04X}); a name is a one-line label"]
    if len(value) > 200:
        return [f"name: {len(value)} characters; a name is a label of at most 200"]
    return []


def _check_field(path, value, f) -> list[str]:
    md = f.metadata
    if not md:
        return []
    if path == "name":
        return _check_name(value)
    out = []
    if path == "solver.t_end":
        if value == "trip":
            return []
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 \
                or not math.isfinite(value):
            return [f"{path} = {value!r}: expected a positive number of seconds or \"trip\""]
        return []
    vals = value if isinstance(value, tuple) else (value,)
    for v in vals:
        if isinstance(v, float) and not math.isfinite(v):
            out.append(f"{path} = {value!r}: must be finite")
            return out
    if md.get("choices") and value not in md["choices"]:
        out.append(f"{path} = {value!r}: allowed values are {', '.join(map(repr, md['choices']))}")
    for v in vals:
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            continue
        if md.get("min_open") is not None and not v > md["min_open"]:
            out.append(f"{path} = {value!r}: must be positive ({md['doc'] or path}, in {md['unit']})")
            break
        if md.get("min") is not None and not v >= md["min"]:
            out.append(f"{path} = {value!r}: must not be negative ({md['doc'] or path}, in {md['unit']})")
            break
        if path in UPPER_BOUNDS and not v <= UPPER_BOUNDS[path][0]:
            top, why = UPPER_BOUNDS[path]
            unit = "" if md["unit"] == "-" else " " + md["unit"]
            out.append(f"{path} = {_short(value)}: at most {top:g}{unit} ({why})")
            break
    return out


def _check_consistency(sc: Scenario) -> list[str]:
    """Cross-field rules: trip vs rope lengths, rope reaching the attachments, the mesh."""
    out = _check_physics(sc)
    tr, geo, br, mesh = sc.trip, sc.geometry, sc.balance_rope, sc.mesh
    if tr.travel > tr.l_left_0 - tr.l_min + 1e-9:
        out.append(f"trip.travel = {tr.travel!r}: longer than the left rope allows (l_left_0 - l_min "
                   f"= {tr.l_left_0 - tr.l_min:g} m): the conveyance would hit the sheave")
    n_per = sc.output.interval / sc.solver.h
    if abs(n_per - round(n_per)) > 1e-9 * max(1.0, n_per) or round(n_per) < 1:
        out.append(f"output.interval = {sc.output.interval!r}: not a whole number of time steps "
                   f"(solver.h = {sc.solver.h!r} s); outputs lie on steps")
    if sc.solver.rho_inf > 1.0:
        out.append(f"solver.rho_inf = {sc.solver.rho_inf!r}: must be in [0, 1]")
    # the attachments are furthest apart at the end of the trip or at its start
    d0 = math.hypot(geo.S_c, geo.H)
    d1 = math.hypot(geo.S_c, geo.H - 2.0 * tr.travel)
    need = max(d0, d1)
    if br.length <= need:
        out.append(f"balance_rope.length = {br.length!r}: too short to reach both attachments "
                   f"(they are up to {need:g} m apart over the trip)")
    if br.count > 1 and not br.spacing > sc.contact.diameter:
        out.append(f"balance_rope.spacing = {br.spacing!r}: at most contact.diameter = "
                   f"{sc.contact.diameter:g} m, so {br.count} ropes (balance_rope.count) would "
                   f"overlap at their attachments; the spacing must exceed the rope diameter")
    if sc.output.observation_depth >= (br.length - geo.H) / 2.0 and br.length > need:
        out.append(f"output.observation_depth = {sc.output.observation_depth!r}: below the loop "
                   f"(the loop hangs about {(br.length - geo.H) / 2:g} m below the left attachment)")
    if len(mesh.part_lengths) != 9 or len(mesh.element_lengths) != 9:
        out.append(f"mesh.part_lengths / mesh.element_lengths: need 9 values each (parts I..IX), got "
                   f"{len(mesh.part_lengths)} and {len(mesh.element_lengths)}")
        return out
    if any(x <= 0 for x in mesh.element_lengths):
        out.append(f"mesh.element_lengths = {list(mesh.element_lengths)}: must all be positive")
    if mesh.mode == "explicit":
        if any(x <= 0 for x in mesh.part_lengths):
            out.append(f"mesh.part_lengths = {list(mesh.part_lengths)}: must all be positive")
        total = sum(mesh.part_lengths)
        if abs(total - br.length) > 1e-9 * br.length:
            out.append(f"mesh.part_lengths add up to {total:.10g} m, but balance_rope.length = "
                       f"{br.length!r} m: make them agree (or use mesh.mode = \"auto\")")
        elif br.length > need:
            s_loop = (br.length - geo.H) / 2.0
            a = sum(mesh.part_lengths[:4])
            b = a + mesh.part_lengths[4]
            if not a <= s_loop <= b:
                out.append(f"mesh.part_lengths: the fine part V spans s = {a:g}..{b:g} m but the loop's "
                           f"lowest point is near s = {s_loop:g} m: move it (or use mesh.mode = \"auto\")")
    else:
        if any(x <= 0 for x in mesh.part_lengths[1:8]):
            out.append(f"mesh.part_lengths = {list(mesh.part_lengths)}: parts II-VIII must be positive")
        elif br.length > need:
            s_loop = (br.length - geo.H) / 2.0
            first = s_loop - mesh.part_lengths[4] / 2 - sum(mesh.part_lengths[1:4])
            last = br.length - first - sum(mesh.part_lengths[1:8])
            if first <= 0 or last <= 0:
                out.append(f"mesh (auto): parts II-VIII ({sum(mesh.part_lengths[1:8]):g} m) do not fit "
                           f"around the loop at s = {s_loop:g} m on a {br.length:g} m rope: shorten them")
    return out


def _check_physics(sc: Scenario) -> list[str]:
    """Cross-field physical limits: a positive definite section stiffness, a rope that can be
    pulled but not pushed, a moving rope slower than its waves, a consistent geometry."""
    out = []
    br, tr, geo, hr, sh = sc.balance_rope, sc.trip, sc.geometry, sc.hoisting_ropes, sc.sheave
    # MODEL.md s.4: W = 1/2 [Q_a eps^2 + (Q_b + Q_c) eps tau + Q_d tau^2] (+ EI kappa^2); the
    # (eps, tau) block [[Q_a, c], [c, Q_d]] with c = (Q_b + Q_c)/2 is positive definite iff
    # Q_a > 0, Q_d > 0 (field checks) and c^2 < Q_a Q_d. (Q_b Q_c < Q_a Q_d, the determinant
    # of the unsymmetrised matrix, is weaker: c^2 >= Q_b Q_c.)
    if br.Q_b * br.Q_c < 0:
        out.append(f"balance_rope.Q_b = {br.Q_b!r}, balance_rope.Q_c = {br.Q_c!r}: the two "
                   f"couplings must have the same sign (an elastic section's coupling is "
                   f"reciprocal, Q_b ~ Q_c; both negative describe the opposite lay direction)")
    c = 0.5 * (br.Q_b + br.Q_c)
    if not c * c < br.Q_a * br.Q_d:
        out.append(f"balance_rope.Q_b, Q_c = {br.Q_b!r}, {br.Q_c!r}: ((Q_b + Q_c)/2)^2 = {c * c:.4g} "
                   f"must be below Q_a Q_d = {br.Q_a * br.Q_d:.4g} N^2 m^2, else the section "
                   f"stiffness [[Q_a, (Q_b+Q_c)/2], [(Q_b+Q_c)/2, Q_d]] is not positive definite "
                   f"(some stretch-twist combination would release energy)")
    if br.J_m > br.rho * 1.0:
        out.append(f"balance_rope.J_m = {br.J_m!r}: at most rho x 1 m^2 = {br.rho:g} kg m (the "
                   f"section's radius of gyration would exceed 1 m; a 40 mm rope: rho d^2/16)")
    if sh.A0 > 0.1 * sh.R:
        out.append(f"sheave.A0 = {sh.A0!r}: at most a tenth of the sheave radius ({0.1 * sh.R:g} m): "
                   f"the excitation is a small run-out of the worn groove")
    if not tr.a_max < sc.g:
        out.append(f"trip.a_max = {tr.a_max!r}: must be below g = {sc.g:g} m/s^2, or the ropes "
                   f"would have to push the decelerating conveyance (a rope only pulls)")
    for side, Qa, rho in (("left", hr.Q_a_left, hr.rho_left), ("right", hr.Q_a_right, hr.rho_right)):
        c_wave = math.sqrt(Qa / rho)
        if not tr.v_max < c_wave:
            out.append(f"trip.v_max = {tr.v_max!r}: must be below the {side} hoisting rope's "
                       f"longitudinal wave speed sqrt(Q_a/rho) = {c_wave:.4g} m/s (the moving-rope "
                       f"equations of MODEL.md s.3 change type at that speed)")
    # MODEL.md s.1: the attachments hang below the conveyances, which hang l_left_0 and
    # l_right_0 below the sheave: H = l_left_0 - l_right_0 + (difference of the attachments'
    # depths below the rope ends), which a conveyance's height bounds
    dH = geo.H - (tr.l_left_0 - tr.l_right_0)
    if abs(dH) > ATTACHMENT_OFFSET:
        out.append(f"geometry.H = {geo.H!r}: the hoisting ropes (trip.l_left_0 = {tr.l_left_0:g} m, "
                   f"trip.l_right_0 = {tr.l_right_0:g} m) put the right attachment "
                   f"{tr.l_left_0 - tr.l_right_0:g} m above the left one; H may differ from that "
                   f"by at most {ATTACHMENT_OFFSET:g} m (the attachments' depths below the two "
                   f"conveyances; the paper: 0.8 m)")
    neg = [t for t in sc.output.configuration_times if t < 0]
    if neg:
        out.append(f"output.configuration_times = {list(sc.output.configuration_times)}: times "
                   f"before the start of the trip (t < 0)")
    return out


def _check_mesh_size(sc: Scenario) -> list[str]:
    """Element lengths the slender-beam element can represent, and a mesh that fits in memory
    (counted before anything is allocated)."""
    short = [x for x in sc.mesh.element_lengths if x < MIN_ELEMENT_LENGTH]
    if short:
        return [f"mesh.element_lengths = {list(sc.mesh.element_lengths)}: each at least "
                f"{MIN_ELEMENT_LENGTH:g} m (the ANCF cable is a slender-beam element; 1 mm is a "
                f"fortieth of the paper rope's diameter)"]
    from .mesh import part_element_counts
    n = sum(part_element_counts(sc)) * sc.balance_rope.count
    if n > MAX_BALANCE_ROPE_ELEMENTS:
        ropes = (f" ({sc.balance_rope.count} ropes, balance_rope.count)"
                 if sc.balance_rope.count > 1 else "")
        return [f"mesh.element_lengths = {list(sc.mesh.element_lengths)}: {n} balance-rope{ropes} "
                f"elements, at most {MAX_BALANCE_ROPE_ELEMENTS} (about 0.1-0.2 MB of memory each "
                f"in a run; the uniform 0.2 m mesh of the paper rope has 4832)"]
    return []


def _message(problems: list[str]) -> str:
    if len(problems) == 1:
        return "invalid scenario: " + problems[0]
    return "invalid scenario:\n  - " + "\n  - ".join(problems)
