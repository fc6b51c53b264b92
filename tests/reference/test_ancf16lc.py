"""Tests of the NumPy reference ANCF16LC elements against independent truths."""
import numpy as np
import pytest

from exuhoist.model import kinematics as kin
from exuhoist.reference.ancf16lc import BalanceRopeElements

PAPER = dict(Q_a=1.097e8, Q_b=2.371e5, Q_c=2.301e5, Q_d=2.751e3, EI=52.12, rho=6.42)
LE = np.array([0.7, 1.1, 0.5, 0.9])


def rope(**kw):
    p = dict(PAPER, zeta_B=0.01)
    p.update(kw)
    return BalanceRopeElements(LE, **p)


def curved_state(el, rng, noise=0.02):
    """A curved (planar arc + out-of-plane bow), stretched, twisted state."""
    x = el.node_arclength()
    R = 1.3
    th = x / R
    q = np.zeros((el.n_nodes, 8))
    q[:, 0:3] = np.stack([R * np.sin(th), R * (1 - np.cos(th)), 0.2 * np.sin(x)], -1)
    q[:, 3] = 0.3 * x**2
    q[:, 4:7] = np.stack([np.cos(th), np.sin(th), 0.2 * np.cos(x)], -1) * 1.01
    q[:, 7] = 0.6 * x
    return q.ravel() + noise * rng.normal(size=el.ndof)


def fd_jacobian(f, x, h):
    J = np.zeros((np.size(f(x)), x.size))
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h
        J[:, j] = (f(x + e) - f(x - e)) / (2 * h)
    return J


def relerr(a, b):
    a = a.toarray() if hasattr(a, "toarray") else np.asarray(a)
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def rotation(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def rotate_state(el, q, Rm):
    Q = q.reshape(el.n_nodes, 8).copy()
    Q[:, 0:3] = Q[:, 0:3] @ Rm.T
    Q[:, 4:7] = Q[:, 4:7] @ Rm.T
    return Q.ravel()


@pytest.mark.parametrize("axial", kin.AXIAL)
def test_elastic_force_is_energy_gradient_and_stiffness_its_jacobian(axial):
    el = rope(axial=axial)
    q = curved_state(el, np.random.default_rng(1))
    f, K = el.elastic_force_and_stiffness(q)
    np.testing.assert_allclose(f, el.elastic_force(q), rtol=1e-13, atol=1e-9)
    assert relerr(f, fd_jacobian(lambda x: np.array([el.strain_energy(x)]), q, 1e-6)[0]) < 1e-6
    assert relerr(K, fd_jacobian(el.elastic_force, q, 1e-7)) < 1e-6
    assert abs(K - K.T).max() < 1e-9 * abs(K).max()


def u_loop(R, n, twist):
    """Semicircle of radius R in the X-Y plane (the paper's U-loop), interpolated by n elements."""
    el = BalanceRopeElements(np.full(n, np.pi * R / n), **PAPER, zeta_B=0.01)
    x = el.node_arclength()
    th = x / R
    Q = np.zeros((el.n_nodes, 8))
    Q[:, 0:3] = np.stack([R * (1 - np.cos(th)), -R * np.sin(th), 0 * th], -1)
    Q[:, 4:7] = np.stack([np.sin(th), -np.cos(th), 0 * th], -1)
    Q[:, 3], Q[:, 7] = twist * x, twist
    return el, Q.ravel()


def test_u_loop_curvature_energy_and_tangent():
    R, c = 1.25, 0.05
    err = []
    for n in (16, 32):
        el, q = u_loop(R, n, c)
        st = el.strains(q)
        err.append(np.max(np.abs(st.kappa * R - 1)))
        np.testing.assert_allclose(st.tau, c, atol=1e-13)
        assert np.max(np.abs(st.eps)) < 1e-4
        U = 0.5 * PAPER["EI"] / R**2 * np.pi * R + 0.5 * PAPER["Q_d"] * c**2 * np.pi * R
        np.testing.assert_allclose(el.strain_energy(q), U, rtol=1e-2)
    assert err[0] < 5e-3 and err[1] < err[0] / 3              # Hermite curvature error ~ le^2
    q = q + 1e-3 * np.random.default_rng(11).normal(size=el.ndof)
    f, K = el.elastic_force_and_stiffness(q)
    assert relerr(K, fd_jacobian(el.elastic_force, q, 1e-7)) < 1e-6
    Kq, C = el.damping_jacobians(q, np.ones(el.ndof))
    assert relerr(Kq, fd_jacobian(lambda y: el.damping_force(y, np.ones(el.ndof)), q, 1e-7)) < 1e-5


def test_sparse_assembly_matches_dense_loop():
    el = rope()
    rng = np.random.default_rng(2)
    Ke = rng.normal(size=(el.ne, 16, 16))
    fe = rng.normal(size=(el.ne, 16))
    Kd = np.zeros((el.ndof, el.ndof))
    fd = np.zeros(el.ndof)
    for e in range(el.ne):
        Kd[8 * e:8 * e + 16, 8 * e:8 * e + 16] += Ke[e]
        fd[8 * e:8 * e + 16] += fe[e]
    np.testing.assert_allclose(el.assemble_matrix(Ke).toarray(), Kd, atol=1e-14)
    np.testing.assert_allclose(el.assemble_vector(fe), fd, atol=1e-14)


@pytest.mark.parametrize("axial", kin.AXIAL)
def test_rigid_translation_and_rotation_give_zero_elastic_force(axial):
    el = rope(axial=axial)
    for d in [(1, 0, 0), (0.2, -1, 0.3), (-1, 0.5, -2)]:
        q = el.straight_coordinates(direction=d, origin=(1.0, -5.0, 2.0), phi0=0.4)
        f = el.elastic_force(q)
        assert np.max(np.abs(f)) < 1e-14 * el.Q_a          # round-off of Q_a * eps
        assert el.strain_energy(q) < 1e-20
    q = curved_state(el, np.random.default_rng(3))
    shift = np.tile([3.0, -7.0, 0.5, 0, 0, 0, 0, 0], el.n_nodes)
    np.testing.assert_allclose(el.elastic_force(q + shift), el.elastic_force(q), rtol=1e-12, atol=1e-6)
    qr = rotate_state(el, q, rotation((0, 0, 1), 0.8))    # about Z: theta3 shifts, phi unchanged
    np.testing.assert_allclose(el.strain_energy(qr), el.strain_energy(q), rtol=1e-11)


def test_uniform_twist_torque_and_section_forces():
    el = rope()
    c = 0.25
    q = el.straight_coordinates(direction=(0.6, -0.8, 0.0), twist_rate=c)
    N, Mt = el.section_forces(q)
    np.testing.assert_allclose(Mt, PAPER["Q_d"] * c, rtol=1e-12)
    Q_bc = 0.5 * (PAPER["Q_b"] + PAPER["Q_c"])
    np.testing.assert_allclose(N, Q_bc * c, rtol=1e-9)
    f = el.elastic_force(q).reshape(el.n_nodes, 8)
    expect = np.zeros(el.n_nodes)
    expect[0], expect[-1] = -PAPER["Q_d"] * c, PAPER["Q_d"] * c     # dU = Q_d c [dphi]_0^L
    np.testing.assert_allclose(f[:, 3], expect, atol=1e-9)
    np.testing.assert_allclose(f[:, 7], 0, atol=1e-9)
    lam = 1.002
    N, Mt = el.section_forces(el.straight_coordinates(stretch=lam))
    np.testing.assert_allclose(N, PAPER["Q_a"] * 0.5 * (lam**2 - 1), rtol=1e-12)
    np.testing.assert_allclose(Mt, Q_bc * 0.5 * (lam**2 - 1), rtol=1e-12)
    xi = np.array([0.0, 0.3, 1.0])
    N, Mt = el.section_forces(el.straight_coordinates(stretch=lam, twist_rate=c), xi)
    assert N.shape == (el.ne, 3)
    np.testing.assert_allclose(Mt, PAPER["Q_d"] * c + Q_bc * 0.5 * (lam**2 - 1), rtol=1e-12)


def test_mass_of_straight_rope_and_gravity():
    el = rope()
    L = LE.sum()
    q = el.straight_coordinates(direction=(0.3, -1.0, 0.2))
    M = el.mass_matrix(q)
    for c in range(3):
        e = np.zeros((el.n_nodes, 8))
        e[:, c] = 1.0
        e = e.ravel()
        np.testing.assert_allclose(e @ (M @ e), PAPER["rho"] * L, rtol=1e-12)
    spin = np.zeros((el.n_nodes, 8))
    spin[:, 3] = 1.0
    spin = spin.ravel()
    np.testing.assert_allclose(spin @ (M @ spin), 2 * el.J_m * L, rtol=1e-12)   # polar 2 J_m
    np.testing.assert_allclose(el.J_m, PAPER["rho"] * 0.04**2 / 16)
    fg = el.gravity_force().reshape(el.n_nodes, 8)
    np.testing.assert_allclose(fg[:, 1].sum(), -PAPER["rho"] * 9.81 * L, rtol=1e-12)
    np.testing.assert_allclose(fg[:, [0, 2, 3]], 0)


def kinetic_energy_independent(el, q, qd, h=1e-6):
    """1/2 int rho |r_dot|^2 + J_m (|n_dot|^2 + |b_dot|^2), rates by central FD of r, n, b in time."""
    qe_p, qe_m = el.element_coordinates(q + h * qd), el.element_coordinates(q - h * qd)
    pos = lambda qe: np.einsum("egij,ej->egi", el.S, qe)
    up, um = (np.einsum("egij,ej->egi", el.B0, x) for x in (qe_p, qe_m))
    _, n_p, b_p = kin.frame(up[..., :3], up[..., 3])
    _, n_m, b_m = kin.frame(um[..., :3], um[..., 3])
    rd = (pos(qe_p) - pos(qe_m))[..., :3] / (2 * h)
    nd, bd = (n_p - n_m) / (2 * h), (b_p - b_m) / (2 * h)
    dens = 0.5 * el.rho * np.sum(rd**2, -1) + 0.5 * el.J_m * (np.sum(nd**2, -1) + np.sum(bd**2, -1))
    return float(np.sum(el.wl * dens))


def test_mass_matrix_and_quadratic_velocity_forces_from_lagrangian():
    el = rope(J_m=0.8)            # large J_m so that the rotary terms are well above FD noise
    rng = np.random.default_rng(4)
    q = curved_state(el, rng)
    qd, qdd = rng.normal(size=el.ndof), rng.normal(size=el.ndof)
    M = el.mass_matrix(q)
    np.testing.assert_allclose(0.5 * qd @ (M @ qd), kinetic_energy_independent(el, q, qd), rtol=1e-8)
    dT_dqd = fd_jacobian(lambda v: np.array([kinetic_energy_independent(el, q, v)]), qd, 1e-3)[0]
    assert relerr(M @ qd, dT_dqd) < 1e-7
    # Lagrange: d/dt(dT/dqd) - dT/dq along q(t) = q + t qd + t^2/2 qdd
    h = 1e-5
    p = lambda t: el.mass_matrix(q + t * qd + 0.5 * t * t * qdd) @ (qd + t * qdd)
    dp_dt = (p(h) - p(-h)) / (2 * h)
    dT_dq = fd_jacobian(lambda x: np.array([kinetic_energy_independent(el, x, qd)]), q, 1e-5)[0]
    lag = dp_dt - dT_dq
    f_in = el.inertia_force(q, qd, qdd)
    assert relerr(f_in, lag) < 1e-5
    fqv = el.quadratic_velocity_force(q, qd)
    assert relerr(fqv, lag - M @ qdd) < 1e-4
    assert np.max(np.abs(fqv)) > 1e-3 * np.max(np.abs(f_in))    # the test sees the qv terms


def test_inertia_jacobians_fd():
    el = rope(J_m=0.8)
    rng = np.random.default_rng(5)
    q = curved_state(el, rng)
    qd, qdd = rng.normal(size=el.ndof), rng.normal(size=el.ndof)
    Jq, Jqd = el.inertia_jacobians(q, qd, qdd)
    assert relerr(Jq, fd_jacobian(lambda x: el.inertia_force(x, qd, qdd), q, 1e-6)) < 1e-6
    assert relerr(Jqd, fd_jacobian(lambda v: el.inertia_force(q, v, qdd), qd, 1e-4)) < 1e-8


def test_rotary_inertia_terms_small_for_paper_parameters():
    """J_m = rho d^2/16: rotary terms acting on the slopes are ~1e-4 of the translational mass."""
    el = rope()
    q = curved_state(el, np.random.default_rng(6), noise=0.0)
    M = el.mass_matrix(q).toarray()
    r_dofs = (np.arange(el.n_nodes)[:, None] * 8 + np.arange(3)).ravel()
    slope_dofs = r_dofs + 4
    Mt = np.zeros_like(M)
    for e in range(el.ne):
        Mt[8 * e:8 * e + 16, 8 * e:8 * e + 16] += el.M_trans_e[e]
    rot = M - Mt
    assert np.abs(rot[np.ix_(slope_dofs, slope_dofs)]).max() < 1e-3 * np.abs(Mt[np.ix_(r_dofs, r_dofs)]).max()


def dissipation_independent(el, q, qd, h=1e-6):
    """1/2 zeta int sdot^T D sdot with sdot by central FD in time of (eps, tau, kappa^2)."""
    sp_, sm_ = el.strains(q + h * qd), el.strains(q - h * qd)
    s0 = el.strains(q)
    ed = (sp_.eps - sm_.eps) / (2 * h)
    td = (sp_.tau - sm_.tau) / (2 * h)
    kd = (sp_.kappa2 - sm_.kappa2) / (2 * h) / (2 * np.sqrt(s0.kappa2 + el.kappa0**2))
    dens = el.Q_a * ed**2 + 2 * el.Q_bc * ed * td + el.Q_d * td**2 + el.EI * kd**2
    return 0.5 * el.zeta_B * float(np.sum(el.wl * dens))


@pytest.mark.parametrize("axial", kin.AXIAL)
def test_damping_force_and_jacobians(axial):
    el = rope(axial=axial)
    rng = np.random.default_rng(7)
    q = curved_state(el, rng)
    qd = rng.normal(size=el.ndof)
    np.testing.assert_allclose(el.dissipation(q, qd), dissipation_independent(el, q, qd), rtol=1e-6)
    f = el.damping_force(q, qd)
    assert relerr(f, fd_jacobian(lambda v: np.array([el.dissipation(q, v)]), qd, 1e-3)[0]) < 1e-8
    Kq, C = el.damping_jacobians(q, qd)
    assert relerr(C, fd_jacobian(lambda v: el.damping_force(q, v), qd, 1e-3)) < 1e-8
    assert relerr(Kq, fd_jacobian(lambda x: el.damping_force(x, qd), q, 1e-7)) < 1e-5
    np.testing.assert_allclose(C @ qd, f, rtol=1e-10, atol=1e-8)


def test_damping_vanishes_for_rigid_motion_and_is_smooth_on_straight_rope():
    el = rope()
    q = curved_state(el, np.random.default_rng(8))
    Q = q.reshape(el.n_nodes, 8)
    w = np.array([0.0, 0.0, 0.7])                      # rigid rotation rate about Z (phi_dot = 0)
    qd = np.zeros_like(Q)
    qd[:, 0:3] = np.cross(w, Q[:, 0:3]) + [0.3, -1.0, 2.0]
    qd[:, 4:7] = np.cross(w, Q[:, 4:7])
    f = el.damping_force(q, qd.ravel())
    assert np.max(np.abs(f)) < 1e-9 * el.zeta_B * el.Q_a
    qs = el.straight_coordinates(direction=(0.2, -1.0, 0.1))
    qd = np.random.default_rng(9).normal(size=el.ndof)
    Kq, C = el.damping_jacobians(qs, qd)
    assert np.all(np.isfinite(Kq.data)) and np.all(np.isfinite(C.data))
    assert relerr(C, fd_jacobian(lambda v: el.damping_force(qs, v), qd, 1e-3)) < 1e-8


def test_invalid_inputs():
    with pytest.raises(ValueError):
        rope(axial="log")
    el = rope()
    with pytest.raises(ValueError):
        el.elastic_force(np.zeros(el.ndof - 1))
    with pytest.raises(ValueError, match="along Z"):
        el.elastic_force(el.straight_coordinates(direction=(0, 0, 1)))
