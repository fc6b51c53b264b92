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
    r1 = np.real(r1)
    A = np.einsum("...i,...i->...", r1, r1)
    rho2 = r1[..., 0] ** 2 + r1[..., 1] ** 2
    bad = rho2 <= Z_TOL * A
    if np.any(bad):
        raise ValueError(
            f"ANCF16LC frame singular: tangent r' (nearly) along Z at {int(bad.sum())} point(s) "
            "(Eq. 8 Tait-Bryan 3-2-1 angles undefined); also raised for r' = 0")


def frame(r1, phi):
    """Material frame rows of Eq. 8: t = r'/|r'|, n, b (each (..., 3)) from r' (..., 3), phi (...).

    theta3 = atan2(r'_Y, r'_X), theta2 = atan2(-r'_Z, rho), theta1 = phi; n x b = t.
    Raises ValueError if r' is (nearly) along Z.
    """
    r1 = np.asarray(r1, float)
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


def strains(qe, le, xi, axial="green", order=2):
    """Strains of elements qe (ne, 16), lengths le (ne,), at xi (ng,) in [0, 1].

    Returns ``Strains``; grad/hess are the exact derivatives w.r.t. the 16 element coordinates
    (None above ``order``). kappa = sqrt(kappa2) (value only: not differentiable at 0).
    """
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


def energy_density(qe, le, xi, Q_a, Q_bc, Q_d, EI, axial="green", order=2):
    """Strain energy density W (ne, ng) of Eq. 13/25 with exact dW (ne, ng, 16), d2W (ne, ng, 16, 16).

    W = 1/2 [Q_a eps^2 + 2 Q_bc eps tau + Q_d tau^2 + EI kappa^2], Q_bc = (Q_b + Q_c)/2.
    The element energy is le * sum_g w_g W. Exudyn plugin: Q_a = 0, EI = 0, axial='engineering'.
    """
    qe, B, w, _ = _interp(qe, le, xi)
    out = local_energy_density(w, Q_a, Q_bc, Q_d, EI, axial, order)
    if order == 0:
        return out
    dW = np.einsum("egi,egij->egj", out[1], B)
    if order == 1:
        return out[0], dW
    d2W = np.swapaxes(B, -1, -2) @ out[2] @ B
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


def chain_energy(Q, V, le, rho, Q_a, Q_bc, Q_d, EI, axial="green", n_gauss=5):
    """Strain energy (Eq. 13) plus translational kinetic energy 1/2 rho |r_dot|^2 of an element
    chain from node coordinates Q, V (n, 8): a backend-neutral diagnostic (remesh energy jumps).
    The rotary kinetic energy (J_m) is left out."""
    Q, V, le = np.asarray(Q, float), np.asarray(V, float), np.asarray(le, float)
    qe = np.concatenate([Q[:-1], Q[1:]], axis=1)
    xi, wg = gauss_legendre(n_gauss)
    W = energy_density(qe, le, xi, Q_a, Q_bc, Q_d, EI, axial, order=0)
    N = hermite(le, xi)[0]                                   # (ne, ng, 4)
    ve = np.concatenate([V[:-1], V[1:]], axis=1)
    rd = (N[..., 0, None] * ve[:, None, 0:3] + N[..., 1, None] * ve[:, None, 4:7]
          + N[..., 2, None] * ve[:, None, 8:11] + N[..., 3, None] * ve[:, None, 12:15])
    wl = le[:, None] * wg[None, :]
    return float(np.sum(wl * W) + 0.5 * rho * np.sum(wl * np.sum(rd * rd, axis=-1)))
