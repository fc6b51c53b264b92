"""Several hoisting ropes per side (exuhoist/model/hoisting_rope_set.py, plugin/hoist.py): the
scenario fields and their errors, and the Exudyn backend's separate ropes against independent
truth:

1. N equal separate ropes (Q_a/N, rho/N each) on one conveyance are the equivalent rope: the
   rod equations are linear in Q_a and rho, so the runs agree to the Newton tolerance;
2. unequal unstretched lengths, at rest: the tension split of parallel springs sharing a rigid
   conveyance (closed form derived in the test);
3. a groove of radius R + dR during the constant-speed phase: the rope's length differs from
   its neighbour's by (dR/R) s(t), and the tension difference follows the closed form of the
   two stretched rods;
4. the NumPy reference (reference/hoisting_rope_set.py, its own rod3 matrices and DAE
   assembly) and the Exudyn backend on a set with length and groove offsets.

A small hoist (40 m between the attachments, the balance rope of test_channels.py) on a short
trip (5 m at 1 m/s, 2 m/s^2: constant speed from 0.5 s to 5 s); the runs start from the NumPy
static state of the balance rope.
"""
import math

import numpy as np
import pytest

from exuhoist import Scenario, ScenarioError, simulate, solve_static

SMALL = {"geometry.H": 40.0, "balance_rope.length": 50.0,
         "mesh.part_lengths": (1.0, 1.0, 1.0, 1.0, 4.0, 2.0, 2.0, 2.0, 36.0),
         "mesh.element_lengths": (1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0, 4.0),
         "trip.l_left_0": 60.0, "trip.l_right_0": 10.0, "trip.travel": 5.0,
         "trip.v_max": 1.0, "trip.a_max": 2.0, "output.observation_depth": 2.0}
SEPARATE = {"hoisting_ropes.tension_balancing": False}


@pytest.fixture(scope="module")
def small():
    sc = Scenario.paper().with_updates(SMALL)
    return sc, solve_static(sc, backend="numpy")


def _run(sc, st, t_end):
    return simulate(sc, t_end=t_end, backend="exudyn", progress=False, static=st)


# ------------------------------------------------------------------------------ scenario
@pytest.mark.parametrize("upd, words", [
    ({"hoisting_ropes.count": 4, "hoisting_ropes.ropes": [{}]},
     ["hoisting_ropes.ropes", "1 tables", "count = 4"]),
    ({"hoisting_ropes.count": 2, "hoisting_ropes.ropes": [{}, {}]},
     ["hoisting_ropes.ropes", "tension_balancing = false"]),
    ({"hoisting_ropes.count": 2, **SEPARATE,
      "hoisting_ropes.ropes": [{"length_offset": 0.1}, {}]},
     ["hoisting_ropes.ropes[0]", "slack", "right rope"]),
    ({"hoisting_ropes.count": 2, **SEPARATE,
      "hoisting_ropes.ropes": [{"length_offset": -20.0}, {}]},
     ["hoisting_ropes.ropes[0]", "below trip.l_min"]),
    ({"hoisting_ropes.count": 2, **SEPARATE,
      "hoisting_ropes.ropes": [{"groove_radius_offset": 0.001}, {}]},
     ["hoisting_ropes.ropes[1]", "slack", "end of the travel"]),
    ({"hoisting_ropes.count": 2, **SEPARATE,
      "hoisting_ropes.ropes": [{"groove_radius_offset": 0.5}, {}]},
     ["hoisting_ropes.ropes[0].groove_radius_offset", "tenth"]),
    ({"hoisting_ropes.count": 2, **SEPARATE, "hoisting_ropes.ropes": [{"radius": 1.0}, {}]},
     ["hoisting_ropes.ropes[0].radius", "unknown key"]),
    ({"hoisting_ropes.count": 2, **SEPARATE,
      "hoisting_ropes.ropes": [{"length_offset": float("nan")}, {}]},
     ["hoisting_ropes.ropes[0].length_offset", "finite"]),
    ({"hoisting_ropes.count": 1, **SEPARATE, "hoisting_ropes.ropes": "x"},
     ["hoisting_ropes.ropes", "list of tables"]),
    ({"hoisting_ropes.count": 2, **SEPARATE,
      "hoisting_ropes.ropes": [{"length_offset": 0.01, "length_offset_left": 0.02}, {}]},
     ["hoisting_ropes.ropes[0]", "not both"]),
    ({"hoisting_ropes.count": 2, **SEPARATE,
      "hoisting_ropes.ropes": [{"length_offset_right": 60.0}, {}]},
     ["hoisting_ropes.ropes[0].length_offset_right", "at most"]),
    ({"hoisting_ropes.count": 0}, ["hoisting_ropes.count", "positive"]),
    ({"hoisting_ropes.count": 50}, ["hoisting_ropes.count", "at most 12"]),
])
def test_bad_rope_sets_are_refused(upd, words):
    with pytest.raises(ScenarioError) as exc:
        Scenario.paper().with_updates(upd)
    for w in words:
        assert w in str(exc.value), str(exc.value)


def test_rope_set_toml_round_trip(tmp_path):
    text = ("[hoisting_ropes]\ncount = 2\ntension_balancing = false\n"
            "[[hoisting_ropes.ropes]]\nlength_offset = 0.001\n"
            "[[hoisting_ropes.ropes]]\ngroove_radius_offset = 1e-5\nlength_offset_right = 0.002\n")
    p = tmp_path / "s.toml"
    p.write_text(text)
    sc = Scenario.from_toml(p)
    hr = sc.hoisting_ropes
    assert hr.count == 2 and not hr.tension_balancing
    assert [(o.length_offset, o.groove_radius_offset) for o in hr.ropes] == [(0.001, 0.0),
                                                                            (0.0, 1e-5)]
    assert [(o.side_offset("left"), o.side_offset("right")) for o in hr.ropes] == [
        (0.001, 0.001), (0.0, 0.002)]
    sc.to_toml(tmp_path / "b.toml")
    assert Scenario.from_toml(tmp_path / "b.toml") == sc
    assert Scenario.paper().hoisting_ropes.count == 1
    assert Scenario.paper().hoisting_ropes.tension_balancing is True


# ------------------------------------------------------------------------------ dynamics
def test_equal_separate_ropes_are_the_equivalent_rope(small):
    """count = 3 without balancing (three rods of Q_a/3, rho/3 on one conveyance) and with
    balancing (the equivalent rope) against count = 1, 1 s of the trip (ramp and cruise).
    The three rods' equations sum to the one rod's exactly (linear in Q_a and rho; the same
    shape functions and lengths), so the runs differ only by where Newton stops: the
    tolerance 1e-8 m on q_C (about 1e-7 of its 0.08 m, 2e-10 of the conveyance's 60 m depth)
    is above the measured 1.7e-9 m with the scenario's Newton tolerance 1e-6."""
    sc, st = small
    one = _run(sc, st, 1.0)
    sep = _run(sc.with_updates({"hoisting_ropes.count": 3, **SEPARATE}), st, 1.0)
    bal = _run(sc.with_updates({"hoisting_ropes.count": 3}), st, 1.0)
    np.testing.assert_array_equal(bal.conveyance, one.conveyance)
    np.testing.assert_allclose(sep.conveyance, one.conveyance, rtol=0, atol=1e-8)
    y = np.column_stack([one.trip.l_left(one.t), one.trip.l_right(one.t)]) + one.conveyance
    ys = np.column_stack([sep.trip.l_left(sep.t), sep.trip.l_right(sep.t)]) + sep.conveyance
    np.testing.assert_allclose(ys, y, rtol=1e-9)
    # each rope a third of the side's tension, the sum the equivalent rope's
    Ts = sep.rope_sheave_tension
    assert Ts.shape == (one.t.size, 2, 3)
    np.testing.assert_allclose(Ts.sum(axis=2), one.sheave_tension, rtol=1e-6)
    np.testing.assert_allclose(sep.rope_conveyance_tension.sum(axis=2),
                               one.conveyance_tension, rtol=1e-6)
    np.testing.assert_allclose(Ts, Ts[:, :, :1].repeat(3, axis=2), rtol=1e-9)
    s = sep.summary()
    assert s["max_rope_tension_spread_sheave_left"] == pytest.approx(1.0, abs=1e-9)
    assert bal.rope_slip_margin == pytest.approx(one.sheave_slip_margin[:, None].repeat(3, 1))


def test_unequal_lengths_static_split(small, tmp_path):
    """Three ropes per side of unstretched lengths l + d_k, at rest (no travel); rope 0
    longer on both sides (length_offset), ropes 1 and 2 on one side each differently
    (length_offset_left / _right), so that the two sides split differently.

    Closed form (parallel springs on a rigid conveyance): rope k (EA_k = Q_a/3, rho_k = rho/3,
    unstretched hanging length L_k) carries T_k at the conveyance and T_k + rho_k g (L_k - x)
    at x below the sheave, so it stretches by
        Delta_k = int_0^L_k T(x)/EA_k dx = (T_k L_k + rho_k g L_k^2 / 2) / EA_k;
    every rope ends at the conveyance's depth y = L_k + Delta_k, hence
        T_k = EA_k (y - L_k) / L_k - rho_k g L_k / 2,
    and the conveyance's balance sum_k T_k = W = M_C g + P (P the balance rope's static pull,
    info["balance_load_left/right"]) gives
        y = (W + sum_k EA_k + g sum_k rho_k L_k / 2) / sum_k (EA_k / L_k).
    The sheave tension is T_k + rho_k g L_k. The static w of a linear rod is quadratic in x,
    which the 3-node elements hold exactly, so at t = 0 the split agrees to round-off (1e-9
    of the tension; measured 2e-13); over 0.5 s at rest it stays there to the start's small
    dynamic residue (the balance rope's NumPy static state in the Exudyn model; measured
    0.09 N, tolerance 2e-5 of the 2.5e4-4.3e4 N per rope). Per-rope slip margin: exp(mu alpha)
    min/max of rope k's two sheave tensions."""
    sc0, st = small
    d_side = {"left": np.array([0.001, 0.002, -0.003]), "right": np.array([0.001, -0.002, 0.0])}
    sc = sc0.with_updates({"trip.travel": 0.0, "hoisting_ropes.count": 3, **SEPARATE,
                           "hoisting_ropes.ropes": [
                               {"length_offset": 0.001},
                               {"length_offset_left": 0.002, "length_offset_right": -0.002},
                               {"length_offset_left": -0.003}]})
    sol = _run(sc, st, 0.5)
    hr, g, N = sc.hoisting_ropes, sc.g, 3
    T_conv, T_sheave = [], []
    for side, l0, Qa, rho, M in (("left", sc.trip.l_left_0, hr.Q_a_left, hr.rho_left,
                                  sc.conveyances.M_left),
                                 ("right", sc.trip.l_right_0, hr.Q_a_right, hr.rho_right,
                                  sc.conveyances.M_right)):
        EA, rk, L = Qa / N, rho / N, l0 + d_side[side]
        W = M * g + sol.info[f"balance_load_{side}"]
        y = (W + N * EA + 0.5 * g * rk * L.sum()) / (EA / L).sum()
        Tc = EA * (y - L) / L - 0.5 * rk * g * L
        T_conv.append(Tc)
        T_sheave.append(Tc + rk * g * L)
    T_conv, T_sheave = np.array(T_conv), np.array(T_sheave)
    assert np.ptp(T_conv[1]) > 5e3            # the split is far from equal on the short side
    np.testing.assert_allclose(sol.rope_conveyance_tension[0], T_conv, rtol=1e-9)
    np.testing.assert_allclose(sol.rope_sheave_tension[0], T_sheave, rtol=1e-9)
    np.testing.assert_allclose(sol.rope_conveyance_tension, T_conv[None].repeat(sol.t.size, 0),
                               rtol=2e-5)
    sh = sc.sheave
    lo, hi = T_sheave.min(axis=0), T_sheave.max(axis=0)
    np.testing.assert_allclose(sol.rope_slip_margin[0], math.exp(sh.mu_lining * sh.wrap_angle)
                               * lo / hi, rtol=1e-9)
    s = sol.summary()
    assert s["max_rope_tension_spread_conveyance_right"] == pytest.approx(
        T_conv[1].max() / T_conv[1].min(), rel=1e-4)
    # the per-rope channels survive the solution file and reach the xarray export
    from exuhoist import load
    sol.save(tmp_path / "s.npz")
    back = load(tmp_path / "s.npz")
    np.testing.assert_array_equal(back.rope_sheave_tension, sol.rope_sheave_tension)
    np.testing.assert_array_equal(back.rope_conveyance_tension, sol.rope_conveyance_tension)
    ds = sol.to_xarray()
    assert ds["hoisting_rope_conveyance_tension"].dims == ("time", "side", "hoisting_rope")
    np.testing.assert_array_equal(ds["hoisting_rope_slip_margin"].values, sol.rope_slip_margin)
    sol.plot(tmp_path / "loads.png")                 # the per-rope margins drawn
    assert (tmp_path / "loads.png").stat().st_size > 0


def test_groove_radius_offset_tension_rate(small):
    """Rope 0 in a groove of radius R + dR (dR = 5 mm), rope 1 in the nominal groove: at the
    cruise speed v the groove moves rope 0 at (1 + dR/R) v, so its unstretched length differs
    from rope 1's by delta(t) = sigma (dR/R) s(t) (sigma = -1 on the left, which pays in: rope
    0 shortens and tightens; +1 on the right: it lengthens and slackens).

    Closed form of the difference of the two ropes' tensions at the conveyance: each rope is a
    Kelvin-Voigt rod (T = EA_k (eps + zeta_v eps_dot)) ending at the common depth y, so with
    the quasi-static stretch of test_unequal_lengths_static_split,
        T_0 - T_1 = EA_k y (1/L_0 - 1/L_1) - rho_k g (L_0 - L_1)/2
                    + zeta_v EA_k y (L_1_dot/L_1^2 - L_0_dot/L_0^2),
    y = l(t) + q_C(t) from the run, L_k(t) = l(t) + d_k(t). The ropes' vibrations (the
    start-up rings the conveyance at about 2 Hz) are the same in both ropes up to their
    relative stiffness difference delta/L (below 1e-4 here), so they cancel in the difference.
    Over the cruise window 0.6-1.5 s the differences grow by 1.7 kN (left) and 8.5 kN (right);
    the run follows the closed form to 0.2 % of that growth (measured 0.03 % and 0.04 %;
    without the weight and damping terms the closed form misses by 0.55-0.6 %, so the
    tolerance tells them apart)."""
    sc0, st = small
    dR = 0.005
    sc = sc0.with_updates({"hoisting_ropes.count": 2, **SEPARATE,
                           "hoisting_ropes.ropes": [{"groove_radius_offset": dR}, {}]})
    sol = _run(sc, st, 1.5)
    tr, hr, g, R = sol.trip, sc.hoisting_ropes, sc.g, sc.sheave.R
    t = sol.t
    win = (t >= 0.6 - 1e-9)
    assert np.allclose(tr.v(t[win]), sc.trip.v_max)          # the cruise phase
    s, v = tr.s(t), tr.v(t)
    for j, (l, l_dot, sigma, Qa, rho) in enumerate((
            (tr.l_left(t), -v, -1.0, hr.Q_a_left, hr.rho_left),
            (tr.l_right(t), v, 1.0, hr.Q_a_right, hr.rho_right))):
        EA, rk = Qa / 2, rho / 2
        L0, L1 = l + sigma * dR / R * s, l
        L0_dot, L1_dot = l_dot + sigma * dR / R * v, l_dot
        y = l + sol.conveyance[:, j]
        cf = (EA * y * (1 / L0 - 1 / L1) - 0.5 * rk * g * (L0 - L1)
              + hr.zeta_v * EA * y * (L1_dot / L1 ** 2 - L0_dot / L0 ** 2))
        T = sol.rope_conveyance_tension[:, j]
        run = T[:, 0] - T[:, 1]
        growth = abs(cf[win][-1] - cf[win][0])
        assert growth > 1e3
        assert np.sign(cf[win][-1]) == -sigma            # left tighter, right slacker
        np.testing.assert_allclose(run[win], cf[win], rtol=0, atol=0.002 * growth)


def test_backends_agree_on_a_rope_set(small):
    """Three ropes with length and groove offsets, 0.3 s from rest (ramp), NumPy reference
    against Exudyn. The tolerance is the backends' agreement on the equivalent rope of the
    same hoist (measured over 0.5 s: q_C 1.26e-8 m, the side's tension 0.29 N; the set: the
    same 1.26e-8 m and 0.1 N per rope): q_C within 5e-8 m, each rope's tensions within
    0.5 N of about 3e4 N."""
    sc0, st = small
    sc = sc0.with_updates({"hoisting_ropes.count": 3, **SEPARATE, "hoisting_ropes.ropes": [
        {"groove_radius_offset": 0.005}, {"length_offset": 0.002},
        {"length_offset": -0.002, "groove_radius_offset": -0.003}]})
    ref = simulate(sc, t_end=0.3, backend="numpy", progress=False, static=st)
    exu = _run(sc, st, 0.3)
    np.testing.assert_allclose(ref.conveyance, exu.conveyance, rtol=0, atol=5e-8)
    for name in ("rope_sheave_tension", "rope_conveyance_tension"):
        a, b = getattr(ref, name), getattr(exu, name)
        assert a.shape == b.shape == (exu.t.size, 2, 3)
        np.testing.assert_allclose(a, b, rtol=0, atol=0.5)
    assert np.ptp(ref.rope_conveyance_tension[-1, 1]) > 5e3      # far from an equal split
    np.testing.assert_allclose(ref.sheave_tension, ref.rope_sheave_tension.sum(axis=2),
                               rtol=1e-12)
