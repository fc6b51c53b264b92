"""Tests of the reference generalized-alpha integrator and the set-valued Coulomb friction.

Every reference value is independent of the integrator: closed-form solutions, scipy's
solve_ivp on minimal-coordinate ODEs, or the exact one-step map written out by hand.
"""
import numpy as np
import pytest
import scipy.sparse as sp
from scipy.integrate import solve_ivp

from exuhoist.reference.genalpha import (FunctionModel, GeneralizedAlpha, NewtonFailure,
                                         NewtonOptions, genalpha_parameters, integrate)
from exuhoist.reference.friction import (CoulombFriction, STICK, SLIP_POS, SLIP_NEG,
                                         active_set_changed, classify, projection_residual)


# ----------------------------------------------------------------------------- models
def oscillator(w, c=0.0):
    """q'' + c q' + w^2 q = 0 written as M a + f = 0, f = c v + w^2 q."""
    return FunctionModel(n=1, mass=lambda q, t: np.eye(1),
                         force=lambda q, v, t: w * w * q + c * v,
                         force_jacobians=lambda q, v, t: (w * w * np.eye(1), c * np.eye(1)))


L, MP, GRAV = 1.0, 2.0, 9.81


def pendulum():
    """Cartesian pendulum (x, y), Y up, g = (x^2 + y^2 - L^2)/2 = 0 (index 3)."""
    return FunctionModel(
        n=2, mass=lambda q, t: MP * np.eye(2),
        force=lambda q, v, t: np.array([0.0, MP * GRAV]),          # f = -f_ext (gravity -g e_Y)
        force_jacobians=lambda q, v, t: (None, None),
        constraint=lambda q, t: np.array([0.5 * (q @ q - L * L)]),
        constraint_jacobian=lambda q, t: sp.csr_matrix(q.reshape(1, 2)),
        constraint_hessian=lambda q, lam, t: lam[0] * sp.eye(2),
        constraint_acc_rhs=lambda q, v, t: np.array([-(v @ v)]),
        constraint_dt=lambda q, t: np.zeros(1))


TH0 = np.pi / 3


def pendulum_truth(T):
    """theta'' = -(g/L) sin theta (minimal coordinates), tight solve_ivp."""
    s = solve_ivp(lambda t, y: [y[1], -GRAV / L * np.sin(y[0])], (0, T), [TH0, 0.0],
                  method="DOP853", rtol=1e-13, atol=1e-13)
    th, om = s.y[:, -1]
    x = np.array([L * np.sin(th), -L * np.cos(th)])
    lam = MP * (L * om ** 2 + GRAV * np.cos(th)) / L     # G^T lam = -rod force; |G| = L
    return x, lam


def order(errs):
    errs = np.asarray(errs)
    return np.log2(errs[:-1] / errs[1:])


# ----------------------------------------------------------------------------- order 2
@pytest.mark.parametrize("rho", [1.0, 0.8, 0.5, 0.0])
def test_linear_oscillator_second_order(rho):
    w, T = 2 * np.pi, 1.3
    errs = []
    for h in (0.01, 0.005, 0.0025):
        r = integrate(oscillator(w), [1.0], [0.0], 0.0, T, h, rho_inf=rho, output_interval=T)
        assert r.t[-1] == pytest.approx(T)
        errs.append(abs(r.q[-1, 0] - np.cos(w * T)) + abs(r.v[-1, 0] + w * np.sin(w * T)) / w)
    p = order(errs)
    assert np.all((p > 1.85) & (p < 2.3)), (errs, p)


@pytest.mark.parametrize("formulation", ["index3", "ggl"])
def test_pendulum_index3_second_order(formulation):
    T = 1.0
    xe, lam_e = pendulum_truth(T)
    eq, el = [], []
    for h in (0.02, 0.01, 0.005):
        r = integrate(pendulum(), [L * np.sin(TH0), -L * np.cos(TH0)], [0, 0], 0.0, T, h,
                      rho_inf=0.8, formulation=formulation)
        g = 0.5 * ((r.q ** 2).sum(1) - L * L)
        assert np.max(np.abs(g)) < 1e-10                   # position constraint every step
        if formulation == "ggl":                           # ... and the velocity constraint
            assert np.max(np.abs((r.q * r.v).sum(1))) < 1e-7   # to the Newton tolerance
        eq.append(np.linalg.norm(r.q[-1] - xe))
        el.append(abs(r.lam[-1, 0] - lam_e))
    pq, pl = order(eq), order(el)
    assert np.all((pq > 1.8) & (pq < 2.3)), (eq, pq)
    assert np.all(pl > 1.5), (el, pl)                      # multipliers converge too
    assert eq[-1] < 5e-5


def test_ggl_multipliers_second_order_from_the_first_step():
    """Pendulum started with a velocity: 'ggl' + perturbed start keeps the lambda error O(h^2)
    at every step; plain index 3 shows the O(h) start-up transient (documented)."""
    T = 0.3
    mx = {}
    for form in ("ggl", "index3"):
        e = []
        for h in (0.01, 0.005):
            r = integrate(pendulum(), [L * np.sin(TH0), -L * np.cos(TH0)],
                          [np.cos(TH0), np.sin(TH0)], 0.0, T, h, rho_inf=0.8, formulation=form)
            s = solve_ivp(lambda t, y: [y[1], -GRAV / L * np.sin(y[0])], (0, T), [TH0, 1.0],
                          method="DOP853", rtol=1e-12, atol=1e-12, t_eval=r.t)
            lam_e = MP * (L * s.y[1] ** 2 + GRAV * np.cos(s.y[0])) / L
            e.append(np.max(np.abs(r.lam[:, 0] - lam_e)))
        mx[form] = e
    assert order(mx["ggl"])[0] > 1.8 and mx["ggl"][0] < 0.02
    assert order(mx["index3"])[0] < 1.3 and mx["index3"][0] > 10 * mx["ggl"][0]


def test_modified_newton_matches_full_newton():
    args = (pendulum(), [L * np.sin(TH0), -L * np.cos(TH0)], [0, 0], 0.0, 0.5, 0.005)
    full = integrate(*args, rho_inf=0.8)
    mod = integrate(*args, rho_inf=0.8, newton=NewtonOptions(reuse_jacobian=True))
    assert np.max(np.abs(full.q - mod.q)) < 5e-9          # both solve the same discrete problem
    assert mod.stats["factorizations"] < full.stats["factorizations"] / 3


# ----------------------------------------------------------------------------- dissipation
def test_energy_conserved_for_rho_one_and_decays_for_rho_below_one():
    w, h = 3.0, 0.2                                        # omega h = 0.6, 500 steps
    E = {}
    for rho in (1.0, 0.6):
        r = integrate(oscillator(w), [1.0], [0.0], 0.0, 100.0, h, rho_inf=rho)
        E[rho] = 0.5 * r.v[:, 0] ** 2 + 0.5 * w * w * r.q[:, 0] ** 2
    assert np.max(np.abs(E[1.0] / E[1.0][0] - 1.0)) < 1e-12
    # rho < 1: the discrete energy is not monotone step by step, but it decays over periods
    per = int(round(2 * np.pi / w / h))
    Ep = np.array([E[0.6][i:i + per].mean() for i in range(0, len(E[0.6]) - per, per)])
    assert np.all(np.diff(Ep) < 0) and Ep[-1] < 0.9 * Ep[0] and E[0.6].max() < 1.01 * E[0.6][0]


def one_step_map(w, h, rho):
    """The integrator's one-step map of (q, v, a) for q'' + w^2 q = 0, measured column-wise."""
    ga = GeneralizedAlpha(oscillator(w), h, rho_inf=rho)
    ga.initialize([1.0], [0.0])
    A = np.zeros((3, 3))
    for j in range(3):
        x = np.eye(3)[j]
        ga.set_state(0.0, [x[0]], [x[1]], [-w * w * x[0]], a=[x[2]])
        ga.step()
        A[:, j] = [ga.q[0], ga.v[0], ga.a[0]]
    return A


def hand_map(w, h, rho):
    """The same map from the Chung-Hulbert formulas solved by hand (linear, scalar)."""
    am, af, g, b = genalpha_parameters(rho)
    A = np.zeros((3, 3))
    for j in range(3):
        q, v, a = np.eye(3)[j]
        acc = -w * w * q
        c1 = h * h * b * (1 - af) / (1 - am)
        c0 = q + h * v + h * h * (0.5 - b) * a + h * h * b * (af * acc - am * a) / (1 - am)
        acc1 = -w * w * c0 / (1 + w * w * c1)
        a1 = ((1 - af) * acc1 + af * acc - am * a) / (1 - am)
        A[:, j] = [c0 + c1 * acc1, v + h * ((1 - g) * a + g * a1), a1]
    return A


@pytest.mark.parametrize("rho", [0.0, 0.3, 0.6, 0.9, 1.0])
def test_spectral_radius_high_frequency(rho):
    A = one_step_map(1e3, 1.0, rho)
    assert np.allclose(A, hand_map(1e3, 1.0, rho), rtol=1e-9, atol=1e-12)
    # omega h -> infinity: spectral radius -> rho_inf (triple root, error ~ (omega h)^(-2/3))
    sr = np.max(np.abs(np.linalg.eigvals(one_step_map(1e6, 1.0, rho))))
    assert abs(sr - rho) < 1e-3, sr
    # omega h small: the physical pair is (almost) undamped
    ev = np.sort(np.abs(np.linalg.eigvals(one_step_map(1.0, 0.01, rho))))
    assert ev[-1] > 1 - 1e-7 and ev[-2] > 1 - 1e-7


def test_high_mode_damped_low_mode_kept():
    """Two decoupled modes, omega h = 1e4 and 0.02: measured decay per step of the stiff one."""
    wl, wh_, h, rho = 1.0, 1e5, 0.02, 0.6
    K = np.diag([wl ** 2, wh_ ** 2])
    mod = FunctionModel(n=2, mass=lambda q, t: np.eye(2), force=lambda q, v, t: K @ q,
                        force_jacobians=lambda q, v, t: (K, None))
    r = integrate(mod, [1.0, 1e-3], [0.0, 0.0], 0.0, 2.0, h, rho_inf=rho)
    x = np.hypot(r.q[:, 1] * wh_, r.v[:, 1])              # stiff-mode amplitude
    n0, n1 = 20, 80
    assert (x[n1] / x[n0]) ** (1.0 / (n1 - n0)) == pytest.approx(rho, abs=0.03)
    assert r.q[-1, 0] == pytest.approx(np.cos(wl * r.t[-1]), abs=1e-4)


# ----------------------------------------------------------------------------- stick-slip
J, KT, OM, TF = 1.0, 100.0, 1.0, 10.37         # inertia, torsion spring, drive rate, mu|Tm|
WN = np.sqrt(KT / J)
D = TF / KT


def stick_slip_truth():
    """Disk on a spring whose far end turns at OM until t_stop, Coulomb torque TF on the disk.
    stick [0, ts] -> slip, phi = OM t - D - (OM/WN) sin(WN (t - ts)) -> drive stops at
    tstop = ts + pi/(2 WN) (phi_dot = OM) -> slip about c = theta1 - D with amplitude R until
    phi_dot = 0 at tr = tstop + 3 pi/(4 WN); there |k (theta1 - phi)| = k |D - R| < TF: stuck."""
    ts = D / OM
    tstop = ts + np.pi / (2 * WN)
    th1 = OM * tstop
    A, B = -OM / WN, OM / WN                   # phi - c and phi_dot / WN at tstop
    R = np.hypot(A, B)
    tr = tstop + np.arctan2(B, A) / WN
    assert KT * abs(D - R) < TF                # the re-stick is final

    def phi(t):
        t = np.asarray(t, float)
        p1 = OM * t - D - OM / WN * np.sin(WN * (t - ts))
        tau = t - tstop
        p2 = th1 - D + A * np.cos(WN * tau) + B * np.sin(WN * tau)
        return np.where(t < ts, 0.0, np.where(t < tstop, p1, np.where(t < tr, p2, th1 - D + R)))
    return dict(ts=ts, tstop=tstop, tr=tr, th1=th1, phi_rest=th1 - D + R, phi=phi)


def drive(t, tstop):
    return OM * min(t, tstop)


def disk_model(tstop):
    return FunctionModel(n=1, mass=lambda q, t: J * np.eye(1),
                         force=lambda q, v, t: np.array([KT * (q[0] - drive(t, tstop))]),
                         force_jacobians=lambda q, v, t: (KT * np.eye(1), None))


def transitions(r):
    st = r.friction_state[:, 0]
    i1 = int(np.argmax(st != STICK))
    i2 = i1 + int(np.argmax(st[i1:] == STICK))
    return i1, i2


@pytest.mark.parametrize("rho", [1.0, 0.8, 0.0])
@pytest.mark.parametrize("h", [1e-3, 5e-4])
def test_stick_slip_restick_closed_form(rho, h):
    tr_ = stick_slip_truth()
    fr = CoulombFriction.on_coordinates([0], 1, TF, names=["disk"])
    r = integrate(disk_model(tr_["tstop"]), [0.0], [0.0], 0.0, 0.6, h, rho_inf=rho, friction=fr)
    st, lamT, t = r.friction_state[:, 0], r.friction_lambda[:, 0], r.t
    i1, i2 = transitions(r)
    assert i1 > 0 and i2 > i1 and np.all(st[i2:] == STICK)         # one slip phase only
    assert np.all(st[i1:i2] == SLIP_POS)
    assert abs(t[i1] - tr_["ts"]) <= h + 1e-12                      # slip start
    assert abs(t[i2] - tr_["tr"]) <= h + 1e-12                      # re-stick
    # stick phases: velocity exactly zero, position frozen (no creep)
    assert np.all(r.v[:i1, 0] == 0.0) and np.all(r.q[:i1, 0] == 0.0)
    assert np.max(np.abs(r.v[i2:, 0])) < 1e-15
    assert np.ptp(r.q[i2 + 1:, 0]) < 1e-15
    # slip: torque saturated exactly, opposing the rate; trajectory follows the closed form
    assert np.all(lamT[i1:i2] == -TF) and np.all(r.v[i1:i2, 0] > 0)
    assert np.max(np.abs(r.q[:, 0] - tr_["phi"](t))) < 30 * h * OM / WN * (WN * h + 0.1)
    assert abs(r.q[-1, 0] - tr_["phi_rest"]) < 2e3 * h * h
    # after re-stick the holding torque is the spring torque k (phi - theta1), inside the cone
    hold = KT * (r.q[i2 + 2:, 0] - tr_["th1"])
    assert np.allclose(lamT[i2 + 2:], hold, rtol=1e-10, atol=1e-9)
    ok = np.ones(len(t), bool)
    ok[i2] = False          # the first stuck step carries the stopping impulse (documented)
    assert np.all(np.abs(lamT[ok]) <= TF + 1e-12)
    # friction dissipates: the work of lambda_T on the disk is <= 0 in every step
    assert np.all(lamT * r.v[:, 0] <= 1e-15)


@pytest.mark.parametrize("rho, h", [(0.8, 1e-3), (1.0, 1e-3), (0.8, 5e-4)])
def test_free_coulomb_oscillator_reversals(rho, h):
    """J phi'' + k phi = -TF sign(phi'), phi(0) = 0, phi'(0) = w0: half-cycles about -+TF/k;
    the motion reverses at t1 and t2 (|k phi| > TF there) and stops for good at t3."""
    k, Tf, w0, om = 100.0, 2.0, 1.0, 10.0
    d = Tf / k
    t1 = np.arctan2(w0 / om, d) / om
    p1 = -d + np.hypot(d, w0 / om)
    t2, p2 = t1 + np.pi / om, 2 * d - p1
    t3, p3 = t2 + np.pi / om, -2 * d - p2
    assert abs(p1) > d and abs(p2) > d and abs(p3) < d
    fr = CoulombFriction.on_coordinates([0], 1, Tf)
    r = integrate(oscillator(om), [0.0], [w0], 0.0, 1.0, h, rho_inf=rho, friction=fr)
    st = r.friction_state[:, 0]
    j1 = int(np.argmax(st == SLIP_NEG))
    j2 = j1 + int(np.argmax(st[j1:] == SLIP_POS))
    j3 = j2 + int(np.argmax(st[j2:] == STICK))
    for j, te, k_ in ((j1, t1, 1), (j2, t2, 2), (j3, t3, 3)):
        assert 0 <= r.t[j] - te <= (k_ + 1) * h + 1e-12   # each stop costs at most a step
    assert np.all(st[j3:] == STICK) and abs(r.v[j3, 0]) < 1e-15 and np.all(r.v[j3 + 1:, 0] == 0.0)
    assert abs(r.q[-1, 0] - p3) < 2e3 * h * h
    assert np.all(r.friction_lambda[st != STICK, 0] == -Tf * st[st != STICK])


@pytest.mark.slow
def test_stick_slip_errors_shrink_with_h():
    tr_ = stick_slip_truth()
    fr = CoulombFriction.on_coordinates([0], 1, TF)
    e = []
    for h in (2e-3, 1e-3, 5e-4):
        r = integrate(disk_model(tr_["tstop"]), [0.0], [0.0], 0.0, 0.6, h, rho_inf=0.8,
                      friction=fr)
        e.append(np.max(np.abs(r.q[:, 0] - tr_["phi"](r.t))))
    assert e[2] < e[1] < e[0]
    assert order(e)[-1] > 0.9


@pytest.mark.parametrize("rho", [0.9, 0.3])
def test_torque_below_limit_stays_exactly_stuck(rho):
    """Applied torque 0.95 TF sin(7 t) plus a preloaded spring: |torque| < TF at all times."""
    k, pre = 50.0, 0.02                        # spring torque k*(phi - pre) at phi = 0: -1 N m

    def T_ext(t):
        return 0.9 * TF * np.sin(7 * t)
    mod = FunctionModel(n=1, mass=lambda q, t: J * np.eye(1),
                        force=lambda q, v, t: np.array([k * (q[0] - pre) - T_ext(t)]),
                        force_jacobians=lambda q, v, t: (k * np.eye(1), None))
    fr = CoulombFriction.on_coordinates([0], 1, TF)
    r = integrate(mod, [0.0], [0.0], 0.0, 3.0, 0.01, rho_inf=rho, friction=fr)
    assert np.all(r.friction_state == STICK)
    assert np.all(r.v == 0.0) and np.all(r.q == 0.0)
    # holding torque balances the applied ones exactly (lambda_T = f at rest)
    assert np.allclose(r.friction_lambda[:, 0], -k * pre - T_ext(r.t), rtol=0, atol=1e-10)


def test_projection_equation_and_classification():
    bound = np.array([2.0, 2.0, 2.0, 2.0])
    lam = np.array([1.0, 1.0, -1.5, 2.0])
    w = np.array([0.0, 3.0, 0.0, -1.0])
    st, ls = classify(lam, w, 1.0, bound)
    assert list(st) == [STICK, SLIP_POS, STICK, SLIP_NEG]
    assert ls[1] == -2.0 and ls[3] == 2.0
    # Coulomb states are the zeros of Eq. 27 for any r
    for r in (0.1, 1.0, 10.0):
        assert np.allclose(projection_residual(np.array([1.5, -2.0, 2.0]),
                                               np.array([0.0, 0.7, -3.0]), r, 2.0), 0.0)
        assert abs(projection_residual(np.array([2.0]), np.array([0.5]), r, 2.0)[0]) > 0
    # a slip-direction flip matters only with a non-zero limit (mu = 0 must not cycle Newton)
    old, new = np.array([SLIP_POS, STICK]), np.array([SLIP_NEG, STICK])
    assert not active_set_changed(old, new, np.array([0.0, 1.0]))
    assert active_set_changed(old, new, np.array([1.0, 1.0]))
    assert active_set_changed(old, np.array([STICK, STICK]), np.array([0.0, 1.0]))


# ----------------------------------------------------------------------------- rheonomic
def base_driven(c, cd, k=400.0, cdamp=2.0, m1=1.0, mb=0.5):
    """q = [base, mass]; g = q_base - c(t) (rheonomic, B q - c(t)); spring/damper between."""
    Km = np.array([[k, -k], [-k, k]])
    Cm = np.array([[cdamp, -cdamp], [-cdamp, cdamp]])
    return FunctionModel(n=2, mass=lambda q, t: np.diag([mb, m1]),
                         force=lambda q, v, t: Km @ q + Cm @ v,
                         force_jacobians=lambda q, v, t: (Km, Cm),
                         constraint=lambda q, t: np.array([q[0] - c(t)]),
                         constraint_jacobian=lambda q, t: sp.csr_matrix([[1.0, 0.0]]),
                         constraint_dt=lambda q, t: np.array([-cd(t)]))


@pytest.mark.parametrize("formulation", ["index3", "ggl"])
def test_rheonomic_constraint_round_off_and_order(formulation):
    c = lambda t: 0.3 * np.sin(5 * t) + 2.0 * t * t + 100.0
    cd = lambda t: 1.5 * np.cos(5 * t) + 4.0 * t
    k, cdamp, m1 = 400.0, 2.0, 1.0
    T = 0.5
    ref = solve_ivp(lambda t, y: [y[1], (-k * (y[0] - c(t)) - cdamp * (y[1] - cd(t))) / m1],
                    (0, T), [100.0, 1.5], method="DOP853", rtol=1e-13, atol=1e-13)
    errs = []
    for h in (0.004, 0.002, 0.001):
        r = integrate(base_driven(c, cd), [100.0, 100.0], [1.5, 1.5], 0.0, T, h, rho_inf=0.7,
                      formulation=formulation)
        assert len(r.t) == round(T / h) + 1                  # stored every step
        gres = np.abs(r.q[:, 0] - c(r.t))
        assert np.max(gres) <= 4 * np.finfo(float).eps * 102.0   # round-off at every step
        errs.append(abs(r.q[-1, 1] - ref.y[0, -1]))
    p = order(errs)
    assert np.all(p > 1.8), (errs, p)


def test_friction_with_rheonomic_drive():
    """The stick-slip case with the drive as a prescribed coordinate (constraint + friction)."""
    tr_ = stick_slip_truth()
    h = 1e-3
    c = lambda t: drive(t, tr_["tstop"])
    mod = FunctionModel(n=2, mass=lambda q, t: np.diag([0.1, J]),
                        force=lambda q, v, t: KT * np.array([q[0] - q[1], q[1] - q[0]]),
                        force_jacobians=lambda q, v, t: (KT * np.array([[1., -1.], [-1., 1.]]),
                                                         None),
                        constraint=lambda q, t: np.array([q[0] - c(t)]),
                        constraint_jacobian=lambda q, t: sp.csr_matrix([[1.0, 0.0]]))
    fr = CoulombFriction.on_coordinates([1], 2, TF)
    r = integrate(mod, [0.0, 0.0], [OM, 0.0], 0.0, 0.6, h, rho_inf=0.8, friction=fr)
    i1, i2 = transitions(r)
    assert abs(r.t[i1] - tr_["ts"]) <= h + 1e-12 and abs(r.t[i2] - tr_["tr"]) <= h + 1e-12
    assert np.max(np.abs(r.q[:, 0] - np.array([c(t) for t in r.t]))) < 1e-15
    assert abs(r.q[-1, 1] - tr_["phi_rest"]) < 2e3 * h * h


# ----------------------------------------------------------------------------- driver
def test_output_interval_progress_and_callback():
    seen, prog = [], []
    r = integrate(oscillator(1.0), [1.0], [0.0], 0.0, 1.0, 0.01, output_interval=0.1,
                  output_callback=lambda ga: seen.append(ga.t), store=("q",),
                  progress=lambda t, te, wall: prog.append((t, te, wall)), progress_interval=0.0)
    assert np.allclose(r.t, np.linspace(0, 1, 11)) and r.q.shape == (11, 1) and r.v is None
    assert np.allclose(seen, r.t)
    assert prog[-1][0] == pytest.approx(1.0) and prog[-1][1] == 1.0 and prog[-1][2] >= 0


def test_newton_failure_reports_time_and_halving_recovers():
    class Flaky:
        """Returns NaN once at t ~ 0.3 (first attempt fails, the half steps succeed)."""
        n, mass_constant, armed = 1, True, True
        def mass(self, q, t): return np.eye(1)
        def force(self, q, v, t):
            if self.armed and abs(t - 0.3) < 1e-9:
                self.armed = False
                return np.array([np.nan])
            return 4.0 * q
        def force_jacobians(self, q, v, t): return 4.0 * np.eye(1), None
    r = integrate(Flaky(), [1.0], [0.0], 0.0, 1.0, 0.01, rho_inf=0.9)
    assert r.stats["halvings"] == 1
    assert r.q[-1, 0] == pytest.approx(np.cos(2.0), abs=1e-3)

    class Broken(Flaky):
        def force(self, q, v, t):
            return np.array([np.nan]) if t > 0.05 else 4.0 * q
    with pytest.raises(NewtonFailure) as e:
        integrate(Broken(), [1.0], [0.0], 0.0, 1.0, 0.01)
    # reported: the last (halved 4 times) attempt, starting at t = 0.05
    assert e.value.h == pytest.approx(0.01 / 16) and e.value.t == pytest.approx(0.05 + 0.01 / 16)
    assert "t = 0.050625" in str(e.value) and e.value.iteration == 0


def test_zero_friction_limit_is_released_end():
    """mu = 0 (T_FT = 0): identical to the frictionless oscillator, also with w == 0 exactly."""
    w = 3.0
    fr = CoulombFriction.on_coordinates([0], 1, 0.0)
    a = integrate(oscillator(w), [0.1], [0.0], 0.0, 2.0, 0.01, rho_inf=0.8, friction=fr)
    b = integrate(oscillator(w), [0.1], [0.0], 0.0, 2.0, 0.01, rho_inf=0.8)
    assert np.max(np.abs(a.q - b.q)) < 1e-13 and np.all(a.friction_lambda == 0.0)
    assert np.all(a.friction_state != STICK)
    rest = integrate(oscillator(w), [0.0], [0.0], 0.0, 0.5, 0.01, rho_inf=0.8, friction=fr)
    assert np.all(rest.q == 0.0) and rest.stats["max_iterations_in_step"] <= 2
