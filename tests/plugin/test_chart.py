"""Charts of the ANCF16LC frame (kinematics.py "Charts"): the Eq. 8 construction with its
singular axis turned about Y, used when the loop's tangent swings towards Z.

Truths: the frame and tau = n'.b are physical (chart-independent) quantities, so a chart
change only re-labels phi (exact at a point); n'.b by finite differences along the rope; the
closed-form offset -psi / +psi of the up- and down-going vertical branches; the chart's
energy and forces against finite differences; the energy of a remapped smooth state converging
to the original at O(le^2)."""
from __future__ import annotations

import numpy as np
import pytest

from exuhoist.model import kinematics as kin


def relerr(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(np.asarray(b)).max(), 1e-300)


def helix(x):
    return np.stack([np.cos(x), 0.3 * x, np.sin(x)], -1)


def helix_chain(x, twist=lambda x: 0.4 * x ** 2, dtwist=lambda x: 0.8 * x):
    """(n, 8) exact nodal data of a twisted helix (r, phi, r', phi') in chart 0."""
    X = np.zeros((x.size, 8))
    X[:, 0:3] = helix(x)
    X[:, 4:7] = np.stack([-np.sin(x), 0.3 * np.ones_like(x), np.cos(x)], -1)
    X[:, 3], X[:, 7] = twist(x), dtwist(x)
    return X


@pytest.mark.parametrize("psi", [0.3, 1.2, 2.9])
def test_frame_is_chart_independent(psi):
    rng = np.random.default_rng(3)
    a, phi = rng.normal(size=(20, 3)), rng.normal(size=20)
    t0, n0, b0 = kin.frame(a, phi)
    t1, n1, b1 = kin.frame(a, phi + kin.chart_offset(a, 0.0, psi), psi)
    assert max(np.abs(t1 - t0).max(), np.abs(n1 - n0).max(), np.abs(b1 - b0).max()) < 1e-14


def test_tau_is_n_prime_dot_b_in_a_turned_chart():
    x = np.array([0.7, 0.75])
    X = helix_chain(x)
    qe = np.concatenate([X[0], X[1]])[None]
    psi, le, xi, h = 1.0, np.array([0.05]), np.array([0.2, 0.5, 0.9]), 1e-6
    st = kin.strains(qe, le, xi, "green", 0, psi=psi)
    dn = (kin.strains(qe, le, xi + h / le[0], "green", 0, psi=psi).n
          - kin.strains(qe, le, xi - h / le[0], "green", 0, psi=psi).n) / (2 * h)
    assert relerr(st.tau, np.einsum("...i,...i", dn, st.b)) < 1e-7
    # singular only along the chart's own axis: the Z tangent is fine in chart 90 deg
    kin.frame(np.array([[1e-9, 0.0, 1.0]]), np.zeros(1), np.pi / 2)
    with pytest.raises(ValueError, match="singular"):
        kin.frame(np.array([[1.0, 1e-9, 0.0]]), np.zeros(1), np.pi / 2)


def test_offsets_of_vertical_branches_are_minus_and_plus_psi():
    """t = +Y: n0 = e x Y turns by psi from Z x Y: phi_psi = phi_0 - psi; t = -Y: + psi."""
    psi = 0.8
    assert np.isclose(kin.chart_offset(np.array([0.0, 1.0, 0.0]), 0.0, psi), -psi)
    assert np.isclose(kin.chart_offset(np.array([0.0, -1.0, 0.0]), 0.0, psi), psi)
    # second order away from the vertical: a 1e-2 rad tilt changes it by O(1e-4)
    tilt = np.array([1e-2, 1.0, 1e-2])
    assert abs(kin.chart_offset(tilt, 0.0, psi) + psi) < 2e-4


def test_choose_chart_turns_away_from_the_loop_tangents():
    """A U-loop in the Y-Z plane (its bottom tangent along Z): chart 0 is singular there; the
    chosen chart has its axis along X, perpendicular to every tangent."""
    th = np.linspace(0, np.pi, 61)
    t = np.stack([np.zeros_like(th), -np.cos(th), np.sin(th)], -1)     # -Y -> Z -> +Y
    psi = kin.choose_chart(t, 0.0)
    assert psi is not None and np.isclose(psi, np.pi / 2)
    assert kin.choose_chart(t, psi) is None                      # keeps a good chart
    t_xy = np.stack([np.sin(th), -np.cos(th), np.zeros_like(th)], -1)
    assert kin.choose_chart(t_xy, 0.0) is None                    # the paper's plane loop


def test_remap_chart_keeps_tau_and_converges():
    """Nodal tau (with the node mean r'') is kept exactly; the element energies of the remapped
    state approach the original ones at second order in the element length."""
    psi, L = 1.3, 1.0
    Q = dict(Q_a=0.0, Q_bc=2.0, Q_d=3.0, EI=0.0)
    errs = []
    for ne in (8, 16, 32):
        x = np.linspace(0.5, 0.5 + L, ne + 1)
        le = np.diff(x)
        X = helix_chain(x)
        V = np.zeros_like(X)
        V[:, 4:7] = np.stack([np.cos(x), np.zeros_like(x), np.sin(x)], -1)  # slopes turning
        V[:, 3] = 1.0
        Y, W = kin.remap_chart(X, V, le, 0.0, psi)
        assert np.allclose(Y[:, [0, 1, 2, 4, 5, 6]], X[:, [0, 1, 2, 4, 5, 6]])
        c = kin.node_curvature_vectors(X, le)
        tau0 = X[:, 7] + kin.chart_term(X[:, 4:7], c, 0.0)
        tau1 = Y[:, 7] + kin.chart_term(Y[:, 4:7], c, psi)
        assert relerr(tau1, tau0) < 1e-13
        # the frame's spin about the tangent, n_dot . b (time differences of the frame
        # itself), is the same at every node in both charts with the remapped phi_dot
        h = 1e-6

        def spin(A, B, p):
            a, ad = A[:, 4:7], B[:, 4:7]
            _, n1, _ = kin.frame(a + h * ad, A[:, 3] + h * B[:, 3], p)
            _, n0, b = kin.frame(a - h * ad, A[:, 3] - h * B[:, 3], p)
            return np.einsum("ij,ij->i", (n1 - n0) / (2 * h), kin.frame(a, A[:, 3], p)[2])

        assert np.allclose(spin(Y, W, psi), spin(X, V, 0.0), atol=1e-7)
        E0 = kin.chain_energy(X, np.zeros_like(X), le, 0.0, **Q, psi=0.0)
        E1 = kin.chain_energy(Y, np.zeros_like(Y), le, 0.0, **Q, psi=psi)
        errs.append(abs(E1 - E0) / E0)
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert errs[-1] < 1e-4 and np.all(rates > 1.8), (errs, rates)


# ---------------------------------------------------------------- the Exudyn torsion object
import exudyn as exu  # noqa: E402
from exuhoist.plugin import torsion_kernel as tk  # noqa: E402
from exuhoist.plugin.torsion_coupling import TorsionCoupling  # noqa: E402
from oracles import torsion as oracles  # noqa: E402
from rope_states import bent_twisted_chain  # noqa: E402
from exuhoist.plugin.cable import ancf16_permutation  # noqa: E402

LE = np.array([0.5, 0.3, 0.8, 0.4])
Q_BC, Q_D = 2.336e5, 2.751e3


def _fd(f, x, h):
    return np.column_stack([(f(x + e) - f(x - e)) / (2 * h) for e in h * np.eye(x.size)])


def _jacobians(tc, q, v):
    """(K, D) dense of the torsion object's compiled Jacobian (the callbacks' path)."""
    return (tc._csr(tk.coupling_jacobian(tc.operators, q + tc.ref, v, fK, fD)).toarray()
            for fK, fD in ((1.0, 0.0), (0.0, 1.0)))


@pytest.fixture(scope="module")
def turned():
    """A curved, twisted, moving 3-D state; torsion object in chart 70 deg."""
    X, x, ref, qd = bent_twisted_chain(LE, seed=0)
    tc = TorsionCoupling(LE, ref, Q_BC, Q_D, 1e-3, 0.01)
    tc.set_chart(np.radians(70.0))
    return tc, x - ref, qd, X


def test_torsion_object_in_a_chart_is_consistent(turned):
    tc, q, qd, X = turned
    qe = X.ravel()[8 * np.arange(LE.size)[:, None] + np.arange(16)]
    xi, wg = kin.gauss_legendre(5)
    W = kin.energy_density(qe, LE, xi, 0.0, Q_BC, Q_D, 0.0, axial="engineering", order=0,
                           psi=tc.psi)
    assert np.isclose(tc.strain_energy(q), np.sum(W * LE[:, None] * wg), rtol=1e-13)
    f_fd = np.array([(tc.strain_energy(q + h) - tc.strain_energy(q - h)) / 2e-6
                     for h in 1e-6 * np.eye(q.size)])
    assert relerr(tc.lhs(q, np.zeros_like(q)), f_fd) < 1e-8
    for v in (np.zeros_like(qd), qd):
        assert relerr(tc.lhs(q, v), oracles.force(tc.operators, q + tc.ref, v)) < 1e-12
    K, D = _jacobians(tc, q, qd)
    assert relerr(K, _fd(lambda x: tc.lhs(x, qd), q, 1e-7)) < 1e-6
    assert relerr(D, _fd(lambda v: tc.lhs(q, v), qd, 1e-7)) < 1e-6
    for method in (oracles.jacobians_complex_step, oracles.jacobians_hessian):
        Km, Dm = (tc._csr(B).toarray() for B in method(tc.operators, q + tc.ref, qd))
        assert relerr(K, Km) < 1e-12 and relerr(D, Dm) < 1e-12


def test_exudyn_callbacks_in_a_chart(turned):
    """The callbacks Exudyn calls (the compiled kernels) in chart 70 deg against the NumPy
    oracle of the same closed forms."""
    tc, q, qd, _ = turned
    K, D = (tc._csr(B).toarray() for B in oracles.numpy_jacobians(tc.operators, q + tc.ref, qd))
    J = tc.uf_jacobian(None, 0.0, 0, list(q), list(qd), 0.7, 0.3)
    assert relerr(J.toarray(), 0.7 * K + 0.3 * D) < 1e-13
    assert relerr(tc.uf_force(None, 0.0, 0, list(q), list(qd)),
                  -oracles.numpy_force(tc.operators, q + tc.ref, qd)) < 1e-13


def test_torsion_object_physics_does_not_depend_on_the_chart(turned):
    """Same physical state in chart 0 and in chart 70 deg (phi, rates remapped): the strain and
    rotary kinetic energies agree up to the O(le^2) re-interpolation of phi. (The generalized
    forces on r, r' differ: they are taken at fixed phi of different charts.)"""
    tc, _, _, _ = turned
    ne, L = 64, 1.0
    x = np.linspace(0.4, 0.4 + L, ne + 1)
    le = np.diff(x)
    X = helix_chain(x)
    w = np.array([0.3, -0.2, 0.5])               # the helix turning rigidly at w, twisting
    V = np.zeros_like(X)
    V[:, 0:3], V[:, 4:7] = np.cross(w, X[:, 0:3]), np.cross(w, X[:, 4:7])
    V[:, 3], V[:, 7] = 0.5, 0.2
    psi = np.radians(70.0)
    Y, W = kin.remap_chart(X, V, le, 0.0, psi)
    nn = ne + 1
    perm = ancf16_permutation(nn)

    def local(A):
        out = np.empty(8 * nn)
        out[perm] = A.ravel()
        return out

    ref = np.zeros(8 * nn)                  # absolute coordinates as displacements
    t0 = TorsionCoupling(le, ref, Q_BC, Q_D, 1e-3, 0.0)
    t1 = TorsionCoupling(le, ref, Q_BC, Q_D, 1e-3, 0.0)
    t1.set_chart(psi)
    T = lambda tc, A, B: 0.5 * local(B) @ (tc._csr(tc.rotary_mass_blocks(local(A))) @ local(B))
    assert np.isclose(T(t1, Y, W), T(t0, X, V), rtol=1e-4)
    assert np.isclose(t1.strain_energy(local(Y)), t0.strain_energy(local(X)), rtol=1e-4)


# ---------------------------------------------------------------- the NumPy reference
from exuhoist.reference.ancf16lc import BalanceRopeElements  # noqa: E402
from exuhoist import NumpyBackend


def test_reference_elements_in_a_chart_are_consistent(turned):
    _, _, qd, X = turned
    el = BalanceRopeElements(LE, 1.097e5, 2.371e3, 2.301e3, 2.751e1, 5.0, 6.42, J_m=1e-2,
                             zeta_B=0.01)
    el.set_chart(np.radians(70.0))
    q = X.ravel()
    f, K = el.elastic_force_and_stiffness(q)
    assert relerr(f, np.array([(el.strain_energy(q + e) - el.strain_energy(q - e)) / 2e-6
                               for e in 1e-6 * np.eye(q.size)])) < 1e-7
    assert relerr(K.toarray(), _fd(el.elastic_force, q, 1e-7)) < 1e-6
    qdd = np.roll(qd, 3)
    Ja, Jd = el.inertia_jacobians(q, qd, qdd)
    assert relerr(Ja.toarray(), _fd(lambda x: el.inertia_force(x, qd, qdd), q, 1e-7)) < 1e-6
    assert relerr(Jd.toarray(), _fd(lambda v: el.inertia_force(q, v, qdd), qd, 1e-7)) < 1e-6
    Cq, C = el.damping_jacobians(q, qd)
    assert relerr(C.toarray(), _fd(lambda v: el.damping_force(q, v), qd, 1e-7)) < 1e-6
    # frames agree with chart 0 once phi is remapped (tangents exactly; normals to the
    # re-interpolation of phi on this coarse, noisy 4-element chain: the rate is tested above)
    el0 = BalanceRopeElements(LE, 1.097e5, 2.371e3, 2.301e3, 2.751e1, 5.0, 6.42)
    Y, _ = kin.remap_chart(X, np.zeros_like(X), LE, 0.0, el.psi)
    t0, n0, _ = el0.frames(X.ravel())
    t1, n1, _ = el.frames(Y.ravel())
    assert np.abs(t1 - t0).max() < 1e-14 and np.abs(n1 - n0).max() < 0.1


# ---------------------------------------------------------------- a switch during a run
def _compare_switch(a, b, t_switch):
    """A run with a chart switch against the same run without: the switch is a re-labelling of
    phi, so the motion must not notice it beyond the O(le^2) re-interpolation of phi."""
    i = b.info
    assert i["chart_switch_count"] == 1 and np.isclose(i["chart_switch_times"][0], t_switch)
    assert np.isclose(i["chart_switch_psi_deg"][0], 60.0)
    # the restart carries accelerations and multipliers over: no force jump is measured
    assert abs(i["chart_switch_energy_jump"][0]) < 1e-3
    assert np.isnan(i["chart_switch_force_jump"][0]) or i["chart_switch_force_jump"][0] < 1e-3
    assert a.info["chart_switch_count"] == 0
    conv = a.conveyance - a.conveyance[0]
    assert np.abs(b.conveyance - a.conveyance).max() < 1e-3 * np.abs(conv).max()
    # end twist rates: 1 % of the peak, or 2e-3 rad/s (the restart with consistent
    # accelerations rings the light torsional modes a little; the trip's rates reach 45 rad/s)
    assert np.abs(b.end_twist_rate - a.end_twist_rate).max() < max(
        0.01 * np.abs(a.end_twist_rate).max(), 2e-3)
    assert np.abs(b.balance_rope.r - a.balance_rope.r).max() < 5e-3          # m
    # stored phi is in the paper's chart on both sides of the switch
    assert np.abs(b.balance_rope.phi - a.balance_rope.phi).max() < 5e-3      # rad


@pytest.mark.slow          # three paper-hoist runs; the chart remap itself is tested above
def test_chart_switch_during_an_exudyn_run():
    from exuhoist.plugin.run import simulate
    from exuhoist.plugin.static import solve_static
    from exuhoist.model.scenario import Scenario
    sc = Scenario.paper()
    st = solve_static(sc)
    a = simulate(sc, 0.6, progress=False, static=st, backend=NumpyBackend(chart_following=False))
    b = simulate(sc, 0.6, progress=False, static=st, backend=NumpyBackend(chart_following=[(0.3, np.radians(60.0))]))
    _compare_switch(a, b, 0.3)
    # free choice: the paper's plane U-loop never asks for a switch
    assert simulate(sc, 0.1, progress=False, static=st).info["chart_switch_count"] == 0


@pytest.mark.slow
def test_chart_switch_during_a_reference_run():
    from exuhoist.reference.run import simulate
    from exuhoist.model.scenario import Scenario
    sc = Scenario.paper()
    kw = dict(progress=False, loop_following=False)
    a = simulate(sc, 0.2, **kw, backend=NumpyBackend(chart_following=False))
    b = simulate(sc, 0.2, **kw, backend=NumpyBackend(chart_following=[(0.1, np.radians(60.0))]))
    _compare_switch(a, b, 0.1)


def test_remap_chart_accelerations_are_the_second_time_derivative():
    """The chain moves along X(t) = X + t V + t^2/2 A (chart 0): remap_chart of its state at
    t = -d, 0, d, differenced twice in time, gives the accelerations in chart psi that
    remap_chart_accelerations computes from (X, V, A) (positions and slopes unchanged).
    Tolerance: the outer difference's O(d^2) with d = 1e-3 and round-off eps / d^2."""
    x = np.linspace(0.5, 1.5, 17)
    le = np.diff(x)
    X = helix_chain(x)
    rng = np.random.default_rng(3)
    V = 0.5 * rng.standard_normal(X.shape)
    A = 2.0 * rng.standard_normal(X.shape)
    for psi in (0.4, 1.3, 2.7):
        d = 1e-3
        Y = [kin.remap_chart(X + t * V + 0.5 * t * t * A, V + t * A, le, 0.0, psi)[0]
             for t in (-d, 0.0, d)]
        fd = (Y[2] - 2 * Y[1] + Y[0]) / d ** 2
        An = kin.remap_chart_accelerations(X, V, A, le, 0.0, psi)
        assert np.array_equal(An[:, [0, 1, 2, 4, 5, 6]], A[:, [0, 1, 2, 4, 5, 6]])
        for col in (3, 7):
            assert np.abs(An[:, col] - fd[:, col]).max() < 1e-5 * np.abs(fd[:, col]).max() + 1e-4
        assert np.abs(An[:, 3] - A[:, 3]).max() > 0.1           # the offsets do move


def test_remap_chart_is_continuous_along_a_u_loop():
    """The offsets of a U-loop (down-going branch +psi, up-going branch -psi) meet at +-pi for
    psi near pi: they are unwrapped along the rope, so no 2 pi jump enters tau between two
    nodes (it did on the paper trip at 118 s: torsion energy -957 J -> 3.2e5 J)."""
    R0, ne = 1.25, 120
    s = np.linspace(0.0, 4.0 + np.pi * R0 + 4.0, ne + 1)
    X = np.zeros((s.size, 8))
    for i, x in enumerate(s):
        if x < 4.0:                                   # down the left branch
            X[i, 0:3], X[i, 4:7] = (0.0, -x, 0.0), (0.0, -1.0, 0.0)
        elif x < 4.0 + np.pi * R0:                    # round the bottom
            th = (x - 4.0) / R0
            X[i, 0:3] = (R0 - R0 * np.cos(th), -4.0 - R0 * np.sin(th), 0.0)
            X[i, 4:7] = (np.sin(th), -np.cos(th), 0.0)
        else:                                         # up the right branch
            X[i, 0:3], X[i, 4:7] = (2 * R0, -4.0 + (x - 4.0 - np.pi * R0), 0.0), (0.0, 1.0, 0.0)
    X[:, 3], X[:, 7] = 0.3 * s, 0.3
    le = np.diff(s)
    Q = dict(rho=0.0, Q_a=0.0, Q_bc=0.0, Q_d=2751.0, EI=0.0)
    E0 = kin.chain_energy(X, 0 * X, le, **Q)
    for deg in (150.0, 175.0):
        psi = np.radians(deg)
        Y, _ = kin.remap_chart(X, np.zeros_like(X), le, 0.0, psi)
        assert np.abs(np.diff(Y[:, 3])).max() < 1.0          # no 2 pi steps between nodes
        assert np.isclose(kin.chain_energy(Y, 0 * Y, le, **Q, psi=psi), E0, rtol=1e-3)
        phi, _ = kin.twist_in_chart(Y, np.zeros_like(Y), psi)
        assert np.allclose(phi, X[:, 3], atol=1e-9)           # back in the paper's chart


def test_end_phi_rows_from_the_end_elements(turned):
    """TorsionCoupling.end_phi_lhs (the RBRSD's internal torque) = the end-phi rows of lhs."""
    tc, q, qd, _ = turned
    perm, nn = tc.perm, tc.nn
    for v in (qd, np.zeros_like(qd)):
        f = tc.lhs(q, v)
        assert np.allclose(tc.end_phi_lhs(q, v), [f[perm[3]], f[perm[8 * (nn - 1) + 3]]],
                           rtol=1e-12, atol=1e-12 * np.abs(f).max())
