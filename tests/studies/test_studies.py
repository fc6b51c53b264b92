"""Parameter studies on Dask (exuhoist/studies/sweeps.py, ``exuhoist sweep``, ``exuhoist run --set``).

The truths: a case of a sweep is the run ``exuhoist.simulate`` makes of the same scenario
(same outputs, bit for bit, on the same machine); a case continued from its checkpoint
agrees with the uninterrupted run to the resume's measured accuracy (tests/plugin/test_resume.py:
on the moving mesh a resumed run repeats the uninterrupted one to about 3e-10, checked at 1e-8
of each channel's range); an invalid case carries the scenario's own
message. One LocalCluster of 2 workers serves the module. The hoist is a 90 m shaft (66
balance-rope elements, Exudyn backend): its static solve and a 0.3 s window cost a few
seconds, where the paper hoist's static solve alone costs 10-30 s.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import distributed  # noqa: F401  (a required dependency)
import pandas  # noqa: F401  (a required dependency)
import exudyn  # noqa: F401  (a required dependency)

import exuhoist  # noqa: E402
from exuhoist.model.scenario import Scenario, ScenarioError  # noqa: E402
from exuhoist.results.solution import load  # noqa: E402
from cases import short_shaft  # noqa: E402  (the 90 m shaft)
from exuhoist.studies.sweeps import (METRICS, _axes, case_id, expand_cases, make_spec,  # noqa: E402
                                     parse_set, plot_maps, read_sweep)

ROOT = Path(__file__).resolve().parents[2]

GRID = {"sheave.A0": [0.01, 0.02], "rbrsd.mu": [0.0, 0.1]}
T_END = 0.3


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def study(client, tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    df = exuhoist.sweep(short_shaft(), grid=GRID, t_end=T_END, out_dir=out, client=client,
                        progress=False, maps=False)
    return df, out


def test_every_json_of_a_sweep_is_strict(study):
    """sweep.json, each case's case.json and summary.json: strict JSON (a NaN of a short case
    written as null), the case summary with its units map."""
    df, out = study

    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")
    files = sorted(out.rglob("*.json"))
    assert len(files) >= 1 + 2 * 4
    for p in files:
        json.loads(p.read_text(), parse_constant=refuse)
    summ = json.loads((out / "cases" / df["case"][0] / "summary.json").read_text())
    assert summ["units"]["resonance_time_left"] == "s"


def test_grid_sweep_gives_one_ok_row_per_case(study):
    df, out = study
    # each case named by its content: the hash of its scenario, end time and backend
    ids = [case_id(Scenario.from_toml(out / "cases" / c / "scenario.toml"), T_END, "exudyn")
           for c in df["case"]]
    assert list(df["case"]) == ids and len(set(ids)) == 4
    assert list(df.columns[:5]) == ["case", "sheave.A0", "rbrsd.mu", "status", "wall_s"]
    assert list(df.columns[5:-1]) == list(METRICS) and df.columns[-1] == "message"
    assert (df["status"] == "ok").all(), df["message"].tolist()
    # the Cartesian product, in order (grid keys in file order, the last one fastest)
    assert df[["sheave.A0", "rbrsd.mu"]].values.tolist() == [[0.01, 0.0], [0.01, 0.1],
                                                              [0.02, 0.0], [0.02, 0.1]]
    m = df[list(METRICS)].to_numpy(float)
    assert np.allclose(m[:, 0], T_END)                              # t_reached_s
    for i in range(4):
        for j in range(i):
            assert not np.allclose(m[i], m[j], equal_nan=True), (i, j)   # distinct metrics
    # the friction acts: with mu = 0 the ends turn freely all the time (fraction 1), with
    # mu = 0.1 they stick part of the time; twice the excitation amplitude changes the
    # conveyance response
    assert (df.loc[df["rbrsd.mu"] == 0.0, "rbrsd_slip_fraction_left"] == 1).all()
    f = df.loc[df["rbrsd.mu"] == 0.1, "rbrsd_slip_fraction_left"]
    assert ((f > 0) & (f < 1)).all(), f.tolist()
    assert df["peak_conveyance_left_m"].nunique() == 4
    for _, row in df.iterrows():
        d = out / "cases" / row["case"]
        for name in ("scenario.toml", "solution.npz", "checkpoint.npz", "summary.json",
                     "log.txt", "case.json"):
            assert (d / name).stat().st_size > 0, (d, name)
        sc = Scenario.from_toml(d / "scenario.toml")
        assert (sc.sheave.A0, sc.rbrsd.mu, sc.geometry.H) == (row["sheave.A0"],
                                                              row["rbrsd.mu"], 90.0)
        assert json.loads((d / "case.json").read_text())["status"] == "ok"
    csv = exuhoist.studies.sweeps.load_results(out)
    assert csv.shape == df.shape and np.allclose(csv[list(METRICS)].to_numpy(float), m,
                                                 equal_nan=True)
    # shared statics: sheave.A0 is dynamic-only, rbrsd.mu a static input: two static solves,
    # stored once each, each used by the two cases of its mu
    from exuhoist.model.static_inputs import static_key
    keys = sorted(p.name for p in (out / "statics").iterdir())
    assert keys == sorted({static_key(Scenario.from_toml(out / "cases" / c / "scenario.toml"),
                                      "exudyn") for c in df["case"]}) and len(keys) == 2
    assert all((out / "statics" / k / "static.npz").is_file() for k in keys)
    for c in df["case"]:
        assert "static state from" in (out / "cases" / c / "log.txt").read_text()
    manifest = json.loads((out / "sweep.json").read_text())
    assert manifest["keys"] == ["sheave.A0", "rbrsd.mu"] and len(manifest["hash"]) == 64


@pytest.fixture(scope="module")
def partial_run(study, tmp_path_factory):
    """Case c001's scenario run directly through the public API to 0.2 s, with a checkpoint."""
    df, out = study
    d = tmp_path_factory.mktemp("direct")
    sc = Scenario.from_toml(out / "cases" / df["case"].iloc[0] / "scenario.toml")
    sol = exuhoist.simulate(sc, 0.2, backend="exudyn", progress=False, out_dir=d)
    return sol, d


def test_a_case_is_the_api_run(study, partial_run):
    """The sweep's c001 (0.3 s) and exuhoist.simulate of its scenario to 0.2 s: the same
    outputs up to 0.2 s, bit for bit (the same steps of h; nothing in the sweep touches the
    solver)."""
    df, out = study
    direct, _ = partial_run
    case = load(out / "cases" / df["case"].iloc[0] / "solution.npz")
    n = direct.t.size
    assert np.array_equal(case.t[:n], direct.t)
    assert np.array_equal(case.conveyance[:n], direct.conveyance)
    assert np.array_equal(case.balance_rope.r[:n], direct.balance_rope.r)
    assert np.array_equal(case.end_twist_rate[:n], direct.end_twist_rate)


def test_second_start_skips_finished_and_resumes_partial(study, partial_run, client):
    df0, out = study
    cases = out / "cases"
    logs = {c: (cases / c / "log.txt").read_text() for c in df0["case"]}
    df1 = exuhoist.sweep(short_shaft(), grid=GRID, t_end=T_END, out_dir=out, client=client,
                         progress=False, maps=False)
    assert df1.drop(columns="wall_s").equals(df0.drop(columns="wall_s"))
    assert {c: (cases / c / "log.txt").read_text() for c in df0["case"]} == logs   # nothing ran
    # c001 as a killed sweep leaves it: a checkpoint at 0.2 s, no record of a finished case
    _, d = partial_run
    c1 = cases / df0["case"].iloc[0]
    (c1 / "solution.npz").unlink()
    (c1 / "case.json").unlink()
    shutil.copy(d / "checkpoint.npz", c1 / "checkpoint.npz")
    shutil.copy(d / "solution.npz", c1 / "solution.partial.npz")
    df2 = exuhoist.sweep(short_shaft(), grid=GRID, t_end=T_END, out_dir=out, client=client,
                         progress=False, maps=False)
    assert (df2["status"] == "ok").all(), df2["message"].tolist()
    for c in df0["case"].iloc[1:]:
        assert (cases / c / "log.txt").read_text() == logs[c]
    assert "continuing from checkpoint.npz" in (c1 / "log.txt").read_text()
    sol = load(c1 / "solution.npz")
    assert sol.info["resumed_from"] == pytest.approx(0.2)
    assert sol.t[-1] == pytest.approx(T_END) and not (c1 / "solution.partial.npz").exists()
    assert json.loads((c1 / "case.json").read_text())["resumed_from"] == pytest.approx(0.2)
    # the continued case against the uninterrupted one (tolerances: module docstring)
    a, b = df0.iloc[0], df2.iloc[0]
    for side in ("left", "right"):
        rng = np.ptp(partial_run[0].conveyance[:, 0 if side == "left" else 1])
        assert abs(a[f"peak_conveyance_{side}_m"] - b[f"peak_conveyance_{side}_m"]) < 1e-8 * rng
        peak = a[f"max_twist_rate_{side}_rad_per_s"]
        assert abs(peak - b[f"max_twist_rate_{side}_rad_per_s"]) <= 1e-8 * peak
    assert abs(a["max_swing_in_plane_m"] - b["max_swing_in_plane_m"]) < 1e-8


def test_rejected_value_is_invalid_and_the_rest_runs(client, tmp_path):
    grid = {"rbrsd.mu": [-1.0, 0.1]}
    with pytest.raises(ScenarioError) as want:
        short_shaft().with_updates({"rbrsd.mu": -1.0})
    # through the scheduler's address, as exuhoist sweep --scheduler does
    df = exuhoist.sweep(short_shaft(), grid=grid, t_end=T_END, out_dir=tmp_path,
                        scheduler=client.scheduler.address, progress=False, maps=False)
    assert df["status"].tolist() == ["invalid", "ok"]
    assert df["message"].iloc[0] == str(want.value)
    assert np.isnan(df[list(METRICS)].iloc[0].to_numpy(float)).all()
    assert df["t_reached_s"].iloc[1] == pytest.approx(T_END)
    bad = tmp_path / "cases" / df["case"].iloc[0]
    rec = json.loads((bad / "case.json").read_text())
    assert rec["status"] == "invalid" and "rbrsd.mu" in rec["message"]
    assert not (bad / "solution.npz").exists()


def test_solver_failure_is_failed_with_its_message(tmp_path, monkeypatch):
    """run_case (what each worker runs) when the solver raises: status failed, the message,
    the traceback in log.txt and case.json written; nothing is raised to the sweep."""
    from exuhoist.studies.sweeps import run_case

    def failing(*args, **kwargs):
        raise RuntimeError("injected failure in the time integration")

    monkeypatch.setattr(exuhoist, "simulate", failing)
    short_shaft().to_toml(tmp_path / "scenario.toml")
    row = run_case(tmp_path, "c007", {"rbrsd.mu": 0.1}, T_END, "exudyn")
    assert row["status"] == "failed" and row["case"] == "c007" and row["rbrsd.mu"] == 0.1
    assert row["message"] == "RuntimeError: injected failure in the time integration"
    assert np.isnan([row[k] for k in METRICS]).all() and row["wall_s"] >= 0
    rec = json.loads((tmp_path / "case.json").read_text())
    assert rec["status"] == "failed" and "injected" in rec["message"]
    log = (tmp_path / "log.txt").read_text()
    assert "Traceback" in log and "failed after" in log


def test_a_failed_shared_static_fails_its_case(tmp_path):
    from exuhoist.studies.sweeps import run_case
    short_shaft().to_toml(tmp_path / "scenario.toml")
    row = run_case(tmp_path, "c1", {}, T_END, "exudyn",
                   static={"path": "", "message": "static solve: StaticSolveError: no"})
    assert row["status"] == "failed" and row["message"] == \
        "RuntimeError: static solve: StaticSolveError: no"
    assert not (tmp_path / "solution.npz").exists()


def test_a_folder_that_holds_no_sweep_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(ScenarioError, match="holds no sweep"):
        exuhoist.sweep(short_shaft(), grid={"sheave.A0": [0.03]}, t_end=T_END,
                       out_dir=tmp_path, progress=False, force=True)
    assert (tmp_path / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def _runs(out):
    """{case id: number of runs started in its folder} (run_case logs one line per start)."""
    return {d.name: (d / "log.txt").read_text().count(f"case {d.name} on ")
            if (d / "log.txt").exists()
            else 0 for d in (out / "cases").iterdir()}


def test_a_grown_sweep_runs_only_its_new_case(client, tmp_path):
    """Two cases, then the grid grown to three: exactly one run more, the two finished cases
    untouched (their logs and solution files as they were) and their rows equal; the grid
    shrunk to one value keeps the other folders on disk and out of the table; force reruns
    only the case it names."""
    sc = short_shaft()
    kw = dict(t_end=T_END, out_dir=tmp_path, client=client, progress=False, maps=False)
    df2 = exuhoist.sweep(sc, grid={"rbrsd.mu": [0.0, 0.1]}, **kw)
    assert (df2["status"] == "ok").all(), df2["message"].tolist()
    runs2 = _runs(tmp_path)
    assert sorted(runs2.values()) == [1, 1]
    stamps = {c: (tmp_path / "cases" / c / "solution.npz").stat().st_mtime_ns
              for c in df2["case"]}
    df3 = exuhoist.sweep(sc, grid={"rbrsd.mu": [0.0, 0.05, 0.1]}, **kw)
    runs3 = _runs(tmp_path)
    new = set(runs3) - set(runs2)
    assert len(new) == 1 and runs3[new.pop()] == 1
    assert all(runs3[c] == 1 for c in runs2)                    # exactly one case ran
    assert {c: (tmp_path / "cases" / c / "solution.npz").stat().st_mtime_ns
            for c in df2["case"]} == stamps
    assert df3["rbrsd.mu"].tolist() == [0.0, 0.05, 0.1]
    assert (df3["status"] == "ok").all()
    same = df3.set_index("case").loc[df2["case"]].reset_index()
    assert same.drop(columns="wall_s").equals(df2.drop(columns="wall_s"))
    # an explicit case equal in content to a grid point is that case: nothing runs
    df4 = exuhoist.sweep(sc, grid={"rbrsd.mu": [0.1]}, cases=[{"sheave.A0": sc.sheave.A0}],
                         **kw)
    assert df4["case"].tolist() == [df3["case"].iloc[2]] and _runs(tmp_path) == runs3
    assert len(list((tmp_path / "cases").iterdir())) == 3       # the others stay on disk
    assert exuhoist.studies.load_results(tmp_path)["case"].tolist() == df4["case"].tolist()
    # --force names one case (by a prefix of its id): only it runs again
    target = df3["case"].iloc[1]
    exuhoist.sweep(sc, grid={"rbrsd.mu": [0.0, 0.05, 0.1]}, force=[target[:6]], **kw)
    runs5 = _runs(tmp_path)
    assert runs5 == {**runs3, target: 2}
    with pytest.raises(ScenarioError, match="no case of this sweep"):
        exuhoist.sweep(sc, grid={"rbrsd.mu": [0.0]}, force=["cffffff"], **kw)


def test_maps_one_per_metric(study, tmp_path):
    df, _ = study
    paths = plot_maps(df, ["sheave.A0", "rbrsd.mu"], tmp_path / "two",
                      metrics=["peak_conveyance_left_m", "rbrsd_slip_fraction_left"])
    assert [p.name for p in paths] == ["peak_conveyance_left_m.png",
                                       "rbrsd_slip_fraction_left.png"]
    assert all(p.stat().st_size > 5000 for p in paths)
    one = df[df["rbrsd.mu"] == 0.1]
    assert plot_maps(one, ["sheave.A0", "rbrsd.mu"], tmp_path / "one",
                     metrics=["max_swing_in_plane_m"])[0].stat().st_size > 5000


def test_keys_that_change_together_are_one_axis():
    import pandas as pd
    df = pd.DataFrame({"rbrsd.mu": [0.0, 0.0, 0.1, 0.1],
                       "balance_rope.Q_b": [1.0, 0.5, 1.0, 0.5],
                       "balance_rope.Q_c": [2.0, 1.0, 2.0, 1.0], "sheave.k": [2.0] * 4})
    axes = _axes(df, list(df.columns))
    assert [a[0] for a in axes] == [["rbrsd.mu"], ["balance_rope.Q_b", "balance_rope.Q_c"]]
    assert axes[1][1] == [(0.5, 1.0), (1.0, 2.0)]          # numeric values sorted


def test_sweep_file_grid_times_cases(tmp_path):
    """Bare and quoted dotted keys, [[case]] tables combined with every grid point, the
    scenario file relative to the sweep file, and the errors that name the entry."""
    short_shaft().to_toml(tmp_path / "shaft.toml")
    f = tmp_path / "s.toml"
    f.write_text('scenario = "shaft.toml"\n[run]\nt_end = 0.5\n[grid]\nrbrsd.mu = [0.0, 0.1]\n'
                 '[[case]]\n"balance_rope.Q_b" = 1.0e5\nbalance_rope.Q_c = 1.0e5\n'
                 '[[case]]\nbalance_rope.Q_b = 2.0e5\nbalance_rope.Q_c = 2.0e5\n')
    spec = read_sweep(f)
    assert spec.backend == "exudyn" and spec.t_end == 0.5
    cases = expand_cases(spec)
    assert [c.updates for c in cases] == [
        {"rbrsd.mu": 0.0, "balance_rope.Q_b": 1e5, "balance_rope.Q_c": 1e5},
        {"rbrsd.mu": 0.0, "balance_rope.Q_b": 2e5, "balance_rope.Q_c": 2e5},
        {"rbrsd.mu": 0.1, "balance_rope.Q_b": 1e5, "balance_rope.Q_c": 1e5},
        {"rbrsd.mu": 0.1, "balance_rope.Q_b": 2e5, "balance_rope.Q_c": 2e5}]
    assert len({c.id for c in cases}) == 4
    assert all(c.scenario.geometry.H == 90.0 and c.t_end == 0.5 for c in cases)
    assert cases[3].scenario.balance_rope.Q_c == 2e5 and cases[3].scenario.rbrsd.mu == 0.1
    assert read_sweep(f, t_end=0.2).t_end == 0.2
    cut = expand_cases(read_sweep(f, grid={"rbrsd.mu": [0.2]}, set={"sheave.k": 3.0}))
    assert [c.updates["rbrsd.mu"] for c in cut] == [0.2, 0.2]
    assert all(c.scenario.sheave.k == 3.0 and c.scenario.geometry.H == 90.0 for c in cut)
    f.write_text("[grid]\nrbrsd.mu = 0.1\n")
    with pytest.raises(ScenarioError, match="expected a non-empty list"):
        read_sweep(f)
    f.write_text("[run]\nbackend = 'fortran'\n")
    with pytest.raises(ScenarioError, match="run.backend"):
        read_sweep(f)
    with pytest.raises(ScenarioError, match="also in the grid"):
        make_spec("paper", grid={"rbrsd.mu": [0.1]}, cases=[{"rbrsd.mu": 0.2}])
    # a window the time grid refuses is an invalid case, found before anything runs
    bad = expand_cases(make_spec("paper", grid={"solver.h": [0.01, 0.03]}, t_end=0.3))
    assert bad[0].scenario is not None and bad[1].scenario is None
    assert "output.interval" in bad[1].message


def test_sweep_file_maps_limits_and_table_valued_fields(tmp_path):
    """``[maps] limits`` and a field that takes a table (trip.emergency_stop) in [[case]]:
    kept whole, not read as dotted keys; a limit on an unknown metric is named."""
    f = tmp_path / "s.toml"
    f.write_text('[grid]\n"trip.v_max" = [4.0, 5.0]\n[[case]]\n'
                 '"trip.emergency_stop" = {time = 12.0, deceleration = 1.5}\n'
                 '[maps]\nlimits = {min_sheave_slip_margin = 1.5}\n')
    spec = read_sweep(f)
    assert spec.limits == {"min_sheave_slip_margin": 1.5}
    assert spec.keys() == ["trip.v_max", "trip.emergency_stop"]
    cases = expand_cases(spec)
    assert [c.scenario.trip.emergency_stop.deceleration for c in cases] == [1.5, 1.5]
    assert [c.scenario.trip.v_max for c in cases] == [4.0, 5.0]
    f.write_text('[maps]\nlimits = {slip = 1.5}\n')
    with pytest.raises(ScenarioError, match="limits slip"):
        read_sweep(f)
    from exuhoist.studies.sweeps import _table
    df = _table([{"case": "c1", "trip.emergency_stop": {"time": 12.0, "deceleration": 1.5},
                  "status": "ok"}], ["trip.emergency_stop"])
    assert df["trip.emergency_stop"].iloc[0] == '{"deceleration": 1.5, "time": 12.0}'


def test_parse_set_reads_toml_values():
    assert parse_set(["rbrsd.mu=0.05", "contact.enabled=false", "mesh.mode=auto",
                      "mesh.element_lengths=[1, 2.5]", 'name="a b"']) == {
        "rbrsd.mu": 0.05, "contact.enabled": False, "mesh.mode": "auto",
        "mesh.element_lengths": [1, 2.5], "name": "a b"}
    with pytest.raises(ScenarioError, match="key=value"):
        parse_set(["rbrsd.mu"])


def test_run_set_rejects_what_the_scenario_rejects(tmp_path, capsys):
    """``exuhoist run --set`` with an unknown key, a value out of range and a value of the
    wrong type: exit 2 and, as the one line on stderr, the scenario's own message; nothing
    runs and no output folder is made."""
    from exuhoist.cli import main
    for key, value in (("balance_rope.EJ", "3"), ("rbrsd.mu", "-1"), ("sheave.k", "'two'")):
        with pytest.raises(ScenarioError) as want:
            Scenario.paper().with_updates(parse_set([f"{key}={value}"]))
        code = main(["run", "--set", f"{key}={value}", "--t-end", "0.1", "--out",
                     str(tmp_path / "run")])
        assert code == 2
        assert capsys.readouterr().err.strip() == f"exuhoist: {want.value}"
        assert not (tmp_path / "run").exists()
    assert "did you mean 'balance_rope.EI'" in str(
        pytest.raises(ScenarioError, Scenario.paper().with_updates,
                      {"balance_rope.EJ": 3}).value)


def test_cli_sweep_bad_file_is_one_message(tmp_path, capsys):
    from exuhoist.cli import main
    f = tmp_path / "s.toml"
    f.write_text("[grid]\nbalance_rope.EJ = [1.0]\n[runs]\nt_end = 1\n")
    assert main(["sweep", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "'runs'" in err and "Traceback" not in err and not (tmp_path / "out").exists()


@pytest.mark.slow
def test_cli_sweep_killed_and_started_again(tmp_path):
    """``exuhoist sweep`` on its own LocalCluster: a SIGTERM while the cases run keeps their
    checkpoints (exit 130); the same command started again continues them (log: "continuing
    from checkpoint.npz") and writes results.csv and the maps."""
    import os
    import signal
    import time
    short_shaft().to_toml(tmp_path / "shaft.toml")
    f = tmp_path / "s.toml"
    # two cases of about the same cost, long enough that neither ends before both have
    # written a checkpoint and the kill has stopped the cluster (the kill must find both
    # running; their static states are solved before, as tasks of their own: 12 s of the
    # 90 m shaft cost several seconds on a quiet core)
    f.write_text('scenario = "shaft.toml"\n[run]\nt_end = 12.0\ncheckpoint_every = 0.25\n'
                 '[grid]\nrbrsd.mu = [0.05, 0.1]\n')
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "exuhoist.cli", "sweep", str(f), "--out", str(out),
           "--workers", "2"]
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                         cwd=tmp_path)
    t0 = time.time()
    while len(list(out.glob("cases/*/checkpoint.npz"))) < 2:
        assert p.poll() is None, p.stderr.read().decode(errors="replace")
        assert time.time() - t0 < 600
        time.sleep(0.5)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err.decode(errors="replace")
    assert b"started again" in err
    r = subprocess.run(cmd, capture_output=True, env=env, cwd=tmp_path, timeout=900)
    assert r.returncode == 0, r.stderr.decode(errors="replace")
    assert b"dashboard: http" in r.stderr and b"2/2 cases" in r.stderr
    df = exuhoist.studies.sweeps.load_results(out)
    assert df["status"].tolist() == ["ok", "ok"] and np.allclose(df["t_reached_s"], 12.0)
    for c in df["case"]:
        assert "continuing from checkpoint.npz" in (out / "cases" / c / "log.txt").read_text()
        assert load(out / "cases" / c / "solution.npz").info["resumed_from"] > 0
    assert (out / "maps" / "max_twist_rate_left_rad_per_s.png").stat().st_size > 5000


def test_load_metrics_are_each_cases_own_loads(study):
    """The hoist-load columns against each case's stored solution, read back from its folder
    and reduced here with NumPy (the margin from its definition exp(mu alpha) T_slack /
    T_tight, MODEL.md s.1), and against the case's summary.json."""
    df, out = study
    for _, row in df.iterrows():
        d = out / "cases" / row["case"]
        sol = load(d / "solution.npz")
        summ = json.loads((d / "summary.json").read_text())
        sh = sol.scenario.sheave
        T = np.asarray(sol.sheave_tension, float)
        margin = np.exp(sh.mu_lining * sh.wrap_angle) * T.min(axis=1) / T.max(axis=1)
        i = int(np.argmin(margin))
        assert row["min_sheave_slip_margin"] == pytest.approx(margin[i], rel=1e-12)
        assert row["t_min_sheave_slip_margin_s"] == sol.t[i]
        assert row["min_sheave_slip_margin"] == summ["min_sheave_slip_margin"]
        Tc = np.asarray(sol.conveyance_tension, float)
        acc = np.abs(np.asarray(sol.conveyance_acceleration, float))
        F = np.sqrt((np.asarray(sol.attachment_force, float) ** 2).sum(axis=2))
        for j, side in enumerate(("left", "right")):
            assert row[f"max_sheave_tension_{side}_N"] == T[:, j].max()
            assert row[f"min_sheave_tension_{side}_N"] == T[:, j].min()
            assert row[f"t_max_sheave_tension_{side}_s"] == sol.t[np.argmax(T[:, j])]
            assert row[f"max_conveyance_tension_{side}_N"] == Tc[:, j].max()
            assert row[f"min_conveyance_tension_{side}_N"] == Tc[:, j].min()
            assert row[f"max_conveyance_acceleration_{side}_m_per_s2"] == acc[:, j].max()
            assert row[f"t_max_conveyance_acceleration_{side}_s"] == sol.t[np.argmax(acc[:, j])]
            assert row[f"max_attachment_force_{side}_N"] == pytest.approx(F[:, j].max(),
                                                                         rel=1e-14)
            assert row[f"max_attachment_force_{side}_N"] == summ[f"max_attachment_force_{side}"]
        # the paper hoist's ropes hang with tensions of order 10^5 N: finite, positive
        assert 1.0 < row["min_sheave_slip_margin"] < 10.0
        assert row["min_sheave_tension_left_N"] > 1e4


def test_units_in_the_table_the_csv_and_the_labels(study):
    from exuhoist.studies.metrics import UNITS, column_label, metric_label
    df, out = study
    units = df.attrs["units"]
    assert units["sheave.A0"] == "m" and units["rbrsd.mu"] == "1" and units["wall_s"] == "s"
    assert units["min_sheave_slip_margin"] == "1"
    assert units["max_sheave_tension_left_N"] == "N"
    assert units["max_conveyance_acceleration_left_m_per_s2"] == "m/s^2"
    assert units["max_twist_rate_left_rad_per_s"] == "rad/s"
    assert all(units[k] == UNITS[k] for k in METRICS)
    lines = (out / "results.csv").read_text().splitlines()
    assert lines[1].startswith("[unit],m,1,,s,s,")        # case, A0, mu, status, wall_s, ...
    back = exuhoist.studies.load_results(out)
    assert back.attrs["units"] == {**units, "case": ""} and len(back) == len(df)
    assert back["min_sheave_slip_margin"].dtype == float
    assert column_label("max_twist_rate_right_rad_per_s") == "max twist rate right [rad/s]"
    assert column_label("trip.v_max") == "trip.v_max [m/s]"
    assert metric_label("min_sheave_slip_margin") == "min sheave slip margin"


def _synthetic(x, y, f):
    import pandas as pd
    X, Y = np.meshgrid(x, y, indexing="ij")
    return pd.DataFrame({"case": [f"c{i:03d}" for i in range(X.size)], "trip.v_max": X.ravel(),
                         "sheave.k": Y.ravel(), "status": "ok",
                         "min_sheave_slip_margin": f(X, Y).ravel()})


def test_limit_contour_where_the_metric_crosses_it(tmp_path):
    """A synthetic table m = 3 - v/2 - k/4 on an uneven grid: its level set m = 1.5 is the
    line v/2 + k/4 = 1.5; the contour (linear along the cell edges) lies on it exactly, and
    the map draws it (the red line's points, in cell indices, are the same points)."""
    from exuhoist.studies.sweeps import limit_lines, map_figure
    x, y = np.array([0.0, 1.0, 2.5, 4.0]), np.array([0.0, 1.0, 3.0, 6.0])
    df = _synthetic(x, y, lambda v, k: 3.0 - v / 2 - k / 4)
    keys = ["trip.v_max", "sheave.k"]
    (lines,) = limit_lines(df, keys, "min_sheave_slip_margin", 1.5)
    pts = np.concatenate(lines)
    assert len(pts) >= 3
    assert np.allclose(pts[:, 0] / 2 + pts[:, 1] / 4, 1.5, atol=1e-12)
    assert pts[:, 0].min() == pytest.approx(0.0, abs=1e-12) and pts[:, 0].max() == pytest.approx(3.0)
    fig = map_figure(df, keys, "min_sheave_slip_margin", limit=1.5)
    drawn = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid() == "limit"]
    assert drawn
    xy = np.concatenate([ln.get_xydata() for ln in drawn])
    v = np.interp(xy[:, 0], np.arange(4), x)
    k = np.interp(xy[:, 1], np.arange(4), y)
    assert np.allclose(v / 2 + k / 4, 1.5, atol=1e-12)
    # no crossing: no line; a limit on an unknown column is refused
    assert limit_lines(df, keys, "min_sheave_slip_margin", 10.0) == [[]]
    with pytest.raises(KeyError):
        plot_maps(df, keys, tmp_path, limits={"no_such_metric": 1.0})
    paths = plot_maps(df, keys, tmp_path, metrics=[], limits={"min_sheave_slip_margin": 1.5})
    assert [p.name for p in paths] == ["min_sheave_slip_margin.png"]
    # one axis (cases out of order): the crossing of the piecewise-linear line, by hand
    import pandas as pd
    one = pd.DataFrame({"case": ["c1", "c2", "c3"], "trip.v_max": [6.0, 2.0, 4.0],
                        "status": "ok", "min_sheave_slip_margin": [1.0, 2.0, 1.8]})
    xc = limit_lines(one, ["trip.v_max"], "min_sheave_slip_margin", 1.5)
    assert xc.tolist() == pytest.approx([4.0 + 2.0 * 0.3 / 0.8])
    fig = map_figure(one, ["trip.v_max"], "min_sheave_slip_margin", limit=1.5)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "trip.v_max [m/s]"
    assert ax.get_ylabel() == "min sheave slip margin"
    cross = [ln for ln in ax.get_lines() if ln.get_gid() == "limit_crossing"]
    assert len(cross) == 1 and cross[0].get_xdata()[0] == pytest.approx(xc[0])
