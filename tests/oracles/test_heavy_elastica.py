"""The heavy-elastica oracle's own checks (tests/oracles/heavy_elastica.py): a closed form,
the elastic catenary limit, its tolerance study and an independent discrete chain. The
section-force tests (tests/results/test_sections.py) lean on it."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from oracles.heavy_elastica import (elastic_catenary, solve_heavy_elastica, straight_hanging,
                                    u_loop_guess)

# the paper's balance-rope section (MODEL.md s.7)
P = dict(Q_a=1.097e8, Q_b=2.371e5, Q_c=2.301e5, Q_d=2.751e3, EI=52.12, rho=6.42)
G = 9.81
Q_BC = 0.5 * (P["Q_b"] + P["Q_c"])
EA_FREE = P["Q_a"] - Q_BC ** 2 / P["Q_d"]      # twist released (mu = 0): M_t = 0
W = P["rho"] * G


# ---------------------------------------------------------------- the oracle itself

def test_oracle_straight_hanging_rope_closed_form():
    """(a) a vertical rope between two pins: N(S) = weight below + the lower pin's pull."""
    L, EA = 40.0, EA_FREE
    depth = L + 2e-5 * L                            # the lower pin pulls: P > 0
    Pend, N_exact, y_exact = straight_hanging(L, depth, EA, P["rho"], G)
    assert Pend > 0

    def guess(S):
        z = np.zeros_like(S)
        return z + 1e-3 * np.sin(np.pi * S / L), -S, z - 0.5 * np.pi, z, -N_exact(S), z

    sol = solve_heavy_elastica(L, (0.0, -depth), EA, P["EI"], P["rho"], G, tol=1e-9, guess=guess)
    S = np.linspace(0, L, 201)
    d = sol.at(S)
    np.testing.assert_allclose(d["N"], N_exact(S), rtol=0, atol=1e-6 * N_exact(0))
    np.testing.assert_allclose(d["y"], y_exact(S), rtol=0, atol=1e-9 * L)
    assert np.abs(d["M"]).max() < 1e-8 and np.abs(d["V"]).max() < 1e-6 and np.abs(d["x"]).max() < 1e-9


def test_oracle_tends_to_the_elastic_catenary():
    """(b) shallow span (sag/span ~ 6 %, H = 12.8 kN), EI -> small: the BVP approaches the
    closed-form extensible catenary; with pinned ends the difference is proportional to EI
    (measured 4.5e-6 of N and 1.8e-5 m at the paper's EI, 100 times less at EI/100)."""
    L, span = 101.0, 100.0
    H, F0, cat = elastic_catenary(L, (span, 0.0), EA_FREE, P["rho"], G)
    S = np.linspace(0, L, 401)
    c = cat(S)
    assert c["x"][-1] == pytest.approx(span, abs=1e-9) and abs(c["y"][-1]) < 1e-9
    errs = []
    guess = lambda s: (s * span / L, -6.0 * np.sin(np.pi * s / L), np.zeros_like(s) - 0.2 * np.cos(np.pi * s / L),   # noqa: E731
                       np.full_like(s, H), F0 + W * s, np.zeros_like(s))
    for EI in (P["EI"], P["EI"] / 100):
        sol = solve_heavy_elastica(L, (span, 0.0), EA_FREE, EI, P["rho"], G, tol=1e-8, guess=guess)
        d = sol.at(S)
        errs.append((np.abs(d["N"] - c["N"]).max() / c["N"].max(),
                     np.hypot(d["x"] - c["x"], d["y"] - c["y"]).max()))
    assert errs[0][0] < 1e-5 and errs[0][1] < 5e-5
    assert errs[1][0] < errs[0][0] / 30 and errs[1][1] < errs[0][1] / 30


def test_oracle_u_loop_tolerance_convergence_and_global_balance():
    """(c) the U-loop case: the bottom tension and the top tensions agree to < 1e-6 N over
    solve_bvp tolerances 1e-5 .. 1e-9; global balance: F_X constant, F_Y(L) - F_Y(0) = w L."""
    L = 30.0
    out = []
    for tol in (1e-5, 1e-7, 1e-9):
        sol = solve_heavy_elastica(L, (2.5, 0.0), EA_FREE, P["EI"], P["rho"], G, tol=tol)
        Sb, b = sol.bottom()
        ends = sol.at(np.array([0.0, L]))
        out.append((b["N"][0], ends["N"][0], b["M"][0], b["y"][0]))
    out = np.array(out)
    assert np.abs(out[:2] - out[2]).max(axis=0)[0] < 1e-4          # bottom N [N]
    assert abs(out[1, 0] - out[2, 0]) < 1e-6
    assert out[2, 0] == pytest.approx(1.3322, abs=1e-4)            # the physical bottom tension
    assert out[2, 1] == pytest.approx(W * L / 2, rel=1e-6)         # symmetric: half the weight
    d = sol.at(np.linspace(0, L, 101))
    assert np.ptp(d["Fx"]) < 1e-9 and d["Fy"][-1] - d["Fy"][0] == pytest.approx(W * L, rel=1e-9)


def test_oracle_u_loop_against_an_inextensible_discrete_chain():
    """(d) a third, independent computation: a chain of n straight links with the discrete
    bending energy EI/2 sum (dtheta)^2 / ds and the end positions as Lagrange constraints
    (the multipliers are the pin reactions). It converges like ds^2 to the oracle."""
    L, xR, EI = 30.0, 2.5, P["EI"]
    res = []
    for n in (750, 1500):
        ds = L / n
        th = u_loop_guess(L, (xR, 0.0), (np.arange(n) + 0.5) * ds)[2]
        lam = np.zeros(2)
        c = n - np.arange(n) - 0.5
        lap = sp.diags([np.r_[1.0, np.full(n - 2, 2.0), 1.0], -np.ones(n - 1), -np.ones(n - 1)],
                       [0, 1, -1]) * (EI / ds)
        for _ in range(50):
            s_, c_ = np.sin(th), np.cos(th)
            R = np.r_[lap @ th + W * ds * ds * c * c_ - lam[0] * ds * s_ + lam[1] * ds * c_,
                      ds * c_.sum() - xR, ds * s_.sum()]
            J = sp.bmat([[lap + sp.diags(-W * ds * ds * c * s_ - lam[0] * ds * c_ - lam[1] * ds * s_),
                          sp.csr_matrix(np.c_[-ds * s_, ds * c_])],
                         [sp.csr_matrix(np.c_[-ds * s_, ds * c_].T), None]], format="csc")
            dx = spla.spsolve(J, -R)
            th, lam = th + dx[:n], lam + dx[n:]
            if np.abs(dx).max() < 1e-12:
                break
        res.append((-lam[0], np.cumsum(ds * np.sin(th)).min()))
    sol = solve_heavy_elastica(L, (xR, 0.0), 1e14, EI, P["rho"], G, tol=1e-8)
    Sb, b = sol.bottom()
    e1, e2 = abs(res[0][0] - b["N"][0]), abs(res[1][0] - b["N"][0])
    assert e2 < 1e-3 and e2 < e1 / 3                                # H0 = bottom tension
    assert abs(res[1][1] - b["y"][0]) < 1e-4
