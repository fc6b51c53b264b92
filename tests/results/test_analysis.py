"""Post-processing (exuhoist.results.analysis) against closed forms and hand-built synthetic runs."""
import numpy as np
import pytest

import exuhoist
from cases import synthetic
from exuhoist.results import analysis as A
from exuhoist.results.solution import BalanceRopeHistory, Solution

QA, RHO, M = 1.097e8, 6.42, 1.0e4
C = np.sqrt(QA / RHO)


# -- natural frequencies ----------------------------------------------------------------------
def test_end_mass_roots_limits():
    a = np.array([1e-10, 1e-4, 1e-2])
    x = A.end_mass_rope_roots(a, 1)[:, 0]
    # x tan x = a, x^2 (1 + x^2/3) ~ a  ->  x ~ sqrt(a) (1 - a/6)
    np.testing.assert_allclose(x, np.sqrt(a) * (1 - a / 6), rtol=1e-4)
    x = A.end_mass_rope_roots(np.array([1e6, 1e9]), 3)
    np.testing.assert_allclose(x, (np.arange(3) + 0.5) * np.pi * np.ones((2, 1)), rtol=1e-5)
    x = A.end_mass_rope_roots(np.geomspace(1e-8, 1e8, 200), 4)
    a = np.geomspace(1e-8, 1e8, 200)[:, None]
    resid = x * np.sin(x) - a * np.cos(x)          # x tan x = a without the poles
    assert np.all(np.abs(resid) < 1e-12 * (x + a))
    np.testing.assert_allclose((x * np.tan(x))[:, 0], a[:, 0], rtol=1e-8)
    assert np.all(np.diff(x, axis=1) > 0)


def test_rope_frequency_spring_mass_and_fixed_free_limits():
    l = 0.5                                          # rope mass 3.2 kg << 10 t: a spring
    w = A.rope_end_mass_omega(l, QA, RHO, M, 1)[0]
    assert w == pytest.approx(np.sqrt(QA / (l * M)), rel=2e-4)
    l = 5000.0                                       # rope mass 32 t; huge l: fixed-free rod
    w = A.rope_end_mass_omega(l, QA, RHO, 1.0, 2)
    np.testing.assert_allclose(w, np.array([0.5, 1.5]) * np.pi * C / l, rtol=1e-4)


@pytest.mark.parametrize("l, f1", [(10.0, 5.266), (100.0, 1.649), (500.0, 0.708), (910.0, 0.504)])
def test_rope_frequency_tabulated(l, f1):
    f = A.rope_end_mass_omega(np.array([l]), QA, RHO, M, 2)[0] / (2 * np.pi)
    assert f[0] == pytest.approx(f1, abs=1.5e-3)
    assert f[1] > 2.5 * f[0]


def test_trip_frequencies_and_crossings():
    sc = exuhoist.Scenario.paper()
    t = np.linspace(0, sc.t_end, 301)
    h = A.hoisting_rope_omega(sc, t)
    assert h["left"][0, 0] / (2 * np.pi) == pytest.approx(0.504, abs=2e-3)
    assert h["right"][-1, 0] / (2 * np.pi) == pytest.approx(0.504, abs=2e-3)
    hb = A.hoisting_rope_omega(sc, t, branch_mass=True)
    assert np.all(hb["left"] < h["left"]) and np.all(hb["right"] < h["right"])
    b = A.balance_rope_omega(sc, t)
    L_left, L_right = A.balance_rope_branch_lengths(sc, t)
    np.testing.assert_allclose(L_left + L_right, sc.balance_rope.length)
    np.testing.assert_allclose(b["right"][:, 0], 0.5 * np.pi * C / L_right)
    np.testing.assert_allclose(b["left"][:, 1], 3 * b["left"][:, 0])
    cr = A.resonance_crossings(sc, ropes=("hoisting_left", "hoisting_right"), multiples=(1,))
    trip = exuhoist.Trip(sc)
    cruise = [c for c in cr if 8.0 < c["t"] < 150.0]
    assert len(cruise) == 2
    for c in cruise:   # at the crossing the rope frequency equals k v / R = 0.764 Hz
        side = c["rope"].split("_")[1]
        w = A.hoisting_rope_omega(sc, np.array([c["t"]]), 1)[side][0, 0]
        assert w == pytest.approx(float(trip.excitation_frequency(c["t"])), rel=1e-7)
        assert c["f"] == pytest.approx(2 * 6.0 / 2.5 / (2 * np.pi), rel=1e-7)
    # symmetric trip, equal ropes: the two crossings are mirror images in time
    assert cruise[0]["t"] + cruise[1]["t"] == pytest.approx(sc.t_end, abs=1e-6)
    cb = A.campbell(sc)
    assert cb.f_excitation.shape == (cb.t.size, 2)
    np.testing.assert_allclose(cb.f_excitation[:, 1], 2 * cb.f_excitation[:, 0])


def test_branch_lengths_of_a_run_match_the_estimate():
    sol, _ = synthetic(t_end=20.0, ds=0.5)
    L_left, L_right = A.branch_lengths(sol)
    E_left, E_right = A.balance_rope_branch_lengths(sol.scenario, sol.t)
    # the lowest node is within ds/2 of the lowest point; the synthetic branch's sideways offset
    # (<= 0.3 m) jumps at the bend, adding at most 0.3 m of polyline
    np.testing.assert_allclose(L_left, E_left, atol=0.3 + 0.25)
    np.testing.assert_allclose(L_left + L_right, sol.scenario.balance_rope.length, atol=0.2)
    assert np.ptp(L_left) == pytest.approx(np.ptp(E_left), abs=0.5)


# -- signals ----------------------------------------------------------------------------------
def test_envelope_and_resonance_time_gaussian():
    t = np.arange(0, 150, 0.05)
    t_peak, width, a = 83.0, 9.0, 0.04
    env = a * np.exp(-0.5 * ((t - t_peak) / width) ** 2)
    x = 0.5 - 0.004 * t + env * np.sin(2 * np.pi * 0.76 * t)   # slow drift + modulated tone
    e = A.envelope(t, x)
    inner = (t > 20) & (t < 130)
    np.testing.assert_allclose(e[inner], env[inner], atol=0.03 * a)
    tr, amp = A.resonance_time(t, x)
    assert tr == pytest.approx(t_peak, abs=0.5)
    assert amp == pytest.approx(a, rel=0.03)
    tr2, _ = A.resonance_time(t, x, window=(0, 60))            # restricted window: its edge
    assert tr2 == pytest.approx(60.0, abs=0.1)
    em = A.envelope(t, x, method="max", smooth=2.0)
    assert np.max(em) == pytest.approx(a, rel=0.03)


def test_a_peak_on_the_window_edge_is_no_resonance():
    """The Gaussian-modulated tone peaks at 83 s: searched over the whole record it is found
    there; searched up to 60 s the envelope is largest at the window's end (still rising), which
    is no peak: NaN with a note naming the edge; a record that ends at 70 s while the envelope
    still rises likewise (searched up to 65 s: the high-pass's edge, 5 s, is left out)."""
    t = np.arange(0, 150, 0.05)
    x = 0.04 * np.exp(-0.5 * ((t - 83.0) / 9.0) ** 2) * np.sin(2 * np.pi * 0.76 * t)
    tr, amp, note = A.resonance_peak(t, x)
    assert tr == pytest.approx(83.0, abs=0.5) and note == ""
    tr, amp, note = A.resonance_peak(t, x, window=(0, 60))
    assert np.isnan(tr) and np.isnan(amp) and "largest at its end, t = 60 s" in note
    short = t <= 70.0
    tr, _, note = A.resonance_peak(t[short], x[short])
    assert np.isnan(tr) and "largest at its end, t = 65 s" in note


def test_highpass_keeps_vibration_removes_drift_and_skips_steps():
    t = np.arange(0, 158, 0.05)
    tone = 0.01 * np.sin(2 * np.pi * 0.38 * t + 0.3)
    drift = 0.8 - 0.8 * t / 158 + 0.1 * (t / 158) ** 2
    h = A.highpass(t, drift + tone)
    inner = (t > 20) & (t < 138)
    np.testing.assert_allclose(h[inner], tone[inner], atol=2e-3 * 0.01 + 1e-5)
    # a quasi-static step (acceleration ends at 8 s) rings for about one cutoff period only:
    # searched from 16 s on, the resonance at 60 s is found
    q = drift + 0.06 * (t < 8) + 0.005 * np.exp(-0.5 * ((t - 60) / 8) ** 2) * np.sin(4.8 * t)
    assert A.resonance_time(t, q, window=(16, 142))[0] == pytest.approx(60.0, abs=0.5)


def test_dominant_frequency_and_spectrogram():
    t = np.arange(0, 160, 0.05)
    rng = np.random.default_rng(1)
    x = 0.3 * np.sin(2 * np.pi * 0.38 * t + 0.4) + 0.05 * np.sin(2 * np.pi * 1.3 * t) \
        + 0.02 * rng.standard_normal(t.size) + 0.001 * t
    f = A.dominant_frequency(t, x, 100.0, 140.0)
    assert f == pytest.approx(0.38, abs=0.25 / 40.0)
    assert A.dominant_frequency(t, x, 100.0, 140.0, fmin=0.8) == pytest.approx(1.3, abs=0.01)
    # a large slow swing (0.02 Hz, below the band) does not pass for a peak at fmin
    drift = x + 3.0 * np.sin(2 * np.pi * 0.02 * t)
    assert A.dominant_frequency(t, drift, 100.0, 140.0) == pytest.approx(0.38, abs=0.25 / 40.0)
    fr, tc, S = A.time_frequency(t, x)
    assert fr.max() <= 2.0 and S.shape == (fr.size, tc.size)
    assert tc[0] >= t[0] and tc[-1] <= t[-1]
    ridge = fr[np.argmax(S, axis=0)]
    np.testing.assert_allclose(ridge, 0.38, atol=0.03)
    assert np.median(S.max(axis=0)) == pytest.approx(0.3, rel=0.15)   # amplitude scaling


# -- observation points and loop swing ----------------------------------------------------------
def test_observation_points_follow_height_not_nodes():
    sol, truth = synthetic(t_end=40.0)
    obs = A.observation_points(sol)
    assert obs.y == pytest.approx(-20.0)
    lx, lz, rx = truth(sol.t, -20.0)
    np.testing.assert_allclose(obs.left_x, lx, atol=1e-9)
    np.testing.assert_allclose(obs.left_z, lz, atol=1e-9)      # the static Z offset removed
    np.testing.assert_allclose(obs.right_x, rx, atol=1e-9)
    np.testing.assert_allclose(obs.right_z, 0.0, atol=1e-12)
    # velocity: central differences of the displacement, vs the analytic derivative
    h = 1e-6
    vx = (truth(sol.t + h, -20.0)[0] - truth(sol.t - h, -20.0)[0]) / (2 * h)
    inner = slice(1, -1)
    np.testing.assert_allclose(obs.left_vx[inner], vx[inner], atol=0.01 * np.abs(vx).max())
    # a node-following reading would be wrong: the material runs 6 m/s past the point
    j = np.argmin(np.abs(sol.balance_rope.r[0, :, 1] + 20.0))
    node = sol.balance_rope.r[:, j, 0] - sol.balance_rope.r[0, j, 0]
    assert np.max(np.abs(node - lx)) > 0.05


def test_observation_height_depth_and_explicit_static():
    sol, truth = synthetic(t_end=10.0)
    obs = A.observation_points(sol, depth=10.0, static=sol.balance_rope.r[0])
    np.testing.assert_allclose(obs.left_x, truth(sol.t, -10.0)[0], atol=1e-9)
    # a run that does not start at the static state uses the stored static shape
    late, truth2 = synthetic(t_end=30.0, t0=20.0)
    ref, _ = synthetic(t_end=0.0)
    from exuhoist.results.solution import BalanceRopeState
    late.static = BalanceRopeState(s=ref.balance_rope.s, r=ref.balance_rope.r[0],
                                   phi=ref.balance_rope.phi[0])
    obs = A.observation_points(late)
    np.testing.assert_allclose(obs.left_x, truth2(late.t, -20.0)[0], atol=1e-9)


def test_lateral_extremes_known_swing():
    amp = (0.3, 0.2, 0.15)
    sol, _ = synthetic(t_end=20.0, amp=amp, ds=0.25)
    # read at the nodes: the synthetic swing jumps from g = 1 on the branches to the static
    # bend, where any interpolant between the nodes overshoots
    ext = A.lateral_extremes(sol, spacing=None)
    w = 2 * np.pi * np.array([0.38, 0.5, 0.7])
    t = sol.t
    # largest dX: the lowest steep point of either branch (g -> 1 there); the bend itself is
    # static, read by height with a chord error <= ds^2 / (8 a) / sin(63 deg) = 0.007 m
    gl = np.maximum(amp[0] * np.sin(w[0] * t), amp[2] * np.sin(w[2] * t))
    np.testing.assert_allclose(ext.x_right, np.maximum(gl, 0.0), atol=0.01)
    gm = np.minimum(amp[0] * np.sin(w[0] * t), amp[2] * np.sin(w[2] * t))
    np.testing.assert_allclose(ext.x_left, np.minimum(gm, 0.0), atol=0.01)
    z = amp[1] * np.sin(w[1] * t)
    np.testing.assert_allclose(ext.z_front, np.maximum(z, 0.0), atol=0.02 * amp[1])
    np.testing.assert_allclose(ext.z_back, np.minimum(z, 0.0), atol=0.02 * amp[1])
    assert np.all(ext.y_z_front[z > 0.05] < 0.0)
    for spacing in (None, A.LOOP_SPACING):
        whole = A.lateral_extremes(sol, spacing=spacing)
        chunked = A.lateral_extremes(sol, chunk_points=7 * sol.balance_rope.r.shape[1],
                                     spacing=spacing)
        np.testing.assert_allclose(chunked.x_left, whole.x_left, rtol=0, atol=1e-12)
        np.testing.assert_allclose(chunked.z_front, whole.z_front, rtol=0, atol=1e-12)
        if spacing is None:
            np.testing.assert_array_equal(chunked.y_z_front, whole.y_z_front)
    # the static state itself has no displacement, whichever height reference
    for ref in ("absolute", "loop"):
        e0 = A.lateral_extremes(sol, reference=ref)
        assert abs(e0.x_right[0]) < 1e-12 and abs(e0.z_back[0]) < 1e-12


def _smooth_swing(node_s, t, s_peak=12.4, width=1.5, amp=0.2, w=2.0):
    """Solution whose left branch (X = 0, straight down from the attachment) swings as
    dX = amp sin(w t) exp(-((s - s_peak) / width)^2) at its material points s, on a U of the
    paper geometry (half circle of radius S_c/2 below the branches); nodes at ``node_s``."""
    sc = exuhoist.Scenario.paper()
    L, H, Sc = sc.balance_rope.length, sc.geometry.H, sc.geometry.S_c
    a = 0.5 * Sc
    d = 0.5 * (L - H - np.pi * a)
    sig = np.asarray(node_s, float)
    ang = np.clip((sig - d) / a, 0.0, np.pi)
    Y = np.where(sig <= d, -sig, np.where(sig < d + np.pi * a, -d - a * np.sin(ang),
                                          -d + (sig - d - np.pi * a)))
    X = np.where(sig <= d, 0.0, np.where(sig < d + np.pi * a, a - a * np.cos(ang), Sc))
    bump = amp * np.exp(-((sig - s_peak) / width) ** 2)
    r = np.zeros((t.size, sig.size, 3))
    r[..., 0] = X[None] + np.sin(w * t)[:, None] * bump[None]
    r[..., 1] = Y[None]
    nt = t.size
    return Solution(scenario=sc, t=t, conveyance=np.zeros((nt, 2)),
                    balance_rope=BalanceRopeHistory(s=sig, r=r, phi=np.zeros((nt, sig.size))),
                    end_twist_rate=np.zeros((nt, 2)), rbrsd_slip=np.zeros((nt, 2)),
                    rbrsd_torque=np.zeros((nt, 2)), backend="synthetic")


def test_lateral_extremes_do_not_depend_on_the_nodes():
    """The same smooth swing on meshes of 0.8 and 0.4 m (each shifted against the bump): read
    along the rope every 5 cm, the right extreme converges to the closed form
    max(amp sin(w t), 0) (the bump's peak lies on the straight branch, where dX at the same
    height is the material dX) within the cubic spline's bound 5/384 h^4 max|f^(4)|,
    max|f^(4)| = 12 amp / width^4 (1.3 % of amp for h = 0.8 m, 0.08 % for 0.4 m, above the
    5 cm reading's own floor amp (0.025 / 1.5)^2 = 0.03 %), falling by more than 3 for the
    halving; read at the nodes the 0.8 m mesh misses the peak by 1 - exp(-(0.37 / 1.5)^2) = 6 %."""
    t = np.linspace(0.0, 3.0, 61)
    L = exuhoist.Scenario.paper().balance_rope.length
    amp = 0.2
    truth = np.maximum(amp * np.sin(2.0 * t), 0.0)
    err = []
    for h in (0.8, 0.4):
        nodes = np.concatenate([[0.0], np.arange(0.03, L - h, h), [L]])
        ext = A.lateral_extremes(_smooth_swing(nodes, t, amp=amp))
        err.append(np.abs(ext.x_right - truth).max())
        assert np.abs(ext.y_x_right[truth > 0.05] + 12.4).max() < 0.05
    for h, e in zip((0.8, 0.4), err):
        assert e < 5.0 / 384.0 * h ** 4 * 12.0 * amp / 1.5 ** 4 + 3e-4 * amp, err
    assert err[0] / err[1] > 3.0, err
    nodes = np.concatenate([[0.0], np.arange(0.03, L - 0.8, 0.8), [L]])
    at_nodes = A.lateral_extremes(_smooth_swing(nodes, t, amp=amp), spacing=None)
    assert np.max(truth - at_nodes.x_right) > 0.05 * amp        # the nodes miss the peak


def test_bend_excluded_from_lateral_measure():
    sol, _ = synthetic(t_end=1.0, amp=(0.0, 0.0, 0.0))
    # lift the whole loop by 3 cm: read by height at the bend this would be ~0.4 m of X motion
    sol.balance_rope.r[1:, :, 1] += 0.03
    ext = A.lateral_extremes(sol)
    assert np.nanmax(np.abs(ext.x_right[1:])) < 0.03
    dX, dZ, Y = A.loop_displacements(sol)
    low = Y[1] < A.bend_top(sol.balance_rope.r[0])
    assert np.all(np.isnan(dX[1][low])) and np.all(np.isnan(dZ[1][low]))
    assert np.isfinite(dX[1][(Y[1] < -5.0) & ~low]).all()


def test_summary_keys_and_table():
    sol, _ = synthetic(t_end=60.0, dt=0.1, ds=0.25)
    # the synthetic swing jumps at the branch-bend junction: its extremes read at the nodes
    s = A.summary(sol, extremes=A.lateral_extremes(sol, spacing=None))
    keys = {"resonance_time_left", "resonance_time_right", "resonance_amplitude_left",
            "predicted_resonance_left", "predicted_resonance_right_branch",
            "peak_conveyance_left", "peak_conveyance_right", "peak_twist_rate_left",
            "peak_twist_rate_right", "max_inplane_swing", "t_max_inplane_swing",
            "max_outofplane_swing", "t_max_outofplane_swing", "dominant_frequency_left_obs_x",
            "max_twist", "t_max_twist"}
    assert keys <= set(s)
    # the Gaussian-modulated 0.76 Hz left conveyance signal peaks at 0.6 t_end = 36 s
    assert s["resonance_time_left"] == pytest.approx(36.0, abs=0.5)
    assert abs(s["peak_conveyance_left"]) == pytest.approx(0.02, rel=0.05)
    assert abs(s["peak_conveyance_change_left"]) == pytest.approx(0.02, rel=0.05)
    sol.info["q_CL0"] = 0.5                          # a stored static part is subtracted
    assert A.summary(sol)["peak_conveyance_change_left"] == pytest.approx(-0.5, abs=0.021)
    assert abs(s["peak_twist_rate_left"]) == pytest.approx(0.1, rel=1e-3)
    assert abs(s["max_inplane_swing"]) == pytest.approx(0.3 * (1 - 0.5 / 50), rel=0.03)
    assert s["dominant_frequency_left_obs_x"] == pytest.approx(0.38, abs=0.03)
    assert abs(s["max_twist"]) == pytest.approx(0.01, rel=0.01)
    text = A.format_summary(s)
    assert "resonance_time_left" in text and "Hz" in text and len(text.splitlines()) == len(s) + 2


def test_closest_times():
    idx, inside = A.closest_times(np.arange(0, 10, 0.5), [3.2, 117.0])
    assert list(idx) == [6, 19] and list(inside) == [True, False]


def test_branch_clearance_straight_u_and_known_swing():
    """A static U (branches 2.5 m apart) has clearance S_c; with the branches swinging towards
    each other the clearance equals a brute-force minimum over the analytic shapes (pairs more
    than min_arc apart along the rope), and the height of the pair is at the bottom of the
    admissible range."""
    sol0, _ = synthetic(t_end=1.0, dt=0.5, amp=(0.0, 0.0, 0.0), z_slope=0.0)
    cl = A.branch_clearance(sol0)
    assert np.allclose(cl.distance, 2.5, atol=1e-9)
    f = 0.5
    sol, _ = synthetic(t_end=2.0, dt=0.1, amp=(1.0, 0.0, -1.2), freq=(f, f, f), z_slope=0.0)
    cl = A.branch_clearance(sol, min_arc=6.0)
    sc = sol.scenario
    L, H, Sc = sc.balance_rope.length, sc.geometry.H, sc.geometry.S_c
    a = 0.5 * Sc
    yc = -0.5 * (L - H - np.pi * a)
    trip = exuhoist.Trip(sc)
    for k, tq in enumerate(sol.t):
        sq = float(trip.s(tq))
        amp = np.sin(2 * np.pi * f * tq)
        y = np.linspace(yc, 0.0, 3301)
        xl = 1.0 * amp * (sq - y) / (sq - yc)
        xr = Sc - 1.2 * amp * (H - sq - y) / (H - sq - yc)
        arc = (y[:, None] - yc) + (y[None, :] - yc) + np.pi * a   # left at y1, right at y2
        D = np.hypot(xr[None, :] - xl[:, None], y[None, :] - y[:, None])
        D[arc <= 6.0] = np.inf
        # whole segment pairs are kept or dropped by the arc distance of their closest points,
        # so at the min_arc boundary the result can sit up to (d gap / d y) x ds = 2.2/33 x 0.5 m
        # above the constrained minimum; away from it the two agree to round-off
        assert D.min() - 1e-3 <= cl.distance[k] <= D.min() + 0.035, tq   # 1 cm truth grid
    i = int(np.argmin(cl.distance))
    assert cl.distance[i] < 0.5 and cl.y[i] < yc + 2.0          # just above the bend


def test_branch_clearance_broad_phase_gives_the_all_pairs_minimum():
    """The grid broad phase (pairs closer than 2 reach) changes the cost, not the result: the
    same closest pairs as the search over all pairs (reach = 0 always falls back to it), for
    a swing that brings the branches from 2.5 m to touching. Where the closest pair is unique
    (the branches swung together, not parallel) it is the same pair."""
    sol, _ = synthetic(t_end=2.0, dt=0.1, amp=(1.0, 0.0, -1.2), freq=(0.5, 0.5, 0.5),
                       z_slope=0.0)
    fast, full = A.branch_clearance(sol), A.branch_clearance(sol, reach=0.0)
    assert np.nanmin(fast.distance) < 0.5 < 2.0 < np.nanmax(fast.distance)
    assert np.array_equal(fast.distance, full.distance, equal_nan=True)
    close = full.distance < 2.0
    assert close.sum() > 5
    for name in ("y", "s1", "s2"):
        assert np.array_equal(getattr(fast, name)[close], getattr(full, name)[close]), name


def test_summary_reports_contact():
    sol, _ = synthetic(t_end=2.0, dt=0.1, amp=(1.4, 0.0, -1.2), freq=(0.5, 0.5, 0.5), z_slope=0.0)
    summ = A.summary(sol)
    assert summ["min_branch_clearance"] < 0.04
    assert 0.0 < summ["t_first_branch_contact"] <= summ["t_min_branch_clearance"] + 1e-9
