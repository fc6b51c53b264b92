"""A user's own rope model composed from exuhoist.plugin's public names
(examples/u_loop_between_pins.py): a balance-rope U-loop between two fixed pins, checked
against closed forms."""
import ast
import sys
from pathlib import Path

import numpy as np
import pytest

import exudyn  # noqa: F401  (a required dependency)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
sys.path.insert(0, str(EXAMPLES))
import u_loop_between_pins as ex  # noqa: E402

L, D = 100.0, 2.5


@pytest.fixture(scope="module")
def result():
    return ex.run(length=L, width=D, t_end=0.1)


def test_the_pins_carry_the_ropes_weight(result):
    """Statics of the whole rope: the two reactions sum to its weight rho g L (the static
    Newton residual, 1e-6 N, and after the dynamic steps the dynamic one, 1e-4 N, bound the
    difference); the pins are at one height, so each carries half (symmetry), and their
    horizontal pulls are equal, opposite and outward (a hanging rope pulls its supports
    together); nothing acts out of the plane."""
    W = result["weight"]
    assert W == pytest.approx(6.42 * 9.81 * L)
    for R in (result["static_reactions"], result["reactions"]):
        assert R[:, 1].sum() == pytest.approx(W, rel=1e-6)
        assert R[:, 1] == pytest.approx([W / 2, W / 2], rel=1e-6)
        assert abs(R[0, 0] + R[1, 0]) <= 1e-6 * W
        assert R[0, 0] < 0.0 < R[1, 0]
        assert np.all(np.abs(R[:, 2]) <= 1e-9 * W)


def test_the_static_loop_stays_at_rest(result):
    """Started from its static state at rest, the dynamic steps leave it there (to the
    Newton tolerance): the static and the dynamic solver see the same equilibrium."""
    assert result["t"] == pytest.approx(0.1)
    assert result["drift"] < 1e-6


def test_the_lowest_modes_swing_like_a_folded_hanging_chain(result):
    """The two lowest modes swing the whole loop, one out of its plane (Z), one in it (X), at
    the folded hanging chain's omega = (j_0,1 / 2) sqrt(g / l), l = L / 2 (each branch a chain
    whose tension grows from about zero at the bottom). The chain ignores the loop's width d:
    the bottom half circle changes the pendulum's effective length by a fraction of d, so the
    frequencies lie within d / L (2.5 %) of it."""
    f, chain = result["frequencies"], result["chain_frequency"]
    assert chain == pytest.approx(2.404825557695773 / (4 * np.pi) * np.sqrt(9.81 / 50.0))
    assert np.all(np.abs(f[:2] / chain - 1.0) <= D / L)
    assert np.all(f[2:] > f[1])
    planes = [(result["share_x"][k], result["share_z"][k]) for k in (0, 1)]
    assert all(max(p) > 0.99 for p in planes)                   # each in one plane
    assert {int(np.argmax(p)) for p in planes} == {0, 1}        # one in X, one in Z


def test_the_example_uses_only_public_names():
    """It imports exuhoist, exuhoist.plugin and exuhoist.modes only (no deep module path)."""
    tree = ast.parse((EXAMPLES / "u_loop_between_pins.py").read_text())
    used = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    used |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert {m for m in used if m and m.startswith("exuhoist")} <= {
        "exuhoist", "exuhoist.plugin", "exuhoist.modes"}


def test_the_example_prints_its_checks(capsys):
    ex.main(["--t-end", "0.02"])
    out = capsys.readouterr().out
    assert "weight rho g L" in out and "folded hanging chain" in out
