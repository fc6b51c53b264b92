"""Identification of scenario parameters from measured records (exuhoist/studies/identify.py,
measured.py, identification.py; ``exuhoist identify``).

The truths: a synthetic record made by the project from known parameters is fitted back to
them (within two standard errors with noise of a stated level; within 1e-3 of the range
without noise); a model linear in its parameters (a stand-in for the run on the Dask worker)
gives the closed-form weighted least-squares estimate and covariance; a parameter whose runs
leave the chosen channels bit-identical is reported as undetermined; the same record in kN
and in N gives the same fit; the noise estimate recovers the standard deviation of white
noise added to a smooth signal. The hoist is the 90 m shaft of tests/cases.py (Exudyn
backend) over the trip's first second, the record sampled unevenly, with a gap.
"""
from __future__ import annotations

import dataclasses
import importlib
import json
import math

import numpy as np
import pandas as pd
import pytest

import exudyn  # noqa: F401  (a required dependency)
import pint  # noqa: F401  (a required dependency)

import exuhoist
from exuhoist.cli import main
from exuhoist.errors import IdentifiabilityWarning, IdentificationError, RecordError
from exuhoist.model.scenario import Scenario, ScenarioError
from exuhoist.studies.identification import covariance, identifiability
from exuhoist.studies.measured import estimate_noise, read_record

from cases import SHORT_SHAFT  # noqa: E402  (the 90 m shaft)

identify_module = importlib.import_module("exuhoist.studies.identify")

TRUTH = {"sheave.A0": 0.015, "hoisting_ropes.zeta_v": 0.004}
BOUNDS = {"sheave.A0": (0.0, 0.04), "hoisting_ropes.zeta_v": (0.0, 0.02)}
T_END = 1.0
ACC = ("conveyance_acceleration_left", "conveyance_acceleration_right")
TENSION = "sheave_tension_right"
#: the noise of the synthetic records: a twentieth of the A0 signal, 20 N on ~8 kN swings
NOISE = {ACC[0]: 2e-3, ACC[1]: 2e-3, TENSION: 20.0}


def base():
    """The short shaft with an output at every step (the record's uneven times are outputs)."""
    return Scenario.paper().with_updates({**SHORT_SHAFT, "output.interval": 0.01})


def make_record(sol, scale, seed=3, kN=False, channels=ACC + (TENSION,)):
    """A record of the run ``sol``: 75 % of its output times, chosen at random (uneven
    sampling), each channel plus white noise of ``scale`` times NOISE, the right conveyance
    without samples in 0.4..0.5 s (a gap)."""
    rng = np.random.default_rng(seed)
    df = sol.to_dataframe()
    t = df.index.to_numpy()
    keep = np.sort(np.concatenate([[0, t.size - 1], rng.choice(np.arange(1, t.size - 1),
                                                                int(0.75 * t.size),
                                                                replace=False)]))
    out = {"time [s]": t[keep]}
    for c in channels:
        y = df[c].to_numpy()[keep] + scale * NOISE[c] * rng.standard_normal(keep.size)
        if c == ACC[1]:
            y[(t[keep] >= 0.4) & (t[keep] <= 0.5)] = np.nan
        if c == TENSION and kN:
            out[f"{c} [kN]"] = y / 1000.0
        else:
            out[f"{c} [{'N' if c == TENSION else 'm/s^2'}]"] = y
    return pd.DataFrame(out)


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def truth():
    return exuhoist.simulate(base().with_updates(TRUTH), T_END, progress=False)


@pytest.fixture(scope="module")
def noisy(truth, client, tmp_path_factory):
    d = tmp_path_factory.mktemp("identify")
    path = d / "record.csv"
    make_record(truth, 1.0).to_csv(path, index=False, float_format="%.17g")
    fit = exuhoist.identify(base(), path, list(TRUTH), bounds=BOUNDS, noise=NOISE,
                            out_dir=d / "fit", client=client, progress=False)
    return fit, path, d / "fit"


# -- fits of runs -----------------------------------------------------------------------------
def test_a_noisy_record_is_recovered_within_two_standard_errors(noisy):
    fit, _, out = noisy
    assert fit.success, fit.status
    for k, v in TRUTH.items():
        se = fit.standard_errors[k]
        assert 0 < se < 0.05 * (BOUNDS[k][1] - BOUNDS[k][0]), (k, se)
        assert abs(fit.estimates[k] - v) < 2 * se, (k, fit.estimates[k], v, se)
    # the stated noise is the noise added: chi-square per degree of freedom near 1
    # (its spread over ~220 samples is 0.1)
    assert 0.6 < fit.reduced_chi2 < 1.4, fit.reduced_chi2
    assert fit.identifiable and not fit.notes, (fit.identifiability, fit.notes)
    assert np.allclose(np.diag(fit.correlation), 1.0)
    assert fit.channels[ACC[1]]["samples"] < fit.channels[ACC[0]]["samples"]     # the gap
    for name in ("identify.json", "result.json", "result.txt", "evaluations.csv", "fit.png",
                 "fitted_scenario.toml", "measured.csv", "jacobian.npz"):
        assert (out / name).stat().st_size > 0, name
    fitted = Scenario.from_toml(out / "fitted_scenario.toml")
    assert fitted.sheave.A0 == fit.estimates["sheave.A0"]
    assert fitted.hoisting_ropes.zeta_v == fit.estimates["hoisting_ropes.zeta_v"]
    stored = json.loads((out / "result.json").read_text())
    assert stored["estimates"] == fit.estimates
    ev = pd.read_csv(out / "evaluations.csv")
    assert len(ev) == fit.runs["evaluations"] and (ev["status"] == "ok").all()
    # each evaluation is a case folder holding a run of the public API
    for case in set(ev["case"]):
        assert (out / "cases" / case / "solution.npz").is_file()


def test_a_record_in_kN_gives_the_same_fit(noisy, truth, client, tmp_path):
    fit, path_N, out = noisy
    path = tmp_path / "record_kN.csv"
    make_record(truth, 1.0, kN=True).to_csv(path, index=False, float_format="%.17g")
    rec_N, rec_kN = read_record(path_N), read_record(path)
    assert np.allclose(rec_kN.values[TENSION], rec_N.values[TENSION], rtol=1e-14,
                       equal_nan=True)
    noise = {**NOISE, TENSION: "0.02 kN"}
    again = exuhoist.identify(base(), path, list(TRUTH), bounds=BOUNDS, noise=noise,
                              out_dir=out, client=client, progress=False, force=True)
    for k in TRUTH:
        width = BOUNDS[k][1] - BOUNDS[k][0]
        assert abs(again.estimates[k] - fit.estimates[k]) < 1e-9 * width, k
        assert again.standard_errors[k] == pytest.approx(fit.standard_errors[k], rel=1e-6)
    # parameter values are rounded to 12 digits: the same steps, every run reused
    assert again.runs["new"] == 0 and again.runs["reused"] == fit.runs["runs"], again.runs


def test_the_cli_replays_the_fit_from_its_folder(noisy, client, tmp_path, capsys):
    fit, path, out = noisy
    sc_path = tmp_path / "short.toml"
    base().to_toml(sc_path)
    rc = main(["identify", str(sc_path), str(path), "--params",
               "sheave.A0,hoisting_ropes.zeta_v", "--bounds", "sheave.A0=0:0.04",
               "--bounds", "hoisting_ropes.zeta_v=0:0.02",
               *[f"--noise={c}={v!r}" for c, v in NOISE.items()],
               "--out", str(out), "--scheduler", client.scheduler.address, "--force"])
    text = capsys.readouterr().out
    assert rc == 0
    stored = json.loads((out / "result.json").read_text())
    assert stored["estimates"] == fit.estimates
    assert stored["runs"]["new"] == 0, stored["runs"]
    assert "sheave.A0" in text and "fitted_scenario.toml" in text


@pytest.mark.slow
def test_without_noise_the_parameters_come_back_within_1e_3_of_the_range(truth, client,
                                                                         tmp_path):
    """From the scenario's values, an eighth and a twentieth of the ranges off (9 runs, as
    the noisy record's fit: 20-30 CPU s with the cluster's start)."""
    path = tmp_path / "exact.csv"
    make_record(truth, 0.0).to_csv(path, index=False, float_format="%.17g")
    fit = exuhoist.identify(base(), path, list(TRUTH), bounds=BOUNDS,
                            noise={c: v / 10 for c, v in NOISE.items()},
                            out_dir=tmp_path / "fit", client=client, progress=False)
    for k, v in TRUTH.items():
        assert abs(fit.estimates[k] - v) < 1e-3 * (BOUNDS[k][1] - BOUNDS[k][0]), \
            (k, fit.estimates[k], v)


def test_a_parameter_the_channels_cannot_see_is_flagged(noisy, client, tmp_path):
    """rbrsd.mu in 0.3..1 over the first second: the swivels stick throughout (checked on the
    runs), so mu reaches the conveyance accelerations only through the static solve's
    convergence (1e-8 m/s^2, 5e-6 of the noise): the data leave it undetermined. One
    evaluation (the start and its Jacobian run): a fit would only chase that round-off."""
    _, path, _ = noisy
    rec = pd.read_csv(path)
    rec = rec[[c for c in rec.columns if not c.startswith(TENSION)]]
    rec_path = tmp_path / "acc.csv"
    rec.to_csv(rec_path, index=False, float_format="%.17g")
    with pytest.warns(IdentifiabilityWarning, match="rbrsd.mu"):
        fit = exuhoist.identify(base().with_updates(TRUTH), rec_path, ["rbrsd.mu"],
                                bounds={"rbrsd.mu": (0.3, 1.0)}, start={"rbrsd.mu": 0.5},
                                max_runs=1,
                                noise={c: NOISE[c] for c in ACC}, out_dir=tmp_path / "fit",
                                client=client, progress=False)
    assert [w["parameters"] for w in fit.identifiability] == [["rbrsd.mu"]]
    assert fit.identifiability[0]["spread"] > 1.0            # more than the whole range
    assert fit.standard_errors["rbrsd.mu"] > 0.7             # the range
    sols = [exuhoist.load(p) for p in sorted((tmp_path / "fit" / "cases").glob("*/solution.npz"))]
    assert len(sols) == 2
    for s in sols:
        assert not s.rbrsd_slip.any()
    d = np.abs(sols[0].conveyance_acceleration - sols[1].conveyance_acceleration).max()
    assert d < 2e-5 * NOISE[ACC[0]], d


# -- the fit's machinery on a model linear in its parameters ----------------------------------
@pytest.fixture()
def linear_model(truth, monkeypatch):
    """The run on the worker replaced by a closed form, linear in (A0, zeta_v): the left
    acceleration a g1 + b g2, the right a g2 - b g1; a run with A0 > 0.035 or zeta_v in
    (0.00501, 0.00503) fails (the latter holds the forward Jacobian step from the default
    start)."""
    t = truth.t
    g1, g2 = np.sin(7.0 * t), t ** 2

    def fake(case_dir, case_id, updates, t_end, backend, every):
        from pathlib import Path
        a, b = updates["sheave.A0"], updates["hoisting_ropes.zeta_v"]
        ok = a <= 0.035 and not (0.00501 < b < 0.00503)
        if ok:
            acc = np.stack([a * g1 + b * g2, a * g2 - b * g1], 1)
            dataclasses.replace(truth, conveyance_acceleration=acc).save(
                Path(case_dir) / "solution.npz")
        cost = {"t_end": t_end, "status": "ok" if ok else "failed",
                "message": "" if ok else "forced failure", "wall_s": 0.0, "cpu_s": 0.0}
        (Path(case_dir) / identify_module.RUN_COST).write_text(json.dumps(cost))
        return cost

    monkeypatch.setattr(identify_module, "_run_point", fake)
    rng = np.random.default_rng(5)
    a, b = 0.012, 0.006
    y = {ACC[0]: a * g1 + b * g2, ACC[1]: a * g2 - b * g1}
    sig = {ACC[0]: 0.002, ACC[1]: 0.004}
    df = pd.DataFrame({"time [s]": t, **{f"{c} [m/s^2]": y[c] + sig[c] *
                                         rng.standard_normal(t.size) for c in ACC}})
    # the closed form: weighted linear least squares
    X = np.concatenate([np.stack([g1, g2], 1) / sig[ACC[0]], np.stack([g2, -g1], 1) / sig[ACC[1]]])
    obs = np.concatenate([df[f"{c} [m/s^2]"].to_numpy() / sig[c] for c in ACC])
    theta = np.linalg.lstsq(X, obs, rcond=None)[0]
    r = obs - X @ theta
    s2 = r @ r / (obs.size - 2)
    cov = s2 * np.linalg.inv(X.T @ X)
    from distributed import Client
    with Client(processes=False, n_workers=1, threads_per_worker=2,
                dashboard_address=":0") as c:
        yield c, df, sig, theta, cov


def test_the_fit_of_a_linear_model_is_the_closed_form_and_survives_failed_runs(linear_model,
                                                                              tmp_path):
    c, df, sig, theta, cov = linear_model
    fit = exuhoist.identify(base(), df, list(TRUTH), bounds=BOUNDS, noise=sig,
                            out_dir=tmp_path / "fit", client=c, progress=False)
    for i, k in enumerate(TRUTH):
        # the fit stops when a Gauss-Newton step would gain less than 0.01 in chi-square:
        # within a tenth of a standard error of the optimum
        assert fit.estimates[k] == pytest.approx(theta[i], abs=0.1 * math.sqrt(cov[i, i]))
        assert fit.standard_errors[k] == pytest.approx(math.sqrt(cov[i, i]), rel=1e-4)
    assert fit.covariance[0, 1] == pytest.approx(cov[0, 1], rel=1e-4, abs=1e-4 * math.sqrt(
        cov[0, 0] * cov[1, 1]))
    # the forward step of zeta_v from the start failed: a note, the backward step instead
    assert any("failed and counts as a residual" in n for n in fit.notes), fit.notes
    ev = pd.read_csv(tmp_path / "fit" / "evaluations.csv")
    assert (ev["status"] == "failed").sum() >= 1
    assert ev["role"].str.contains("other side").any()


def test_a_failing_start_is_left_out_and_all_failing_is_an_error(linear_model, tmp_path):
    c, df, sig, theta, cov = linear_model
    with pytest.raises(IdentificationError, match="forced failure"):
        exuhoist.identify(base(), df, list(TRUTH), bounds=BOUNDS, noise=sig,
                          start={"sheave.A0": 0.038}, out_dir=tmp_path / "one", client=c,
                          progress=False)
    fit = exuhoist.identify(base(), df, list(TRUTH), bounds=BOUNDS, noise=sig,
                            start={"sheave.A0": 0.038}, starts=3, out_dir=tmp_path / "three",
                            client=c, progress=False)
    assert fit.starts[0]["status"] == "failed"
    assert any("start 1" in n and "left out" in n for n in fit.notes)
    assert fit.estimates["sheave.A0"] == pytest.approx(theta[0], abs=0.1 * math.sqrt(cov[0, 0]))


# -- statistics without runs -----------------------------------------------------------------
def test_covariance_is_the_inverse_normal_matrix_and_inf_for_a_blind_parameter():
    rng = np.random.default_rng(0)
    J = rng.standard_normal((50, 3))
    cov, se, corr = covariance(J, 1.7, [1.0, 2.0, 0.5])
    ref = 1.7 * np.linalg.inv(J.T @ J)
    assert np.allclose(cov, ref, rtol=1e-10) and np.allclose(se, np.sqrt(np.diag(ref)))
    assert np.allclose(corr, ref / np.outer(se, se))
    J[:, 1] = 0.0
    cov, se, _ = covariance(J, 1.7, [1.0, 2.0, 0.5])
    assert math.isinf(se[1]) and np.all(np.isfinite(se[[0, 2]]))
    [blind] = identifiability(J, 1.7, [1.0, 2.0, 0.5], ["a", "b", "c"])
    assert blind["parameters"] == ["b"] and "do not change with it at all" in blind["message"]
    ref = 1.7 * np.linalg.inv(J[:, [0, 2]].T @ J[:, [0, 2]])
    assert np.allclose(cov[np.ix_([0, 2], [0, 2])], ref)


def test_identifiability_names_the_combination_the_data_cannot_separate():
    """Two parameters whose scaled columns are proportional (the data see only a + 2 b):
    the flagged direction is (2, -1)/sqrt(5) of the scaled parameters."""
    rng = np.random.default_rng(1)
    g = rng.standard_normal(40)
    J = np.stack([g, 2 * g * (1 + 1e-6 * rng.standard_normal(40))], 1)
    out = identifiability(J, 1.0, [1.0, 1.0], ["p.a", "p.b"])
    assert len(out) == 1
    assert out[0]["combination"] == "0.89 p.a - 0.45 p.b"
    assert out[0]["parameters"] == ["p.a", "p.b"]
    assert identifiability(rng.standard_normal((40, 2)), 1.0, [1.0, 1.0], ["p.a", "p.b"]) == []
    # well conditioned but drowned in noise: uncertain over more than half its range
    weak = identifiability(1e-3 * rng.standard_normal((40, 2)), 1.0, [1.0, 1.0], ["a", "b"])
    assert weak and "standard error" in weak[0]["message"]


def test_the_noise_estimate_recovers_white_noise_on_a_smooth_signal():
    rng = np.random.default_rng(2)
    t = np.sort(rng.uniform(0.0, 60.0, 6000))              # uneven, 100 samples/s on average
    smooth = 3.0 * np.sin(2 * np.pi * 0.7 * t) + 0.05 * t ** 2
    y = smooth + 0.02 * rng.standard_normal(t.size)
    y[1000:1200] = np.nan                                   # a gap
    # the MAD of ~6000 correlated normal residuals: a few per cent
    assert estimate_noise(t, y) == pytest.approx(0.02, rel=0.05)
    cubic = 1.0 + t - 0.3 * t ** 2 + 0.01 * t ** 3
    assert estimate_noise(t, cubic) < 1e-9 * np.abs(cubic).max()


# -- the record ------------------------------------------------------------------------------
def _csv(tmp_path, text):
    p = tmp_path / "rec.csv"
    p.write_text(text)
    return p


def test_the_record_is_read_into_the_model_units(tmp_path):
    p = _csv(tmp_path, "# a record\ntime [ms],sheave_tension_right [kN],"
             "conveyance_acceleration_left [g0],end_twist_rate_left [rpm]\n"
             "0,1.5,0.1,60\n500,,0.2,30\n1000,2.5,nan,0\n")
    rec = read_record(p, noise={"sheave_tension_right": "0.2 kN",
                                "conveyance_acceleration_left": 0.01,
                                "end_twist_rate_left": "1 rpm"})
    assert np.allclose(rec.t, [0.0, 0.5, 1.0])
    assert np.allclose(rec.values["sheave_tension_right"], [1500.0, np.nan, 2500.0],
                       equal_nan=True)
    assert np.allclose(rec.values["conveyance_acceleration_left"], [0.980665, 1.96133, np.nan],
                       equal_nan=True)
    assert np.allclose(rec.values["end_twist_rate_left"], [2 * np.pi, np.pi, 0.0])
    assert rec.noise == pytest.approx({"sheave_tension_right": 200.0,
                                       "conveyance_acceleration_left": 0.01,
                                       "end_twist_rate_left": 2 * np.pi / 60})
    assert rec.units_given["sheave_tension_right"] == "kN"


@pytest.mark.parametrize("text, words", [
    ("time [s],sheave_tension_middle [N]\n0,1\n1,2\n", "not one the model produces"),
    ("time [s],sheave_tension_right [kg]\n0,1\n1,2\n", "cannot convert"),
    ("time [s],conveyance_acceleration_left [g]\n0,1\n1,2\n", "g0"),
    ("time [s],sheave_tension_right [blorbs]\n0,1\n1,2\n", "unknown unit"),
    ("time [s],sheave_tension_right\n0,1\n1,2\n", "no unit"),
    ("time [s],sheave_tension_right [N]\n0,1\n0,2\n", "increase"),
    ("time [s],sheave_tension_right [N]\n0,1\n1,abc\n", "non-numeric"),
    ("speed [m/s],sheave_tension_right [N]\n0,1\n1,2\n", "first column"),
])
def test_a_record_that_cannot_be_used_is_refused(tmp_path, text, words):
    with pytest.raises(RecordError, match=words):
        read_record(_csv(tmp_path, text), noise={"sheave_tension_right": 1.0,
                                                 "conveyance_acceleration_left": 1.0,
                                                 "sheave_tension_middle": 1.0})


@pytest.mark.parametrize("kw, words", [
    (dict(), "covers -1..2 s"),
    (dict(window=(0.0, 500.0)), r"trip \(run\) covers 0..3.2"),
    (dict(window=(0.5, 0.6)), "no sample in the window"),
    (dict(params="sheave.nothing"), "not a scenario field"),
    (dict(params="trip.profile"), "only numeric"),
    (dict(bounds={"sheave.A0": (0.0, 5.0)}), "not a valid scenario"),
    (dict(noise={"sheave_tension_right": 0.0}), "not a positive number"),
])
def test_bad_input_is_refused_before_any_run(tmp_path, kw, words):
    p = _csv(tmp_path, "time [s],sheave_tension_right [N]\n-1,1\n0,2\n0.2,2.5\n1,3\n2,4\n")
    if "window" in kw or "noise" in kw or "params" in kw or "bounds" in kw:
        p = _csv(tmp_path, "time [s],sheave_tension_right [N]\n0,2\n0.2,2.5\n0.3,3\n1,3\n2,4\n")
    args = {"params": "sheave.A0", "noise": {"sheave_tension_right": 1.0}, **kw}
    with pytest.raises((RecordError, ScenarioError), match=words):
        exuhoist.identify(base(), p, args.pop("params"), out_dir=tmp_path / "fit",
                          progress=False, **args)
    assert not (tmp_path / "fit").exists()


def test_a_netcdf_record_in_the_project_layout_is_read(truth, tmp_path):
    """exuhoist's own solution.nc (variables over time and side): its channels come back as
    to_dataframe names them, in the model's units."""
    from exuhoist.results.channels import write_netcdf
    path = write_netcdf(truth, tmp_path / "run.nc")
    rec = read_record(path, channels=[ACC[1], TENSION], noise={ACC[1]: 1e-3, TENSION: 10.0})
    df = truth.to_dataframe()
    assert rec.channels == [ACC[1], TENSION]
    assert np.array_equal(rec.t, df.index.to_numpy())
    for c in rec.channels:
        assert np.array_equal(rec.values[c], df[c].to_numpy())
    assert rec.units_given == {ACC[1]: "m/s^2", TENSION: "N"}


def test_a_folder_of_something_else_is_refused(tmp_path):
    p = _csv(tmp_path, "time [s],sheave_tension_right [N]\n0,2\n0.2,2.5\n0.3,3\n1,3\n2,4\n")
    (tmp_path / "fit").mkdir()
    (tmp_path / "fit" / "notes.txt").write_text("mine")
    with pytest.raises(RecordError, match="holds no identification"):
        exuhoist.identify(base(), p, "sheave.A0", noise={"sheave_tension_right": 1.0},
                          out_dir=tmp_path / "fit", progress=False)
    assert sorted(x.name for x in (tmp_path / "fit").iterdir()) == ["notes.txt"]
