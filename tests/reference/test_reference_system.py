"""The coupled NumPy reference hoist (reference/system.py, reference/run.py; MODEL.md s.1-6).

Most checks use a small hoist (40 m between the attachments, 27 balance-rope elements); the
paper case runs 2 s (fast) and 10 s (slow, with a longer fine part V covering the loop's path).
"""
import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cases import AT_REST, SMALL, small
from exuhoist.model.scenario import Scenario
from exuhoist.results.solution import load
from exuhoist.reference.genalpha import GeneralizedAlpha
from exuhoist.reference.run import simulate, make_integrator
from exuhoist.reference.system import HoistSystem, first_frequency, resonance_crossings
from exuhoist import NumpyBackend

class ExcitedFixedTrip:
    """No hoisting (s = v = a = 0), sheave excitation e = A0 sin(w t) (rope-only checks)."""

    def __init__(self, A0, w):
        self.A0, self.w = A0, w

    s = v = a = staticmethod(lambda t: 0.0 * np.asarray(t, float))

    def excitation(self, t):
        return self.A0 * np.sin(self.w * t)

    def excitation_rate(self, t):
        return self.A0 * self.w * np.cos(self.w * t)

    def excitation_acceleration(self, t):
        return -self.A0 * self.w ** 2 * np.sin(self.w * t)


# ------------------------------------------------------------------------- jacobians
def test_jacobians_match_finite_differences():
    S = HoistSystem(small())
    ini = S.initial_state()
    rng = np.random.default_rng(1)
    q = ini.q + 1e-3 * rng.standard_normal(S.n)
    v = 0.1 * rng.standard_normal(S.n)
    acc = rng.standard_normal(S.n)
    t, h = 1.3, 1e-6                       # t inside the acceleration phase: v, a, e all != 0
    dq = rng.standard_normal(S.n)
    K, C = S.force_jacobians(q, v, t)
    fd = (S.force(q + h * dq, v, t) - S.force(q - h * dq, v, t)) / (2 * h)
    assert np.abs(K @ dq - fd).max() <= 1e-7 * np.abs(fd).max()
    fd = (S.force(q, v + h * dq, t) - S.force(q, v - h * dq, t)) / (2 * h)
    assert np.abs(C @ dq - fd).max() <= 1e-7 * np.abs(fd).max()
    fd = (S.mass(q + h * dq, t) @ acc - S.mass(q - h * dq, t) @ acc) / (2 * h)
    assert np.abs(S.mass_jacobian(q, acc, t) @ dq - fd).max() <= 1e-5 * np.abs(fd).max()
    G = S.constraint_jacobian(q, t)
    fd = (S.constraint(q + h * dq, t) - S.constraint(q - h * dq, t)) / (2 * h)
    np.testing.assert_allclose(G @ dq, fd, atol=1e-8)
    fd = (S.constraint(q, t + h) - S.constraint(q, t - h)) / (2 * h)
    np.testing.assert_allclose(S.constraint_dt(q, t), fd, atol=1e-7)
    assert abs(S.constraint_dt(q, t)[3]) > 0.1          # rheonomic attachments
    d = 1e-4
    g2 = (S.constraint(q + d * v, t + d) - 2 * S.constraint(q, t)
          + S.constraint(q - d * v, t - d)) / d ** 2
    np.testing.assert_allclose(S.constraint_acc_rhs(q, v, t), -g2, atol=1e-5)


def test_rope_lengths_and_signs():
    S = HoistSystem(small())
    l, ld, ldd = S.lengths(1.0)                   # accelerating: v = 0.75, a = 0.75
    np.testing.assert_allclose(l, [60.0 - 0.375, 10.0 + 0.375])
    np.testing.assert_allclose(ld, [-0.75, 0.75])   # left pays in (rod3: l_dot < 0)
    np.testing.assert_allclose(ldd, [-0.75, 0.75])


# ------------------------------------------------------------------------- static start
def test_static_initial_state_is_equilibrium():
    S = HoistSystem(small(**AT_REST))
    ini = S.initial_state()
    q, v = ini.q, ini.v
    assert np.abs(S.constraint(q, 0.0)).max() < 1e-12
    f = S.force(q, v, 0.0)
    f[S.i_twist] -= ini.end_torques                   # RBRSD torques hold the end twists
    G = S.constraint_jacobian(q, 0.0).toarray()
    lam, *_ = np.linalg.lstsq(G.T, -f, rcond=None)
    r = f + G.T @ lam
    assert np.abs(r).max() < 1e-6 * np.abs(f).max()
    # the attachments' vertical multipliers are minus the balance-rope loads on the conveyances
    np.testing.assert_allclose(-lam[[3, 6]], ini.P, rtol=1e-9)
    br = S.scenario.balance_rope
    # loads ~ weight of each hanging branch (left 5 m, right 45 m of a 50 m rope)
    np.testing.assert_allclose(ini.P, br.rho * S.scenario.g * np.array([5.0, 45.0]), rtol=0.01)
    # conveyance static displacement = rod3 static with M_C g + P at the end
    kL = S.scenario.hoisting_ropes.Q_a_left / 60.0
    np.testing.assert_allclose(ini.q_C0[0] - S.rope_L.static_displacement(60.0)[-1], ini.P[0] / kL,
                               rtol=1e-9)


def test_stays_at_rest_without_travel_and_excitation():
    sc = small(**AT_REST)
    sol = simulate(sc, 1.0, progress=False)
    assert sol.t[-1] == pytest.approx(1.0)
    assert np.abs(sol.conveyance - sol.conveyance[0]).max() < 1e-9
    assert np.abs(sol.balance_rope.r - sol.balance_rope.r[0]).max() < 1e-7
    assert np.abs(sol.balance_rope.phi - sol.balance_rope.phi[0]).max() < 1e-7
    assert np.abs(sol.end_twist_rate).max() < 1e-7
    assert np.abs(sol.hoisting_left - sol.hoisting_left[0]).max() < 1e-9


# ------------------------------------------------------------------------- ropes vs rod3
def _rod3_only(rope, lengths, e_fun, P, q0, t_eval):
    """Independent implicit (Radau, exact Jacobian) integration of rod3.constrained, first-order
    form, with the load P on the conveyance."""
    k = rope.ndof - 1

    def parts(t):
        l, ld, ldd = lengths(t)
        e, ed, edd = e_fun(t)
        M, C, K, F = rope.constrained(l, ld, ldd, e, ed, edd)
        F = F.copy()
        F[-1] += P
        Mi = np.linalg.inv(M)
        return Mi, C, K, F

    def rhs(t, y):
        Mi, C, K, F = parts(t)
        return np.concatenate([y[k:], Mi @ (F - C @ y[k:] - K @ y[:k])])

    def jac(t, y):
        Mi, C, K, _ = parts(t)
        return np.block([[np.zeros((k, k)), np.eye(k)], [-Mi @ K, -Mi @ C]])

    y0 = np.concatenate([q0[1:], np.zeros(k)])
    return solve_ivp(rhs, (0, t_eval[-1]), y0, t_eval=t_eval, rtol=1e-8, atol=1e-11,
                     method="Radau", jac=jac).y[k - 1]


@pytest.mark.parametrize("moving", [pytest.param(False, marks=pytest.mark.slow), True])
def test_hoisting_ropes_match_rod3_only_model(moving):
    """Balance rope decoupled (couple_balance_rope=False): the conveyances are the rod3 model
    with the static balance-rope load. Fixed length with sheave excitation (1.8 Hz, A0 = 1 cm),
    or the small trip (2 m travel) with the trip's excitation."""
    sc = small(**{"hoisting_ropes.zeta_v": 0.002})
    trip = None if moving else ExcitedFixedTrip(0.01, 2 * np.pi * 1.8)
    S = HoistSystem(sc, trip=trip, couple_balance_rope=False)
    sol = simulate(sc, 1.0, progress=False, h=0.005, output_interval=0.01, backend=NumpyBackend(system=S))
    e_fun = lambda t: (float(S.trip.excitation(t)), float(S.trip.excitation_rate(t)),
                       float(S.trip.excitation_acceleration(t)))
    for k, rope in enumerate((S.rope_L, S.rope_R)):
        lengths = lambda t, k=k: tuple(x[k] for x in S.lengths(t))
        q0 = sol.hoisting_left[0] if k == 0 else sol.hoisting_right[0]
        ref = _rod3_only(rope, lengths, e_fun, S.P[k], q0, sol.t)
        dyn = ref - ref[0]
        assert np.abs(dyn).max() > 1e-3                 # a real response
        err = np.abs(sol.conveyance[:, k] - ref).max()
        assert err < 0.015 * np.abs(dyn).max(), (k, err, np.abs(dyn).max())


@pytest.mark.slow
def test_second_order_in_h_across_the_acceleration_jump():
    """Coupled system (friction on, mu = 0.1), small triangular trip over 2 s: the trip's
    acceleration jumps from +a to -a at t = 1.633 s (off the step grid). Errors against h/4
    fall by ~4-5 per halving of h before AND after the jump (run.py ends a step on the jump with
    the left-limit forcing and carries acc_n, a_n across it; without that: order 1 after it)."""
    sc = small()
    sols = {h: simulate(sc, 2.0, progress=False, h=h, output_interval=0.02)
            for h in (0.02, 0.01, 0.005)}
    ref = sols[0.005]
    i_jump = 82                                   # first output after t = 1.633 s
    err = {}
    for h in (0.02, 0.01):
        e = np.abs(sols[h].conveyance[:, 0] - ref.conveyance[:, 0])
        eb = np.abs(sols[h].balance_rope.r - ref.balance_rope.r).max(axis=(1, 2))
        err[h] = (max(e[:i_jump].max(), eb[:i_jump].max()),
                  max(e[i_jump:].max(), eb[i_jump:].max()))
    # exact order 2 against an h/4 reference: ratio (1 - 1/16) / (1/4 - 1/16) = 5
    assert err[0.02][0] / err[0.01][0] > 3.5, err
    assert err[0.02][1] / err[0.01][1] > 3.5, err
    # a step ends on the jump (t_acc = sqrt(2 travel / a_max)), outputs stay on the grid
    from exuhoist.reference.run import _events
    from exuhoist.model.trip import Trip
    ev = _events(Trip(sc), 3.0)
    assert len(ev) == 1 and ev[0] == pytest.approx(np.sqrt(2.0 / 0.75))
    np.testing.assert_allclose(sols[0.01].t, np.arange(101) * 0.02, atol=1e-12)
    assert sols[0.01].info["steps"] == 201          # 200 regular steps + the split one


# ------------------------------------------------------------------------- energy
def test_energy_conserved_without_damping_and_friction():
    """Free vibration at rest (no travel, A0 = 0, zeta = 0, mu = 0, rho_inf = 1): total
    energy (ropes, conveyances, balance rope with rotary inertia) is conserved to O(h^2)."""
    sc = small(**AT_REST, **{"hoisting_ropes.zeta_v": 0.0, "balance_rope.zeta_B": 0.0,
                             "rbrsd.mu": 0.0})
    S = HoistSystem(sc)
    ini = S.initial_state()
    v0 = np.zeros(S.n)
    v0[S.iL] = np.linspace(0.0, 0.05, S.nw)          # conveyance moving down at 5 cm/s
    vb = v0[S.iB].reshape(-1, 8)
    vb[1:-1, 0] = 0.2                                  # lateral swing of the interior nodes
    vb[1:-1, 2] = 0.1                                  # out of plane
    vb[:, 3] = 0.5                                     # spin (rotary inertia, free ends)
    vb[0, 1] = -0.05                                   # left end follows the conveyance
    assert np.abs(S.constraint_jacobian(ini.q, 0) @ v0).max() < 1e-15
    E0 = S.energy(ini.q, v0, 0.0)
    KE0 = E0 - S.energy(ini.q, np.zeros(S.n), 0.0)
    drift = {}
    for rho in (1.0, 0.8):
        ga = GeneralizedAlpha(S, 0.004, rho_inf=rho, friction=S.friction())
        ga.initialize(ini.q, v0, 0.0)
        res = ga.run(0.5, store=("q", "v"))
        E = np.array([S.energy(q, v, 0.0) for q, v in zip(res.q, res.v)])
        drift[rho] = (E - E0) / KE0
    # measured: 1.8e-5 (h = 0.004), 5e-6 (h = 0.002) for rho_inf = 1
    assert np.abs(drift[1.0]).max() < 1e-4, np.abs(drift[1.0]).max()
    # numerical dissipation (rho_inf = 0.8): energy lost by the end, never gained beyond O(h^2)
    assert drift[0.8][-1] < -1e-4 and drift[0.8].max() < 2e-3


# ------------------------------------------------------------------------- output, RBRSD
def test_small_trip_output_partial_file_and_round_trip(tmp_path):
    sc = small()
    sol = simulate(sc, 1.0, progress=False, out_dir=tmp_path, save_every=0.0)
    nt = len(sol.t)
    assert nt == 21 and sol.t[0] == 0.0
    nn = S_nodes = len(sol.balance_rope.s)
    assert sol.balance_rope.r.shape == (nt, S_nodes, 3) and sol.balance_rope.phi.shape == (nt, nn)
    assert sol.hoisting_left.shape == (nt, 21) and sol.conveyance.shape == (nt, 2)
    np.testing.assert_allclose(sol.conveyance[:, 0], sol.hoisting_left[:, -1])
    assert sol.conveyance[0, 0] == pytest.approx(sol.info["q_CL0"])
    # left attachment moves with the trip: r_Y(0) = s(t) - (q_CL - q_CL0)
    from exuhoist.model.trip import Trip
    s = Trip(sc).s(sol.t)
    np.testing.assert_allclose(sol.balance_rope.r[:, 0, 1],
                               s - (sol.conveyance[:, 0] - sol.info["q_CL0"]), atol=1e-9)
    assert not (tmp_path / "solution.partial.npz").exists()   # removed at the end
    sol.save(tmp_path / "s.npz")
    back = load(tmp_path / "s.npz")
    np.testing.assert_array_equal(back.balance_rope.r, sol.balance_rope.r)
    np.testing.assert_array_equal(back.rbrsd_torque, sol.rbrsd_torque)
    assert back.info["steps"] == 100


def test_partial_file_written_when_interrupted(tmp_path):
    sc = small()
    S = HoistSystem(sc)
    S.initial_state()

    class Stop(Exception):
        pass

    orig = S.force

    def force(q, v, t):
        if t > 0.3:
            raise Stop
        return orig(q, v, t)
    S.force = force
    with pytest.raises(Stop):
        simulate(sc, 1.0, progress=False, out_dir=tmp_path, save_every=0.0, backend=NumpyBackend(system=S))
    part = load(tmp_path / "solution.partial.npz")
    assert part.info["partial"] and 0.25 <= part.t[-1] <= 0.3


@pytest.fixture(scope="module")
def paper_2s():
    sc = Scenario.paper()
    t0 = time.perf_counter()
    sol = simulate(sc, 2.0, progress=False)
    sol.info["test_wall"] = time.perf_counter() - t0
    return sol


@pytest.mark.slow          # the paper case, 2 s on the NumPy reference
def test_paper_case_2s_runs(paper_2s):
    sol = paper_2s
    info = sol.info
    print(f"\npaper case 2 s: wall {info['wall_time']:.1f} s "
          f"(static {info['wall_time_build']:.1f}),"
          f" {info['wall_per_simulated_second']:.1f} wall s / sim s, "
          f"{info['newton_iterations_per_step']:.2f} Newton its/step, "
          f"{info['jacobians']} LU for {info['steps']} steps")
    assert sol.t[-1] == pytest.approx(2.0) and info["halvings"] == 0
    assert np.all(np.isfinite(sol.balance_rope.r))
    # conveyance: static stretch of the 910 m rope (~1.07 m) plus a small dynamic part
    assert 1.0 < sol.conveyance[0, 0] < 1.2
    # the trip's acceleration step (a = 0.75 m/s^2 at t = 0) loads the 910 m rope suddenly:
    # the left conveyance overshoots to about twice the quasi-static extra stretch
    # (~(M_C + rope share) a l / EA ~ 0.08 m) after half a period of the rope's first mode
    dyn = sol.conveyance[:, 0] - sol.conveyance[0, 0]
    i = int(np.argmax(dyn))
    assert 0.12 < dyn[i] < 0.22
    w1 = first_frequency(sol.scenario, 0, 0.0)
    assert abs(sol.t[i] - np.pi / w1) < 0.15
    assert np.abs(sol.conveyance[:, 1] - sol.conveyance[0, 1]).max() < 0.05
    assert info["balance_load_right"] > 20 * info["balance_load_left"]


@pytest.mark.slow
def test_rbrsd_states_recorded(paper_2s):
    sol = paper_2s
    bound = sol.scenario.rbrsd.mu * sol.scenario.rbrsd.T_m
    assert sol.rbrsd_slip.shape == sol.rbrsd_torque.shape == sol.end_twist_rate.shape == (41, 2)
    assert set(np.unique(sol.rbrsd_slip)) <= {0.0, 1.0}
    # static RBRSD state of the paper case: both ends slipping at the limit, opposite torques
    np.testing.assert_array_equal(sol.rbrsd_slip[0], [1.0, 1.0])
    np.testing.assert_allclose(sol.rbrsd_torque[0], [-bound, bound], rtol=1e-9)
    slip = sol.rbrsd_slip == 1
    np.testing.assert_allclose(np.abs(sol.rbrsd_torque[slip]), bound, rtol=1e-12)
    # slipping torque opposes the twist rate
    rate = sol.end_twist_rate[slip]
    tq = sol.rbrsd_torque[slip]
    assert np.all(tq * rate <= 1e-12)


@pytest.mark.slow
def test_paper_case_10s_exact_newton():
    """10 s from the static state with a fine part V long enough for the loop's path
    (s_loop: 33.6 m -> 69.6 m), exact Jacobians (full Newton, mass Jacobian)."""
    sc = Scenario.paper().with_updates({"mesh.part_lengths": (6.4, 6.4, 6.4, 6.4, 48.0, 6.4, 6.4,
                                                              6.4, 873.6)})
    sol = simulate(sc, 10.0, progress=False)
    info = sol.info
    print(f"\npaper case 10 s: {info['n_coordinates']} coordinates, wall {info['wall_time']:.0f} s,"
          f" {info['wall_per_simulated_second']:.1f} wall s / sim s, "
          f"{info['newton_iterations_per_step']:.2f} its/step")
    assert sol.t[-1] == pytest.approx(10.0)
    assert np.all(np.isfinite(sol.balance_rope.r))
    assert np.abs(sol.conveyance - sol.conveyance[0]).max() < 0.2


# ------------------------------------------------------------------------- resonance
def test_resonance_crossing_times_of_the_paper_case():
    """k v / R meets each rope's first natural frequency along l(t) (reported; the full-trip
    resonance check is a later issue). Paper: right ~60 s, left ~110 s."""
    sc = Scenario.paper()
    with_b = resonance_crossings(sc)
    bare = resonance_crossings(sc, include_balance_rope_mass=False)
    print(f"\nresonance crossings, end mass M_C + hanging balance rope: {with_b}"
          f"\n                     end mass M_C only:                  {bare}")
    left = [t for t in with_b["left"] if 8 < t < 150]
    right = [t for t in with_b["right"] if 8 < t < 150]
    assert len(left) == 1 and len(right) == 1
    assert 50 < right[0] < 65 and 95 < left[0] < 115
