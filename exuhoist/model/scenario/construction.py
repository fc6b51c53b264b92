"""A balance rope given by its construction: its coefficients derived by Costello's theory
(exuhoist.model.ropes), and the rule against giving both a construction and coefficients."""
from __future__ import annotations

from dataclasses import fields

from ...errors import ScenarioError

ROPE_COEFFICIENTS = ("Q_a", "Q_b", "Q_c", "Q_d", "EI", "rho")


def _same(a, b) -> bool:
    """Equal to a relative 1e-9: a coefficient written next to its construction agrees."""
    return abs(a - b) <= 1e-9 * max(abs(a), abs(b))


def _both(construction, names, values) -> str:
    """The message of a balance rope given both by its construction and by coefficients."""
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
    from ..ropes import ConstructionError, costello
    try:
        derived = costello(br.construction).coefficients()
    except ConstructionError as exc:
        raise ScenarioError(f"balance_rope.construction = {br.construction!r}: {exc}") from None
    defaults = {f.name: f.default for f in fields(br)}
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

