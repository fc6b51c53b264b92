"""Scenario files: reading one (every reading problem a ScenarioError, the files it names
relative to itself made absolute) and writing a scenario's dict as TOML text."""
from __future__ import annotations

import tomllib
from pathlib import Path

from ...errors import ScenarioError
from ...files import input_file_problem
from .messages import _short
from .sections import SECTIONS

#: largest scenario file read [bytes] (a scenario is a few kB of TOML)
MAX_SCENARIO_BYTES = 10_000_000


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
    why = input_file_problem(path, MAX_SCENARIO_BYTES)
    if why:                                   # a FIFO would block the read, a device not end
        raise ScenarioError(f"scenario file {str(path)!r} {why}")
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


def _read_scenario_toml(path) -> dict:
    """The parsed TOML of a scenario file (:func:`_read_toml`) with the files it names
    relative to itself, a balance-rope construction file and a trip table, made absolute."""
    data = _read_toml(path)
    path = Path(path)
    br = data.get("balance_rope")
    if isinstance(br, dict) and isinstance(br.get("construction"), str):
        br["construction"] = _construction_path(br["construction"], path.parent)
    return resolve_table(data, path.parent)


def resolve_table(data, base) -> dict:
    """``data`` (a parsed scenario) with a trip table named relative to the folder ``base``
    (the scenario file's, or a run folder's for a stored scenario) made absolute."""
    table = data.get("trip", {}).get("table") if isinstance(data.get("trip"), dict) else None
    if isinstance(table, str) and table and not Path(table).is_absolute():
        data["trip"]["table"] = str((Path(base) / table).resolve())   # next to the file
    return data


def relative_table(data, folder) -> dict:
    """``data`` (Scenario.to_dict) with a trip table inside ``folder`` named relative to it,
    so that a scenario stored there (a run folder) finds its table wherever the folder goes."""
    table = data.get("trip", {}).get("table")
    if table:
        try:
            rel = Path(table).resolve().relative_to(Path(folder).resolve())
        except ValueError:
            return data                     # outside the folder: kept absolute
        data["trip"]["table"] = rel.as_posix()
    return data


def _construction_path(c: str, base: Path) -> str:
    """A construction file named relative to a scenario file, made absolute (catalogue names
    and other paths are left as they are)."""
    from ..ropes import _catalogue_tables
    p = Path(c).expanduser()
    target = base / p
    if not c or c in _catalogue_tables() or p.is_absolute() or not target.exists() \
            or target.is_dir():
        return c                     # (a FIFO or device is made absolute: refused by name)
    return str((base / p).resolve())


def _toml_string(v: str) -> str:
    """A TOML basic string of ``v`` (tomli-w's: quote, backslash and the control characters
    escaped, TOML 1.0 "String")."""
    import tomli_w
    return tomli_w.dumps({"x": str(v)})[len("x = "):].rstrip("\n")


def _toml_text(data: dict) -> str:
    """The TOML text of a scenario's ``to_dict`` (written by tomli-w): the top-level fields,
    then one table per section; an optional inline table that is None (the default) is left
    out."""
    import tomli_w
    clean = {k: ({n: x for n, x in v.items() if x is not None} if k in SECTIONS else v)
             for k, v in data.items() if v is not None}
    return ("# exuhoist scenario (units SI; see `exuhoist info` for where defaults come from)\n"
            + tomli_w.dumps(clean))
