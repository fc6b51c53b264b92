"""Tests of exuhoist.model.kinematics against independent truths (finite differences, closed forms)."""
import numpy as np
import pytest

from exuhoist.model import kinematics as kin

PAPER = dict(Q_a=1.097e8, Q_bc=0.5 * (2.371e5 + 2.301e5), Q_d=2.751e3, EI=52.12)


def curved_elements(rng, ne=3):
    """Random curved, stretched, twisted element coordinates (ne, 16) and lengths."""
    le = rng.uniform(0.4, 1.5, ne)
    qe = np.zeros((ne, 16))
    for e in range(ne):
        for node in range(2):
            x = rng.uniform(0, 3)
            qe[e, 8 * node:8 * node + 3] = [x, 0.4 * np.sin(x), 0.3 * np.cos(0.8 * x)]
            qe[e, 8 * node + 3] = rng.normal(0, 0.5)
            qe[e, 8 * node + 4:8 * node + 7] = [1.0, 0.4 * np.cos(x), -0.24 * np.sin(0.8 * x)]
            qe[e, 8 * node + 7] = rng.normal(0, 0.3)
    return qe + 0.05 * rng.normal(size=qe.shape), le


def fd_grad(f, x, h):
    g = []
    for j in range(x.shape[-1]):
        e = np.zeros_like(x)
        e[..., j] = h
        g.append((f(x + e) - f(x - e)) / (2 * h))
    return np.stack(g, -1)


def relerr(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


def test_hermite_reproduces_cubics_and_derivatives():
    le = np.array([0.7, 2.0])
    xi = np.array([0.0, 0.13, 0.5, 0.91, 1.0])
    N, dN, ddN = kin.hermite(le, xi)
    p = np.polynomial.Polynomial([0.3, -1.2, 0.7, 0.25])
    dp, ddp = p.deriv(), p.deriv(2)
    for e, L in enumerate(le):
        x0 = 1.1
        nodal = np.array([p(x0), dp(x0), p(x0 + L), dp(x0 + L)])
        x = x0 + xi * L
        np.testing.assert_allclose(N[e] @ nodal, p(x), atol=1e-12)
        np.testing.assert_allclose(dN[e] @ nodal, dp(x), atol=1e-12)
        np.testing.assert_allclose(ddN[e] @ nodal, ddp(x), atol=1e-11)
    np.testing.assert_allclose(N[:, 0], [[1, 0, 0, 0]] * 2, atol=1e-15)
    np.testing.assert_allclose(N[:, -1], [[0, 0, 1, 0]] * 2, atol=1e-15)


def test_gauss_legendre_on_unit_interval():
    xi, w = kin.gauss_legendre(5)
    for k in range(10):
        assert abs(np.sum(w * xi**k) - 1.0 / (k + 1)) < 1e-14


@pytest.mark.parametrize("axial", kin.AXIAL)
def test_local_strain_gradients_and_hessians_fd(axial):
    rng = np.random.default_rng(3)
    w = rng.normal(size=(6, 7))
    s, ds, d2s = kin.local_strains(w, axial, 2)
    h = 1e-6
    assert relerr(ds, fd_grad(lambda x: kin.local_strains(x, axial, 0), w, h)) < 1e-7
    assert relerr(d2s, fd_grad(lambda x: kin.local_strains(x, axial, 1)[1], w, h)) < 1e-7
    for k in range(3):
        np.testing.assert_allclose(d2s[:, k], np.swapaxes(d2s[:, k], -1, -2), atol=1e-12)


@pytest.mark.parametrize("axial", kin.AXIAL)
def test_element_strain_derivatives_fd(axial):
    rng = np.random.default_rng(4)
    qe, le = curved_elements(rng)
    xi = np.array([0.1, 0.45, 0.8])
    st = kin.strains(qe, le, xi, axial, 2)
    val = lambda q: np.stack([(r := kin.strains(q, le, xi, axial, 0)).eps, r.tau, r.kappa2], -1)
    h = 1e-6
    G = np.zeros_like(st.grad)
    Hs = np.zeros_like(st.hess)
    for j in range(16):
        e = np.zeros(16)
        e[j] = h
        G[..., j] = (val(qe + e) - val(qe - e)) / (2 * h)
        Hs[..., j] = (kin.strains(qe + e, le, xi, axial, 1).grad
                      - kin.strains(qe - e, le, xi, axial, 1).grad) / (2 * h)
    assert relerr(st.grad, G) < 1e-7
    assert relerr(st.hess, Hs) < 1e-7


@pytest.mark.parametrize("axial", kin.AXIAL)
@pytest.mark.parametrize("part", ["full", "plugin"])
def test_energy_density_derivatives_fd(axial, part):
    c = dict(PAPER)
    if part == "plugin":
        c.update(Q_a=0.0, EI=0.0)
    rng = np.random.default_rng(5)
    qe, le = curved_elements(rng)
    xi = np.array([0.2, 0.7])
    W, dW, d2W = kin.energy_density(qe, le, xi, axial=axial, **c)
    st = kin.strains(qe, le, xi, axial, 0)
    W_ref = 0.5 * (c["Q_a"] * st.eps**2 + (2 * c["Q_bc"]) * st.eps * st.tau
                   + c["Q_d"] * st.tau**2 + c["EI"] * st.kappa**2)
    np.testing.assert_allclose(W, W_ref, rtol=1e-12)
    h = 1e-6
    G = np.zeros_like(dW)
    H = np.zeros_like(d2W)
    for j in range(16):
        e = np.zeros(16)
        e[j] = h
        G[..., j] = (kin.energy_density(qe + e, le, xi, axial=axial, order=0, **c)
                     - kin.energy_density(qe - e, le, xi, axial=axial, order=0, **c)) / (2 * h)
        H[..., j] = (kin.energy_density(qe + e, le, xi, axial=axial, order=1, **c)[1]
                     - kin.energy_density(qe - e, le, xi, axial=axial, order=1, **c)[1]) / (2 * h)
    assert relerr(dW, G) < 1e-6
    assert relerr(d2W, H) < 1e-6


def straight_element(le, direction, stretch=1.0, twist=0.0, phi0=0.0):
    e = np.asarray(direction, float) / np.linalg.norm(direction)
    q = np.zeros(16)
    q[0:3] = [0.3, -2.0, 1.0]
    q[8:11] = q[0:3] + stretch * le * e
    q[4:7] = q[12:15] = stretch * e
    q[3], q[11] = phi0, phi0 + twist * le
    q[7] = q[15] = twist
    return q


@pytest.mark.parametrize("axial", kin.AXIAL)
def test_straight_unstrained_untwisted_rope_has_zero_strains(axial):
    xi = np.linspace(0, 1, 7)
    for d in [(1, 0, 0), (0, -1, 0), (0.3, -0.8, 0.5), (-1, 2, -3)]:
        st = kin.strains(straight_element(1.3, d, phi0=0.7), [1.3], xi, axial, 1)
        np.testing.assert_allclose(st.eps, 0, atol=1e-14)
        np.testing.assert_allclose(st.tau, 0, atol=1e-14)
        np.testing.assert_allclose(st.kappa2, 0, atol=1e-14)
        assert np.all(np.isfinite(st.grad))


@pytest.mark.parametrize("c", [0.0, 0.37, -2.0])
def test_uniform_twist_gives_tau_equal_c(c):
    xi = np.linspace(0, 1, 5)
    for d in [(1, 0, 0), (0.3, -0.8, 0.5), (0, 1, -2)]:
        st = kin.strains(straight_element(0.9, d, twist=c), [0.9], xi, "green", 0)
        np.testing.assert_allclose(st.tau, c, atol=1e-13)
        W = kin.energy_density(straight_element(0.9, d, twist=c), [0.9], xi, order=0,
                               **dict(PAPER, Q_bc=0.0))
        np.testing.assert_allclose(W, 0.5 * PAPER["Q_d"] * c * c, rtol=1e-12, atol=1e-12)


def test_green_vs_engineering_strain():
    rng = np.random.default_rng(6)
    qe, le = curved_elements(rng)
    xi = np.linspace(0, 1, 4)
    g = kin.strains(qe, le, xi, "green", 0)
    e = kin.strains(qe, le, xi, "engineering", 0)
    L = np.linalg.norm(g.r1, axis=-1)
    np.testing.assert_allclose(g.eps, 0.5 * (L**2 - 1), rtol=1e-12)
    np.testing.assert_allclose(e.eps, L - 1, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(g.eps, e.eps + 0.5 * e.eps**2, rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(g.tau, e.tau)
    for lam in (0.98, 1.0, 1.003):
        q = straight_element(1.0, (1, -1, 0.2), stretch=lam)
        assert np.allclose(kin.strains(q, [1.0], xi, "green", 0).eps, 0.5 * (lam**2 - 1))
        assert np.allclose(kin.strains(q, [1.0], xi, "engineering", 0).eps, lam - 1)
    with pytest.raises(ValueError):
        kin.strains(qe, le, xi, "log", 0)


def test_tau_equals_n_prime_dot_b_by_fd_along_x():
    rng = np.random.default_rng(7)
    qe, le = curved_elements(rng)
    xi = np.array([0.15, 0.5, 0.85])
    st = kin.strains(qe, le, xi, "green", 0)

    def dn(h):
        n_p = kin.strains(qe, le, xi + h, "green", 0).n
        n_m = kin.strains(qe, le, xi - h, "green", 0).n
        return (n_p - n_m) / (2 * h * le[:, None, None])

    dn_dx = (4 * dn(1e-4) - dn(2e-4)) / 3            # Richardson: O(h^4)
    tau_fd = np.einsum("egi,egi->eg", dn_dx, st.b)
    np.testing.assert_allclose(st.tau, tau_fd, rtol=1e-7, atol=1e-8)
    assert np.max(np.abs(st.tau - st.dphi)) > 1e-2  # the theta3' sin(theta2) term is active


def test_frame_matches_eq8_rotation_matrix():
    rng = np.random.default_rng(8)
    r1 = rng.normal(size=(10, 3))
    phi = rng.uniform(-3, 3, 10)
    t, n, b = kin.frame(r1, phi)
    th3 = np.arctan2(r1[:, 1], r1[:, 0])
    th2 = np.arctan2(-r1[:, 2], np.hypot(r1[:, 0], r1[:, 1]))
    c1, s1, c2, s2, c3, s3 = np.cos(phi), np.sin(phi), np.cos(th2), np.sin(th2), np.cos(th3), np.sin(th3)
    Th = np.array([[c2 * c3, c2 * s3, -s2],
                   [-c1 * s3 + s1 * s2 * c3, c1 * c3 + s1 * s2 * s3, s1 * c2],
                   [s1 * s3 + c1 * s2 * c3, -s1 * c3 + c1 * s2 * s3, c1 * c2]]).transpose(2, 0, 1)
    np.testing.assert_allclose(np.stack([t, n, b], 1), Th, atol=1e-14)
    np.testing.assert_allclose(np.cross(n, b), t, atol=1e-14)


def test_tangent_along_z_raises():
    with pytest.raises(ValueError, match="along Z"):
        kin.frame(np.array([[1e-9, 0.0, 1.0]]), np.zeros(1))
    q = straight_element(1.0, (0, 0, 1))
    with pytest.raises(ValueError, match="along Z"):
        kin.strains(q, [1.0], [0.5], "green", 2)


def test_kappa_of_helix_closed_form():
    R, p, s = 1.7, 0.4, 3.0          # helix (R cos x/s, R sin x/s, p x/s): kappa = R/(R^2 + p^2)
    x = np.linspace(0.1, 2.0, 5)
    th = x / s
    r1 = np.stack([-R * np.sin(th), R * np.cos(th), p * np.ones_like(th)], -1) / s
    r2 = np.stack([-R * np.cos(th), -R * np.sin(th), 0 * th], -1) / s**2
    w = np.concatenate([r1, r2, np.zeros((5, 1))], -1)
    sv = kin.local_strains(w, "green", 0)
    np.testing.assert_allclose(np.sqrt(sv[:, 2]), R / (R**2 + p**2), rtol=1e-12)


def test_frame_inertia_is_kinetic_energy_of_n_and_b():
    rng = np.random.default_rng(9)
    a, phi = rng.normal(size=(8, 3)), rng.normal(size=8)
    ad, phid = rng.normal(size=(8, 3)), rng.normal(size=8)
    J_m = 0.7
    h = 1e-6
    _, n_p, b_p = kin.frame(a + h * ad, phi + h * phid)
    _, n_m, b_m = kin.frame(a - h * ad, phi - h * phid)
    nd, bd = (n_p - n_m) / (2 * h), (b_p - b_m) / (2 * h)
    T = 0.5 * J_m * (np.sum(nd**2, -1) + np.sum(bd**2, -1))
    M, dM, ddM = kin.frame_inertia(a, J_m, 2)
    ud = np.concatenate([ad, phid[:, None]], -1)
    np.testing.assert_allclose(0.5 * np.einsum("ei,eij,ej->e", ud, M, ud), T, rtol=1e-8)
    assert relerr(dM, fd_grad(lambda x: kin.frame_inertia(x, J_m, 0), a, 1e-6).transpose(0, 3, 1, 2)) < 1e-7
    dd = fd_grad(lambda x: kin.frame_inertia(x, J_m, 1)[1], a, 1e-6)     # (.., k, i, j, l)
    assert relerr(ddM, dd.transpose(0, 4, 1, 2, 3)) < 1e-7
