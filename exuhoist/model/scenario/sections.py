"""The typed sections of a scenario: frozen dataclasses of numbers, strings and tuples.

Every field is made by :func:`_f` with its unit, the source of its default (the paper's
Table 1 and Table 2, or a documented choice, MODEL.md s.7) and its allowed range, which
checks.py enforces; :data:`SECTIONS` names the tables of a scenario file.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from functools import lru_cache
from typing import Any, Optional, get_type_hints as _get_type_hints

from .construction import _derive_from_construction


@lru_cache(maxsize=None)
def get_type_hints(cls):
    """typing.get_type_hints of a scenario class, cached (they are evaluated from strings)."""
    return _get_type_hints(cls)


def _f(default, unit: str, source: str, doc: str = "", *, min=None, min_open=None, choices=None):
    """A field with its unit, its source and the allowed range (checked in checks.py)."""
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
    newton_rtol: float = _f(1e-6, "-", CHOICE + ": 1e-8 is below round-off for EA = 1.1e8 over 900 m; "
                            "at 1e-5 the end twist rates move by 4 % of their peak "
                            "(docs/performance.md 'Step size and Newton tolerance')",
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


def iter_fields(scenario):
    """Yield (dotted path, value, dataclass field, section object) for every leaf field of a
    Scenario (a top-level field's section object is the scenario itself)."""
    for f in fields(scenario):
        v = getattr(scenario, f.name)
        if dataclasses.is_dataclass(v):
            for g in fields(v):
                yield f"{f.name}.{g.name}", getattr(v, g.name), g, v
        else:
            yield f.name, v, f, scenario

