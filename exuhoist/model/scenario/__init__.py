"""The whole input of a simulation as plain, typed data.

A :class:`Scenario` is a tree of frozen dataclasses holding numbers, strings and tuples only
(no solver objects), so it can be written to TOML, compared, hashed and copied with changes.
Every field carries its unit and where its default comes from (``field_source``); the paper's
values are Table 1 and Table 2 of the paper, the rest are documented choices (MODEL.md s.7).

Bad input raises :class:`ScenarioError`, whose message names the field, the value and what is
allowed; a scenario that exists is valid.

The package: the section classes (sections.py), reading raw values into typed ones
(coercion.py), the rules a scenario obeys (checks.py) with their limits (limits.py) and
wording (messages.py), a balance rope given by its construction (construction.py), and
scenario files (toml_io.py); this module is the :class:`Scenario` and the public names.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path

from ...errors import ScenarioError
from .checks import _validate
from .coercion import _build_section, _coerce, _plain   # _plain: also the cli's
from .construction import ROPE_COEFFICIENTS, derived_sources
from .limits import MAX_BALANCE_ROPE_ELEMENTS, MIN_ELEMENT_LENGTH, UPPER_BOUNDS
from .messages import _message, _unknown
from .sections import (CHOICE, RBRSD, SECTIONS, BalanceRope, Contact, Conveyances, EmergencyStop,
                       Geometry, HoistingRopeOverride, HoistingRopes, MeshSpec, OutputSettings,
                       RopeOverride, Sheave, SolverSettings, TripSpec, _f, get_type_hints,
                       iter_fields)
from .toml_io import _read_scenario_toml, _toml_text, relative_table, resolve_table
from .toml_io import _toml_string as _toml_string   # re-exported: the tests check it

__all__ = [
    "Scenario", "ScenarioError", "HoistingRopes", "HoistingRopeOverride", "Conveyances", "Sheave", "TripSpec", "EmergencyStop",
    "Geometry", "BalanceRope", "RopeOverride", "RBRSD", "Contact", "MeshSpec", "SolverSettings", "OutputSettings",
    "field_source", "iter_fields", "derived_sources", "UPPER_BOUNDS", "MAX_BALANCE_ROPE_ELEMENTS",
    "MIN_ELEMENT_LENGTH",
]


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
        _validate(self)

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
    def from_stored(cls, data: dict, base=None) -> "Scenario":
        """``from_dict`` for a scenario stored with results: when its balance rope's
        construction no longer gives the stored coefficients (the file moved or changed), the
        stored coefficients, which the run used, are kept (construction cleared, a warning).
        ``base``: the folder of the file it was stored in; a trip table named relative to it
        (``to_toml(relative_to=...)``) is made absolute."""
        if base is not None and isinstance(data, dict):
            data = resolve_table(data, base)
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
        data = _read_scenario_toml(path)
        try:
            return cls.from_dict(data)
        except ScenarioError as exc:
            raise ScenarioError(f"{Path(path)}: {exc}") from None

    def to_dict(self) -> dict:
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = ({g.name: _plain(getattr(v, g.name)) for g in fields(v)}
                           if dataclasses.is_dataclass(v) else _plain(v))
        return out

    def to_toml(self, path=None, relative_to=None) -> str:
        """Write (if ``path``) and return the TOML text; ``from_toml`` reads it back exactly.
        ``relative_to``: a folder; a trip table inside it is named relative to it (a run
        folder's stored scenario, read back by ``from_stored(base=...)``)."""
        data = self.to_dict()
        if relative_to is not None:
            data = relative_table(data, relative_to)
        text = _toml_text(data)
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
            from ..trip import trip_duration
            return trip_duration(self.trip)
        return float(self.solver.t_end)


def field_source(path: str) -> str:
    """Where the default of a dotted field comes from."""
    for p, _, f, _ in iter_fields(Scenario()):
        if p == path:
            return f.metadata.get("source", "")
    raise KeyError(path)

