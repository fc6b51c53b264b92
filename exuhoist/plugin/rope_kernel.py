"""Compiled element kernel of the whole ANCF16LC balance rope on an axially moving mesh.

One set of numba loops over elements and Gauss points gives the rope's generalized internal
force and its Jacobian for every energy of MODEL.md s.4 except the translational inertia and
gravity (linear, ``moving_mesh_inertia`` below):

  * axial ``1/2 Q_a eps^2`` with Exudyn's cable strain eps = |r'| - 1, coupling + torsion
    ``Q_bc eps tau + 1/2 Q_d tau^2`` (Eq. 13/25, Q_bc = (Q_b + Q_c)/2, tau = phi' + u k of
    kinematics.py), Kelvin-Voigt damping zeta_B times the same quadratic form in the strain
    rates (Eq. 13/23); integrated with the axial rule (Gauss, 5 points);
  * bending ``1/2 EI |kappa|^2`` with Exudyn's curvature vector kappa = (r' x r'')/|r'|^2 and
    damping zeta_B EI kappa_dot, on the bending rule (Gauss, 3 points): the strain measures,
    rules and damping of Exudyn's ObjectANCFCable (CObjectANCFCable.cpp), so that the kernel
    and the native cable are the same discretisation;
  * the rotary-inertia quadratic-velocity force f_qv of T_rot = 1/2 J_m (|n_dot|^2 + |b_dot|^2)
    (Eq. 12/22; the Lagrange term Eq. 20 omits) on the axial rule.

Moving mesh (arbitrary Lagrangian-Eulerian): node i sits at the material coordinate
s_i(t); in element e (nodes a, b, length L = s_b - s_a) the material point s has
xi = (s - s_a)/L and r(s, t) = sum_m N_m(xi; L) q_m(t). Strain rates are MATERIAL rates:
the rate of a local variable D^k r (k-th s-derivative) at a fixed material point is
``D^k N q_dot + C^k q``, with the convective operator

    C^k_m = -(s_a_dot + xi L_dot) D^(k+1) N_m + (L_dot / L) (p_m - k) D^k N_m,

p_m = (0, 1, 0, 1) (N_2, N_4 carry a factor L). A Lagrangian element has s_a_dot = L_dot = 0
and C = 0. The damping and f_qv therefore see the rope's material motion whatever the mesh
does; their Jacobian gains fK Bo^T D_loc C (the rate's q-dependence).

Conventions: element dof 4 m + comp (m = Hermite function 0..3, comp = r_X, r_Y, r_Z, phi),
object-local indices idx (ne, 16); forces are LHS forces (dU/dq + dD/dq_dot + f_qv; the Exudyn
callback returns minus them); Jacobians fK dLHS/dq + fD dLHS/dq_dot. A chart rotation R
(kinematics.py "Charts", about Y) enters as in TorsionCoupling: r-parts in row form times R on
input, forces times R^T, blocks R K R^T on output; every energy here is invariant under it.
"""
from __future__ import annotations

import numpy as np

from .torsion_kernel import _jit, _jit_inline, _qv_primal, _qv_tangent

__all__ = ["axial_rule", "bending_rule", "shape_functions", "force_vector",
           "jacobian_csr_data", "local_axial", "local_bending", "moving_mesh_inertia",
           "element_mass", "gravity_vector"]

#: Gauss rules on [0, 1]: Exudyn's ObjectANCFCable uses order 9 (5 points) for the axial strain
#: and order 5 (3 points) for the curvature; the mass matrix uses order 7 (4 points)
def _rule(n):
    x, w = np.polynomial.legendre.leggauss(int(n))
    return 0.5 * (x + 1.0), 0.5 * w


def axial_rule():
    return _rule(5)


def bending_rule():
    return _rule(3)


P_EXP = np.array([0.0, 1.0, 0.0, 1.0])     # power of L in N_m


# ---------------------------------------------------------------------------- shape functions
@_jit_inline
def _shape(xi, L, D):
    """D[k, m] = d^k N_m / ds^k at xi for k = 0..3 (MODEL.md Eq. 31, s = xi L)."""
    x2 = xi * xi
    x3 = x2 * xi
    iL = 1.0 / L
    iL2 = iL * iL
    D[0, 0] = 1 - 3 * x2 + 2 * x3
    D[0, 1] = L * (xi - 2 * x2 + x3)
    D[0, 2] = 3 * x2 - 2 * x3
    D[0, 3] = L * (x3 - x2)
    D[1, 0] = 6 * (x2 - xi) * iL
    D[1, 1] = 1 - 4 * xi + 3 * x2
    D[1, 2] = 6 * (xi - x2) * iL
    D[1, 3] = 3 * x2 - 2 * xi
    D[2, 0] = (12 * xi - 6) * iL2
    D[2, 1] = (6 * xi - 4) * iL
    D[2, 2] = (6 - 12 * xi) * iL2
    D[2, 3] = (6 * xi - 2) * iL
    D[3, 0] = 12 * iL2 * iL
    D[3, 1] = 6 * iL2
    D[3, 2] = -12 * iL2 * iL
    D[3, 3] = 6 * iL2


@_jit_inline
def _convective(xi, L, sad, Ld, D, C):
    """C[k, m] = convective operator of D^k (k = 0..2): -(s_a_dot + xi L_dot) D^(k+1) N_m
    + (L_dot/L)(p_m - k) D^k N_m (module docstring)."""
    al = -(sad + xi * Ld)
    be = Ld / L
    for k in range(3):
        for m in range(4):
            pm = 1.0 if (m == 1 or m == 3) else 0.0
            C[k, m] = al * D[k + 1, m] + be * (pm - k) * D[k, m]


def shape_functions(xi, L):
    """(4, 4) D[k, m] = d^k N_m/ds^k at xi (k = 0..3) for an element of length L."""
    D = np.empty((4, 4))
    _shape(float(xi), float(L), D)
    return D


# ---------------------------------------------------------------------------- pointwise physics
# Local variables o = (r'_X, r'_Y, r'_Z, r''_X, r''_Y, r''_Z, phi', phi): comp(o) and the
# derivative order k(o) of its operator row.
_COMP = np.array([0, 1, 2, 0, 1, 2, 3, 3])
_KORD = np.array([1, 1, 1, 2, 2, 2, 1, 0])


@_jit_inline
def _qv_force(P, od, f):
    """f += f_qv (Eq. 12/22) from torsion_kernel._qv_primal's intermediates P."""
    ax, ay, az, J = P[0], P[1], P[2], P[6]
    mx, my, w, aGa, c1, c2 = P[13], P[14], P[15], P[18], P[22], P[23]
    f[0] += J * (c1 * (od[0] - c2 * ax) + 2 * aGa * mx + 2 * w * P[24])
    f[1] += J * (c1 * (od[1] - c2 * ay) + 2 * aGa * my + 2 * w * P[25])
    f[2] += J * (c1 * (od[2] - c2 * az) + 2 * w * P[26])
    f[7] += 2 * J * aGa


@_jit_inline
def _axial_point(o, od, moving, Qa, Cbc, Qd, zB, Jm, f, K, Dm, S, jac):
    """Axial rule point: f (8) = d(W + D)/do + f_qv, K (8, 8) = df/do, Dm (8, 8) = df/d(od).

    W = 1/2 Q_a eps^2 + Cbc eps tau + 1/2 Q_d tau^2 (engineering eps = |r'| - 1, tau = phi'
    + u k, u = r'_X r''_Y - r'_Y r''_X, k = r'_Z/(rho2 |r'|)), damping D = zeta_B times the
    same form in (eps_dot, tau_dot); f_qv of T_rot (Eq. 12/22) from torsion_kernel's closed
    forms. od = material rates of o."""
    for i in range(8):
        f[i] = 0.0
    if jac:
        for i in range(8):
            for j in range(8):
                K[i, j] = 0.0
                Dm[i, j] = 0.0
    ax, ay, az = o[0], o[1], o[2]
    cx, cy = o[3], o[4]
    rho2 = ax * ax + ay * ay
    A = rho2 + az * az
    L = np.sqrt(A)
    iL = 1.0 / L
    iA = 1.0 / A
    ir = 1.0 / rho2
    k = az * ir * iL
    u = ax * cy - ay * cx
    eps = L - 1.0
    tau = o[6] + u * k
    tx, ty, tz = ax * iL, ay * iL, az * iL
    beta = 2 * ir + iA
    gx = -k * beta
    gz = iL * iA
    dk0, dk1, dk2 = gx * ax, gx * ay, gz
    # d eps / d o (de) and d tau / d o (dt) over (r'_X, r'_Y, r'_Z, r''_X, r''_Y, phi')
    de = (tx, ty, tz, 0.0, 0.0, 0.0)
    dt = (k * cy + u * dk0, -k * cx + u * dk1, u * dk2, -k * ay, k * ax, 1.0)
    # stresses sig = Dc (eps, tau) + zeta_B Dc (eps_dot, tau_dot), Dc = [[Qa, Cbc], [Cbc, Qd]]
    ed = 0.0
    td = 0.0
    if moving:
        for i in range(3):
            ed += de[i] * od[i]
        for i in range(5):
            td += dt[i] * od[i]
        td += od[6]
    Se = Qa * eps + Cbc * tau + zB * (Qa * ed + Cbc * td)
    St = Cbc * eps + Qd * tau + zB * (Cbc * ed + Qd * td)
    # map to o-indices: positions 0..4 -> o 0..4, position 5 (phi') -> o 6
    pos = (0, 1, 2, 3, 4, 6)
    for i in range(6):
        f[pos[i]] = Se * de[i] + St * dt[i]
    if not jac:
        if moving and Jm != 0.0:
            P = _qv_primal(ax, ay, az, od[0], od[1], od[2], od[7], Jm)
            _qv_force(P, od, f)
        return
    ir2 = ir * ir
    iA2 = iA * iA
    dg0 = -dk0 * beta + k * (4 * ax * ir2 + 2 * ax * iA2)
    dg1 = -dk1 * beta + k * (4 * ay * ir2 + 2 * ay * iA2)
    dg2 = -dk2 * beta + k * (2 * az * iA2)
    c3 = -3 * iL * iA2
    # Hessians: H_eps (r' r'), H_tau (r' r'), H_tau (r', r''_XY)
    He = ((1.0 - tx * tx) * iL, -tx * ty * iL, -tx * tz * iL,
          -tx * ty * iL, (1.0 - ty * ty) * iL, -ty * tz * iL,
          -tx * tz * iL, -ty * tz * iL, (1.0 - tz * tz) * iL)
    cxy = cy * dk1 - cx * dk0
    Ht = (u * (ax * dg0 + gx) + 2 * cy * dk0, u * (ax * dg1) + cxy, u * (ax * dg2) + cy * dk2,
          u * (ay * dg0) + cxy, u * (ay * dg1 + gx) - 2 * cx * dk1, u * (ay * dg2) - cx * dk2,
          u * (c3 * ax) + cy * dk2, u * (c3 * ay) - cx * dk2, u * (c3 * az))
    Hc = (-dk0 * ay, dk0 * ax + k, -dk1 * ay - k, dk1 * ax, -dk2 * ay, dk2 * ax)
    # K: J^T Dc J (1 + zB) parts and stress-weighted Hessians
    U, V, H0, H1 = S[0], S[1], S[2], S[3]
    for i in range(6):
        U[i] = Qa * de[i] + Cbc * dt[i]
        V[i] = Cbc * de[i] + Qd * dt[i]
    for i in range(6):
        for j in range(6):
            JDJ = de[i] * U[j] + dt[i] * V[j]
            K[pos[i], pos[j]] += JDJ
            Dm[pos[i], pos[j]] += zB * JDJ
    for i in range(3):
        for j in range(3):
            K[i, j] += Se * He[3 * i + j] + St * Ht[3 * i + j]
        K[i, 3] += St * Hc[2 * i]
        K[i, 4] += St * Hc[2 * i + 1]
        K[3, i] += St * Hc[2 * i]
        K[4, i] += St * Hc[2 * i + 1]
    if moving and zB != 0.0:
        # zB (Dc J)^T (d(eps_dot, tau_dot)/do): eps_dot = de.od, d/do = H_eps od;
        # tau_dot = dt.od, d/do = H_tau od
        for i in range(6):
            H0[i] = 0.0
            H1[i] = 0.0
        for i in range(3):
            H0[i] = He[3 * i] * od[0] + He[3 * i + 1] * od[1] + He[3 * i + 2] * od[2]
            H1[i] = (Ht[3 * i] * od[0] + Ht[3 * i + 1] * od[1] + Ht[3 * i + 2] * od[2]
                     + Hc[2 * i] * od[3] + Hc[2 * i + 1] * od[4])
        H1[3] = Hc[0] * od[0] + Hc[2] * od[1] + Hc[4] * od[2]
        H1[4] = Hc[1] * od[0] + Hc[3] * od[1] + Hc[5] * od[2]
        for i in range(6):
            for j in range(6):
                K[pos[i], pos[j]] += zB * (U[i] * H0[j] + V[i] * H1[j])
    if moving and Jm != 0.0:
        P = _qv_primal(ax, ay, az, od[0], od[1], od[2], od[7], Jm)
        _qv_force(P, od, f)
        Px, Py, Pz = P[24], P[25], P[26]
        for i in range(3):
            kx, ky, kz, kp, vx, vy, vz, vp = _qv_tangent(i, P)
            K[0, i] += kx
            K[1, i] += ky
            K[2, i] += kz
            K[7, i] += kp
            Dm[0, i] += vx
            Dm[1, i] += vy
            Dm[2, i] += vz
            Dm[7, i] += vp
        J2 = 2 * Jm
        Dm[0, 7] += J2 * Px
        Dm[1, 7] += J2 * Py
        Dm[2, 7] += J2 * Pz


@_jit_inline
def _bending_point(o, od, moving, EI, dB, f, K, Dm, J, H, m, kd, jac):
    """Bending rule point: W = 1/2 EI |kappa|^2, kappa = (r' x r'')/|r'|^2, damping
    moment dB kappa_dot (Exudyn's ObjectANCFCable); f (8), K, Dm (8, 8) over o (only r', r''
    entries are set). m = EI kappa + dB kappa_dot; f_a = (r'' x m - 2 r' (kappa.m))/g,
    f_c = (m x r')/g, g = |r'|^2; K = EI J^T J + sum_i m_i H_i + dB J^T (H od), Dm = dB J^T J,
    J = d kappa/d(r', r''), H_i its Hessians."""
    for i in range(8):
        f[i] = 0.0
    if jac:
        for i in range(8):
            for j in range(8):
                K[i, j] = 0.0
                Dm[i, j] = 0.0
    a0, a1, a2 = o[0], o[1], o[2]
    c0, c1, c2 = o[3], o[4], o[5]
    g = a0 * a0 + a1 * a1 + a2 * a2
    ig = 1.0 / g
    f0 = a1 * c2 - a2 * c1
    f1 = a2 * c0 - a0 * c2
    f2 = a0 * c1 - a1 * c0
    kap = (f0 * ig, f1 * ig, f2 * ig)
    ff = (f0, f1, f2)
    # J (3 x 6): d kappa / d r' = (-[c]x - 2 kappa a^T)/g ... written as -[c]x/g - 2 kappa a^T/g
    aa = (a0, a1, a2)
    # [v]x = [[0, -v2, v1], [v2, 0, -v0], [-v1, v0, 0]]
    Sc = ((0.0, -c2, c1), (c2, 0.0, -c0), (-c1, c0, 0.0))
    Sa = ((0.0, -a2, a1), (a2, 0.0, -a0), (-a1, a0, 0.0))
    for i in range(3):
        for j in range(3):
            J[i, j] = -Sc[i][j] * ig - 2 * kap[i] * aa[j] * ig
            J[i, 3 + j] = Sa[i][j] * ig
    for i in range(3):
        kd[i] = 0.0
    if moving:
        for i in range(3):
            s = 0.0
            for j in range(6):
                s += J[i, j] * od[j]
            kd[i] = s
    for i in range(3):
        m[i] = EI * kap[i] + dB * kd[i]
    for j in range(6):
        s = 0.0
        for i in range(3):
            s += J[i, j] * m[i]
        f[j] = s
    # Hessians of kappa_i = f_i / g over (a, c):
    # aa: -(df_i/da (x) 2a + 2a (x) df_i/da)/g^2 + f_i (8 a a^T / g^3 - 2 I / g^2)
    # ac: eps_ijk / g - 2 a (x) df_i/dc / g^2 ; cc: 0
    if not jac:
        return
    ig2 = ig * ig
    ig3 = ig2 * ig
    for i in range(3):
        for j in range(3):
            for l in range(3):
                H[i, 3 + j, 3 + l] = 0.0
        for j in range(3):
            for l in range(3):
                dfa_j = -Sc[i][j]          # d f_i / d a_j
                dfa_l = -Sc[i][l]
                H[i, j, l] = (-(dfa_j * 2 * aa[l] + 2 * aa[j] * dfa_l) * ig2
                              + ff[i] * (8 * aa[j] * aa[l] * ig3
                                                  - (2 * ig2 if j == l else 0.0)))
                # Levi-Civita eps_ijl = d^2 f_i / da_j dc_l
                e = 0.5 * (i - j) * (j - l) * (l - i)
                hac = e * ig - 2 * aa[j] * Sa[i][l] * ig2
                H[i, j, 3 + l] = hac
                H[i, 3 + l, j] = hac
    for j in range(6):
        for l in range(6):
            s = 0.0
            d = 0.0
            for i in range(3):
                s += EI * J[i, j] * J[i, l] + m[i] * H[i, j, l]
                d += J[i, j] * J[i, l]
            K[j, l] = s
            Dm[j, l] = dB * d
    if moving and dB != 0.0:
        for i in range(3):
            for l in range(6):
                hod = 0.0
                for j in range(6):
                    hod += H[i, l, j] * od[j]        # d kappa_dot_i / d o_l
                for j in range(6):
                    K[j, l] += dB * J[i, j] * hod


def local_axial(o, od, Qa, Cbc, Qd, zB, Jm):
    """(f, K, Dm) of one axial-rule point (tests: compared with complex steps)."""
    f, K, Dm = np.empty(8), np.empty((8, 8)), np.empty((8, 8))
    _axial_point(np.asarray(o, float), np.asarray(od, float), bool(np.any(od)), float(Qa),
                 float(Cbc), float(Qd), float(zB), float(Jm), f, K, Dm, np.empty((4, 6)), True)
    return f, K, Dm


def local_bending(o, od, EI, dB):
    """(f, K, Dm) of one bending-rule point (tests)."""
    f, K, Dm = np.empty(8), np.empty((8, 8)), np.empty((8, 8))
    _bending_point(np.asarray(o, float), np.asarray(od, float), bool(np.any(od)), float(EI),
                   float(dB), f, K, Dm, np.empty((3, 6)), np.empty((3, 6, 6)), np.empty(3),
                   np.empty(3), True)
    return f, K, Dm


# ---------------------------------------------------------------------------- element loops
@_jit_inline
def _point_fields(x, v, idx, e, D, C, conv, moving, R, rotate, o, od):
    """o (8) and material rates od (8) at one point from object-local x, v (module docstring)."""
    for i in range(8):
        o[i] = 0.0
        od[i] = 0.0
    for m in range(4):
        xr = (x[idx[e, 4 * m]], x[idx[e, 4 * m + 1]], x[idx[e, 4 * m + 2]])
        xp = x[idx[e, 4 * m + 3]]
        if rotate:
            xr = (xr[0] * R[0, 0] + xr[1] * R[1, 0] + xr[2] * R[2, 0],
                  xr[0] * R[0, 1] + xr[1] * R[1, 1] + xr[2] * R[2, 1],
                  xr[0] * R[0, 2] + xr[1] * R[1, 2] + xr[2] * R[2, 2])
        for c in range(3):
            o[c] += D[1, m] * xr[c]
            o[3 + c] += D[2, m] * xr[c]
        o[6] += D[1, m] * xp
        o[7] += D[0, m] * xp
        if conv:
            for c in range(3):
                od[c] += C[1, m] * xr[c]
                od[3 + c] += C[2, m] * xr[c]
            od[6] += C[1, m] * xp
            od[7] += C[0, m] * xp
        if moving:
            vr = (v[idx[e, 4 * m]], v[idx[e, 4 * m + 1]], v[idx[e, 4 * m + 2]])
            vp = v[idx[e, 4 * m + 3]]
            if rotate:
                vr = (vr[0] * R[0, 0] + vr[1] * R[1, 0] + vr[2] * R[2, 0],
                      vr[0] * R[0, 1] + vr[1] * R[1, 1] + vr[2] * R[2, 1],
                      vr[0] * R[0, 2] + vr[1] * R[1, 2] + vr[2] * R[2, 2])
            for c in range(3):
                od[c] += D[1, m] * vr[c]
                od[3 + c] += D[2, m] * vr[c]
            od[6] += D[1, m] * vp
            od[7] += D[0, m] * vp


@_jit
def _element_loop(x, v, idx, L, sad, Ld, xa, wa, xb, wb, Qa, Cbc, Qd, EI, zB, Jm, R, rotate,
                  z_tol, want_jac, fK, fD, fe, Ke):
    """fe (ne, 16) element LHS forces (chart components), Ke (ne, 16, 16) fK K + fD D when
    want_jac (module docstring); raises for a singular frame."""
    ne = L.shape[0]
    moving = False
    for i in range(v.size):
        if v[i] != 0.0:
            moving = True
            break
    D = np.empty((4, 4))
    C = np.zeros((3, 4))
    o = np.empty(8)
    od = np.empty(8)
    f = np.empty(8)
    K = np.empty((8, 8))
    Dm = np.empty((8, 8))
    Mr = np.empty((8, 8))
    Y = np.empty((8, 16))
    S = np.empty((4, 6))
    Jb = np.empty((3, 6))
    Hb = np.empty((3, 6, 6))
    mb = np.empty(3)
    kb = np.empty(3)
    for e in range(ne):
        for i in range(16):
            fe[e, i] = 0.0
            if want_jac:
                for j in range(16):
                    Ke[e, i, j] = 0.0
        conv = sad[e] != 0.0 or Ld[e] != 0.0
        mov = moving or conv
        Le = L[e]
        for rule in range(2):
            ng = xa.size if rule == 0 else xb.size
            for g in range(ng):
                xi = xa[g] if rule == 0 else xb[g]
                W = (wa[g] if rule == 0 else wb[g]) * Le
                _shape(xi, Le, D)
                if conv:
                    _convective(xi, Le, sad[e], Ld[e], D, C)
                _point_fields(x, v, idx, e, D, C, conv, moving, R, rotate, o, od)
                if rule == 0:
                    rho2 = o[0] * o[0] + o[1] * o[1]
                    if rho2 <= z_tol * (rho2 + o[2] * o[2]):
                        raise ValueError("ANCF16LC frame singular: tangent r' (nearly) along "
                                         "the chart's axis (Eq. 8)")
                    _axial_point(o, od, mov, Qa, Cbc, Qd, zB, Jm, f, K, Dm, S, want_jac)
                else:
                    _bending_point(o, od, mov, EI, zB * EI, f, K, Dm, Jb, Hb, mb, kb, want_jac)
                nact = 8 if rule == 0 else 6
                for oi in range(nact):
                    comp = oi % 3 if oi < 6 else 3
                    kr = 1 if (oi < 3 or oi == 6) else (2 if oi < 6 else 0)
                    for m in range(4):
                        fe[e, 4 * m + comp] += W * D[kr, m] * f[oi]
                if not want_jac:
                    continue
                for i in range(nact):
                    for j in range(nact):
                        Mr[i, j] = fK * K[i, j] + fD * Dm[i, j]
                # Y[o, 4 n + comp'] = sum_o' Mr[o, o'] D^k(o') N_n + fK Dm[o, o'] C^k(o')_n
                for i in range(nact):
                    for j in range(16):
                        Y[i, j] = 0.0
                    for j in range(nact):
                        cj = j % 3 if j < 6 else 3
                        kj = 1 if (j < 3 or j == 6) else (2 if j < 6 else 0)
                        mr = Mr[i, j]
                        md = fK * Dm[i, j]
                        for n in range(4):
                            y = mr * D[kj, n]
                            if conv:
                                y += md * C[kj, n]
                            Y[i, 4 * n + cj] += y
                for i in range(nact):
                    comp = i % 3 if i < 6 else 3
                    kr = 1 if (i < 3 or i == 6) else (2 if i < 6 else 0)
                    for m in range(4):
                        wd = W * D[kr, m]
                        row = 4 * m + comp
                        for j in range(16):
                            Ke[e, row, j] += wd * Y[i, j]
        if rotate:
            # forces: row form fr @ R^T; blocks: R K R^T on the r-parts
            for m in range(4):
                f0, f1, f2 = fe[e, 4 * m], fe[e, 4 * m + 1], fe[e, 4 * m + 2]
                fe[e, 4 * m] = R[0, 0] * f0 + R[0, 1] * f1 + R[0, 2] * f2
                fe[e, 4 * m + 1] = R[1, 0] * f0 + R[1, 1] * f1 + R[1, 2] * f2
                fe[e, 4 * m + 2] = R[2, 0] * f0 + R[2, 1] * f1 + R[2, 2] * f2
            if want_jac:
                for m in range(4):
                    for j in range(16):
                        k0, k1, k2 = Ke[e, 4 * m, j], Ke[e, 4 * m + 1, j], Ke[e, 4 * m + 2, j]
                        Ke[e, 4 * m, j] = R[0, 0] * k0 + R[0, 1] * k1 + R[0, 2] * k2
                        Ke[e, 4 * m + 1, j] = R[1, 0] * k0 + R[1, 1] * k1 + R[1, 2] * k2
                        Ke[e, 4 * m + 2, j] = R[2, 0] * k0 + R[2, 1] * k1 + R[2, 2] * k2
                for i in range(16):
                    for n in range(4):
                        k0, k1, k2 = Ke[e, i, 4 * n], Ke[e, i, 4 * n + 1], Ke[e, i, 4 * n + 2]
                        Ke[e, i, 4 * n] = R[0, 0] * k0 + R[0, 1] * k1 + R[0, 2] * k2
                        Ke[e, i, 4 * n + 1] = R[1, 0] * k0 + R[1, 1] * k1 + R[1, 2] * k2
                        Ke[e, i, 4 * n + 2] = R[2, 0] * k0 + R[2, 1] * k1 + R[2, 2] * k2


@_jit
def _gather(fe, idx, out):
    for i in range(out.size):
        out[i] = 0.0
    ne = fe.shape[0]
    for e in range(ne):
        for i in range(16):
            out[idx[e, i]] += fe[e, i]


@_jit
def _scatter(Ke, inv, out):
    for i in range(out.size):
        out[i] = 0.0
    ne = Ke.shape[0]
    for e in range(ne):
        base = 256 * e
        for i in range(16):
            for j in range(16):
                out[inv[base + 16 * i + j]] += Ke[e, i, j]


@_jit
def _apply_r_blocks(C, K, elems, idx, x, v, out):
    """out[idx] += (C (x) I3) v + (K (x) I3) x on the r components of the elements elems."""
    for j in range(elems.size):
        e = elems[j]
        for m in range(4):
            for c in range(3):
                acc = 0.0
                for n in range(4):
                    i = idx[e, 4 * n + c]
                    acc += C[j, m, n] * v[i] + K[j, m, n] * x[i]
                out[idx[e, 4 * m + c]] += acc


def add_moving_mesh_forces(out, C, K, elems, idx, x, v):
    """out += the moving-mesh inertia forces C q_dot + K q (``moving_mesh_inertia`` blocks of
    the elements elems), in place; returns out."""
    _apply_r_blocks(np.ascontiguousarray(C, dtype=np.float64),
                    np.ascontiguousarray(K, dtype=np.float64),
                    np.ascontiguousarray(elems, dtype=np.int64),
                    np.ascontiguousarray(idx, dtype=np.int64),
                    np.ascontiguousarray(x, dtype=np.float64),
                    np.ascontiguousarray(v, dtype=np.float64), out)
    return out


_EYE3 = np.eye(3)


def _args(x, v, idx, L, sad, Ld, R):
    x = np.ascontiguousarray(x, dtype=np.float64).ravel()
    v = np.ascontiguousarray(v, dtype=np.float64).ravel()
    idx = np.ascontiguousarray(idx, dtype=np.int64)
    L = np.ascontiguousarray(L, dtype=np.float64).ravel()
    ne = L.size
    sad = np.zeros(ne) if sad is None else np.ascontiguousarray(sad, dtype=np.float64).ravel()
    Ld = np.zeros(ne) if Ld is None else np.ascontiguousarray(Ld, dtype=np.float64).ravel()
    if idx.shape != (ne, 16) or sad.shape != (ne,) or Ld.shape != (ne,) or v.shape != x.shape:
        raise ValueError("rope_kernel: need idx (ne, 16), L, s_a_dot, L_dot (ne,), x and v alike")
    rotate = R is not None
    Rm = np.ascontiguousarray(R if rotate else _EYE3, dtype=np.float64)
    return x, v, idx, L, sad, Ld, Rm, rotate


class Rules:
    """The kernel's Gauss rules (axial: 5 points, bending: 3 points, as Exudyn's cable)."""
    xa, wa = axial_rule()
    xb, wb = bending_rule()


def force_vector(x, v, idx, L, params, s_a_dot=None, L_dot=None, R=None, z_tol=1e-10,
                 rules=Rules):
    """Object-local LHS force (n,) of the strain energies, damping and f_qv (module docstring).

    x, v: object-local absolute coordinates and velocities; idx (ne, 16); L (ne,) current
    element material lengths; params = (Q_a, Q_bc, Q_d, EI, zeta_B, J_m); s_a_dot, L_dot (ne,)
    mesh motion (None: Lagrangian); R chart rotation or None."""
    x, v, idx, L, sad, Ld, Rm, rotate = _args(x, v, idx, L, s_a_dot, L_dot, R)
    ne = L.size
    fe = np.empty((ne, 16))
    Qa, Cbc, Qd, EI, zB, Jm = map(float, params)
    _element_loop(x, v, idx, L, sad, Ld, rules.xa, rules.wa, rules.xb, rules.wb, Qa, Cbc, Qd,
                  EI, zB, Jm, Rm, rotate, float(z_tol), False, 0.0, 0.0, fe,
                  np.empty((1, 16, 16)))
    out = np.empty(x.size)
    _gather(fe, idx, out)
    return out


def element_forces(x, v, idx, L, params, s_a_dot=None, L_dot=None, R=None, z_tol=1e-10,
                   rules=Rules):
    """(ne, 16) element LHS forces (global components) of the elements of idx / L."""
    x, v, idx, L, sad, Ld, Rm, rotate = _args(x, v, idx, L, s_a_dot, L_dot, R)
    fe = np.empty((L.size, 16))
    Qa, Cbc, Qd, EI, zB, Jm = map(float, params)
    _element_loop(x, v, idx, L, sad, Ld, rules.xa, rules.wa, rules.xb, rules.wb, Qa, Cbc, Qd,
                  EI, zB, Jm, Rm, rotate, float(z_tol), False, 0.0, 0.0, fe,
                  np.empty((1, 16, 16)))
    return fe


def element_jacobians(x, v, idx, L, params, fK, fD, s_a_dot=None, L_dot=None, R=None,
                      z_tol=1e-10, rules=Rules):
    """(fe (ne, 16), Ke (ne, 16, 16)): element forces and fK K + fD D (global components)."""
    x, v, idx, L, sad, Ld, Rm, rotate = _args(x, v, idx, L, s_a_dot, L_dot, R)
    ne = L.size
    fe = np.empty((ne, 16))
    Ke = np.empty((ne, 16, 16))
    Qa, Cbc, Qd, EI, zB, Jm = map(float, params)
    _element_loop(x, v, idx, L, sad, Ld, rules.xa, rules.wa, rules.xb, rules.wb, Qa, Cbc, Qd,
                  EI, zB, Jm, Rm, rotate, float(z_tol), True, float(fK), float(fD), fe, Ke)
    return fe, Ke


def jacobian_csr_data(x, v, idx, L, params, fK, fD, inv, nnz, s_a_dot=None, L_dot=None, R=None,
                      z_tol=1e-10, rules=Rules):
    """CSR data (nnz,) of fK K + fD D on a pattern given by inv (256 ne,) (TorsionCoupling's
    bincount order), and the object-local LHS force (n,) of the same state."""
    fe, Ke = element_jacobians(x, v, idx, L, params, fK, fD, s_a_dot, L_dot, R, z_tol, rules)
    data = np.empty(int(nnz))
    _scatter(Ke, np.ascontiguousarray(inv, dtype=np.int64).ravel(), data)
    f = np.empty(np.asarray(x).size)
    _gather(fe, np.ascontiguousarray(idx, dtype=np.int64), f)
    return data, f


# ---------------------------------------------------------------------------- translational part
def _scalar_mats(L, xi, w):
    """N, N_s (ne, ng, 4) at the points of rule (xi, w) for lengths L (ne,)."""
    L = np.asarray(L, float)[:, None]
    x = np.asarray(xi, float)[None, :]
    x2, x3 = x * x, x * x * x
    N = np.stack([1 - 3 * x2 + 2 * x3 + 0 * L, L * (x - 2 * x2 + x3), 3 * x2 - 2 * x3 + 0 * L,
                  L * (x3 - x2)], -1)
    Ns = np.stack([6 * (x2 - x) / L, 1 - 4 * x + 3 * x2 + 0 * L, 6 * (x - x2) / L,
                   3 * x2 - 2 * x + 0 * L], -1)
    return N, Ns


MASS_RULE = _rule(4)      # Exudyn's cable mass matrix: Gauss order 7


def element_mass(L, rho):
    """(ne, 4, 4) scalar consistent mass rho int N^T N ds (x I3 on r; Eq. 12 translational)."""
    xi, w = MASS_RULE
    N, _ = _scalar_mats(L, xi, w)
    W = rho * np.asarray(L, float)[:, None] * w[None, :]
    return np.einsum("eg,egm,egn->emn", W, N, N)


def gravity_vector(L, rho, g):
    """(ne, 4) scalar gravity load rho g int N ds (on r_Y, downward: LHS +; Eq. 12 potential
    rho g r_Y)."""
    xi, w = MASS_RULE
    N, _ = _scalar_mats(L, xi, w)
    W = rho * g * np.asarray(L, float)[:, None] * w[None, :]
    return np.einsum("eg,egm->em", W, N)


def kinetic_matrices(L, rho, s_a_dot, L_dot):
    """(M, P, Kg) (ne, 4, 4) scalar: T = 1/2 q_dot^T M q_dot + q_dot^T P q + 1/2 q^T Kg q per
    component, the translational kinetic energy of an element on the moving mesh (Eq. 12;
    ``moving_mesh_inertia``)."""
    xi, w = MASS_RULE
    L = np.asarray(L, float)
    N, Ns = _scalar_mats(L, xi, w)
    x = np.asarray(xi, float)[None, :, None]
    A = P_EXP[None, None, :] * N / L[:, None, None] - x * Ns
    G = (np.asarray(L_dot, float)[:, None, None] * A
         - np.asarray(s_a_dot, float)[:, None, None] * Ns)
    W = rho * L[:, None] * w[None, :]
    ein = lambda X, Y: np.einsum("eg,egm,egn->emn", W, X, Y)
    return ein(N, N), ein(N, G), ein(G, G)


def moving_mesh_inertia(L, rho, s_a_dot, L_dot, s_a_ddot, L_ddot):
    """(C, K) (ne, 4, 4) scalar: the translational-inertia terms of the moving mesh, LHS
    M q_ddot + C q_dot + K q (x I3 on r).

    Kinetic energy T = 1/2 rho int |N q_dot + G q|^2 ds (Eq. 12), G = material-time
    derivative of the shape functions at fixed s: G_n = L_dot A_n + s_a_dot B_n,
    A_n = p_n N_n / L - xi N_s,n, B_n = -N_s,n (module docstring, k = 0). With
    M = rho int N^T N, P = rho int N^T G, Kg = rho int G^T G (ds = L dxi), Lagrange gives
    C = M_dot + P - P^T, K = P_dot - Kg; the L-dependence of each matrix entry is a power
    (M ~ L^(1 + p_m + p_n), P ~ L^(p_m + p_n)), so M_dot and P_dot are exact."""
    xi, w = MASS_RULE
    L = np.asarray(L, float)
    N, Ns = _scalar_mats(L, xi, w)
    x = np.asarray(xi, float)[None, :, None]
    A = P_EXP[None, None, :] * N / L[:, None, None] - x * Ns
    B = -Ns
    W = rho * L[:, None] * w[None, :]
    ein = lambda X, Y: np.einsum("eg,egm,egn->emn", W, X, Y)
    M = ein(N, N)
    PA, PB = ein(N, A), ein(N, B)
    KAA, KAB, KBB = ein(A, A), ein(A, B), ein(B, B)
    sd = np.asarray(s_a_dot, float)[:, None, None]
    Ld = np.asarray(L_dot, float)[:, None, None]
    sdd = np.asarray(s_a_ddot, float)[:, None, None]
    Ldd = np.asarray(L_ddot, float)[:, None, None]
    Lc = L[:, None, None]
    pe = P_EXP[:, None] + P_EXP[None, :]
    P = Ld * PA + sd * PB
    Mdot = (1.0 + pe) * Ld / Lc * M
    Pdot = Ldd * PA + sdd * PB + pe * Ld / Lc * (Ld * PA + sd * PB)
    Kg = Ld * Ld * KAA + Ld * sd * (KAB + np.swapaxes(KAB, 1, 2)) + sd * sd * KBB
    return Mdot + P - np.swapaxes(P, 1, 2), Pdot - Kg
