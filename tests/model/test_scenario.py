"""Scenario: the paper parameter set, TOML round trip, updates, and every bad-input class."""
import math

import pytest

from exuhoist import Scenario, ScenarioError
from exuhoist.model.scenario import field_source, iter_fields


def test_paper_values_table1():
    sc = Scenario.paper()
    br = sc.balance_rope
    assert (br.Q_a, br.Q_b, br.Q_c, br.Q_d, br.EI, br.rho) == (1.097e8, 2.371e5, 2.301e5, 2.751e3, 52.12, 6.42)
    assert br.length == 966.4 and sc.geometry.H == 899.2 and sc.geometry.S_c == 2.5
    assert sc.hoisting_ropes.Q_a_left == sc.hoisting_ropes.Q_a_right == 1.097e8
    assert sc.conveyances.M_left == sc.conveyances.M_right == 10000.0
    assert (sc.sheave.R, sc.sheave.k) == (2.5, 2.0)
    assert (sc.trip.l_left_0, sc.trip.l_right_0, sc.trip.v_max, sc.trip.a_max) == (910, 10, 6, 0.75)
    assert (sc.rbrsd.mu, sc.rbrsd.T_m) == (0.1, 40.0)
    # J_m: the documented 40 mm solid equivalent section
    assert math.isclose(br.J_m, br.rho * 0.04 ** 2 / 16)


def test_every_default_has_a_source():
    for path, _, f, _ in iter_fields(Scenario.paper()):
        assert f.metadata.get("source"), path
        assert field_source(path)


def test_toml_round_trip_exact(tmp_path):
    sc = Scenario.paper().with_updates({"balance_rope.EI": 100.0 / 3.0, "rbrsd.mu": 0.0,
                                         "solver.t_end": 12.5, "name": "x"})
    p = tmp_path / "s.toml"
    sc.to_toml(p)
    back = Scenario.from_toml(p)
    assert back == sc
    assert back.to_toml() == sc.to_toml()


def test_example_file_is_the_paper_case():
    from pathlib import Path
    assert Scenario.from_toml(Path(__file__).parents[2] / "examples" / "paper_case.toml") == Scenario.paper()


def test_with_updates_returns_modified_copy():
    sc = Scenario.paper()
    new = sc.with_updates({"balance_rope.EI": 100.0, "rbrsd.mu": 0.0})
    assert new.balance_rope.EI == 100.0 and new.rbrsd.mu == 0.0
    assert sc.balance_rope.EI == 52.12  # original untouched
    assert new.balance_rope.Q_a == sc.balance_rope.Q_a


def test_partial_toml_takes_defaults(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("[rbrsd]\nmu = 0\n")
    sc = Scenario.from_toml(p)
    assert sc.rbrsd.mu == 0.0 and isinstance(sc.rbrsd.mu, float)
    assert sc.balance_rope == Scenario.paper().balance_rope


@pytest.mark.parametrize("updates, words", [
    ({"balance_rope.EJ": 1.0}, ["balance_rope.EJ", "did you mean 'balance_rope.EI'"]),
    ({"rbrsd.muu": 1.0}, ["rbrsd.muu", "rbrsd.mu"]),
    ({"balance_rop.EI": 1.0}, ["balance_rop.EI", "balance_rope.EI"]),
    ({"balance_rope.EI": "stiff"}, ["balance_rope.EI", "'stiff'", "number"]),
    ({"hoisting_ropes.n_elements": 10.5}, ["hoisting_ropes.n_elements", "integer"]),
    ({"hoisting_ropes.n_elements": True}, ["hoisting_ropes.n_elements", "integer"]),
    ({"balance_rope.length": -3.0}, ["balance_rope.length", "-3.0", "positive"]),
    ({"geometry.S_c": 0.0}, ["geometry.S_c", "positive"]),
    ({"conveyances.M_left": 0}, ["conveyances.M_left", "positive"]),
    ({"balance_rope.Q_d": -1.0}, ["balance_rope.Q_d", "positive"]),
    ({"hoisting_ropes.Q_a_left": 0.0}, ["hoisting_ropes.Q_a_left", "positive"]),
    ({"rbrsd.mu": -0.1}, ["rbrsd.mu", "-0.1", "negative"]),
    ({"balance_rope.zeta_B": -1e-3}, ["balance_rope.zeta_B", "negative"]),
    ({"hoisting_ropes.zeta_v": -1e-3}, ["hoisting_ropes.zeta_v", "negative"]),
    ({"rbrsd.T_m": -40.0}, ["rbrsd.T_m", "negative"]),
    ({"balance_rope.EI": float("nan")}, ["balance_rope.EI", "finite"]),
    ({"trip.travel": 909.5}, ["trip.travel", "909.5", "longer than the left rope allows"]),
    ({"balance_rope.length": 900.0, "mesh.mode": "auto"}, ["balance_rope.length", "too short"]),
    ({"mesh.part_lengths": [6.4] * 8 + [900.0]}, ["mesh.part_lengths", "add up to", "966.4"]),
    ({"mesh.part_lengths": [6.4, 6.4]}, ["mesh.part_lengths", "9 values"]),
    ({"mesh.mode": "uniform"}, ["mesh.mode", "'uniform'", "'explicit'"]),
    ({"geometry.H": 880.0}, ["mesh.part_lengths", "fine part V", "loop"]),
    ({"solver.t_end": -1.0}, ["solver.t_end", "positive"]),
    ({"solver.t_end": "forever"}, ["solver.t_end", "trip"]),
    ({"solver.rho_inf": 1.5}, ["solver.rho_inf", "[0, 1]"]),
])
def test_bad_input_names_the_field(updates, words):
    with pytest.raises(ScenarioError) as exc:
        Scenario.paper().with_updates(updates)
    msg = str(exc.value)
    for w in words:
        assert w in msg, (w, msg)


def test_several_problems_reported_together():
    with pytest.raises(ScenarioError) as exc:
        Scenario.paper().with_updates({"rbrsd.mu": -1.0, "balance_rope.EI": -2.0})
    assert "rbrsd.mu" in str(exc.value) and "balance_rope.EI" in str(exc.value)


def test_bad_toml_file(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[rbrsd]\nmu = \n")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        Scenario.from_toml(p)
    p.write_text("[rbrsd]\nmue = 0.1\n")
    with pytest.raises(ScenarioError, match="did you mean 'rbrsd.mu'"):
        Scenario.from_toml(p)
    with pytest.raises(ScenarioError, match="does not exist"):
        Scenario.from_toml(tmp_path / "missing.toml")


def test_auto_mesh_moves_with_the_loop():
    sc = Scenario.paper().with_updates({"geometry.H": 880.0, "mesh.mode": "auto"})
    from exuhoist import balance_rope_mesh
    m = balance_rope_mesh(sc)
    s_loop = (966.4 - 880.0) / 2
    a, b = sum(m.part_lengths[:4]), sum(m.part_lengths[:5])
    assert math.isclose((a + b) / 2, s_loop)


def test_every_example_scenario_loads():
    """Every examples/*.toml is a valid scenario (the checks of Scenario run on it); the sweep
    files (sweep_*.toml) are valid sweeps, every case of them a valid scenario."""
    from pathlib import Path
    from exuhoist.model.mesh import balance_rope_mesh
    from exuhoist.studies.sweeps import expand_cases, read_sweep
    files = sorted((Path(__file__).parents[2] / "examples").glob("*.toml"))
    assert len(files) >= 2
    for f in files:
        if f.name.startswith("sweep_"):
            cases = expand_cases(read_sweep(f))
            assert cases and all(c.scenario is not None for c in cases), f
            continue
        assert balance_rope_mesh(Scenario.from_toml(f)).n_elements > 0
