"""The reference's mu = 0 U-loop against an independent planar elastica BVP (scipy solve_bvp):
shape, lowest point and the recovered tension along the whole rope."""
import numpy as np
import pytest

import exuhoist
from exuhoist.reference.static import solve_static
from exuhoist.validation.references.elastica import solve_u_loop


def test_u_loop_matches_extensible_elastica():
    sc = exuhoist.Scenario.paper().with_updates({"rbrsd.mu": 0.0})
    br = sc.balance_rope
    sol = solve_static(sc, axial="engineering")
    r = sol.balance_rope.r
    q = sol.balance_rope.q.reshape(-1, 8)
    theta = np.unwrap(np.arctan2(q[:, 5], q[:, 4]))
    Qbc = 0.5 * (br.Q_b + br.Q_c)
    bvp = solve_u_loop(br.length, sc.geometry.S_c, sc.geometry.H, br.Q_a - Qbc ** 2 / br.Q_d, br.EI,
                       br.rho, sc.g, sol.balance_rope.s, np.vstack([r[:, 0], r[:, 1], theta]))
    Y = bvp.sol(sol.balance_rope.s)
    d = np.hypot(Y[0] - r[:, 0], Y[1] - r[:, 1])
    assert d.max() < 3e-3                            # within the mesh's own out-of-plane error
    # the loop's lowest point, and the tension at both attachments
    i = np.argmin(Y[1])
    assert r[:, 1].min() == pytest.approx(Y[1][i], abs=2e-3)
    N_bvp = Y[3] * np.cos(Y[2]) + Y[4] * np.sin(Y[2])
    np.testing.assert_allclose(sol.balance_rope.axial_force[[0, -1]], N_bvp[[0, -1]], rtol=1e-4)
    # the tension recovered from the element equilibrium (results/sections.py) along the whole
    # rope, the loop included: within the bound stated for the 0.2 m bend mesh, 0.05 N
    # (measured 0.022 N of 58.7 kN), and at the lowest point (0.845 N against 0.856 N)
    N = sol.balance_rope.axial_force
    assert np.abs(N - N_bvp).max() < 0.05
    assert abs(N[i] - N_bvp[i]) < 0.05 and N.min() > 0
