"""Ensembles (exuhoist/studies/ensemble.py, ``exuhoist ensemble``).

The truths: the reductions against values computed by hand on synthetic members (percentiles
by linear interpolation between order statistics, the empirical contact probability, a
divergence time in closed form); the draws against their stated ranges and moments; a zero
perturbation gives members identical to the nominal run; on a short window (the 90 m shaft of
test_studies.py, 0.3 s, far from any contact) the members' deviations from the nominal run
are the linear response to their parameter change, with the slope estimated from two members
by finite differences: the excitation amplitude A0 acts linearly on the hoist at these small
amplitudes (measured residual below 1e-7 of the response for conveyances and tensions; 1e-3 is
the bound, far above it and far below a wrong draw or a mixed-up member).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import exuhoist
from exuhoist.model.scenario import ScenarioError
from exuhoist.studies.ensemble import (contact_probability, divergence_time, ensemble,
                                       envelopes, member_updates, parse_perturb)

from cases import short_shaft  # noqa: E402

T_END = 0.3


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as c:
        yield c


def test_percentiles_contact_and_divergence_by_hand():
    v = np.array([[0.0, 4.0], [1.0, 3.0], [2.0, 2.0], [3.0, 1.0], [4.0, np.nan]])
    e = envelopes(v, (5, 25, 50, 75, 95))
    # column 0: 0..4, rank (n - 1) p = 4 p; column 1: 1..4 (the NaN member left out)
    assert e[:, 0].tolist() == pytest.approx([0.2, 1.0, 2.0, 3.0, 3.8])
    assert e[:, 1].tolist() == pytest.approx([1.15, 1.75, 2.5, 3.25, 3.85])
    t = np.array([0.0, 1.0, 1.5, 2.0, 3.0])
    p = contact_probability(t, [np.nan, 1.0, 2.0, 2.0])
    assert p.tolist() == [0.0, 0.25, 0.25, 0.75, 0.75]
    # members drifting apart: member i at (0.1 i t, 0), the reference at rest; the farthest
    # (i = 4) passes 0.5 m at t = 1.25 s, the first output after it is 1.3 s
    t = np.round(np.arange(0, 3.0, 0.1), 10)
    pos = np.zeros((5, t.size, 2))
    pos[:, :, 0] = 0.1 * np.arange(5)[:, None] * t[None]
    assert divergence_time(t, pos, np.zeros((t.size, 2)), 0.5) == pytest.approx(1.3)
    assert math.isnan(divergence_time(t, pos, np.zeros((t.size, 2)), 5.0))


def test_draws_within_their_ranges_and_moments():
    sc = short_shaft()
    pert = parse_perturb("sheave.A0=10%,rbrsd.mu=0.02")
    assert pert == {"sheave.A0": (0.1, True), "rbrsd.mu": (0.02, False)}
    m = member_updates(sc, 2000, pert, seed=3)
    a0 = np.array([u["sheave.A0"] for u in m])
    mu = np.array([u["rbrsd.mu"] for u in m])
    assert np.all(np.abs(a0 - sc.sheave.A0) <= 0.1 * sc.sheave.A0)
    assert np.all(np.abs(mu - sc.rbrsd.mu) <= 0.02)
    # uniform on +-w: mean 0, variance w^2 / 3 (4 standard errors)
    w = 0.1 * sc.sheave.A0
    assert abs(a0.mean() - sc.sheave.A0) < 4 * w / math.sqrt(3 * 2000)
    assert a0.std() == pytest.approx(w / math.sqrt(3), rel=0.05)
    # a member's draw depends on the seed and its index only: growing n keeps the first ones
    assert member_updates(sc, 5, pert, seed=3) == m[:5]
    assert member_updates(sc, 5, pert, seed=4) != m[:5]
    g = np.array([u["sheave.A0"] for u in member_updates(sc, 2000, pert, seed=3,
                                                          distribution="normal")])
    assert g.std() == pytest.approx(w, rel=0.05) and np.abs(g - sc.sheave.A0).max() > w
    # numerical members: the step only, each dividing the output interval
    num = member_updates(sc, 3, numerical=True)
    assert [set(u) for u in num] == [{"solver.h"}] * 3
    ratio = [sc.output.interval / u["solver.h"] for u in num]
    assert ratio == pytest.approx([6.0, 7.0, 8.0])
    for bad, match in (("sheave.A0", "KEY=WIDTH"), ("sheave.A0=-1%", "KEY=WIDTH"),
                       ("sheave.A0=x", "KEY=WIDTH")):
        with pytest.raises(ScenarioError, match=match):
            parse_perturb(bad)
    with pytest.raises(ScenarioError, match="takes a number"):
        member_updates(sc, 2, parse_perturb("trip.profile=1%"))
    with pytest.raises(ScenarioError, match="did you mean"):
        member_updates(sc, 2, parse_perturb("sheave.AO=1%"))
    with pytest.raises(ScenarioError, match="--perturb"):
        member_updates(sc, 2)


def test_zero_perturbation_gives_identical_members(client, tmp_path):
    res = ensemble(short_shaft(), n=3, perturb="sheave.A0=0%", t_end=T_END, out_dir=tmp_path,
                   client=client, progress=False, figures=False)
    assert len(res.table) == 4 and res.table["case"].nunique() == 1     # one content, one run
    for name, stack in res.members.items():
        assert all(np.array_equal(stack[i], stack[0], equal_nan=True) for i in range(4)), name
    for name, env in res.envelopes.items():
        assert np.array_equal(env, np.repeat(res.nominal[name][None], 5, axis=0),
                              equal_nan=True), name
    assert math.isnan(res.divergence_time)


@pytest.fixture(scope="module")
def a0_ensemble(client, tmp_path_factory):
    out = tmp_path_factory.mktemp("ensemble")
    res = ensemble(short_shaft(), n=3, perturb="sheave.A0=50%", t_end=T_END, out_dir=out,
                   client=client, progress=False, seed=1)
    return res, out


def test_spread_within_the_linear_response(a0_ensemble):
    res, _ = a0_ensemble
    dp = res.table["sheave.A0"].to_numpy(float) - short_shaft().sheave.A0
    dp[0] = 0.0                                          # the nominal run
    assert np.all(np.abs(dp[1:]) > 0) and np.all(np.abs(dp) <= 0.5 * 0.01 + 1e-15)
    j = int(np.argmax(np.abs(dp)))
    for ch in ("conveyance_left", "conveyance_right", "sheave_tension_left",
               "sheave_tension_right", "conveyance_tension_left", "conveyance_tension_right"):
        d = res.members[ch] - res.members[ch][0]
        slope = d[j] / dp[j]                             # finite difference of two members
        assert np.abs(d[j]).max() > 0, ch                # A0 acts on it
        for i in range(1, len(dp)):
            lin = slope * dp[i]
            assert np.abs(d[i] - lin).max() <= 1e-3 * np.abs(lin).max(), (ch, i)
        # the envelope's 5-95 % band lies within the linear band of the drawn range
        e = res.envelopes[ch]
        band = np.abs(slope) * (dp.max() - dp.min())
        assert np.all(e[-1] - e[0] <= band * (1 + 1e-3) + 1e-12 * np.abs(e).max()), ch


def test_ensemble_files_and_cli(a0_ensemble, capsys):
    """The ensemble's folder (its summary, arrays and figures), and ``exuhoist ensemble`` on
    it: every member is finished, so the command only reduces (no run: the logs stay)."""
    from exuhoist.cli import main
    res, out = a0_ensemble
    d = out / "ensemble"
    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")
    for p in out.rglob("*.json"):             # strict JSON: NaN written as null
        json.loads(p.read_text(), parse_constant=refuse)
    summ = json.loads((d / "summary.json").read_text())
    assert summ["members"] == 4 and summ["units"]["sheave_tension_left"] == "N"
    arr = np.load(d / "envelopes.npz")
    assert np.array_equal(arr["envelope_conveyance_left"], res.envelopes["conveyance_left"])
    assert all((d / f).stat().st_size > 5000 for f in ("envelopes.png", "contact_and_swing.png"))
    sc = out / "nominal.toml"
    short_shaft().to_toml(sc)
    logs = {p: p.read_text() for p in out.glob("cases/*/log.txt")}
    assert main(["ensemble", str(sc), "--out", str(out), "--n", "3", "--perturb",
                 "sheave.A0=50%", "--seed", "1", "--t-end", str(T_END)]) == 0
    printed = capsys.readouterr().out
    assert "4 members" in printed and "peak in-plane swing" in printed
    assert {p: p.read_text() for p in out.glob("cases/*/log.txt")} == logs
    assert main(["ensemble", str(sc), "--out", str(out), "--n", "3"]) == 2


def test_numerical_members_part_by_the_integration_error(client, tmp_path):
    """--numerical: members that differ in their step only. Their deviation from the nominal
    run is the generalized-alpha integration's error, second order in h (Exudyn's
    generalized-alpha): d(h_i) = C (h_0^2 - h_i^2) gives d_2 / d_1 = 1.603 for h = 1/100,
    1/120, 1/140 s. The conveyances follow it within 1 % (measured 1.603 and 1.600)."""
    res = ensemble(short_shaft(), n=2, numerical=True, t_end=T_END, out_dir=tmp_path,
                   client=client, progress=False, figures=False)
    h = np.r_[short_shaft().solver.h, res.table["solver.h"].to_numpy(float)[1:]]
    assert h[1:] == pytest.approx([0.05 / 6, 0.05 / 7], rel=1e-15)
    want = (h[0] ** 2 - h[2] ** 2) / (h[0] ** 2 - h[1] ** 2)
    for ch in ("conveyance_left", "conveyance_right"):
        y = res.members[ch]
        d1, d2 = np.abs(y[1] - y[0]).max(), np.abs(y[2] - y[0]).max()
        assert d1 > 0 and d2 / d1 == pytest.approx(want, rel=0.01), ch
