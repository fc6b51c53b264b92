"""Reference statics against closed forms, an independent BVP solve and the paper case."""
import numpy as np
import pytest
from scipy.integrate import solve_bvp
from scipy.optimize import brentq

import exuhoist
from exuhoist.reference.ancf16lc import BalanceRopeElements
from exuhoist.reference.static import equilibrium

QA, QB, QC, QD, EI, RHO, G = 1.097e8, 2.371e5, 2.301e5, 2.751e3, 52.12, 6.42, 9.81
QBC = 0.5 * (QB + QC)


def hanging_rope(L=50.0, n=10, M=10000.0, bottom_twist_fixed=False):
    """Vertical rope clamped (position and twist) at the top, end mass at the bottom."""
    el = BalanceRopeElements(np.full(n, L / n), QA, QB, QC, QD, EI, RHO, g=G)
    q0 = el.straight_coordinates(direction=(0, -1, 0))
    fixed = [0, 1, 2, 3]
    if bottom_twist_fixed:
        fixed.append(8 * n + 3)
    f = el.gravity_force()
    f[8 * n + 1] -= M * G
    q, it, res = equilibrium(el, q0, fixed, f, tol=1e-10)
    return el, q


def green_strain_for_tension(W, Qa_eff, offset=0.0):
    """Green strain eps with (Qa_eff eps + offset) sqrt(1 + 2 eps) = W (force along r' = N r')."""
    return np.array([brentq(lambda e: (Qa_eff * e + offset) * np.sqrt(1 + 2 * e) - w, -0.1, 0.1,
                            xtol=1e-16) for w in np.atleast_1d(W)])


def test_hanging_rope_twist_free_bottom_closed_form():
    L, n, M = 50.0, 10, 10000.0
    el, q = hanging_rope(L, n, M)
    x = np.linspace(0, L, 401)
    Qa_rel = QA - QBC ** 2 / QD            # twist released: M_t = 0 everywhere
    eps = green_strain_for_tension((M + RHO * (L - x)) * G, Qa_rel)
    stretch = np.sqrt(1 + 2 * eps)
    y_exact = -np.concatenate([[0], np.cumsum(0.5 * (stretch[1:] + stretch[:-1]) * np.diff(x))])
    tau = -QBC / QD * eps
    phi_exact = np.concatenate([[0], np.cumsum(0.5 * (tau[1:] + tau[:-1]) * np.diff(x))])
    qn = q.reshape(n + 1, 8)
    xn = np.linspace(0, L, n + 1)
    np.testing.assert_allclose(qn[:, 1], np.interp(xn, x, y_exact), atol=1e-9)
    np.testing.assert_allclose(qn[:, 3], np.interp(xn, x, phi_exact), rtol=1e-5, atol=1e-9)
    # the coupling matters: without it the bottom would rotate by zero and stretch less
    assert abs(qn[-1, 3]) > 0.05
    N, Mt = el.section_forces(q)
    assert np.abs(Mt).max() < 1e-3 * QBC * eps.max()
    s_g = el.gauss_arclength()
    W_g = (M + RHO * (L - s_g)) * G
    np.testing.assert_allclose(N * np.sqrt(1 + 2 * green_strain_for_tension(W_g.ravel(), Qa_rel)
                                           ).reshape(N.shape), W_g, rtol=1e-6)


def test_hanging_rope_both_ends_clamped_in_twist_closed_form():
    L, n, M = 50.0, 10, 10000.0
    el, q = hanging_rope(L, n, M, bottom_twist_fixed=True)
    N, Mt = el.section_forces(q)
    C = Mt.mean()
    # constant twisting moment C; tau = (C - Q_bc eps)/Q_d with zero total twist, so
    # (Q_a - Q_bc^2/Q_d) eps + Q_bc C / Q_d = N, N sqrt(1 + 2 eps) = W
    Qa_rel = QA - QBC ** 2 / QD
    x = np.linspace(0, L, 2001)

    def total_twist(C):
        eps = green_strain_for_tension((M + RHO * (L - x)) * G, Qa_rel, QBC * C / QD)
        return np.trapezoid((C - QBC * eps) / QD, x)

    C_exact = brentq(total_twist, 0.0, 1e4, xtol=1e-12)
    assert C == pytest.approx(C_exact, rel=1e-5)
    np.testing.assert_allclose(Mt, C_exact, rtol=1e-4)
    # end torque: the support's reaction on the top twist equals -C, the bottom +C
    f = el.elastic_force(q)
    assert f[3] == pytest.approx(-C_exact, rel=1e-5) and f[8 * n + 3] == pytest.approx(C_exact, rel=1e-5)


def elastica_tip(P, L, EI):
    """Tip of a clamped inextensible elastica under a tip load P (-Y), by a scipy BVP solve."""
    def ode(s, y):
        return np.vstack([np.cos(y[2]), np.sin(y[2]), y[3], P / EI * np.cos(y[2])])

    def bc(ya, yb):
        return np.array([ya[0], ya[1], ya[2], yb[3]])

    s = np.linspace(0, L, 200)
    y0 = np.vstack([s, np.zeros_like(s), np.zeros_like(s), np.zeros_like(s)])
    sol = solve_bvp(ode, bc, s, y0, tol=1e-10, max_nodes=100000)
    assert sol.success
    return sol.y[0, -1], sol.y[1, -1]


def test_cantilever_elastica_large_deflection():
    L, EIc, n = 2.0, 52.12, 24
    P = 3.0 * EIc / L ** 2                 # P L^2 / EI = 3: tip sags by ~0.6 L
    # EA / EI = 2e4: inextensible enough (P / EA = 4e-5) without membrane-locking the elements
    el = BalanceRopeElements(np.full(n, L / n), 1e6, 0.0, 0.0, QD, EIc, RHO, g=0.0)
    q0 = el.straight_coordinates(direction=(1, 0, 0))
    f = np.zeros(el.ndof)
    steps = 6
    fixed = [0, 1, 2, 3, 4, 5, 6]        # clamp: r, phi and the slope r'
    q = q0
    for k in range(1, steps + 1):        # load stepping
        f[8 * n + 1] = -P * k / steps
        q, _, _ = equilibrium(el, q, fixed, f, tol=1e-9)
    x_tip, y_tip = q[8 * n], q[8 * n + 1]
    xe, ye = elastica_tip(P, L, EIc)
    assert ye < -0.5 * L                   # large deflection indeed
    assert abs(x_tip - xe) < 2e-4 * L and abs(y_tip - ye) < 2e-4 * L


@pytest.fixture(scope="module")
def paper_static():
    sc = exuhoist.Scenario.paper()
    return {mu: exuhoist.solve_static(sc.with_updates({"rbrsd.mu": mu}), backend="numpy")
            for mu in (0.0, 0.1)}


def test_paper_mu0_is_planar_in_the_mesh_limit(paper_static):
    """mu = 0: M_t = 0 in the continuum, so the loop is planar; the discrete M_t is the Galerkin
    projection residue, and the out-of-plane offset vanishes quickly with the mesh."""
    z1 = np.abs(paper_static[0.0].balance_rope.r[:, 2]).max()
    fine = exuhoist.Scenario.paper().with_updates({
        "rbrsd.mu": 0.0, "mesh.element_lengths": [x / 2 for x in exuhoist.Scenario().mesh.element_lengths]})
    z2 = np.abs(exuhoist.solve_static(fine, backend="numpy").balance_rope.r[:, 2]).max()
    assert z1 < 5e-3
    assert z2 < z1 / 4


def test_paper_mu0_equals_twist_released_rope_without_coupling(paper_static):
    sol = paper_static[0.0]
    released = exuhoist.Scenario.paper().with_updates({
        "rbrsd.mu": 0.0, "balance_rope.Q_b": 0.0, "balance_rope.Q_c": 0.0,
        "balance_rope.Q_a": QA - QBC ** 2 / QD})
    plain = exuhoist.solve_static(released, backend="numpy")
    assert np.abs(plain.balance_rope.r[:, 2]).max() < 1e-9      # no coupling: exactly planar
    assert np.abs(plain.balance_rope.phi).max() < 1e-9
    d = np.linalg.norm(sol.balance_rope.r - plain.balance_rope.r, axis=1)
    assert d.max() < 5e-3
    # and it is not the same as the rope with the full (twist-locked) axial stiffness
    locked = exuhoist.solve_static(released.with_updates({"balance_rope.Q_a": QA}), backend="numpy")
    assert np.linalg.norm(locked.balance_rope.r - sol.balance_rope.r, axis=1).max() > 10 * d.max()


def test_paper_mu01_twists_and_leaves_the_plane(paper_static):
    sol = paper_static[0.1]
    br = sol.balance_rope
    assert sol.info["rbrsd_left"] == sol.info["rbrsd_right"] == "slip"
    assert sol.info["end_torque_left"] == pytest.approx(-4.0) and sol.info["end_torque_right"] == pytest.approx(4.0)
    # the twisting moment carried by the straight parts equals the friction limit
    straight = (br.s > 60) & (br.s < 900)
    np.testing.assert_allclose(np.abs(br.twisting_moment[straight]), 4.0, rtol=1e-3)
    z = np.abs(br.r[:, 2])
    k = int(np.argmax(z))
    s_low, _ = br.lowest_point()
    assert z[k] > 0.05                                   # clearly out of plane
    assert s_low < br.s[k] < s_low + 10.0                # just past the loop, on the long side
    assert z[k] > 100 * np.abs(paper_static[0.0].balance_rope.r[:, 2]).max()
    # gauge: zero mean twist
    assert abs(np.trapezoid(br.phi, br.s)) < 1e-6 * br.s[-1]


def test_static_solution_roundtrip_and_plot(paper_static, tmp_path):
    sol = paper_static[0.1]
    sol.save(tmp_path / "s.npz")
    back = exuhoist.load(tmp_path / "s.npz")
    np.testing.assert_array_equal(back.balance_rope.r, sol.balance_rope.r)
    assert back.scenario == sol.scenario and back.info["rbrsd_left"] == "slip"
    sol.plot(tmp_path / "fig2.png", others=[paper_static[0.0]])
    assert (tmp_path / "fig2.png").stat().st_size > 10000
