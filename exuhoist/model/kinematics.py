"""ANCF16LC strain kinematics, shared by both backends (MODEL.md s.4; paper Eqs. 8-9, 15, 31-32).

Element coordinates qe (ne, 16): [r(3), phi, r'(3), phi'] for node a, then node b
(docs/CONVENTIONS.md). Index 4k + c holds component c (X, Y, Z, phi) of Hermite function k
(N1, N2, N3, N4 of Eq. 31). Everything is vectorised over elements and points.

Local strain variables at a point: w = (r'(3), r''(3), phi') (7), linear in qe: w = B qe
(``strain_operator``). Strains are computed with exact gradients and Hessians w.r.t. w
(hand-derived chain/product rules); since B is constant, grad_q = B^T grad_w and
Hess_q = B^T Hess_w B are exact too.

Strain stack order everywhere: s = (eps, tau, kappa2) with
  eps    'green' (r'.r' - 1)/2 (Eq. 15, paper/reference) or 'engineering' |r'| - 1 (Exudyn cable),
  tau    = phi' - theta3' sin(theta2) = phi' + r'_Z (r'_X r''_Y - r'_Y r''_X) / (rho2 |r'|)
         with rho2 = r'_X^2 + r'_Y^2 (equals n'.b of the Eq. 8 frame),
  kappa2 = kappa^2 = |r' x r''|^2 / |r'|^6 (Eq. 15 squared: smooth at kappa = 0).

Charts (the Eq. 8 frame is singular where the tangent is along Z): a chart psi is the Eq. 8
construction applied in coordinates rotated by psi about the vertical Y, i.e. with the
singular axis e = (sin psi, 0, cos psi) instead of Z; psi = 0 is the paper's frame. The
reference normal of chart e is n0 = e x t / |e x t| (b0 = t x n0) and phi is the angle of n
from n0 about t, so phi and the term tau - phi' depend on the chart while tau = n'.b, the
frame and all energies do not. ``chart_rotation``, ``to_chart``/``from_chart_*`` rotate
element arrays; ``remap_chart`` carries a state from one chart to another; ``choose_chart``
picks the chart farthest from every tangent.
"""
from typing import NamedTuple, Optional

import numpy as np

AXIAL = ("green", "engineering")
Z_TOL = 1e-12


def gauss_legendre(n):
    """Gauss-Legendre points and weights on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(int(n))
    return 0.5 * (x + 1.0), 0.5 * w


def hermite(le, xi):
    """Cubic Hermite functions of Eq. 31 and their x-derivatives (Eq. 32).

    le (ne,), xi (ng,) -> N, dN, ddN, each (ne, ng, 4); dN = dN/dx, ddN = d2N/dx2.
    """
    le = np.asarray(le, float).reshape(-1, 1)
    x = np.asarray(xi, float).reshape(1, -1)
    x2, x3 = x * x, x * x * x
    one = np.ones_like(le)
    N = [1 - 3 * x2 + 2 * x3, le * (x - 2 * x2 + x3), 3 * x2 - 2 * x3, le * (x3 - x2)]
    dN = [6 * (x2 - x) / le, 1 - 4 * x + 3 * x2, 6 * (x - x2) / le, 3 * x2 - 2 * x]
    ddN = [(12 * x - 6) / le**2, (6 * x - 4) / le, (6 - 12 * x) / le**2, (6 * x - 2) / le]
    return tuple(np.stack([one * f for f in F], axis=-1) for F in (N, dN, ddN))


def strain_operator(dN, ddN):
    """B (..., 7, 16) with w = (r', r'', phi') = B qe."""
    B = np.zeros(dN.shape[:-1] + (7, 16))
    for c in range(3):
        B[..., c, c::4] = dN
        B[..., 3 + c, c::4] = ddN
    B[..., 6, 3::4] = dN
    return B


def frame_operator(N, dN):
    """B0 (..., 4, 16) with u = (r', phi) = B0 qe (the variables the frame t, n, b depends on)."""
    B0 = np.zeros(N.shape[:-1] + (4, 16))
    for c in range(3):
        B0[..., c, c::4] = dN
    B0[..., 3, 3::4] = N
    return B0


def position_operator(N):
    """S (..., 4, 16) with (r, phi) = S qe (Eq. 10-11: S_t rows 0-2, S_r row 3)."""
    S = np.zeros(N.shape[:-1] + (4, 16))
    for c in range(4):
        S[..., c, c::4] = N
    return S


def _check_not_along_z(r1):
    """Raise where r' is (nearly) along Z (in the coordinates of the chart being evaluated)."""
    r1 = np.real(r1)
    A = np.einsum("...i,...i->...", r1, r1)
    rho2 = r1[..., 0] ** 2 + r1[..., 1] ** 2
    bad = rho2 <= Z_TOL * A
    if np.any(bad):
        raise ValueError(
            f"ANCF16LC frame singular: tangent r' (nearly) along Z at {int(bad.sum())} point(s) "
            "(Eq. 8 Tait-Bryan 3-2-1 angles undefined; in chart psi: along its axis e); "
            "also raised for r' = 0")


def frame(r1, phi, psi=0.0):
    """Material frame rows of Eq. 8: t = r'/|r'|, n, b (each (..., 3)) from r' (..., 3), phi (...).

    theta3 = atan2(r'_Y, r'_X), theta2 = atan2(-r'_Z, rho), theta1 = phi; n x b = t.
    psi: chart (module docstring; the angles are taken in the coordinates rotated by psi about
    Y). Raises ValueError if r' is (nearly) along the chart's singular axis.
    """
    r1 = np.asarray(r1, float)
    if psi:
        R = chart_rotation(psi)
        t, n, b = frame(r1 @ R, phi)
        return t @ R.T, n @ R.T, b @ R.T
    _check_not_along_z(r1)
    ax, ay, az = r1[..., 0], r1[..., 1], r1[..., 2]
    rho2 = ax * ax + ay * ay
    A = rho2 + az * az
    L, rho = np.sqrt(A), np.sqrt(rho2)
    t = r1 / L[..., None]
    n0 = np.stack([-ay, ax, np.zeros_like(ax)], -1) / rho[..., None]
    b0 = np.stack([-az * ax, -az * ay, rho2], -1) / (L * rho)[..., None]
    c1, s1 = np.cos(phi)[..., None], np.sin(phi)[..., None]
    return t, c1 * n0 + s1 * b0, c1 * b0 - s1 * n0


# ---------------------------------------------------------------- local strain functions

def _outer(x, y):
    return x[..., :, None] * y[..., None, :]


def _eye(shape, n):
    return np.broadcast_to(np.eye(n), shape + (n, n))


def _axial(a, axial):
    """eps(r') with gradient (..., 3) and Hessian (..., 3, 3)."""
    A = np.einsum("...i,...i->...", a, a)
    if axial == "green":
        return 0.5 * (A - 1.0), a.copy(), np.array(_eye(A.shape, 3))
    if axial == "engineering":
        L = np.sqrt(A)
        t = a / L[..., None]
        return L - 1.0, t, (_eye(A.shape, 3) - _outer(t, t)) / L[..., None, None]
    raise ValueError(f"axial must be one of {AXIAL}, got {axial!r}")


def _kappa2(a, c):
    """kappa^2 = (A C - D^2) / A^3, A = r'.r', C = r''.r'', D = r'.r''; gradient/Hessian over (r', r'')."""
    A = np.einsum("...i,...i->...", a, a)
    C = np.einsum("...i,...i->...", c, c)
    D = np.einsum("...i,...i->...", a, c)
    iA = 1.0 / A
    K = (C - D * D * iA) * iA * iA
    fA = (-2 * C + 3 * D * D * iA) * iA**3
    fC = iA * iA
    fD = -2 * D * iA**3
    fAA = (6 * C - 12 * D * D * iA) * iA**4
    fAC = -2 * iA**3
    fAD = 6 * D * iA**4
    fDD = -2 * iA**3
    z = np.zeros_like(a)
    gA = np.concatenate([2 * a, z], -1)
    gC = np.concatenate([z, 2 * c], -1)
    gD = np.concatenate([c, a], -1)
    grad = fA[..., None] * gA + fC[..., None] * gC + fD[..., None] * gD
    e = lambda f: f[..., None, None]
    H = (e(fAA) * _outer(gA, gA) + e(fAC) * (_outer(gA, gC) + _outer(gC, gA))
         + e(fAD) * (_outer(gA, gD) + _outer(gD, gA)) + e(fDD) * _outer(gD, gD))
    I3 = np.eye(3)
    H[..., :3, :3] += 2 * e(fA) * I3
    H[..., 3:, 3:] += 2 * e(fC) * I3
    H[..., :3, 3:] += e(fD) * I3
    H[..., 3:, :3] += e(fD) * I3
    return K, grad, H


def _product(vals, grads, hess):
    """Value, gradient, Hessian of prod(vals); hess entries may be None (zero)."""
    m = len(vals)

    def prod_except(*skip):
        out = 1.0
        for k in range(m):
            if k not in skip:
                out = out * vals[k]
        return out

    val = prod_except()
    grad = 0.0
    H = 0.0
    for i in range(m):
        grad = grad + prod_except(i)[..., None] * grads[i]
        if hess[i] is not None:
            H = H + prod_except(i)[..., None, None] * hess[i]
        for j in range(i + 1, m):
            gij = _outer(grads[i], grads[j])
            H = H + prod_except(i, j)[..., None, None] * (gij + np.swapaxes(gij, -1, -2))
    return val, grad, H


def _twist(a, c, p):
    """tau = phi' + u v w s (u = r'_X r''_Y - r'_Y r''_X, v = r'_Z, w = 1/rho2, s = 1/|r'|).

    Gradient (..., 7) and Hessian (..., 7, 7) over (r', r'', phi').
    """
    sh = p.shape
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    cx, cy = c[..., 0], c[..., 1]
    zero = np.zeros(sh)
    u = ax * cy - ay * cx
    gu = np.stack([cy, -cx, zero, -ay, ax, zero], -1)
    Hu = np.zeros(sh + (6, 6))
    Hu[..., 0, 4] = Hu[..., 4, 0] = 1.0
    Hu[..., 1, 3] = Hu[..., 3, 1] = -1.0
    gv = np.zeros(sh + (6,))
    gv[..., 2] = 1.0
    rho2 = ax * ax + ay * ay
    w = 1.0 / rho2
    gw = np.stack([-2 * ax * w * w, -2 * ay * w * w, zero, zero, zero, zero], -1)
    Hw = np.zeros(sh + (6, 6))
    axy = np.stack([ax, ay], -1)
    Hw[..., :2, :2] = 8 * (w**3)[..., None, None] * _outer(axy, axy) - 2 * (w * w)[..., None, None] * np.eye(2)
    A = rho2 + az * az
    s = 1.0 / np.sqrt(A)
    gs = np.concatenate([-a * (s**3)[..., None], np.zeros(sh + (3,))], -1)
    Hs = np.zeros(sh + (6, 6))
    Hs[..., :3, :3] = 3 * (s**5)[..., None, None] * _outer(a, a) - (s**3)[..., None, None] * np.eye(3)
    g, dg, Hg = _product([u, az, w, s], [gu, gv, gw, gs], [Hu, None, Hw, Hs])
    grad = np.concatenate([dg, np.ones(sh + (1,))], -1)
    H = np.zeros(sh + (7, 7))
    H[..., :6, :6] = Hg
    return p + g, grad, H


def local_strains(w, axial="green", order=2):
    """Strains s = (eps, tau, kappa2) (..., 3) at local variables w = (r', r'', phi') (..., 7).

    order 0: s; 1: (s, ds (..., 3, 7)); 2: (s, ds, d2s (..., 3, 7, 7)).
    """
    w = np.asarray(w, float)
    a, c, p = w[..., 0:3], w[..., 3:6], w[..., 6]
    _check_not_along_z(a)
    e, de, He = _axial(a, axial)
    t, dt, Ht = _twist(a, c, p)
    k, dk, Hk = _kappa2(a, c)
    s = np.stack([e, t, k], -1)
    if order == 0:
        return s
    sh = p.shape
    ds = np.zeros(sh + (3, 7))
    ds[..., 0, :3] = de
    ds[..., 1, :] = dt
    ds[..., 2, :6] = dk
    if order == 1:
        return s, ds
    d2s = np.zeros(sh + (3, 7, 7))
    d2s[..., 0, :3, :3] = He
    d2s[..., 1, :, :] = Ht
    d2s[..., 2, :6, :6] = Hk
    return s, ds, d2s


def constitutive_matrix(Q_a, Q_bc, Q_d, EI):
    """D (3, 3) of the density W = 1/2 s^T D' s with s = (eps, tau, kappa2) (Eq. 13/25 symmetrised).

    W = 1/2 [Q_a eps^2 + 2 Q_bc eps tau + Q_d tau^2 + EI kappa2], Q_bc = (Q_b + Q_c)/2: the
    (eps, tau) block is the quadratic-form matrix; kappa2 enters linearly (EI/2 kappa2).
    """
    return np.array([[Q_a, Q_bc, 0.0], [Q_bc, Q_d, 0.0], [0.0, 0.0, EI]], float)


def local_energy_density(w, Q_a, Q_bc, Q_d, EI, axial="green", order=2):
    """Strain energy density W (Eq. 13 symmetrised, Eq. 25) over local variables w (..., 7).

    W = 1/2 [Q_a eps^2 + 2 Q_bc eps tau + Q_d tau^2 + EI kappa^2]. Returns W, dW (..., 7),
    d2W (..., 7, 7) up to ``order``. Set Q_a = 0, EI = 0 for the coupling+torsion part only.
    """
    out = local_strains(w, axial, order)
    s = out if order == 0 else out[0]
    e, t, k = s[..., 0], s[..., 1], s[..., 2]
    W = 0.5 * (Q_a * e * e + 2 * Q_bc * e * t + Q_d * t * t + EI * k)
    if order == 0:
        return W
    ds = out[1]
    N = Q_a * e + Q_bc * t
    Mt = Q_bc * e + Q_d * t
    dW = N[..., None] * ds[..., 0, :] + Mt[..., None] * ds[..., 1, :] + 0.5 * EI * ds[..., 2, :]
    if order == 1:
        return W, dW
    d2s = out[2]
    de, dt = ds[..., 0, :], ds[..., 1, :]
    d2W = (Q_a * _outer(de, de) + Q_bc * (_outer(de, dt) + _outer(dt, de)) + Q_d * _outer(dt, dt)
           + N[..., None, None] * d2s[..., 0, :, :] + Mt[..., None, None] * d2s[..., 1, :, :]
           + 0.5 * EI * d2s[..., 2, :, :])
    return W, dW, d2W


# ---------------------------------------------------------------- element-level (q-space) API

class Strains(NamedTuple):
    """Fields at (ne, ng) points: r1 = r', r2 = r'', dphi = phi' (x-derivatives), frame t, n, b;
    grad (ne, ng, 3, 16), hess (ne, ng, 3, 16, 16) of (eps, tau, kappa2) over qe."""
    eps: np.ndarray
    tau: np.ndarray
    kappa2: np.ndarray
    kappa: np.ndarray
    r1: np.ndarray
    r2: np.ndarray
    phi: np.ndarray
    dphi: np.ndarray
    t: np.ndarray
    n: np.ndarray
    b: np.ndarray
    grad: Optional[np.ndarray]
    hess: Optional[np.ndarray]


def _interp(qe, le, xi):
    qe = np.asarray(qe, float)
    if qe.ndim == 1:
        qe = qe[None, :]
    N, dN, ddN = hermite(le, xi)
    B = strain_operator(dN, ddN)
    w = np.einsum("egij,ej->egi", B, qe)
    phi = np.einsum("egk,ek->eg", N, qe[:, 3::4])
    return qe, B, w, phi


def strains(qe, le, xi, axial="green", order=2, psi=0.0):
    """Strains of elements qe (ne, 16), lengths le (ne,), at xi (ng,) in [0, 1].

    Returns ``Strains``; grad/hess are the exact derivatives w.r.t. the 16 element coordinates
    (None above ``order``). kappa = sqrt(kappa2) (value only: not differentiable at 0).
    psi: the chart of phi (module docstring); r1, r2, t, n, b, grad, hess in global components.
    """
    if psi:
        st = strains(to_chart(np.atleast_2d(np.asarray(qe, float)), psi), le, xi, axial, order)
        R = chart_rotation(psi)
        rot = lambda v: v @ R.T
        grad = None if st.grad is None else from_chart_vector(st.grad, psi)
        hess = None if st.hess is None else from_chart_blocks(st.hess, psi)
        return st._replace(r1=rot(st.r1), r2=rot(st.r2), t=rot(st.t), n=rot(st.n), b=rot(st.b),
                           grad=grad, hess=hess)
    qe, B, w, phi = _interp(qe, le, xi)
    out = local_strains(w, axial, order)
    s = out if order == 0 else out[0]
    grad = hess = None
    if order >= 1:
        grad = np.einsum("egsi,egij->egsj", out[1], B)
    if order >= 2:
        hess = np.swapaxes(B, -1, -2)[:, :, None] @ out[2] @ B[:, :, None]
    t, n, b = frame(w[..., 0:3], phi)
    return Strains(s[..., 0], s[..., 1], s[..., 2], np.sqrt(np.maximum(s[..., 2], 0.0)),
                   w[..., 0:3], w[..., 3:6], phi, w[..., 6], t, n, b, grad, hess)


def energy_density(qe, le, xi, Q_a, Q_bc, Q_d, EI, axial="green", order=2, psi=0.0):
    """Strain energy density W (ne, ng) of Eq. 13/25 with exact dW (ne, ng, 16), d2W (ne, ng, 16, 16).

    W = 1/2 [Q_a eps^2 + 2 Q_bc eps tau + Q_d tau^2 + EI kappa^2], Q_bc = (Q_b + Q_c)/2.
    The element energy is le * sum_g w_g W. Exudyn plugin: Q_a = 0, EI = 0, axial='engineering'.
    psi: the chart of phi (module docstring); derivatives in global components.
    """
    qe, B, w, _ = _interp(to_chart(np.atleast_2d(np.asarray(qe, float)), psi), le, xi)
    out = local_energy_density(w, Q_a, Q_bc, Q_d, EI, axial, order)
    if order == 0:
        return out
    dW = from_chart_vector(np.einsum("egi,egij->egj", out[1], B), psi)
    if order == 1:
        return out[0], dW
    d2W = from_chart_blocks(np.swapaxes(B, -1, -2) @ out[2] @ B, psi)
    return out[0], dW, d2W


# ---------------------------------------------------------------- rotary inertia of the frame

def _frame_inertia(a, J_m, order):
    """Complex-safe M_u(r') and dM_u/dr' (no branches, no abs): see ``frame_inertia``."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    rho2 = ax * ax + ay * ay
    A = rho2 + az * az
    L = np.sqrt(A)
    f = az / (rho2 * L)
    zero = np.zeros_like(ax)
    wv = np.stack([-ay, ax, zero], -1)
    m = f[..., None] * wv
    I3 = np.eye(3)
    P = I3 / A[..., None, None] - _outer(a, a) / (A * A)[..., None, None]
    sh = ax.shape
    M = np.zeros(sh + (4, 4), dtype=a.dtype)
    M[..., :3, :3] = P + 2 * _outer(m, m)
    M[..., :3, 3] = 2 * m
    M[..., 3, :3] = 2 * m
    M[..., 3, 3] = 2.0
    M = J_m * M
    if order == 0:
        return M
    g = -f * (2 / rho2 + 1 / A)
    df = np.stack([g * ax, g * ay, 1 / (L * A)], -1)
    W = np.zeros((3, 3))
    W[0, 1], W[1, 0] = 1.0, -1.0
    dm = df[..., :, None] * wv[..., None, :] + f[..., None, None] * W
    ek = np.broadcast_to(I3, sh + (3, 3))
    dP = (-2 * a[..., :, None, None] * I3 / (A * A)[..., None, None, None]
          - (ek[..., :, :, None] * a[..., None, None, :] + a[..., None, :, None] * ek[..., :, None, :])
          / (A * A)[..., None, None, None]
          + 4 * a[..., :, None, None] * _outer(a, a)[..., None, :, :] / (A**3)[..., None, None, None])
    dM = np.zeros(sh + (3, 4, 4), dtype=a.dtype)
    dM[..., :3, :3] = dP + 2 * (dm[..., :, :, None] * m[..., None, None, :]
                                + m[..., None, :, None] * dm[..., :, None, :])
    dM[..., :3, 3] = 2 * dm
    dM[..., 3, :3] = 2 * dm
    return M, J_m * dM


def frame_inertia(r1, J_m, order=1):
    """Rotary inertia of the material frame (Eq. 12, 22): T_rot = 1/2 J_m (|n_dot|^2 + |b_dot|^2).

    With omega the frame's angular velocity, |n_dot|^2 + |b_dot|^2 = 2 omega_t^2 + |t_dot|^2,
    omega_t = phi_dot - theta3_dot sin(theta2) = phi_dot + m(r').r'_dot (the time analogue of tau),
    |t_dot|^2 = r'_dot^T P r'_dot, P = (I - t t^T)/|r'|^2. Hence T_rot = 1/2 u_dot^T M_u u_dot with
    u = (r', phi) and M_u = J_m [[P + 2 m m^T, 2 m], [2 m^T, 2]], independent of phi.
    Returns M_u (..., 4, 4), and up to ``order``: dM (..., 3, 4, 4) = dM_u/dr'_k (analytic),
    ddM (..., 3, 3, 4, 4) = d2M_u/dr'_l dr'_k (complex step of the analytic dM: exact to round-off).
    """
    r1 = np.asarray(r1, float)
    _check_not_along_z(r1)
    if order == 0:
        return _frame_inertia(r1, J_m, 0)
    M, dM = _frame_inertia(r1, J_m, 1)
    if order == 1:
        return M, dM
    h = 1e-30 * np.maximum(np.sqrt(np.einsum("...i,...i->...", r1, r1)), 1e-300)
    ddM = np.empty(r1.shape[:-1] + (3, 3, 4, 4))
    for l in range(3):
        ac = r1.astype(complex)
        ac[..., l] += 1j * h
        ddM[..., l, :, :, :] = _frame_inertia(ac, J_m, 1)[1].imag / h[..., None, None, None]
    return M, dM, ddM


def chain_energy(Q, V, le, rho, Q_a, Q_bc, Q_d, EI, axial="green", n_gauss=5, psi=0.0):
    """Strain energy (Eq. 13) plus translational kinetic energy 1/2 rho |r_dot|^2 of an element
    chain from node coordinates Q, V (n, 8) whose phi is in chart psi: a backend-neutral
    diagnostic (remesh energy jumps). The rotary kinetic energy (J_m) is left out."""
    Q, V, le = np.asarray(Q, float), np.asarray(V, float), np.asarray(le, float)
    qe = to_chart(np.concatenate([Q[:-1], Q[1:]], axis=1), psi)
    xi, wg = gauss_legendre(n_gauss)
    W = energy_density(qe, le, xi, Q_a, Q_bc, Q_d, EI, axial, order=0)
    N = hermite(le, xi)[0]                                   # (ne, ng, 4)
    ve = np.concatenate([V[:-1], V[1:]], axis=1)
    rd = (N[..., 0, None] * ve[:, None, 0:3] + N[..., 1, None] * ve[:, None, 4:7]
          + N[..., 2, None] * ve[:, None, 8:11] + N[..., 3, None] * ve[:, None, 12:15])
    wl = le[:, None] * wg[None, :]
    return float(np.sum(wl * W) + 0.5 * rho * np.sum(wl * np.sum(rd * rd, axis=-1)))


# ---------------------------------------------------------------- charts (module docstring)

def chart_rotation(psi):
    """R (3, 3): rotation by psi [rad] about Y. Chart psi evaluates Eq. 8 on R^T r' (row form
    r' @ R), so its singular axis is e = R e_Z = (sin psi, 0, cos psi)."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def chart_axis(psi):
    """Singular axis e = (sin psi, 0, cos psi) of chart psi."""
    return np.array([np.sin(psi), 0.0, np.cos(psi)])


def to_chart(qe, psi):
    """Element (or node-pair) arrays (..., 16) in exuhoist order with their r and r' parts
    rotated into chart psi (r @ R); phi entries unchanged. psi = 0: returned as is."""
    if not psi:
        return qe
    R = chart_rotation(psi)
    x = np.array(qe, dtype=np.result_type(qe, float)).reshape(qe.shape[:-1] + (4, 4))
    x[..., :3] = x[..., :3] @ R
    return x.reshape(qe.shape)


def from_chart_vector(fe, psi):
    """Element force vectors (..., 16) computed in chart psi back to global components."""
    if not psi:
        return fe
    R = chart_rotation(psi)
    x = np.array(fe, float).reshape(fe.shape[:-1] + (4, 4))
    x[..., :3] = x[..., :3] @ R.T
    return x.reshape(fe.shape)


def chart_matrix(psi):
    """P (16, 16) with qe_chart = P qe: kron(I4, blockdiag(R^T, 1))."""
    P1 = np.eye(4)
    P1[:3, :3] = chart_rotation(psi).T
    return np.kron(np.eye(4), P1)


def from_chart_blocks(Ke, psi):
    """Element blocks (..., 16, 16) computed in chart psi back to global: P^T K P."""
    if not psi:
        return Ke
    P = chart_matrix(psi)
    return P.T @ Ke @ P


def singular_distance(r1, psi):
    """|e x t| (...): sine of the angle between the tangent r' (..., 3) and the singular axis of
    chart psi (1 = perpendicular, 0 = singular)."""
    r1 = np.asarray(r1, float)
    ct = (r1 @ chart_axis(psi)) / np.linalg.norm(r1, axis=-1)
    return np.sqrt(np.maximum(1.0 - ct * ct, 0.0))


def choose_chart(r1, psi, switch_below=0.6, step=np.radians(5.0)):
    """New chart for the tangents r1 (..., 3), or None to keep psi.

    Keeps psi while every tangent is farther than asin(switch_below) (default 37 deg) from its
    singular axis; otherwise returns the psi on a ``step`` grid over [0, pi) whose smallest
    |e x t| is largest, if that improves on the current chart by more than 0.02 (a switch is
    a solver restart: none to the same axis)."""
    r1 = np.asarray(r1, float).reshape(-1, 3)
    cur = float(np.min(singular_distance(r1, psi)))
    if cur >= switch_below:
        return None
    cands = np.arange(0.0, np.pi, step)
    t = r1 / np.linalg.norm(r1, axis=-1, keepdims=True)
    E = np.stack([np.sin(cands), np.zeros_like(cands), np.cos(cands)], -1)      # (nc, 3)
    ct = t @ E.T                                                                  # (n, nc)
    best = np.sqrt(np.maximum(1.0 - ct * ct, 0.0)).min(axis=0)
    j = int(np.argmax(best))
    same = abs(np.angle(np.exp(2j * (cands[j] - psi)))) < 1e-9      # the axis it already has
    return float(cands[j]) if best[j] > cur + 0.02 and not same else None


def chart_term(r1, r2, psi=0.0):
    """g = tau - phi' of chart psi (= -theta3' sin(theta2) of Eq. 8 in that chart) at r', r''."""
    w = np.concatenate([np.asarray(r1, float), np.asarray(r2, float),
                        np.zeros(np.shape(r1)[:-1] + (1,))], -1)
    if psi:
        R = chart_rotation(psi)
        w[..., 0:3] = w[..., 0:3] @ R
        w[..., 3:6] = w[..., 3:6] @ R
    _check_not_along_z(w[..., 0:3])
    return _twist(w[..., 0:3], w[..., 3:6], w[..., 6])[0]


def chart_offset(r1, psi_from, psi_to):
    """alpha (...) with phi_to = phi_from + alpha: the angle about t from the reference normal
    n0 = e x t / |e x t| of chart psi_to to that of chart psi_from."""
    r1 = np.asarray(r1, float)
    t = r1 / np.linalg.norm(r1, axis=-1, keepdims=True)
    n_from = np.cross(chart_axis(psi_from), t)
    n_to = np.cross(chart_axis(psi_to), t)
    for n in (n_from, n_to):
        n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300)
    return np.arctan2(np.einsum("...i,...i->...", np.cross(n_to, n_from), t),
                      np.einsum("...i,...i->...", n_to, n_from))


def node_curvature_vectors(X, le):
    """r'' (n, 3) at the nodes of a chain (X (n, 8) exuhoist order): the mean of the two
    adjacent elements' Hermite r'' at the shared node (an end node: its element's value)."""
    X, le = np.asarray(X, float), np.asarray(le, float)
    ddN = hermite(le, np.array([0.0, 1.0]))[2]              # (ne, 2, 4)
    Xr = np.stack([X[:-1, 0:3], X[:-1, 4:7], X[1:, 0:3], X[1:, 4:7]], axis=1)   # (ne, 4, 3)
    c = ddN @ Xr                                             # (ne, 2, 3): r'' at xi = 0, 1
    out = np.empty((X.shape[0], 3))
    out[0], out[-1] = c[0, 0], c[-1, 1]
    out[1:-1] = 0.5 * (c[:-1, 1] + c[1:, 0])
    return out


def remap_chart(X, V, le, psi_from, psi_to, h=1e-6):
    """(X, V) (n, 8) of a chain in chart psi_from carried to chart psi_to.

    Positions, slopes and their rates are unchanged; at each node phi += alpha(r')
    (chart_offset) and phi' += g_from - g_to (chart_term at the node's r' and mean r'', so that
    tau = phi' + g is kept); phi_dot and phi'_dot get the time derivatives of those offsets
    (central differences along (r'_dot, r''_dot), step h relative to |r'|: O(h^2)). alpha is
    unwrapped along the node sequence (its change over one element is far below pi): an
    offset that jumped by 2 pi between two nodes would put a spurious 2 pi / le into tau."""
    X, V = np.array(X, float), np.array(V, float)
    a, ad = X[:, 4:7], V[:, 4:7]
    c, cd = node_curvature_vectors(X, le), node_curvature_vectors(V, le)
    al, dal = _offset_and_rate(a, ad, psi_from, psi_to, h)

    def dg(s):                  # g_from - g_to at the state moved by s along the rates
        aa, cc = a + s * ad, c + s * cd
        return chart_term(aa, cc, psi_from) - chart_term(aa, cc, psi_to)

    scale = _rate_step(ad, h)
    X[:, 3] += al
    X[:, 7] += dg(0.0)
    V[:, 3] += dal
    V[:, 7] += (dg(scale) - dg(-scale)) / (2 * scale)
    return X, V


def remap_chart_accelerations(X, V, A, le, psi_from, psi_to, h=1e-4):
    """A (n, 8) of a chain's accelerations, with its state X, V in chart psi_from, carried to
    chart psi_to, as remap_chart carries X and V: the accelerations of positions and slopes
    unchanged; phi_tt and phi'_tt get the second time derivatives of remap_chart's offsets
    (alpha(r'), g_from - g_to at (r', r'')) along the motion r'(s) = r' + s r'_dot +
    s^2/2 r'_ddot, r''(s) likewise: central second differences with a step that moves r' by
    at most h (truncation O(h^2))."""
    X, V, A = (np.array(x, float) for x in (X, V, A))
    a, ad, add = X[:, 4:7], V[:, 4:7], A[:, 4:7]
    c, cd, cdd = (node_curvature_vectors(Y, le) for Y in (X, V, A))
    rate = max(float(np.max(np.linalg.norm(ad, axis=1))),
               float(np.sqrt(np.max(np.linalg.norm(add, axis=1)))), 1e-300)
    s = h / rate

    def at(k):
        return a + k * s * ad + 0.5 * (k * s) ** 2 * add, c + k * s * cd + 0.5 * (k * s) ** 2 * cdd

    def off(k):
        return chart_offset(at(k)[0], psi_from, psi_to)

    def dg(k):
        aa, cc = at(k)
        return chart_term(aa, cc, psi_from) - chart_term(aa, cc, psi_to)

    a0 = off(0)
    wrap = lambda d: np.angle(np.exp(1j * d))          # noqa: E731 - offsets are angles
    A[:, 3] += (wrap(off(1) - a0) + wrap(off(-1) - a0)) / s ** 2
    A[:, 7] += (dg(1) - 2.0 * dg(0) + dg(-1)) / s ** 2
    return A


def _rate_step(ad, h):
    """Time step of the central differences along the rates ad: moves r' by at most h."""
    return h / max(float(np.max(np.linalg.norm(ad, axis=1))), 1e-300)


def _offset_and_rate(a, ad, psi_from, psi_to, h):
    """(alpha, d alpha/dt) (n,) of chart_offset(r', psi_from, psi_to) at node slopes a moving
    at ad: alpha unwrapped along the nodes, its rate by central differences (_rate_step)."""
    scale = _rate_step(ad, h)
    al = np.unwrap(chart_offset(a, psi_from, psi_to))   # continuous along the rope
    d = chart_offset(a + scale * ad, psi_from, psi_to) - chart_offset(a - scale * ad, psi_from, psi_to)
    return al, np.angle(np.exp(1j * d)) / (2 * scale)


def twist_in_chart(X, V, psi_from, psi_to=0.0, h=1e-6):
    """(phi, phi_dot) (n,) at the nodes of X, V (n, 8) (phi in chart psi_from) expressed in
    chart psi_to (default the paper's Eq. 8 chart): phi + alpha, phi_dot + d alpha/dt with
    alpha = chart_offset(r', psi_from, psi_to). Undefined where r' is along e(psi_to)."""
    X, V = np.asarray(X, float), np.asarray(V, float)
    if psi_from == psi_to:
        return X[:, 3].copy(), V[:, 3].copy()
    al, dal = _offset_and_rate(X[:, 4:7], V[:, 4:7], psi_from, psi_to, h)
    return X[:, 3] + al, V[:, 3] + dal


def chart_schedule(chart_following):
    """Function of the output time giving what switch_chart is asked for: None (choose_chart
    decides) for True; for a list of (t, psi) pairs the forced psi once at the first output at
    or after each t, and False (no switch) otherwise; callers skip the check for False."""
    if chart_following is True or chart_following is False:
        return lambda t: None
    pending = sorted((float(t), float(p)) for t, p in chart_following)

    def forced(t):
        if pending and t >= pending[0][0] - 1e-9 * max(1.0, t):
            return pending.pop(0)[1]
        return False
    return forced
