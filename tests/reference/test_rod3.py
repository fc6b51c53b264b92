"""Tests of the variable-length 3-node hoisting-rope element (exuhoist/reference/rod3.py).

Each test compares with an independent truth: the exact end-mass rope frequencies, the closed
form static elongation, the sympy derivation (rod3_sympy.py), the quasi-static pay-out, and
the continuum energy balance of a rope of time-varying length (derived in test_energy_balance).
"""
import functools
import importlib.util
import pathlib

import numpy as np
import pytest
from scipy.optimize import brentq

from exuhoist.reference.rod3 import HoistingRope, natural_frequencies, shape_functions

QA, RHO, MC, G = 1.097e8, 6.42, 1.0e4, 9.81
ROOT = pathlib.Path(__file__).resolve().parents[2]


def _load_sympy_derivation():
    path = ROOT / "exuhoist" / "reference" / "derivations" / "rod3_sympy.py"
    spec = importlib.util.spec_from_file_location("rod3_sympy", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# scipy.optimize.brentq's defaults: the root z it returns satisfies |z - z*| <= XTOL + RTOL |z|
BRENTQ_XTOL, BRENTQ_RTOL = 2e-12, 4 * np.finfo(float).eps


def exact_roots(l, rho, M_C, k=2):
    """First k roots z = beta l of z tan z = rho l / M_C (brentq with its default tolerances)."""
    r = rho * l / M_C
    f = lambda z: z * np.sin(z) - r * np.cos(z)      # same roots, no poles
    return np.array([brentq(f, j * np.pi + 1e-14, j * np.pi + np.pi / 2 - 1e-14,
                            xtol=BRENTQ_XTOL, rtol=BRENTQ_RTOL) for j in range(k)])


def exact_frequencies(l, Q_a, rho, M_C, k=2):
    """First k roots of beta l tan(beta l) = rho l / M_C, omega = beta sqrt(Q_a / rho)."""
    return exact_roots(l, rho, M_C, k) / l * np.sqrt(Q_a / rho)


# ---------------------------------------------------------------------------------------------
# derivation
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def sym():
    return _load_sympy_derivation()


@pytest.mark.parametrize("n,l,v,a,rho,Qa,zeta", [
    (5, 123.0, 3.1, -0.6, RHO, QA, 0.013),        # paper scale
    (4, 2.0, 3.0, 1.5, 1.0, 1.0, 0.3),            # all terms comparable
    (1, 7.0, -2.0, 0.4, 2.0, 5.0, 0.1),           # single element, shortening
])
def test_element_matrices_match_sympy(sym, n, l, v, a, rho, Qa, zeta):
    rope = HoistingRope(Qa, rho, zeta, n, G)
    Me, Ce, Ke, Fe = rope.element_matrices(l, v, a)
    for i in range(1, n + 1):
        m, c, k, f = sym.element_matrices_numeric(i, n, l, v, a, rho, Qa, zeta, G)
        for A, B in ((Me[i - 1], m), (Ce[i - 1], c), (Ke[i - 1], k), (Fe[i - 1], f)):
            np.testing.assert_allclose(A, B, rtol=1e-12, atol=1e-12 * np.abs(B).max())


def test_lagrange_and_extended_differ_only_in_top_row():
    args = (3.0, 4.0, 0.7, 1.0, 10)
    ext = HoistingRope(*args[:2], 0.0, args[4], G, end_mass=2.0)
    lag = HoistingRope(*args[:2], 0.0, args[4], G, end_mass=2.0, flux="lagrange")
    (Me, *rest_e), (Ml, *rest_l) = ext.matrices(50.0, 2.5, 0.3), lag.matrices(50.0, 2.5, 0.3)
    np.testing.assert_array_equal(Me, Ml)
    for A, B in zip(rest_e, rest_l):                  # C, K, F
        D = np.atleast_2d(np.abs(A - B).T).T
        assert np.all(D[1:] == 0) and np.any(D[0] != 0)


def test_sparse_equals_dense():
    rope = HoistingRope(QA, RHO, 0.01, 7, G, end_mass=MC)
    dense = rope.matrices(300.0, -4.0, 0.5)
    sparse = rope.matrices(300.0, -4.0, 0.5, sparse=True)
    for A, B in zip(dense[:3], sparse[:3]):
        np.testing.assert_allclose(A, B.toarray(), rtol=0, atol=1e-9 * np.abs(A).max())
    np.testing.assert_array_equal(dense[3], sparse[3])


# ---------------------------------------------------------------------------------------------
# natural frequencies (v = 0)
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("l", [10.0, 100.0, 500.0, 910.0])
def test_natural_frequencies_exact_end_mass(l):
    """The consistent mass gives a Rayleigh-Ritz upper bound, checked to the accuracy of the two
    numbers compared: the exact root from brentq is good to (xtol + rtol z) / z relative (2.5e-11
    at l = 10 m, where z = 0.08), and eigh's eigenvalue lambda_i to about eps lambda_max
    (backward stable), i.e. omega_i to eps lambda_max / (2 lambda_i) (1.0e-10 at l = 10 m, 1.3e-12
    at 910 m). The true discretisation error at 10 m is 3e-12 (40-digit check), below both: there
    the bound is only checked to round-off; at 500-910 m it is 6e-9-1.6e-8, far above them."""
    import scipy.linalg
    from exuhoist.reference.rod3 import HoistingRope
    w_fe = natural_frequencies(l, QA, RHO, MC, n=10)
    z = exact_roots(l, RHO, MC)
    w_ex = z / l * np.sqrt(QA / RHO)
    M, _, K, _ = HoistingRope(QA, RHO, 0.0, 10, end_mass=MC).matrices(l, 0.0, 0.0)
    lam_max = scipy.linalg.eigh(K[1:, 1:], M[1:, 1:], eigvals_only=True,
                                subset_by_index=[K.shape[0] - 2, K.shape[0] - 2])[0]
    tol = (BRENTQ_XTOL + BRENTQ_RTOL * z) / z + np.finfo(float).eps * lam_max / (2 * w_fe ** 2)
    rel = np.abs(w_fe - w_ex) / w_ex
    assert np.all(w_fe >= w_ex * (1 - tol)), ((w_fe - w_ex) / w_ex, tol)
    assert rel[0] < 1e-7 and rel[1] < 1e-4, rel


def test_frequency_convergence_order():
    l = 910.0
    w_ex = exact_frequencies(l, QA, RHO, MC)
    ns = np.array([2, 4, 8, 16])
    err = np.array([np.abs(natural_frequencies(l, QA, RHO, MC, n=n) - w_ex) / w_ex
                    for n in ns])                 # (len(ns), 2)
    order = np.log(err[:-1] / err[1:]) / np.log(2.0)
    # quadratic elements: eigenvalue error O(h^4)
    assert np.all(order > 3.7) and np.all(order < 4.3), order


# ---------------------------------------------------------------------------------------------
# statics
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("l", [10.0, 400.0, 910.0])
def test_static_hanging_rope_with_end_mass(l):
    a = 0.0
    rope = HoistingRope(QA, RHO, 0.02, 10, G, end_mass=MC)
    q = rope.static_displacement(l)
    x = rope.node_positions(l)
    ge = G - a
    exact = lambda x: ge / QA * (MC * x + RHO * (l * x - x**2 / 2))
    np.testing.assert_allclose(q, exact(x), rtol=1e-10, atol=0)
    xs = np.linspace(0.0, l, 997)                 # quadratic field: exact between nodes too
    np.testing.assert_allclose(rope.interpolate(q, l, xs), exact(xs), rtol=1e-10,
                               atol=1e-14 * exact(l))
    eps = rope.interpolate(q, l, xs, derivative=1)
    np.testing.assert_allclose(QA * eps, ge * (MC + RHO * (l - xs)), rtol=1e-9)
    # sheave reaction = weight of rope and conveyance (minus transport inertia)
    lam = rope.top_reaction(q, 0 * q, 0 * q, l, 0.0, a)
    assert lam == pytest.approx(-ge * (MC + RHO * l), rel=1e-10)


# ---------------------------------------------------------------------------------------------
# time integration (test-local Newmark average acceleration, top node prescribed)
# ---------------------------------------------------------------------------------------------
def newmark(rope, t, l, v, a, e, ed, edd, q0, qd0, model=None):
    """Average-acceleration Newmark of M q'' + C q' + K q = F on the free dofs 1..2n, node 0
    prescribed. Returns full nodal q, qd, qdd at all t."""
    model = model or rope.constrained
    nt, nf = len(t), rope.ndof - 1
    q = np.zeros((nt, nf)); qd = np.zeros_like(q); qdd = np.zeros_like(q)
    q[0], qd[0] = q0[1:], qd0[1:]
    M, C, K, F = model(l[0], v[0], a[0], e[0], ed[0], edd[0])
    qdd[0] = np.linalg.solve(M, F - C @ qd[0] - K @ q[0])
    for k in range(nt - 1):
        h = t[k + 1] - t[k]
        M, C, K, F = model(l[k + 1], v[k + 1], a[k + 1], e[k + 1], ed[k + 1], edd[k + 1])
        qp = q[k] + h * qd[k] + h * h / 4 * qdd[k]
        vp = qd[k] + h / 2 * qdd[k]
        S = M + h / 2 * C + h * h / 4 * K
        qdd[k + 1] = np.linalg.solve(S, F - C @ vp - K @ qp)
        q[k + 1] = qp + h * h / 4 * qdd[k + 1]
        qd[k + 1] = vp + h / 2 * qdd[k + 1]
    return (np.hstack([e[:, None], q]), np.hstack([ed[:, None], qd]),
            np.hstack([edd[:, None], qdd]))


def smooth_trip(t, l0, V, T):
    """v = V (1 - cos(pi t / T)) / 2 for t <= T, then V: l, v, a, a_dot."""
    tc = np.minimum(t, T)
    v = V * (1 - np.cos(np.pi * tc / T)) / 2
    a = np.where(t <= T, V * np.pi / (2 * T) * np.sin(np.pi * tc / T), 0.0)
    ad = np.where(t <= T, V * np.pi**2 / (2 * T**2) * np.cos(np.pi * tc / T), 0.0)
    l = l0 + V * (tc - T / np.pi * np.sin(np.pi * tc / T)) / 2 + V * np.maximum(t - T, 0.0)
    return l, v, a, ad


@pytest.mark.parametrize("l0,V", [(200.0, 6.0), (800.0, -6.0)])
def test_quasi_static_payout(l0, V):
    """A slowly accelerated rope (damped) follows the static elongation of its current length
    with gravity g - a; the nodal rates follow d/dt of the static field at fixed s."""
    rope = HoistingRope(QA, RHO, 0.05, 10, G, end_mass=MC)
    T, t_end = 30.0, 60.0
    t = np.linspace(0.0, t_end, 12001)
    l, v, a, _ = smooth_trip(t, l0, V, T)
    z = np.zeros_like(t)
    q0 = rope.static_displacement(l0)
    q, qd, _ = newmark(rope, t, l, v, a, z, z, z, q0, 0 * q0)
    s = np.linspace(0.0, 1.0, rope.ndof)
    for k in (len(t) // 2, -1):
        L, ge = l[k], G - a[k]
        w_qs = ge / QA * (MC * s * L + RHO * L**2 * (s - s**2 / 2))
        np.testing.assert_allclose(q[k], w_qs, rtol=0, atol=2e-4 * w_qs[-1])
    k = -1                                         # cruise: a = 0
    qd_qs = G / QA * (MC * s + 2 * RHO * l[k] * (s - s**2 / 2)) * v[k]
    np.testing.assert_allclose(qd[k], qd_qs, rtol=0, atol=2e-3 * np.abs(qd_qs[-1]))


# ---------------------------------------------------------------------------------------------
# energy balance of a rope of time-varying length
# ---------------------------------------------------------------------------------------------
# Field equation rho (D2w/Dt2 + a) - Q_a w_xx = rho g on 0 < x < l(t), w(0,t) = e(t),
# conveyance M_C (q_C'' + a) = M_C g - Q_a w_x(l), omega = Dw/Dt = w_t + v w_x.
# Multiply by omega: D/Dt(1/2 rho omega^2 + 1/2 Q_a w_x^2 - rho (g-a) w) = Q_a (w_x omega)_x
# + rho a_dot w  (uses D(w_x)/Dt = omega_x). For a control volume [0, l(t)] whose lower end moves
# with the material, d/dt int_0^l f dx = int Df/Dt dx + v f(0) (material enters at x = 0 for
# v > 0). With omega(l) = q_C' the conveyance term cancels Q_a w_x(l) q_C', so for
#   E = int [1/2 rho omega^2 + 1/2 Q_a w_x^2 - rho (g-a) w] dx + 1/2 M_C q_C'^2 - M_C (g-a) q_C
#   dE/dt = -Q_a w_x(0) omega(0)                                   (work of the sheave motion)
#           + v [1/2 rho omega(0)^2 + 1/2 Q_a w_x(0)^2 - rho (g-a) e]   (carried over the sheave)
#           + a_dot (rho int w dx + M_C q_C)                        (unsteady transport),
# omega(0) = e' + v w_x(0). (The absolute energy with kinetic 1/2 rho (omega + v)^2 and the
# rigid-motion potential obeys the same law plus rigid-motion identities.)
_XQ, _WQ = np.polynomial.legendre.leggauss(5)
_XQ, _WQ = (_XQ + 1) / 2, _WQ / 2
PAPER = dict(Q_a=QA, rho=RHO, M_C=MC)
FAST = dict(Q_a=2.0e3, rho=1.0, M_C=20.0)      # wave speed 45 m/s: convective terms matter


def relative_energy(p, n, l, v, a, q, qd):
    """E above from the FE fields by 5-point Gauss quadrature, and int w dx; vectorised over
    time (l, v, a: (nt,), q, qd: (nt, 2n+1))."""
    Qa, rho, M_C = p["Q_a"], p["rho"], p["M_C"]
    le = (l / n)[:, None, None]
    N, dN, _ = shape_functions(_XQ)
    idx = 2 * np.arange(n)[:, None] + np.arange(3)
    qe, qde = q[:, idx], qd[:, idx]                   # (nt, n, 3)
    beta = 1 - (np.arange(n)[:, None] + _XQ[None, :]) / n   # (n, ng), fixed in s
    w = qe @ N.T                                      # (nt, n, ng)
    wx = qe @ dN.T / le
    om = qde @ N.T + v[:, None, None] * beta * wx
    dens = (0.5 * rho * om**2 + 0.5 * Qa * wx**2
            - rho * (G - a)[:, None, None] * w)
    Ew = np.sum(le * dens * _WQ, axis=(1, 2))
    Iw = np.sum(le * w * _WQ, axis=(1, 2))
    return Ew + 0.5 * M_C * qd[:, -1]**2 - M_C * (G - a) * q[:, -1], Iw


@functools.lru_cache(maxsize=None)
def balance_residual(case, n, l0, V, T, A0=0.05, k_exc=2.0, R=2.5, dt=2e-3, wrong_gyro=False):
    """max |E(t) - E(0) - int P dt| / int |P| dt over the trip, zeta_v = 0, and int |P| dt."""
    p = PAPER if case == "paper" else FAST
    Qa, rho, M_C = p["Q_a"], p["rho"], p["M_C"]
    rope = HoistingRope(Qa, rho, 0.0, n, G, end_mass=M_C)
    t = np.arange(0.0, T + dt / 2, dt)
    l, v, a, ad = smooth_trip(t, l0, V, T)
    s = np.abs(l - l0)                                # travel, >= 0
    sv, sa = np.abs(v), np.sign(V) * a
    ph = k_exc * s / R
    e = A0 * np.sin(ph)
    ed = A0 * np.cos(ph) * k_exc * sv / R
    edd = -A0 * np.sin(ph) * (k_exc * sv / R) ** 2 + A0 * np.cos(ph) * k_exc * sa / R
    q0 = rope.static_displacement(l0)
    model = None
    if wrong_gyro:                                    # deliberately wrong: -2 rho v G
        def model(l_, v_, a_, e_, ed_, edd_):
            M, C, K, F = rope.matrices(l_, v_, a_)
            Cg = np.zeros_like(C)
            np.add.at(Cg, (rope._rows, rope._cols), (2 * rho * v_ * rope._G).ravel())
            C = C - 2 * Cg
            Ff = F[1:] - M[1:, 0] * edd_ - C[1:, 0] * ed_ - K[1:, 0] * e_
            return M[1:, 1:], C[1:, 1:], K[1:, 1:], Ff
    q, qd, _ = newmark(rope, t, l, v, a, e, ed, edd, q0, 0 * q0, model)
    E, Iw = relative_energy(p, n, l, v, a, q, qd)
    wx0 = (q[:, :3] @ np.array([-3.0, 4.0, -1.0])) / (l / n)     # w_x(0)
    om0 = ed + v * wx0
    P = (-Qa * wx0 * om0 + v * (0.5 * rho * om0**2 + 0.5 * Qa * wx0**2 - rho * (G - a) * e)
         + ad * (rho * Iw + M_C * q[:, -1]))
    # absolute form: kinetic 1/2 rho (omega + v)^2, potential of x + w, power with u = omega + v
    u0 = om0 + v
    Eabs = (E + 0.5 * (rho * l + M_C) * v**2 + v * (rho * _omega_integral(n, l, v, q, qd)
                                                    + M_C * qd[:, -1])
            - a * (rho * Iw + M_C * q[:, -1])                 # undo the (g - a) of E
            - rho * G * l**2 / 2 - M_C * G * l)
    Pabs = -Qa * wx0 * u0 + v * (0.5 * rho * u0**2 + 0.5 * Qa * wx0**2 - rho * G * e)
    res, sc = [], []
    for EE, PP in ((E, P), (Eabs, Pabs)):
        work = np.concatenate([[0.0], np.cumsum(0.5 * (PP[1:] + PP[:-1]) * dt)])
        res.append(np.max(np.abs((EE - EE[0]) - work)))
        sc.append(np.sum(0.5 * (np.abs(PP[1:]) + np.abs(PP[:-1])) * dt))
    return res[0] / sc[0], sc[0], res[1] / sc[1], sc[1]


def _omega_integral(n, l, v, q, qd):
    """int omega dx (omega = Dw/Dt) by Gauss quadrature, vectorised over time."""
    le = (l / n)[:, None, None]
    N, dN, _ = shape_functions(_XQ)
    idx = 2 * np.arange(n)[:, None] + np.arange(3)
    beta = 1 - (np.arange(n)[:, None] + _XQ[None, :]) / n
    om = qd[:, idx] @ N.T + v[:, None, None] * beta * (q[:, idx] @ dN.T) / le
    return np.sum(le * om * _WQ, axis=(1, 2))


@pytest.mark.parametrize("case,l0,V,tol", [("paper", 100.0, 4.0, 1e-6),
                                           ("paper", 150.0, -4.0, 1e-6),
                                           ("fast", 30.0, 4.0, 1e-4),
                                           ("fast", 50.0, -4.0, 1e-4)])
def test_energy_balance_variable_length(case, l0, V, tol):
    rel, scale, rel_abs, scale_abs = balance_residual(case, 10, l0, V, 10.0)
    assert scale > 1.0                                 # energy actually exchanged [J]
    assert rel < tol, rel
    assert rel_abs < tol, rel_abs                      # absolute form (rigid motion included)


def test_energy_balance_residual_converges():
    """The remaining residual is spatial discretization error: O(h^2) (fast rope, n = 5, 10)."""
    r5 = balance_residual("fast", 5, 30.0, 4.0, 10.0)[0]
    r10 = balance_residual("fast", 10, 30.0, 4.0, 10.0)[0]
    assert 1.7 < np.log2(r5 / r10) < 2.3, (r5, r10)


def test_energy_balance_detects_wrong_gyroscopic_term():
    """The balance is sensitive: flipping the sign of the gyroscopic matrix 2 rho v G breaks it
    by far more than the tolerance used above."""
    good = balance_residual("fast", 10, 30.0, 4.0, 10.0)[0]
    bad = balance_residual("fast", 10, 30.0, 4.0, 10.0, wrong_gyro=True)[0]
    assert bad > 20 * good and bad > 1e-2, (good, bad)


@pytest.mark.parametrize("rate", ["material", "spatial"])
def test_kelvin_voigt_rate_in_steady_payout(rate):
    """Steady pay-out of the static field: the material strain rate is zero (a material point
    keeps the weight below it), so the material-rate damping force vanishes; the spatial rate
    (paper Eq. 5, d/dt at fixed x) gives eps_t = rho g v / Q_a and a damping force."""
    l, v, zeta = 300.0, 6.0, 0.05
    kw = dict(n_elements=10, g=G, end_mass=MC, damping_rate=rate)
    r1, r0 = HoistingRope(QA, RHO, zeta, **kw), HoistingRope(QA, RHO, 0.0, **kw)
    s = np.linspace(0.0, 1.0, r1.ndof)
    q = G / QA * (MC * s * l + RHO * l**2 * (s - s**2 / 2))
    qd = G / QA * (MC * s + 2 * RHO * l * (s - s**2 / 2)) * v      # d/dt at fixed s
    (_, C1, K1, _), (_, C0, K0, _) = r1.matrices(l, v, 0.0), r0.matrices(l, v, 0.0)
    fd = (C1 - C0) @ qd + (K1 - K0) @ q
    if rate == "material":
        assert np.abs(fd).max() < 1e-9 * RHO * G * l
    else:  # generalized force of the uniform stress zeta rho g v: +-zeta rho g v at the ends
        np.testing.assert_allclose(fd[[0, -1]], [-zeta * RHO * G * v, zeta * RHO * G * v],
                                   rtol=1e-9)
        assert np.abs(fd[1:-1]).max() < 1e-9 * RHO * G * l
