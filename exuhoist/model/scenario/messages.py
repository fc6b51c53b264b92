"""How a scenario's problems are worded: a value shortened, an unknown key with its closest
known one, and every problem found as one ScenarioError message."""
from __future__ import annotations

import difflib


def _unknown(key: str, known) -> str:
    """``key`` is not a field: the message, with the closest of ``known`` if one is close."""
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.5)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"{key}: unknown key{hint}"


def _short(value, limit=80) -> str:
    """The repr of ``value``, cut to ``limit`` characters (a message quotes a long array)."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 5] + " ...)"


def _message(problems: list[str]) -> str:
    """The ScenarioError message of one problem or of several (one a line)."""
    if len(problems) == 1:
        return "invalid scenario: " + problems[0]
    return "invalid scenario:\n  - " + "\n  - ".join(problems)
