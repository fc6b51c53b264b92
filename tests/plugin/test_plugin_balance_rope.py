"""Tests of the Exudyn balance rope (plugin/balance_rope.py, plugin/static.py).

Truths: finite differences of the energy / forces, the shared kernel (kinematics.py), closed
forms of straight ropes, and the NumPy reference backend (cross-check on the paper's static
U-loop, apples to apples with the reference's axial='engineering', and bounded against its
Green-strain result).
"""
from __future__ import annotations

import numpy as np
import pytest

import exudyn as exu
import exudyn.itemInterface as eii

from exuhoist.model import kinematics as kin
from exuhoist.model.section import RopeSection
from exuhoist.plugin import torsion_kernel as tk
from exuhoist.plugin.balance_rope import add_balance_rope
from exuhoist.plugin.torsion_coupling import TorsionCoupling
from exuhoist.plugin.cable import dynamic_settings
from exuhoist.model.scenario import Scenario
from oracles import torsion as oracles
from rope_states import bent_twisted_chain

P = dict(Q_a=1.097e8, Q_b=2.371e5, Q_c=2.301e5, Q_d=2.751e3, EI=52.12, rho=6.42)
Q_BC = 0.5 * (P["Q_b"] + P["Q_c"])
LE = np.array([0.5, 0.3, 0.8, 0.4])


def relerr(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(np.asarray(b)).max(), 1e-300)


def fd(f, x, h):
    cols = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    return np.column_stack(cols)


@pytest.fixture(scope="module")
def random_state():
    """A curved, stretched, twisted 3-D state on a non-uniform 4-element mesh, an arbitrary
    (different) reference, random velocities; object-local vectors."""
    X, x, ref, qd = bent_twisted_chain(LE, seed=0)
    tc = TorsionCoupling(LE, ref, Q_BC, P["Q_d"], 1e-3, 0.01)
    return tc, x - ref, qd, X


def test_energy_matches_kernel_and_force_is_its_gradient(random_state):
    tc, q, qd, X = random_state
    qe = X.ravel()[8 * np.arange(LE.size)[:, None] + np.arange(16)]
    xi, wg = kin.gauss_legendre(5)
    W = kin.energy_density(qe, LE, xi, 0.0, Q_BC, P["Q_d"], 0.0, axial="engineering", order=0)
    assert np.isclose(tc.strain_energy(q), np.sum(W * LE[:, None] * wg), rtol=1e-13)
    f = tc.lhs(q, np.zeros_like(q))
    f_fd = np.array([(tc.strain_energy(q + h) - tc.strain_energy(q - h)) / 2e-6
                     for h in 1e-6 * np.eye(q.size)])
    assert relerr(f, f_fd) < 1e-8
    # closed form == the kinematics.py kernel (oracle), at rest and moving (damping +
    # quadratic velocity terms)
    for v in (np.zeros_like(qd), qd):
        assert relerr(tc.lhs(q, v), oracles.force(tc.operators, q + tc.ref, v)) < 1e-12


def _jacobians(tc, q, v):
    """(K, D) dense of the torsion object's compiled Jacobian (the callbacks' path)."""
    return (tc._csr(tk.coupling_jacobian(tc.operators, q + tc.ref, v, fK, fD)).toarray()
            for fK, fD in ((1.0, 0.0), (0.0, 1.0)))


def test_jacobians_vs_finite_differences(random_state):
    tc, q, qd, _ = random_state
    K, D = _jacobians(tc, q, qd)
    assert relerr(K, fd(lambda x: tc.lhs(x, qd), q, 1e-7)) < 1e-6
    assert relerr(D, fd(lambda v: tc.lhs(q, v), qd, 1e-7)) < 1e-6
    # the closed form agrees with the oracles: full complex step and the kernel's analytic
    # Hessians; at rest too (no damping / quadratic-velocity terms)
    for v in (qd, np.zeros_like(qd)):
        Kf, Df = _jacobians(tc, q, v)
        for method in (oracles.jacobians_complex_step, oracles.jacobians_hessian):
            Km, Dm = (tc._csr(B).toarray() for B in method(tc.operators, q + tc.ref, v))
            assert relerr(Kf, Km) < 1e-12 and relerr(Df, Dm) < 1e-12
    # the Exudyn callback returns fODE2 K + fODE2_t D (lists in, as Exudyn passes them)
    J = tc.uf_jacobian(None, 0.0, 0, list(q), list(qd), 0.7, 0.3)
    assert relerr(J.toarray(), 0.7 * K + 0.3 * D) < 1e-14
    assert relerr(tc.uf_force(None, 0.0, 0, list(q), list(qd)), -tc.lhs(q, qd)) < 1e-15


def test_quadratic_velocity_terms_are_lagrange(random_state):
    """f_qv = dM/dt qd - d/dq (1/2 qd^T M qd) with M = the rotary mass of the mass callback."""
    tc, q, qd, _ = random_state
    M = lambda x: tc._csr(tc.rotary_mass_blocks(x)).toarray()
    h = 1e-6
    T = lambda x: 0.5 * qd @ M(x) @ qd
    f_qv = (M(q + h * qd) - M(q - h * qd)) / (2 * h) @ qd - np.array(
        [(T(q + e) - T(q - e)) / (2 * h) for e in h * np.eye(q.size)])
    tc0 = TorsionCoupling(tc.le, tc.ref, Q_BC, P["Q_d"], 0.0, tc.zeta_B)
    assert relerr(tc.lhs(q, qd) - tc0.lhs(q, qd), f_qv) < 1e-6
    # mass symmetric positive semi-definite, twist block 2 J_m int N N
    Mq = M(q)
    assert np.allclose(Mq, Mq.T) and np.linalg.eigvalsh(Mq).min() > -1e-12


def _system(le, X, g=0.0, **kw):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    section = RopeSection(**P, J_m=kw.pop("J_m", None), zeta_B=kw.pop("zeta_B", 0.0))
    items = add_balance_rope(mbs, le, section, X, g=g, show=False, **kw)
    gn = mbs.AddNode(eii.NodePointGround(visualization=eii.VNodePointGround(show=False)))
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    return SC, mbs, items, gm


def _fix(mbs, gm, node, coords):
    for c in coords:
        m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=c))
        mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, m]))


def _static(mbs, steps=5, verbose=0):
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.staticSolver.numberOfLoadSteps = steps
    ss.staticSolver.newton.relativeTolerance = 1e-9
    ss.staticSolver.newton.absoluteTolerance = 1e-7
    ss.staticSolver.verboseMode = verbose
    assert mbs.SolveStatic(ss)


def _straight(le, direction):
    s = np.concatenate([[0.0], np.cumsum(le)])
    X = np.zeros((s.size, 8))
    X[:, 0:3] = s[:, None] * np.asarray(direction, float)
    X[:, 4:7] = direction
    return s, X


def test_coordinates_roundtrip_and_markers():
    le = np.array([1.0, 0.5, 2.0])
    s, X = _straight(le, (1.0, 0.0, 0.0))
    X[:, 3], X[:, 7] = 0.1 * s, 0.1
    SC, mbs, items, gm = _system(le, X)
    mL, mR = items.phi_marker(mbs, 0), items.phi_marker(mbs, -1)
    assert items.phi_marker(mbs, 3) == mR
    mbs.Assemble()
    assert np.allclose(items.coordinates(mbs), X)
    q = items.global_vector(mbs, X + 0.01)
    assert np.allclose(items.coordinates(mbs, q), X + 0.01)
    assert items.phi_index(mbs, -1) == mbs.GetNodeODE2Index(items.torsion_node) + 6


def test_cable_damping_is_kelvin_voigt_zeta_B():
    """Exudyn's cable adds axialDamping * eps_t to N and bendingDamping * kappa_t to the moment
    (strain-rate damping, checked here through its outputs): add_balance_rope sets them to
    zeta_B Q_a [N s] and zeta_B EI [N m^2 s], the Kelvin-Voigt parts of Eq. 13."""
    le, zeta, v, w = np.array([2.0]), 0.01, 0.3, 0.4
    s, X = _straight(le, (1.0, 0.0, 0.0))
    V = np.zeros_like(X)
    V[1, 0], V[:, 4] = v, v / 2.0          # uniform stretching rate eps_t = v / L
    V[1, 5] = w                            # slope rate at the right end: kappa_t = (6 xi - 2) w / L
    SC, mbs, items, gm = _system(le, X, zeta_B=zeta, initial_velocities=V)
    mbs.Assemble()
    o, cfg = items.cable.objects[0], exu.ConfigurationType.Initial
    for x in (0.3, 1.0):
        N = mbs.GetObjectOutputBody(o, exu.OutputVariableType.ForceLocal, localPosition=[x, 0, 0],
                                    configuration=cfg)
        M = mbs.GetObjectOutputBody(o, exu.OutputVariableType.TorqueLocal, localPosition=[x, 0, 0],
                                    configuration=cfg)
        assert np.isclose(float(np.atleast_1d(N)[0]), zeta * P["Q_a"] * v / 2.0, rtol=1e-10)
        assert np.isclose(np.atleast_1d(M)[-1], zeta * P["EI"] * (6 * x / 2.0 - 2) * w / 2.0,
                          rtol=1e-10)


def test_uniform_twist_straight_rope_torque():
    """Straight rope, torque T at the right end, axially free: M_t = T, N = 0 everywhere, so
    [eps, tau] = [[Q_a, Q_bc], [Q_bc, Q_d]]^-1 [0, T]; end rotation tau L, elongation eps L."""
    le = np.array([1.5, 0.5, 1.0, 2.0])
    L, T = le.sum(), 20.0
    s, X = _straight(le, (1.0, 0.0, 0.0))
    SC, mbs, items, gm = _system(le, X)
    _fix(mbs, gm, items.cable.nodes[0], (0, 1, 2))
    _fix(mbs, gm, items.cable.nodes[-1], (1, 2))
    mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, items.phi_marker(mbs, 0)]))
    mbs.AddLoad(eii.LoadCoordinate(markerNumber=items.phi_marker(mbs, -1), load=T))
    mbs.Assemble()
    _static(mbs)
    eps, tau = np.linalg.solve([[P["Q_a"], Q_BC], [Q_BC, P["Q_d"]]], [0.0, T])
    Y = items.coordinates(mbs)
    assert np.isclose(Y[-1, 3], tau * L, rtol=1e-7)
    assert np.allclose(Y[:, 7], tau, rtol=1e-7)
    assert np.isclose(Y[-1, 0] - L, eps * L, rtol=1e-6)
    assert np.abs(Y[:, [1, 2, 5, 6]]).max() < 1e-10
    _, N, Mt = items.section_forces(mbs)
    assert np.abs(N).max() < 1e-6 * abs(Q_BC * tau) and np.allclose(Mt, T, rtol=1e-7)


def test_vertical_rope_end_mass_free_twist_closed_form():
    """Rope hanging along -Y, clamped and twist-fixed at the top, end force M g at the free,
    twist-free bottom (a LoadForceVector; the top slope direction is held, |r'| free). Closed form:
    N(x) = (M + rho (L - x)) g; M_t = 0 -> tau = -Q_bc/Q_d eps, N = (Q_a - Q_bc^2/Q_d) eps;
    bottom rotation phi(L) = int tau dx, bottom drop L + int eps dx."""
    le = np.array([4.0, 6.0, 5.0, 10.0, 12.5, 12.5])
    L, M, g = le.sum(), 1.0e4, 9.81
    s, X = _straight(le, (0.0, -1.0, 0.0))
    SC, mbs, items, gm = _system(le, X, g=g)
    _fix(mbs, gm, items.cable.nodes[0], (0, 1, 2, 3, 5))   # slope direction, not |r'|
    mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, items.phi_marker(mbs, 0)]))
    mb = items.position_marker(mbs, -1)
    mbs.AddLoad(eii.LoadForceVector(markerNumber=mb, loadVector=[0.0, -M * g, 0.0]))
    mbs.Assemble()
    _static(mbs, steps=4)
    Q_eff = P["Q_a"] - Q_BC ** 2 / P["Q_d"]
    N_x = lambda x: (M + P["rho"] * (L - x)) * g
    s_g, N, Mt = items.section_forces(mbs)
    assert relerr(N, N_x(s_g)) < 1e-7
    assert np.abs(Mt).max() < 1e-6 * Q_BC * N_x(0.0) / Q_eff
    int_eps = g * (M * L + P["rho"] * L ** 2 / 2) / Q_eff
    Y = items.coordinates(mbs)
    assert np.isclose(Y[-1, 3], -Q_BC / P["Q_d"] * int_eps, rtol=1e-7)
    assert np.isclose(-Y[-1, 1] - L, int_eps, rtol=1e-7)
    eps_n = N_x(s) / Q_eff
    assert np.allclose(Y[:, 7], -Q_BC / P["Q_d"] * eps_n, rtol=1e-6)


@pytest.mark.parametrize("mass", ["split", "callback"])
def test_rigid_spin_dynamics_uses_rotary_inertia(mass):
    """Straight free-twist rope, ends pinned in position, constant torque T at one end:
    the mean twist follows the rigid spin  T t^2 / (2 * 2 J_m L) (axial angular momentum;
    |n_dot|^2 + |b_dot|^2 = 2 phi_dot^2 on a straight rope), whatever the torsion waves do.
    Split mass: the whole J_m sits in the constant M0 (r' does not change)."""
    le = np.array([0.5, 0.25, 0.75, 0.5])
    L, T, J_m = le.sum(), 1.0, 6.42e-4
    s, X = _straight(le, (1.0, 0.0, 0.0))
    SC, mbs, items, gm = _system(le, X, J_m=J_m, mass=mass)
    _fix(mbs, gm, items.cable.nodes[0], (0, 1, 2))
    _fix(mbs, gm, items.cable.nodes[-1], (0, 1, 2))
    mbs.AddLoad(eii.LoadCoordinate(markerNumber=items.phi_marker(mbs, -1), load=T))
    mbs.Assemble()
    t_end = 0.02
    ss = dynamic_settings(1e-3, t_end, spectral_radius=0.8, relative_tolerance=1e-8,
                          absolute_tolerance=1e-8)
    mbs.SolveDynamic(ss)
    Y = items.coordinates(mbs)
    # exact integral of the Hermite-interpolated phi (Eq. 31)
    mean_phi = np.sum(le / 2 * (Y[:-1, 3] + Y[1:, 3]) + le ** 2 / 12 * (Y[:-1, 7] - Y[1:, 7])) / L
    assert np.isclose(mean_phi, T * t_end ** 2 / (4 * J_m * L), rtol=1e-9)
    assert items.coupling.stats["jacobian"] > 0
    assert items.coupling.stats["mass" if mass == "callback" else "mass_evaluations"] > 0


# ---------------------------------------------------------------- cross-check, paper U-loop
@pytest.fixture(scope="module")
def cross():
    import exuhoist
    from exuhoist.reference.static import solve_static as ref_static
    out = {}

    def get(mu, backends=("exudyn", "numpy")):
        """(exudyn, numpy) static solutions of the paper case at mu, each solved once, on
        first use (None for a backend not asked for)."""
        sc = Scenario.paper().with_updates({"rbrsd.mu": mu})
        for b in backends:
            if (mu, b) not in out:
                out[mu, b] = (exuhoist.solve_static(sc, backend="exudyn") if b == "exudyn"
                              else ref_static(sc, axial="engineering"))
        return tuple(out.get((mu, b)) for b in ("exudyn", "numpy"))
    return get


@pytest.mark.parametrize("mu", [0.0, pytest.param(0.1, marks=pytest.mark.slow)])
def test_cross_check_reference_engineering(cross, mu):
    """Same strain measure: node positions within 1 mm, twist within 1e-3 rad; same RBRSD
    states and end torques. Remaining differences: Exudyn's curvature (r' x r'')/|r'|^2 vs
    the paper's /|r'|^3 (a factor 1 + O(eps) on EI) and its 3-point bending quadrature."""
    ex, nu = (c.balance_rope for c in cross(mu))
    ie, inu = cross(mu)[0].info, cross(mu)[1].info
    assert np.abs(ex.r - nu.r).max() < 1e-3
    assert np.abs(ex.phi - nu.phi).max() < 1e-3
    assert (ie["rbrsd_left"], ie["rbrsd_right"]) == (inu["rbrsd_left"], inu["rbrsd_right"])
    assert np.isclose(ie["end_torque_left"], inu["end_torque_left"])
    assert np.isclose(ie["end_torque_right"], inu["end_torque_right"])
    assert abs(ie["relative_end_twist_free"] - inu["relative_end_twist_free"]) < 1e-3
    # the section forces recovered from the element equilibrium (results/sections.py) agree
    # along the whole rope, the loop included; read from the strain, N = Q_a eps + Q_bc tau
    # would differ by EI kappa^2 there (the bending energy also carries axial force:
    # d/d|r'| of EI |r' x r''|^2/|r'|^k, k = 4 for Exudyn, 6 for the paper: 70 N)
    assert np.abs(ex.axial_force - nu.axial_force).max() < 0.1
    assert np.abs(ex.bending_moment - nu.bending_moment).max() < 0.5   # N m (of 60)
    assert np.abs(ex.twisting_moment - nu.twisting_moment).max() < 0.01  # N m (of 0.7-4.9)
    # pinned ends, zero-mean-twist gauge when not stuck
    assert np.allclose(ex.r[0], 0, atol=1e-9) and np.allclose(ex.r[-1], [2.5, 899.2, 0], atol=1e-9)
    assert abs(np.trapezoid(ex.phi, ex.s)) < 1e-9 * ex.s[-1]


def test_cross_check_reference_green(cross):
    """Against the reference solved with the Green strain (a second strain measure): its
    conjugate axial force differs from the true tension by the factor |r'| = 1 + eps
    (eps <= 5.4e-4), so the twist driven by the coupling differs by ~eps_mean * 25.9 rad ~
    1e-2 rad, and positions by int eps^2/2 dx plus that, < 1 mm. In slip the end torques are
    the friction limit mu |T_m| = 4 N m (closed form)."""
    from exuhoist.reference.static import solve_static as ref_static
    for mu in (0.0, 0.1):
        ex = cross(mu, backends=("exudyn",))[0]
        nu = ref_static(Scenario.paper().with_updates({"rbrsd.mu": mu}), axial="green")
        (s_ex, r_ex), (s_nu, r_nu) = ex.balance_rope.lowest_point(), nu.balance_rope.lowest_point()
        assert np.isclose(s_ex, s_nu) and np.abs(r_ex[:2] - r_nu[:2]).max() < 1e-3
        assert np.abs(ex.balance_rope.r - nu.balance_rope.r).max() < 1e-3
        assert abs(ex.info["relative_end_twist_free"] - nu.info["relative_end_twist_free"]) < 0.02
        assert (ex.info["rbrsd_left"], ex.info["rbrsd_right"]) == (nu.info["rbrsd_left"],
                                                                 nu.info["rbrsd_right"])
    assert ex.info["rbrsd_left"] == "slip"
    assert np.isclose(ex.info["end_torque_left"], -4.0) and np.isclose(ex.info["end_torque_right"], 4.0)


@pytest.mark.slow
def test_stick_state_matches_reference():
    """Large friction (mu = 5: limit 200 N m): both ends stick; end torques vs the reference."""
    import exuhoist
    from exuhoist.reference.static import solve_static as ref_static
    sc = Scenario.paper().with_updates({"rbrsd.mu": 5.0})
    ex, nu = exuhoist.solve_static(sc, backend="exudyn"), ref_static(sc, axial="engineering")
    assert ex.info["rbrsd_left"] == nu.info["rbrsd_left"] == "stick"
    assert abs(ex.info["end_torque_right"] - nu.info["end_torque_right"]) < 0.05
    assert np.isclose(ex.info["end_torque_left"], -ex.info["end_torque_right"], atol=1e-6)
    assert np.abs(ex.balance_rope.r - nu.balance_rope.r).max() < 1e-3
    assert np.abs(ex.balance_rope.phi - nu.balance_rope.phi).max() < 1e-3


def _swinging_rope():
    """A 2 m rope of 4 elements as a stress-free planar arc (curvature 0.8 1/m) with a small
    twist: (element lengths, X (5, 8))."""
    le = np.array([0.5, 0.5, 0.5, 0.5])
    s = np.concatenate([[0.0], np.cumsum(le)])
    th = (s - 1.0) * 0.8
    X = np.zeros((s.size, 8))
    X[:, 0], X[:, 1] = np.sin(th) / 0.8, (np.cos(th) - np.cos(0.8)) / 0.8
    X[:, 4], X[:, 5] = np.cos(th), -np.sin(th)
    X[:, 3], X[:, 7] = 0.05 * np.sin(np.pi * s / 2), 0.025 * np.pi * np.cos(np.pi * s / 2)
    return le, X


def test_mass_update_modes_agree_on_a_swinging_twisted_rope():
    """A short rope pinned at both ends, released from a stress-free planar arc with a small
    twist under gravity (J_m 15x the paper's, to make it visible): the rotary-mass modes
    'step' (once per step) and 'constant' stay within 10 % of the effect of J_m itself
    (J_m = 1e-2 vs 1e-3) from the exact 'iteration' run."""
    le, X = _swinging_rope()
    out = {}
    for mode, J_m in (("iteration", 1e-2), ("step", 1e-2), ("constant", 1e-2), ("iteration", 1e-3)):
        SC, mbs, items, gm = _system(le, X, g=9.81, J_m=J_m, zeta_B=0.002, mass_update=mode)
        for i in (0, -1):
            _fix(mbs, gm, items.cable.nodes[i], (0, 1, 2))
        mbs.Assemble()
        mbs.SolveDynamic(dynamic_settings(1e-3, 0.05, relative_tolerance=1e-8,
                                          absolute_tolerance=1e-8))
        out[mode, J_m] = items.coordinates(mbs)
    ref = out["iteration", 1e-2]
    assert np.abs(ref - X).max() > 0.1                                   # it moves
    effect = np.abs(out["iteration", 1e-3] - ref).max()
    assert effect > 1e-3
    assert np.abs(out["step", 1e-2] - ref).max() < 0.1 * effect
    assert np.abs(out["constant", 1e-2] - ref).max() < 0.1 * effect


def test_split_mass_equals_callback_on_a_swinging_twisted_rope():
    """The swinging twisted rope above (r' turns, so M_rot(q) - M0 does not vanish): the split
    mass (constant M0 + remainder force, plugin/split_mass.py) and the mass callback give the
    same run to round-off, for mass_update 'iteration' and 'step'."""
    le, X = _swinging_rope()
    for mode in ("iteration", "step"):
        out = {}
        for mass in ("split", "callback"):
            SC, mbs, items, gm = _system(le, X, g=9.81, J_m=1e-2, zeta_B=0.002,
                                         mass_update=mode, mass=mass)
            for i in (0, -1):
                _fix(mbs, gm, items.cable.nodes[i], (0, 1, 2))
            mbs.Assemble()
            mbs.SolveDynamic(dynamic_settings(1e-3, 0.05, relative_tolerance=1e-8,
                                              absolute_tolerance=1e-8))
            out[mass] = items.coordinates(mbs)
        assert np.abs(out["callback"] - X).max() > 0.1                   # it moves
        assert np.abs(out["split"] - out["callback"]).max() < 1e-9
