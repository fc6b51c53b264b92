"""Bad input, as a new user would give it: every value is either refused with a ScenarioError
that names a field, or gives a scenario that is physically sound and survives its own TOML
file; the CLI answers every bad file, argument and folder with one line and a non-zero exit.

The property tests (hypothesis) draw updates of one to three fields at a time: values near the
paper's (both signs, twelve decades), NumPy scalars, and garbage (None, nan, inf, strings with
control characters, lists, tables, huge integers). The independent checks of an accepted
scenario are the definitions, not the validator's code: Sylvester's criterion in exact rational
arithmetic for the section stiffness, the mesh actually built, the TOML text parsed back by
tomllib.
"""
from __future__ import annotations

import json
import math
import tomllib
import unicodedata
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from exuhoist import Scenario, ScenarioError
from exuhoist.cli import main
from exuhoist.model.scenario import (MAX_BALANCE_ROPE_ELEMENTS, MIN_ELEMENT_LENGTH, UPPER_BOUNDS,
                               EmergencyStop, RopeOverride, iter_fields)
from exuhoist.results.solution import BalanceRopeHistory, Solution, SolutionFileError, load

PAPER = Scenario.paper()
DEFAULTS = {path: value for path, value, _, _ in iter_fields(PAPER)}
PATHS = sorted(DEFAULTS)
HYPO = settings(max_examples=250, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow])
HYPO_SMALL = settings(HYPO, max_examples=100)

# ------------------------------------------------------------------------------ strategies
CONTROL = st.sampled_from(["\n", "\r", "\t", "\x00", "\x1b", "\x7f", "\u2028", "\x0c"])
GARBAGE = st.one_of(
    st.none(), st.booleans(), st.just(float("nan")), st.just(float("inf")),
    st.just(-float("inf")), st.integers(min_value=-2 ** 80, max_value=2 ** 80),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.lists(st.one_of(st.none(), st.text(max_size=2), st.floats()), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
    st.builds(lambda a, c, b: a + c + b, st.text(max_size=5), CONTROL, st.text(max_size=5)))


def near(default):
    """Values around a default: scaled by 1e-6..1e6, either sign, zero; NumPy scalars too."""
    if isinstance(default, bool):
        return st.booleans() | st.booleans().map(np.bool_)
    if isinstance(default, int):
        ints = st.integers(min_value=-3, max_value=4 * default + 3)
        return ints | ints.map(np.int64) | st.integers(min_value=0, max_value=10 ** 7)
    if isinstance(default, float):
        scaled = st.tuples(st.floats(-6, 6), st.sampled_from([1.0, -1.0])).map(
            lambda p: p[1] * (default or 1.0) * 10.0 ** p[0])
        return scaled | scaled.map(np.float64) | st.just(0.0) | st.just(default)
    if isinstance(default, tuple):
        scale = st.floats(-3, 1).map(lambda e: tuple(x * 10.0 ** e for x in default))
        return scale | st.lists(st.floats(-1e3, 1e3), max_size=10) | \
            scale.map(np.array)
    if isinstance(default, str):
        return st.text(max_size=20) | st.sampled_from(["trip", "auto", "explicit", "x"])
    return GARBAGE


#: a per-rope override table of balance_rope.ropes: known and unknown keys, sound and bad values
ROPE_TABLE = st.dictionaries(
    st.sampled_from(["length_offset", "lay", "mu", "lay_direction"]),
    st.one_of(st.sampled_from([1, -1, 0, 2]), st.floats(-100, 100), st.none(), st.booleans(),
              st.text(max_size=2), st.just(float("nan"))), max_size=3)


def value_for(path):
    d = DEFAULTS[path]
    if path == "balance_rope.ropes":
        return st.lists(ROPE_TABLE | st.floats(), max_size=4) | GARBAGE
    if path == "solver.t_end":
        return st.sampled_from(["trip", "forever"]) | st.floats(-10, 1e4) | GARBAGE
    return near(d) | GARBAGE


@st.composite
def updates(draw):
    keys = draw(st.lists(st.sampled_from(PATHS), min_size=1, max_size=3, unique=True))
    return {k: draw(value_for(k)) for k in keys}


def _plain(v):
    if isinstance(v, tuple) and v and isinstance(v[0], RopeOverride):   # balance_rope.ropes
        return all(isinstance(o, RopeOverride) and type(o.length_offset) is float
                   and math.isfinite(o.length_offset) and type(o.lay) is int and o.lay in (1, -1)
                   and (o.mu is None or (type(o.mu) is float and 0 <= o.mu <= 10))
                   for o in v)
    if v is None or isinstance(v, EmergencyStop):  # the optional inline table
        return v is None or (type(v.time) is float and type(v.deceleration) is float and
                             math.isfinite(v.time) and v.time >= 0 and
                             math.isfinite(v.deceleration) and v.deceleration > 0)
    return type(v) in (int, float, str, bool) or (
        type(v) is tuple and all(type(x) is float for x in v))


def assert_sound(sc: Scenario):
    """An accepted scenario: plain finite values within the documented bounds, a positive
    definite section stiffness, a buildable mesh within the limits, and a TOML file that reads
    back to the same scenario."""
    from exuhoist.model.mesh import balance_rope_mesh
    for path, v, _, _ in iter_fields(sc):
        assert _plain(v), (path, v, type(v))
        for x in (v if isinstance(v, tuple) else (v,)):
            if isinstance(x, float):
                assert math.isfinite(x), path
        if path in UPPER_BOUNDS:
            assert v <= UPPER_BOUNDS[path][0], path
    br = sc.balance_rope
    # Sylvester: [[Q_a, c], [c, Q_d]], c = (Q_b + Q_c)/2, positive definite, exactly
    c = (Fraction(br.Q_b) + Fraction(br.Q_c)) / 2
    assert Fraction(br.Q_a) > 0 and Fraction(br.Q_a) * Fraction(br.Q_d) - c * c > 0
    assert br.Q_b * br.Q_c >= 0
    assert sc.trip.a_max < sc.g
    for Qa, rho in ((sc.hoisting_ropes.Q_a_left, sc.hoisting_ropes.rho_left),
                    (sc.hoisting_ropes.Q_a_right, sc.hoisting_ropes.rho_right)):
        assert sc.trip.v_max < math.sqrt(Qa / rho)
    assert min(sc.mesh.element_lengths) >= MIN_ELEMENT_LENGTH
    assert balance_rope_mesh(sc).n_elements <= MAX_BALANCE_ROPE_ELEMENTS
    assert not any(unicodedata.category(ch) in ("Cc", "Cf", "Cs", "Zl", "Zp") for ch in sc.name)
    assert all(t >= 0 for t in sc.output.configuration_times)
    ropes = sc.balance_rope.ropes
    assert len(ropes) in (0, sc.balance_rope.count)
    if sc.balance_rope.count > 1:
        assert sc.balance_rope.spacing > sc.contact.diameter
    from exuhoist.model.rope_set import rope_scenario
    for k in range(len(ropes)):
        one = rope_scenario(sc, k)                  # each rope on its own is a sound scenario
        assert one.balance_rope.count == 1 and balance_rope_mesh(one).n_elements >= 1
    text = sc.to_toml()
    assert Scenario.from_dict(tomllib.loads(text)) == sc


@HYPO
@given(updates())
def test_with_updates_refuses_or_gives_a_sound_scenario(upd):
    try:
        sc = PAPER.with_updates(upd)
    except ScenarioError as exc:
        msg = str(exc)
        assert msg and any(p in msg for p in PATHS), msg
        return
    assert_sound(sc)


@HYPO_SMALL
@given(st.integers(1, 4).flatmap(lambda n: st.tuples(
    st.just(n), st.lists(ROPE_TABLE, min_size=n, max_size=n) | st.lists(ROPE_TABLE, max_size=5),
    st.sampled_from([0.03, 0.6, 5.0]))))
def test_rope_sets_are_refused_or_sound(drawn):
    """balance_rope.count with a per-rope table for each rope (or a wrong number of them)."""
    n, ropes, spacing = drawn
    try:
        sc = PAPER.with_updates({"balance_rope.count": n, "balance_rope.ropes": ropes,
                                 "balance_rope.spacing": spacing})
    except ScenarioError as exc:
        assert "balance_rope." in str(exc), str(exc)
        return
    assert_sound(sc)
    assert len(sc.balance_rope.ropes) == len(ropes)


TOML_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-10 ** 20, 10 ** 20), st.floats(),
              st.text(max_size=8)),
    lambda kids: st.lists(kids, max_size=3) | st.dictionaries(st.text(max_size=6), kids,
                                                              max_size=3), max_leaves=10)


@HYPO_SMALL
@given(st.dictionaries(st.sampled_from(["name", "g", "rbrsd", "mesh", "solver", "balance_rope",
                                        "x", "trip.v_max"]), TOML_VALUES, max_size=4))
def test_from_dict_refuses_or_gives_a_sound_scenario(data):
    try:
        sc = Scenario.from_dict(data)
    except ScenarioError:
        return
    assert_sound(sc)


@HYPO_SMALL
@given(st.text(max_size=40) | st.builds(lambda a, c, b: a + c + b, st.text(max_size=5),
                                        st.sampled_from(["\u202e", "\u200b", "\ufeff", "\u2066",
                                                         "\u00ad"]), st.text(max_size=5)))
def test_any_name_is_refused_or_round_trips_through_toml(name):
    """The TOML writer escapes every character TOML requires (quote, backslash, U+0000-U+001F,
    U+007F); a name with a control or format character is refused (a name is a one-line label;
    a right-to-left override U+202E would reverse the line it is printed on)."""
    try:
        sc = PAPER.with_updates({"name": name})
    except ScenarioError as exc:
        assert "name" in str(exc)
        assert any(unicodedata.category(ch) in ("Cc", "Cf", "Cs", "Zl", "Zp") for ch in name) \
            or len(name) > 200
        return
    assert Scenario.from_dict(tomllib.loads(sc.to_toml())).name == name


def test_toml_string_escapes():
    from exuhoist.model.scenario import _toml_string
    for s in ['q"uote', "back\\slash", "\x00\x01\x1f\x7f", "tab\tnl\ncr\r", "é \U0001F600"]:
        assert tomllib.loads(f"x = {_toml_string(s)}")["x"] == s


# ------------------------------------------------------------------------------ API
def test_api_misuse_raises_scenario_error():
    for bad in (None, [("rbrsd.mu", 0.0)], "rbrsd.mu=0", 3):
        with pytest.raises(ScenarioError, match="mapping"):
            PAPER.with_updates(bad)
    with pytest.raises(ScenarioError, match="field name must be a string"):
        PAPER.with_updates({1: 2})
    for bad in (None, 3, ["a.toml"]):
        with pytest.raises(ScenarioError, match="path of a TOML file"):
            Scenario.from_toml(bad)
    with pytest.raises(ScenarioError, match="g = 'x': expected a number"):
        Scenario(g="x")
    from exuhoist.model.scenario import BalanceRope
    with pytest.raises(ScenarioError, match="balance_rope.EI"):
        Scenario(balance_rope=BalanceRope(EI=None))
    with pytest.raises(ScenarioError, match="BalanceRope section"):
        Scenario(balance_rope={"EI": 3.0})


def test_numpy_scalars_are_accepted_as_plain_numbers():
    sc = PAPER.with_updates({"balance_rope.EI": np.float64(60.0),
                             "hoisting_ropes.n_elements": np.int64(12),
                             "contact.enabled": np.bool_(False), "solver.t_end": np.float32(2.5),
                             "mesh.element_lengths": np.array(PAPER.mesh.element_lengths)})
    assert type(sc.balance_rope.EI) is float and type(sc.hoisting_ropes.n_elements) is int
    assert sc.contact.enabled is False and sc.solver.t_end == 2.5
    assert Scenario(g=np.float64(9.0)).g == 9.0 and type(Scenario(g=np.float64(9.0)).g) is float
    assert Scenario.from_dict(tomllib.loads(sc.to_toml())) == sc


@pytest.mark.parametrize("updates, words", [
    ({"balance_rope.Q_b": -2.0e5}, ["Q_b", "same sign"]),
    ({"balance_rope.Q_b": 5.6e5, "balance_rope.Q_c": 5.6e5}, ["positive definite", "Q_a Q_d"]),
    # Q_b Q_c < Q_a Q_d, yet ((Q_b + Q_c)/2)^2 > Q_a Q_d: not positive definite
    ({"balance_rope.Q_b": 1.0e6, "balance_rope.Q_c": 1.5e5}, ["positive definite"]),
    ({"solver.static_load_steps": 10 ** 9}, ["static_load_steps", "at most 1000"]),
    ({"solver.newton_max_iterations": 10 ** 9}, ["newton_max_iterations", "at most 1000"]),
    ({"hoisting_ropes.n_elements": 9_200_000_000_000_000_000}, ["n_elements", "at most 1000"]),
    ({"balance_rope.Q_a": 1e308}, ["balance_rope.Q_a", "steel"]),
    ({"sheave.A0": 1000.0}, ["sheave.A0", "tenth of the sheave radius"]),
    ({"mesh.element_lengths": [1e-300] * 9}, ["mesh.element_lengths", "0.001 m"]),
    ({"mesh.element_lengths": [0.005] * 9}, ["balance-rope elements", "at most 100000"]),
    ({"output.configuration_times": [-5.0, 117.0]}, ["configuration_times", "t < 0"]),
    ({"trip.l_right_0": 500.0}, ["geometry.H", "trip.l_right_0 = 500", "at most 30 m"]),
    ({"output.interval": 0.015}, ["output.interval", "whole number of time steps"]),
    ({"trip.a_max": 10.0}, ["trip.a_max", "below g"]),
    ({"hoisting_ropes.Q_a_left": 1.0}, ["v_max", "wave speed"]),
    ({"balance_rope.J_m": 100.0}, ["J_m", "radius of gyration"]),
    ({"name": "two\nlines"}, ["name", "control character"]),
    ({"name": "paper\u202egnp.exe"}, ["name", "format character U+202E",
                                       "RIGHT-TO-LEFT OVERRIDE"]),
    ({"balance_rope.EI": 10 ** 400}, ["balance_rope.EI", "too large"]),
])
def test_unphysical_values_are_refused_with_the_reason(updates, words):
    with pytest.raises(ScenarioError) as exc:
        PAPER.with_updates(updates)
    for w in words:
        assert w in str(exc.value), (w, str(exc.value))


def test_coupling_condition_is_the_symmetrised_one():
    """The energy uses (Q_b + Q_c)/2 (MODEL.md s.4): the limit is ((Q_b+Q_c)/2)^2 < Q_a Q_d,
    just below accepted, just above refused."""
    br = PAPER.balance_rope
    c_max = math.sqrt(br.Q_a * br.Q_d)
    PAPER.with_updates({"balance_rope.Q_b": 0.999 * c_max, "balance_rope.Q_c": 0.999 * c_max})
    with pytest.raises(ScenarioError, match="positive definite"):
        PAPER.with_updates({"balance_rope.Q_b": 1.001 * c_max, "balance_rope.Q_c": 1.001 * c_max})
    # both negative: the opposite lay direction, accepted
    PAPER.with_updates({"balance_rope.Q_b": -br.Q_b, "balance_rope.Q_c": -br.Q_c})


def test_memory_is_estimated_before_allocating(tmp_path, capsys, monkeypatch):
    """A mesh and an output count that cannot fit: refused with the estimate, before the folder
    is made and before any static solve."""
    import exuhoist.api
    from exuhoist.run.resources import ResourceError, check_run, run_memory
    from exuhoist.run.trip_run import Backend
    sc = PAPER.with_updates({"mesh.element_lengths": [0.01] * 9, "solver.t_end": 5000.0,
                             "output.interval": 0.01})
    assert run_memory(sc) > 1e12
    with pytest.raises(ResourceError, match="GB of memory"):
        check_run(sc)
    monkeypatch.setattr(Backend, "_run", _never)
    with pytest.raises(ResourceError):
        exuhoist.api.simulate(sc, backend="exudyn", out_dir=tmp_path / "x")
    p = tmp_path / "big.toml"
    sc.to_toml(p)
    assert main(["run", str(p), "--out", str(tmp_path / "out")]) == 2
    assert "memory" in capsys.readouterr().err and not (tmp_path / "out").exists()
    # the paper case fits easily: 421 elements, 3161 outputs
    assert run_memory(PAPER) < 1e9


# ------------------------------------------------------------------------------ CLI: files
def _one_line_error(capsys, *words):
    err = capsys.readouterr().err
    lines = [ln for ln in err.strip().splitlines()   # the start notes of run and resume
             if "static equilibrium, then" not in ln and "resuming the run" not in ln]
    assert "Traceback" not in err and len(lines) == 1, err
    err = lines[0]
    for w in words:
        assert w in err, (w, err)
    return err


def test_scenario_files_that_cannot_be_read(tmp_path, capsys, monkeypatch):
    latin = tmp_path / "latin1.toml"
    latin.write_bytes("[rbrsd]\nmu = 0.0 # réglé\n".encode("latin-1"))
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    secret = tmp_path / "secret.toml"
    secret.write_text("[rbrsd]\nmu = 0.0\n")
    import os
    if os.geteuid() != 0:
        secret.chmod(0)
    else:                                    # root reads everything: the OS error, simulated
        orig = Path.read_bytes

        def read_bytes(self):
            if self.name == "secret.toml":
                raise PermissionError(13, "Permission denied", str(self))
            return orig(self)
        monkeypatch.setattr(Path, "read_bytes", read_bytes)
    cases = [(latin, "not a UTF-8 text file"), (deep, "nest too deeply"),
             (secret, "Permission denied"), (tmp_path, "is a folder"),
             (tmp_path / "missing.toml", "does not exist")]
    for path, words in cases:
        for cmd in ("info", "static", "run"):
            assert main([cmd, str(path), "--out", str(tmp_path / "o")] if cmd != "info"
                        else [cmd, str(path)]) == 2, (cmd, path)
            _one_line_error(capsys, words)
    assert not (tmp_path / "o").exists()


def test_a_byte_order_mark_is_accepted(tmp_path):
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf[rbrsd]\nmu = 0.0\n")
    assert Scenario.from_toml(p) == PAPER.with_updates({"rbrsd.mu": 0.0})


def test_info_on_unbuildable_meshes_is_one_line(tmp_path, capsys):
    p = tmp_path / "tiny.toml"
    p.write_text("[mesh]\nelement_lengths = [1e-300, 1e-300, 1e-300, 1e-300, 1e-300, 1e-300, "
                 "1e-300, 1e-300, 1e-300]\n")
    assert main(["info", str(p)]) == 2
    _one_line_error(capsys, "mesh.element_lengths")


@pytest.mark.parametrize("t_end", ["-1", "0", "nan", "inf", "0.001"])
def test_bad_end_times_refused_before_any_work(tmp_path, capsys, monkeypatch, t_end):
    from exuhoist.run.trip_run import Backend
    monkeypatch.setattr(Backend, "_run", _never)
    out = tmp_path / "out"
    assert main(["run", f"--t-end={t_end}", "--out", str(out)]) == 2
    _one_line_error(capsys, "t_end")
    assert not out.exists()


@pytest.mark.parametrize("extra, word", [(["--backend", "exudyn"], "--backend"),
                                         (["--out", "x"], "--out"), (["--force"], "--force"),
                                         (["--output-interval", "0.1"], "--output-interval")])
def test_resume_refuses_settings_it_would_ignore(tmp_path, capsys, extra, word):
    assert main(["run", "--resume", str(tmp_path), *extra]) == 2
    _one_line_error(capsys, word, "leave out")


def _fake_solution(sc, backend="exudyn", nt=5, nn=4):
    t = np.arange(nt) * 0.05
    z = np.zeros((nt, 2))
    return Solution(sc, t, z, BalanceRopeHistory(np.linspace(0, sc.balance_rope.length, nn),
                                                 np.zeros((nt, nn, 3)), np.zeros((nt, nn))),
                    z, z, z, hoisting_left=np.zeros((nt, 21)), hoisting_right=np.zeros((nt, 21)),
                    backend=backend, info={"partial": True})


def test_damaged_checkpoints_are_one_line(tmp_path, capsys):
    """--resume on a checkpoint that is empty, truncated or lacks its metadata: one line, exit 2
    (read before any static solve)."""
    import exudyn  # noqa: F401  (a required dependency)
    _fake_solution(PAPER).save(tmp_path / "solution.partial.npz")
    good = tmp_path / "good.npz"
    np.savez_compressed(good, meta_json=np.array(json.dumps({"t_end": 1.0})), t=np.array(0.2),
                        k_out=np.array(4), q=np.zeros(100))
    data = good.read_bytes()
    for content, words in ((b"", "empty file"), (data[: len(data) // 2], "truncated"),
                           (None, "missing")):
        ck = tmp_path / "checkpoint.npz"
        if content is None:
            np.savez(ck, t=np.array(0.2), k_out=np.array(4))
        else:
            ck.write_bytes(content)
        assert main(["run", "--resume", str(tmp_path)]) == 2
        _one_line_error(capsys, "checkpoint.npz is damaged", words)


def test_resume_says_why_a_folder_cannot_be_resumed(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["run", "--resume", str(empty)]) == 2
    _one_line_error(capsys, "no run was made here", "before its first checkpoint")
    numpy_run = tmp_path / "numpy"
    numpy_run.mkdir()
    _fake_solution(PAPER, backend="numpy").save(numpy_run / "solution.partial.npz")
    assert main(["run", "--resume", str(numpy_run)]) == 2
    _one_line_error(capsys, "numpy backend", "no checkpoint.npz")


def test_truncated_solution_files_and_render_on_garbage(tmp_path, capsys):
    good = tmp_path / "solution.npz"
    _fake_solution(PAPER).save(good)
    data = good.read_bytes()
    files = {"truncated.npz": data[: len(data) // 2], "empty.npz": b"",
             "garbage.npz": bytes(range(256)) * 4, "text.npz": b"hello\n"}
    np.save(tmp_path / "array.npy", np.zeros(3))
    for name, content in files.items():
        (tmp_path / name).write_bytes(content)
    for name in [*files, "array.npy"]:
        with pytest.raises(SolutionFileError, match=name):
            load(tmp_path / name)
        assert main(["render", str(tmp_path / name)]) == 2
        _one_line_error(capsys, name)


# ------------------------------------------------------------------------------ CLI: folders
def test_out_that_is_a_file_or_under_one(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    for out, words in ((f, "is a file, not a folder"), (f / "sub", "is a file, so no folder")):
        for cmd in ("run", "static"):
            assert main([cmd, "--out", str(out)]) == 2
            _one_line_error(capsys, words)


def _never(*args, **kwargs):
    raise AssertionError("the computation started")


def _small_run_file(tmp_path, **updates):
    """The reference tests' small hoist as a scenario file: a real run of 0.2 s takes seconds
    on the numpy backend."""
    from cases import SMALL
    p = tmp_path / "small.toml"
    sc = PAPER.with_updates({**SMALL, **updates})
    sc.to_toml(p)
    return p, sc


def _spy_writes(monkeypatch, written):
    """Record the names of the files written atomically."""
    import exuhoist.files
    orig = exuhoist.files.atomic_write

    def spy(path, write):
        written.append(Path(path).name)
        orig(path, write)

    monkeypatch.setattr(exuhoist.files, "atomic_write", spy)


def test_each_file_written_once(tmp_path, monkeypatch):
    """A finished run writes each of its result files once, atomically: the partial solution
    and the checkpoint at the first output (so that a kill keeps the run's start), the
    solution, the summary and the last checkpoint at the end; and it leaves no temporary file
    or lock behind."""
    written = []
    _spy_writes(monkeypatch, written)
    p, _ = _small_run_file(tmp_path)
    assert main(["run", str(p), "--backend", "numpy", "--t-end", "0.2",
                 "--out", str(tmp_path / "run")]) == 0
    assert written[:2] == ["solution.partial.npz", "checkpoint.npz"]
    rest = written[2:]
    assert {"solution.npz", "summary.json", "checkpoint.npz"} <= set(rest)
    assert len(rest) == len(set(rest)) and "solution.partial.npz" not in rest, written
    assert not list((tmp_path / "run").glob("*.tmp")) and \
        not (tmp_path / "run" / "run.lock").exists()


def test_another_scenarios_folder_refused_unless_force(tmp_path, monkeypatch, capsys):
    """A folder holding another scenario's results is refused; --force removes them first, so
    render can never serve the other scenario's solution."""
    from exuhoist.render import resolve_solution_path
    out = tmp_path / "run"
    p, sc = _small_run_file(tmp_path)
    other = PAPER.with_updates({"name": "other", "rbrsd.mu": 0.0})
    out.mkdir()
    _fake_solution(other).save(out / "solution.npz")
    (out / "fig5.png").write_bytes(b"old figure")
    run = ["run", str(p), "--backend", "numpy", "--t-end", "0.1", "--out", str(out)]
    assert main(run) == 2
    _one_line_error(capsys, "another scenario", "'other'", "--force")
    assert load(out / "solution.npz").scenario == other          # untouched
    assert (out / "fig5.png").read_bytes() == b"old figure"
    assert main(run + ["--force"]) == 0
    assert "removed the other scenario's solution.npz, fig5.png" in capsys.readouterr().err
    assert load(resolve_solution_path(out)).scenario == sc
    assert (out / "fig5.png").read_bytes() != b"old figure"       # this run's own figure
    # the same scenario again: no --force needed
    assert main(run) == 0


def test_render_refuses_a_folder_with_two_scenarios(tmp_path, capsys):
    _fake_solution(PAPER).save(tmp_path / "solution.npz")
    _fake_solution(PAPER.with_updates({"rbrsd.mu": 0.0})).save(tmp_path / "solution.partial.npz")
    assert main(["render", str(tmp_path)]) == 2
    _one_line_error(capsys, "different scenarios")


def test_not_enough_disk_is_refused(tmp_path):
    from exuhoist.run.runfolder import RunFolderError, prepare
    with pytest.raises(RunFolderError, match="MB free"):
        prepare(tmp_path / "x", need_bytes=10 ** 18)


def test_static_solve_failure_is_one_line(tmp_path, monkeypatch, capsys):
    import exuhoist.api
    from exuhoist.reference.static import StaticSolveError

    def fail(*a, **k):
        raise StaticSolveError("gravity 0.4 (of 1): no convergence in 50 iterations (residual "
                               "3e-2 of the load); try more solver.static_load_steps")

    monkeypatch.setattr(exuhoist.api, "simulate", fail)
    assert main(["run", "--t-end", "0.2", "--out", str(tmp_path / "o")]) == 4
    _one_line_error(capsys, "static equilibrium was not found", "gravity 0.4",
                    "solver.static_load_steps")


# ------------------------------------------------------------------------------ second round
def test_a_save_period_below_the_step_is_refused_at_once(tmp_path, capsys, monkeypatch):
    """``--checkpoint-every 1e-300`` (which hung: the next save was counted up by additions
    that add nothing) and 0.005 s on a 0.01 s step: one line, exit 2, before any work; the API
    the same; 0 (every output) stays allowed."""
    import exuhoist.api
    from exuhoist.run.trip_run import Backend
    monkeypatch.setattr(Backend, "_run", _never)
    for every in ("1e-300", "0.005"):
        assert main(["run", "--t-end", "0.3", "--checkpoint-every", every,
                     "--out", str(tmp_path / "o")]) == 2
        _one_line_error(capsys, "--checkpoint-every", "below the time step h = 0.01 s")
    assert not (tmp_path / "o").exists()
    with pytest.raises(ValueError, match="save_every = 1e-08 s: below the time step"):
        exuhoist.api.simulate(PAPER, 0.3, save_every=1e-8, out_dir=tmp_path / "p")


def test_a_fifo_as_the_scenario_or_the_table_is_refused(tmp_path, capsys):
    """A named pipe as the scenario file (info, static, run) or as the trip table: one line,
    exit 2, never a blocked read (the commands run in a thread with a deadline)."""
    import os
    import threading
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    tab = tmp_path / "table.toml"
    tab.write_text(f'[trip]\nprofile = "table"\ntable = "{tmp_path / "pipe.csv"}"\n')
    os.mkfifo(tmp_path / "pipe.csv")
    for argv in (["info", str(fifo)], ["static", str(fifo), "--out", str(tmp_path / "o")],
                 ["run", str(fifo), "--out", str(tmp_path / "o")], ["info", str(tab)],
                 ["run", str(tab), "--t-end", "0.1", "--out", str(tmp_path / "o")]):
        rc = []
        th = threading.Thread(target=lambda: rc.append(main(argv)), daemon=True)
        th.start()
        th.join(30)
        assert not th.is_alive(), f"{argv} blocked"
        assert rc == [2], argv
        _one_line_error(capsys, "FIFO")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("text, argv_set, words", [
    ("[solver]\nh = 5e-324\n", [], ["solver.h = 5e-324", "unphysically small"]),
    ("", ["--set", "solver.h=5e-324"], ["solver.h = 5e-324", "unphysically small"]),
    ("[solver]\nh = 1e-300\n", [], ["solver.h", "unphysically small"]),
    ("[trip]\nv_max = 5e-324\n", [], ["the trip takes inf s", "trip.v_max"]),
    ("[balance_rope]\nEI = 1e-300\n", [], ["balance_rope.EI", "unphysically small"]),
    ('name = "ab\\u202Ecd"\n', [], ["format character U+202E", "RIGHT-TO-LEFT OVERRIDE"]),
])
def test_values_that_failed_late_are_refused_by_info_and_run(tmp_path, capsys, monkeypatch,
                                                             text, argv_set, words):
    """A step of 5e-324 s (an OverflowError at round(interval / h)), 1e-300 s (3e299 steps,
    failing after the static solve), a speed of 5e-324 m/s (phases of nan and inf in info), a
    bending stiffness of 1e-300 N m^2, a right-to-left override in the name: one line, exit 2,
    from info and from run before any work; the name's character is quoted escaped, so the
    line is not reversed."""
    from exuhoist.run.trip_run import Backend
    monkeypatch.setattr(Backend, "_run", _never)
    p = tmp_path / "s.toml"
    p.write_text(text)
    if not argv_set:
        assert main(["info", str(p)]) == 2
        err = _one_line_error(capsys, *words)
        assert "\u202e" not in err
    assert main(["run", str(p), "--out", str(tmp_path / "o"), *argv_set]) == 2
    _one_line_error(capsys, *words)
    assert not (tmp_path / "o").exists()


def test_a_table_beyond_the_ropes_is_refused_by_info_and_run(tmp_path, capsys, monkeypatch):
    """0.5 m/s for 1e9 s: info printed "left rope 910 -> -4.99999e+08 m" and run failed after the
    static solve with "rope length must be positive"; now both refuse it in one line naming
    trip.table and the travel. A latin-1 table's message names trip.table."""
    from exuhoist.run.trip_run import Backend
    monkeypatch.setattr(Backend, "_run", _never)
    far = tmp_path / "far.csv"
    far.write_text("time [s],speed [m/s]\n0,0\n1,0.5\n1e9,0.5\n1.0000001e9,0\n")
    latin = tmp_path / "latin.csv"
    latin.write_bytes("time [s],speed [m/s]\n0,0\n1,1 # réglé\n2,0\n".encode("latin-1"))
    for table, words in ((far, ["trip.table", "far.csv", "travels up to 5e+08 m"]),
                         (latin, ["trip.table", "latin.csv", "not a UTF-8 text file"])):
        p = tmp_path / "s.toml"
        p.write_text(f'[trip]\nprofile = "table"\ntable = "{table}"\n')
        assert main(["info", str(p)]) == 2
        _one_line_error(capsys, *words)
        for t_end in ([], ["--t-end", "1"]):
            assert main(["run", str(p), "--out", str(tmp_path / "o"), *t_end]) == 2
            _one_line_error(capsys, *words)
    assert not (tmp_path / "o").exists()


def test_notes_for_an_output_interval_longer_than_the_run_and_a_late_stop(tmp_path, capsys):
    """output.interval = 1000 s on a 0.2 s run stores its start and end only, and says so; an
    emergency stop after the trip's end does nothing, and info and run say so (one note line
    each, the run goes on)."""
    from exuhoist.errors import ScenarioNote
    with pytest.warns(ScenarioNote):
        p, _ = _small_run_file(tmp_path, **{"output.interval": 1000.0,
                                             "trip.emergency_stop": {"time": 900.0,
                                                                     "deceleration": 1.0}})
    assert main(["info", str(p)]) == 0
    out = capsys.readouterr()
    assert "note: trip.emergency_stop.time = 900 s is at or after the end" in out.err
    assert main(["run", str(p), "--backend", "numpy", "--t-end", "0.2",
                 "--out", str(tmp_path / "run")]) == 0
    err = capsys.readouterr().err
    assert "note: output interval 1000 s is longer than the run (t_end = 0.2 s)" in err, err
    assert err.count("note: trip.emergency_stop") == 1
    with pytest.warns(ScenarioNote):                     # its stored scenario says so too
        assert load(tmp_path / "run" / "solution.npz").t.size == 2


def _bomb(good, target, key="t.npy", shape=(2 ** 31,)):
    """``good`` (an .npz) with the member ``key`` replaced by a header claiming ``shape`` over
    a few bytes of data."""
    import io
    import zipfile
    with zipfile.ZipFile(good) as zf:
        parts = {i.filename: zf.read(i) for i in zf.infolist()}
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False,
                                               "shape": shape})
    parts[key] = buf.getvalue() + bytes(40)
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, raw in parts.items():
            zf.writestr(name, raw)


def test_export_compare_render_refuse_damaged_solutions(tmp_path, capsys):
    """A solution whose t header claims 2^31 values (a 16 GiB allocation: MemoryError), one
    with arrays of different lengths (IndexError in compare, a pandas message in export,
    render exited 0) and one with NaN times (export wrote an empty time column): export,
    compare and render answer each with one line naming the file, exit 2."""
    good = tmp_path / "good" / "solution.npz"
    good.parent.mkdir()
    _fake_solution(PAPER).save(good)
    from exuhoist.results.format import read_npz
    d = read_npz(good)
    cases = {}
    for name, change in (("bomb", None), ("lengths", ("conveyance", np.zeros((3, 2)))),
                         ("nan_t", ("t", np.array([0.0, np.nan, 0.1, 0.15, 0.2])))):
        folder = tmp_path / name
        folder.mkdir()
        if change is None:
            _bomb(good, folder / "solution.npz")
        else:
            e = dict(d)
            e[change[0]] = change[1]
            np.savez_compressed(folder / "solution.npz", **e)
        cases[name] = folder
    for name, folder in cases.items():
        for argv in (["export", str(folder)], ["export", str(folder), "--format", "csv"],
                     ["compare", str(folder), str(good.parent)],
                     ["compare", str(good.parent), str(folder)],
                     ["render", str(folder), "--out", str(tmp_path / "frames")]):
            assert main(argv) == 2, (name, argv)
            _one_line_error(capsys, str(folder / "solution.npz"), "damaged")
    assert not (tmp_path / "frames").exists()


def test_ENOSPC_and_EACCES_name_the_file(tmp_path, capsys, monkeypatch):
    """A full disk while the partial solution is written, and a folder whose files cannot be
    made: the messages name the file (they named none)."""
    import errno
    import os
    import exuhoist.files
    from exuhoist.files import atomic_write
    def full(f):
        raise OSError(errno.ENOSPC, "No space left on device")
    with pytest.raises(OSError) as err:
        atomic_write(tmp_path / "solution.partial.npz", full)
    assert err.value.errno == errno.ENOSPC and err.value.filename == str(tmp_path / "solution.partial.npz")
    assert not list(tmp_path.iterdir())                  # no temporary file left
    orig = os.open

    def refused(path, flags, *args):
        if str(path).endswith(".tmp"):
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return orig(path, flags, *args)
    monkeypatch.setattr(exuhoist.files.os, "open", refused)
    p, _ = _small_run_file(tmp_path)
    assert main(["run", str(p), "--backend", "numpy", "--t-end", "0.2",
                 "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    last = err.strip().splitlines()[-1]                  # after the progress line, its own
    assert last.startswith("exuhoist: cannot run: Permission denied: "), err
    assert last.endswith(str(tmp_path / "run" / "solution.partial.npz")), err


def test_the_disk_estimate_covers_what_a_run_writes(tmp_path, capsys):
    """The space asked for before a run (resources.disk_bytes: solutions, checkpoints,
    figures) is at least what the run folder holds at its end (the former estimate, twice the
    outputs, asked for 380 kB where a run wrote 1.8 MB); every figure the run writes is one of
    runfolder.RESULT_NAMES, so --force removes it."""
    from exuhoist.results.plots import FIGURES, SECTION_FIGURES, SET_FIGURES
    from exuhoist.run.resources import disk_bytes, output_bytes
    from exuhoist.run.runfolder import RESULT_NAMES
    p, sc = _small_run_file(tmp_path)
    out = tmp_path / "run"
    assert main(["run", str(p), "--backend", "numpy", "--t-end", "0.5", "--out", str(out)]) == 0
    capsys.readouterr()
    written = {f.name: f.stat().st_size for f in out.iterdir()}
    assert sum(written.values()) <= disk_bytes(sc, 0.5, sc.output.interval), written
    assert sum(written.values()) > 2 * output_bytes(sc, 0.5, sc.output.interval)
    assert {f"{n}.png" for n in FIGURES + SET_FIGURES + SECTION_FIGURES} <= set(RESULT_NAMES)
    assert set(written) <= set(RESULT_NAMES), set(written) - set(RESULT_NAMES)
