"""Compiled (numba) kernels of the torsion object's force, Jacobian and rotary mass
(plugin/balance_rope.py, docs/MODEL.md s.4).

The torsion object has one evaluation path: the closed-form force and Jacobian written out in
this module as loops over elements and Gauss points, compiled by numba (a required
dependency). The independent evaluators the tests compare them against (a NumPy evaluation of
the same closed forms, the kinematics.py kernel, complex steps) are in tests/oracles/torsion.py.

Compilation: serial (the machine has 2 cores and Exudyn runs beside it), ``cache=True``
(machine code kept in __pycache__: compiled once per machine, later processes load it), ``error_model='numpy'`` (IEEE division as in NumPy, no ZeroDivisionError branches) and
WITHOUT ``fastmath``: its no-NaN/no-inf assumptions would break the NaN path of a singular
frame (``nan_on_singular``) and re-association / FMA contraction change the rounding (results
must not depend on the CPU's FMA support).

Inputs. The functions on the operators (``coupling_force``, ``coupling_jacobian``,
``rotary_mass``, ``rotary_inertia``) take a ``TorsionOperators`` (plugin/torsion_operators.py:
Hermite tables N, dN, ddN (ne, ng, 4), weights wl (ne, ng), index map idx (ne, 16), CSR pattern
inv / nnz, material Q_bc, Q_d, J_m, zeta_B, coupling_factor, chart psi) and object-local
ABSOLUTE coordinates x (Exudyn's displacements + the reference) and rates v; they apply the
chart rotation themselves. The array functions below them take the Gauss-point fields
``z = (a, c, p, ad, cd, pd, phd)`` of ``fields``: a = r', c = r'', ad = r'_dot, cd = r''_dot
(ne, ng, 3), p = phi', pd = phi'_dot, phd = phi_dot (ne, ng), and ``moving`` (False: the last
four are None and every rate term is skipped); they see the fields in the chart (whose
frame-singular axis is their Z, Eq. 8) and return chart components. The element blocks use
the local rows (r' (3) = dN, r'' (3) = ddN, phi' = dN, phi = N; element dof 4 m + comp,
m = Hermite function, comp = (r_X, r_Y, r_Z, phi)): ``sum_g w_g Bo^T Ko Bo`` without a dense
(8, 16) operator. The operators are read on every call, so a remesh needs nothing here.

Public functions:

  coupling_force(ops, x, v) -> (n,)                LHS force, global components
  coupling_jacobian(ops, x, v, fK, fD, csr_data=False)
      -> (ne, 16, 16) fK K + fD D in global components, or its CSR data (nnz,)
  rotary_mass(ops, x) -> (nnz,)                    CSR data of M_rot (chart psi = 0 only)
  rotary_inertia(ops, x, q_tt) -> (n,)             M_rot(q) q_tt, matrix-free
  fields(x, v, idx, N, dN, ddN, R=None) -> (z, moving)
  jacobian_blocks(z, moving, Cbc, Q_d, zeta_B, J_m, fK, fD, N, dN, ddN, wl, out=None)
      -> (ne, 16, 16) fK K + fD D in chart components
  jacobian_csr_data(z, moving, Cbc, Q_d, zeta_B, J_m, fK, fD, N, dN, ddN, wl, inv, nnz,
                    out=None)
      -> (nnz,) CSR data of the same, scattered in the kernel (= np.bincount(inv,
         weights=blocks.ravel(), minlength=nnz)); only without a chart rotation
  scatter_csr(Ke, inv, nnz, out=None) -> (nnz,)  that scatter for given (e.g. rotated) blocks
  rotary_mass_csr_data(a, J_m, N, dN, wl, inv, nnz, out=None) -> (nnz,)  M_rot (no rotation)
  rotary_inertia_elements(a, add, phdd, J_m, N, dN, wl)
      -> fr (ne, 4, 3), fpe (ne, 4): M_rot(q) q_tt per element, matrix-free (before ``gather``)
  force_elements(z, moving, Cbc, Q_d, zeta_B, J_m, N, dN, ddN, wl, z_tol=Z_TOL)
      -> fr (ne, 4, 3), fpe (ne, 4): the LHS force per element before ``gather``
  gather(fr, fpe, idx, n) -> (n,)       element forces to the object-local vector (no rotation)
  force_vector(z, moving, Cbc, Q_d, zeta_B, J_m, N, dN, ddN, wl, idx, n, z_tol=Z_TOL)
      -> (n,) = force_elements + gather (no rotation)
(Cbc = coupling_factor * Q_bc.)

Physics (docs/MODEL.md s.4; the module docstring of balance_rope.py):
  * coupling + torsion energy per length c Q_bc eps tau + 1/2 Q_d tau^2 (Eq. 13/25 with the
    ENGINEERING strain eps = |r'| - 1; Q_bc = (Q_b + Q_c)/2, c = coupling_factor),
    tau = phi' + u k, u = r'_X r''_Y - r'_Y r''_X, k = r'_Z / (rho2 |r'|), and its
    Kelvin-Voigt damping zeta_B (c Q_bc eps_dot tau_dot + 1/2 Q_d tau_dot^2) (Eq. 13);
  * rotary inertia T_rot = 1/2 J_m (|n_dot|^2 + |b_dot|^2) (Eq. 12; mass M_rot(q), Eq. 22):
    the Lagrange quadratic-velocity force f_qv = dM/dt q_dot - d/dq (1/2 q_dot^T M q_dot)
    (the term Eq. 20 omits) in the closed form of ``torsion_coupling.quadratic_velocity_local``;
    its q and q_dot Jacobians are written out analytically (the tangents of every
    intermediate) and agree with the complex-step oracle to round-off.
Sign convention: LHS (the force Exudyn gets is minus these).
"""
from __future__ import annotations

import numpy as np

from ..model.kinematics import Z_TOL

from numba import njit as _njit

__all__ = ["Z_TOL", "jacobian_blocks", "jacobian_csr_data", "scatter_csr",
           "rotary_mass_csr_data", "rotary_inertia_elements", "force_elements", "force_vector",
           "gather", "fields", "coupling_force", "coupling_jacobian", "rotary_mass",
           "rotary_inertia"]


def _jit(f):
    """numba njit (serial, cached, NumPy division semantics, no fastmath)."""
    return _njit(cache=True, error_model="numpy", nogil=True)(f)


def _jit_inline(f):
    """_jit's options, the function inlined into its caller at numba's IR level (point
    functions called once per Gauss point: an out-of-line call passes each array argument
    with a reference count update); compiled with, and cached in, its callers."""
    return _njit(error_model="numpy", nogil=True, inline="always")(f)


# ---------------------------------------------------------------------------- pointwise kernels
# Local index o' (7) of the Jacobian blocks: (r'_X, r'_Y, r'_Z, r''_X, r''_Y, phi', phi), i.e.
# the local rows (r', r'', phi', phi) without r''_Z (nothing depends on r''_Z: its row/column
# vanish).
# The pointwise helpers take and return scalars (tuples) only: a numba call with array
# arguments costs an out-of-line atomic incref/decref per array, which dominated the cost.
@_jit
def _frame_scalars(ax, ay, az):
    """(rho2, A, L, 1/L, 1/A, 1/rho2, k) of r' = (ax, ay, az): rho2 = ax^2 + ay^2, A = |r'|^2,
    L = |r'|, k = r'_Z/(rho2 |r'|) (Eq. 8 frame, tau = phi' + u k)."""
    rho2 = ax * ax + ay * ay
    A = rho2 + az * az
    L = np.sqrt(A)
    iL = 1.0 / L
    ir = 1.0 / rho2
    return rho2, A, L, iL, 1.0 / A, ir, az * ir * iL


@_jit
def _strain_point(ax, ay, az, cx, cy, p, adx, ady, adz, cdx, cdy, pd, moving, Cbc, Qd, zB):
    """Pointwise pieces of the strain-part Jacobian (tests/oracles/torsion.py
    numpy_jacobians) of the Eq. 13/25 energy with engineering strain eps = |r'| - 1,
    tau = phi' + u k, and its zeta_B damping.
    Returns 31 values: stresses incl. damping S_e, S_t; t = r'/|r'| = d eps/d r' (3);
    d tau/d(r', r''_X, r''_Y) (5); H_eps = (I - t t^T)/|r'| (6: xx xy xz yy yz zz);
    H_tau over r' r' = u H_k + du_a dk^T + dk du_a^T (9, row-major; H_k[x|y, i] =
    delta gx + a_{x|y} dgx_i, H_k[z, i] = dgz_i); H_tau over (r', r''_XY) = dk du_c^T
    + k [[0, 1], [-1, 0], [0, 0]] (6, row-major); du_a = (cy, -cx, 0), du_c = (-ay, ax)."""
    rho2, A, L, iL, iA, ir, k = _frame_scalars(ax, ay, az)
    u = ax * cy - ay * cx
    eps = L - 1.0
    tau = p + u * k
    tx, ty, tz = ax * iL, ay * iL, az * iL
    beta = 2 * ir + iA
    gx = -k * beta
    gz = iL * iA
    dk0, dk1, dk2 = gx * ax, gx * ay, gz                      # grad k
    ir2 = ir * ir
    iA2 = iA * iA
    dg0 = -dk0 * beta + k * (4 * ax * ir2 + 2 * ax * iA2)      # grad gx
    dg1 = -dk1 * beta + k * (4 * ay * ir2 + 2 * ay * iA2)
    dg2 = -dk2 * beta + k * (2 * az * iA2)
    c3 = -3 * iL * iA2                                         # grad gz = c3 r'
    dta0 = k * cy + u * dk0
    dta1 = -k * cx + u * dk1
    dta2 = u * dk2
    dtc0 = -k * ay
    dtc1 = k * ax
    Se = Cbc * tau
    St = Cbc * eps + Qd * tau
    if moving:
        ed = tx * adx + ty * ady + tz * adz
        td = pd + (dta0 * adx + dta1 * ady + dta2 * adz) + (dtc0 * cdx + dtc1 * cdy)
        Se = Se + zB * Cbc * td
        St = St + zB * (Cbc * ed + Qd * td)
    cxy = cy * dk1 - cx * dk0
    return (Se, St, tx, ty, tz, dta0, dta1, dta2, dtc0, dtc1,
            (1.0 - tx * tx) * iL, -tx * ty * iL, -tx * tz * iL,
            (1.0 - ty * ty) * iL, -ty * tz * iL, (1.0 - tz * tz) * iL,
            u * (ax * dg0 + gx) + 2 * cy * dk0, u * (ax * dg1) + cxy, u * (ax * dg2) + cy * dk2,
            u * (ay * dg0) + cxy, u * (ay * dg1 + gx) - 2 * cx * dk1, u * (ay * dg2) - cx * dk2,
            u * (c3 * ax) + cy * dk2, u * (c3 * ay) - cx * dk2, u * (c3 * az),
            -dk0 * ay, dk0 * ax + k, -dk1 * ay - k, dk1 * ax, -dk2 * ay, dk2 * ax)


@_jit
def _qv_primal(ax, ay, az, adx, ady, adz, phd, J):
    """Intermediates of the closed-form quadratic-velocity force of ``balance_rope.
    quadratic_velocity_local`` (Lagrange term of T_rot = J_m/2 (|n_dot|^2 + |b_dot|^2), Eq. 12/22):
    f_r' = J [c1 (r'_dot - c2 r') + 2 aGa m + 2 w P], f_phi = 2 J aGa, with s = r'.r'_dot,
    A = |r'|^2, c1 = -2 s/A^2, c2 = s/A, m = k (-r'_Y, r'_X, 0), w = phi_dot + m.r'_dot,
    aGa = wv gk, wv = -r'_Y r'_X_dot + r'_X r'_Y_dot, gk = grad k . r'_dot, P = (G - G^T) r'_dot
    (G = dm/dr'). Returned as one tuple for ``_qv_tangent``."""
    rho2, A, L, iL, iA, ir, k = _frame_scalars(ax, ay, az)
    beta = 2 * ir + iA
    gx = -k * beta
    gz = iL * iA
    sd = ax * adx + ay * ady + az * adz
    sxy = ax * adx + ay * ady
    mx, my = -ay * k, ax * k
    w = phd + mx * adx + my * ady
    wv = -ay * adx + ax * ady
    gk = gx * sxy + gz * adz
    aGa = wv * gk
    iA2 = iA * iA
    c1 = -2 * sd * iA2
    c2 = sd * iA
    Px = -ay * gk - gx * ax * wv - 2 * k * ady
    Py = ax * gk - gx * ay * wv + 2 * k * adx
    Pz = -gz * wv
    return (ax, ay, az, adx, ady, adz, J, k, beta, gx, gz, sd, sxy, mx, my, w, wv, gk, aGa,
            iA, iA2, ir * ir, c1, c2, Px, Py, Pz, -3 * iL * iA2)


@_jit
def _qv_tangent(i, P):
    """Exact derivatives of f_qv = (f_r'x, f_r'y, f_r'z, f_phi) w.r.t. r'_i (first 4 values)
    and w.r.t. r'_dot_i (last 4): the tangents of every intermediate of ``_qv_primal``."""
    (ax, ay, az, adx, ady, adz, J, k, beta, gx, gz, sd, sxy, mx, my, w, wv, gk, aGa,
     iA, iA2, ir2, c1, c2, Px, Py, Pz, c3) = P
    bx, by, bz = adx - c2 * ax, ady - c2 * ay, adz - c2 * az
    if i == 0:
        ai, vi = ax, adx
        dki = gx * ax
        dgi = -dki * beta + k * (4 * ax * ir2 + 2 * ax * iA2)
    elif i == 1:
        ai, vi = ay, ady
        dki = gx * ay
        dgi = -dki * beta + k * (4 * ay * ir2 + 2 * ay * iA2)
    else:
        ai, vi = az, adz
        dki = gz
        dgi = -dki * beta + k * (2 * az * iA2)
    dzi = c3 * ai
    ex = 1.0 if i == 0 else 0.0
    ey = 1.0 if i == 1 else 0.0
    ez = 1.0 if i == 2 else 0.0
    # ---- d / d r'_i
    d_sxy = vi if i < 2 else 0.0
    d_A = 2 * ai
    d_mx = -ay * dki - ey * k
    d_my = ax * dki + ex * k
    d_w = adx * d_mx + ady * d_my
    d_wv = ex * ady - ey * adx
    d_gk = sxy * dgi + gx * d_sxy + adz * dzi
    d_aGa = gk * d_wv + wv * d_gk
    d_c1 = -2 * vi * iA2 + 4 * sd * d_A * iA2 * iA
    d_c2 = vi * iA - sd * d_A * iA2
    d_Px = -ay * d_gk - wv * ax * dgi - gx * ax * d_wv - 2 * ady * dki - ex * gx * wv - ey * gk
    d_Py = ax * d_gk - wv * ay * dgi - gx * ay * d_wv + 2 * adx * dki + ex * gk - ey * gx * wv
    d_Pz = -wv * dzi - gz * d_wv
    kx = J * (d_c1 * bx - c1 * (ax * d_c2 + ex * c2)
              + 2 * (mx * d_aGa + aGa * d_mx) + 2 * (Px * d_w + w * d_Px))
    ky = J * (d_c1 * by - c1 * (ay * d_c2 + ey * c2)
              + 2 * (my * d_aGa + aGa * d_my) + 2 * (Py * d_w + w * d_Py))
    kz = J * (d_c1 * bz - c1 * (az * d_c2 + ez * c2) + 2 * (Pz * d_w + w * d_Pz))
    kp = 2 * J * d_aGa
    # ---- d / d r'_dot_i
    d_sxy = ai if i < 2 else 0.0
    d_w = ex * mx + ey * my
    d_wv = ey * ax - ex * ay
    d_aGa = gk * d_wv + wv * dki
    d_c1 = -2 * ai * iA2
    d_c2 = ai * iA
    d_Px = -ay * dki - gx * ax * d_wv - ey * 2 * k
    d_Py = ax * dki - gx * ay * d_wv + ex * 2 * k
    d_Pz = -gz * d_wv
    vx = J * (d_c1 * bx + c1 * (ex - ax * d_c2) + 2 * (mx * d_aGa) + 2 * (Px * d_w + w * d_Px))
    vy = J * (d_c1 * by + c1 * (ey - ay * d_c2) + 2 * (my * d_aGa) + 2 * (Py * d_w + w * d_Py))
    vz = J * (d_c1 * bz + c1 * (ez - az * d_c2) + 2 * (Pz * d_w + w * d_Pz))
    vp = 2 * J * d_aGa
    return kx, ky, kz, kp, vx, vy, vz, vp


@_jit
def _jac_core(a, c, p, ad, cd, pd, phd, moving, Cbc, Qd, zB, Jm, fK, fD, N, dN, ddN, wl,
              inv, out, scatter):
    """Element blocks fK K + fD D = sum_g w_g Bo^T M_g Bo of all elements, M_g = fK Ko + fD Do
    the (7, 7) local blocks over o' (tests/oracles/torsion.py numpy_jacobians:
    Kw = J^T Dc J + S_e H_eps + S_t H_tau + zeta_B (Dc J)^T (H wd), Cw = zeta_B J^T Dc J, plus the f_qv Jacobians).
    scatter False: out (ne * 256,) = the blocks (ne, 16, 16) row-major; True: out (nnz,) =
    CSR data, out[inv[256 e + 16 r + s]] += Ke[e, r, s] in bincount's order (inv unused
    when False). Bo rows (element dof 4 m + comp): r'_c = dN_m e_c,
    r''_c = ddN_m e_c, phi' = dN_m e_phi, phi = N_m e_phi. Accumulated in a comp-major local
    layout KL[4 comp + m, 4 comp' + n]; the 16-wide loops run to a trip count read from an
    argument's shape so that LLVM keeps them as loops and vectorises them (a constant 16 is
    fully unrolled into scalar code: numba disables LLVM's SLP vectoriser)."""
    ne, ng = wl.shape
    n4 = dN.shape[2]                # = 4 (runtime: see above)
    nc = 4 * n4
    M = np.empty((7, 7))
    de, dt, U, V = np.zeros(7), np.zeros(7), np.zeros(7), np.zeros(7)
    H0, H1 = np.zeros(7), np.zeros(7)
    Hs = np.empty(24)               # H_eps (3x3), H_tau r'r' (3x3), H_tau r'r''_XY (3x2)
    T = np.empty((3, 4))            # w dN, w ddN, w N  (row factors)
    Y = np.empty((7, 16))           # M Bo, columns 4 comp' + n
    KL = np.empty((16, 16))
    cJ = fK + fD * zB
    cz = fK * zB
    damp = moving and zB != 0.0
    qv = moving and Jm != 0.0
    if scatter:
        for i in range(out.size):
            out[i] = 0.0
    for e in range(ne):
        for r in range(16):
            for q in range(nc):
                KL[r, q] = 0.0
        for g in range(ng):
            ax, ay, az = a[e, g, 0], a[e, g, 1], a[e, g, 2]
            if moving:
                adx, ady, adz = ad[e, g, 0], ad[e, g, 1], ad[e, g, 2]
                cdx, cdy, pdv, phv = cd[e, g, 0], cd[e, g, 1], pd[e, g], phd[e, g]
            else:
                adx = ady = adz = cdx = cdy = pdv = phv = 0.0
            R = _strain_point(ax, ay, az, c[e, g, 0], c[e, g, 1], p[e, g],
                              adx, ady, adz, cdx, cdy, pdv, moving, Cbc, Qd, zB)
            cSe = fK * R[0]
            cSt = fK * R[1]
            de[0], de[1], de[2] = R[2], R[3], R[4]
            dt[0], dt[1], dt[2], dt[3], dt[4], dt[5] = R[5], R[6], R[7], R[8], R[9], 1.0
            Hs[0], Hs[1], Hs[2], Hs[3], Hs[4], Hs[5] = R[10], R[11], R[12], R[11], R[13], R[14]
            Hs[6], Hs[7], Hs[8] = R[12], R[14], R[15]
            for j in range(15):
                Hs[9 + j] = R[16 + j]
            for i in range(7):
                U[i] = Cbc * dt[i]
                V[i] = Cbc * de[i] + Qd * dt[i]
            # J^T Dc J = Cbc (de dt^T + dt de^T) + Qd dt dt^T = de U^T + dt V^T (K, zB D)
            if damp:
                # zeta_B (Dc J)^T (H wd) = zeta_B (U H0^T + V H1^T), H0 = H_eps r'_dot,
                # H1 = H_tau (r'_dot, r''_dot) (K only)
                for i in range(3):
                    H0[i] = Hs[3 * i] * adx + Hs[3 * i + 1] * ady + Hs[3 * i + 2] * adz
                    H1[i] = ((Hs[9 + 3 * i] * adx + Hs[10 + 3 * i] * ady + Hs[11 + 3 * i] * adz)
                             + (Hs[18 + 2 * i] * cdx + Hs[19 + 2 * i] * cdy))
                H1[3] = Hs[18] * adx + Hs[20] * ady + Hs[22] * adz
                H1[4] = Hs[19] * adx + Hs[21] * ady + Hs[23] * adz
                for i in range(7):
                    for j in range(7):
                        M[i, j] = (cJ * (de[i] * U[j] + dt[i] * V[j])
                                   + cz * (U[i] * H0[j] + V[i] * H1[j]))
            else:
                for i in range(7):
                    for j in range(7):
                        M[i, j] = cJ * (de[i] * U[j] + dt[i] * V[j])
            # + S_e H_eps + S_t H_tau (K only)
            for i in range(3):
                for j in range(3):
                    M[i, j] += cSe * Hs[3 * i + j] + cSt * Hs[9 + 3 * i + j]
                M[i, 3] += cSt * Hs[18 + 2 * i]
                M[i, 4] += cSt * Hs[19 + 2 * i]
                M[3, i] += cSt * Hs[18 + 2 * i]
                M[4, i] += cSt * Hs[19 + 2 * i]
            if qv:
                # f_qv: d/d r' into K (rows r', phi; columns r'), d/d(r'_dot, phi_dot) into D
                P = _qv_primal(ax, ay, az, adx, ady, adz, phv, Jm)
                for i in range(3):
                    kx, ky, kz, kp, vx, vy, vz, vp = _qv_tangent(i, P)
                    M[0, i] += fK * kx + fD * vx
                    M[1, i] += fK * ky + fD * vy
                    M[2, i] += fK * kz + fD * vz
                    M[6, i] += fK * kp + fD * vp
                J2 = 2 * Jm
                M[0, 6] += fD * (J2 * P[24])
                M[1, 6] += fD * (J2 * P[25])
                M[2, 6] += fD * (J2 * P[26])
            w = wl[e, g]
            for n in range(n4):
                T[0, n] = w * dN[e, g, n]
                T[1, n] = w * ddN[e, g, n]
                T[2, n] = w * N[e, g, n]
            for o in range(7):
                m0, m1, m2, m3, m4, m5, m6 = (M[o, 0], M[o, 1], M[o, 2], M[o, 3], M[o, 4],
                                              M[o, 5], M[o, 6])
                for n in range(n4):
                    d1 = dN[e, g, n]
                    d2 = ddN[e, g, n]
                    Y[o, n] = m0 * d1 + m3 * d2
                    Y[o, 4 + n] = m1 * d1 + m4 * d2
                    Y[o, 8 + n] = m2 * d1
                    Y[o, 12 + n] = m5 * d1 + m6 * N[e, g, n]
            for ci in range(4):
                # rows of comp ci: o1 (dN) and o2 (ddN for r_X, r_Y; N for phi; none for r_Z)
                o1 = ci if ci < 3 else 5
                o2 = 3 + ci if ci < 2 else 6
                a2 = 1 if ci < 3 else 2
                t10, t11, t12, t13 = T[0, 0], T[0, 1], T[0, 2], T[0, 3]
                r0 = 4 * ci
                if ci == 2:
                    for col in range(nc):
                        y1 = Y[o1, col]
                        KL[r0, col] += t10 * y1
                        KL[r0 + 1, col] += t11 * y1
                        KL[r0 + 2, col] += t12 * y1
                        KL[r0 + 3, col] += t13 * y1
                else:
                    t20, t21, t22, t23 = T[a2, 0], T[a2, 1], T[a2, 2], T[a2, 3]
                    for col in range(nc):
                        y1 = Y[o1, col]
                        y2 = Y[o2, col]
                        KL[r0, col] += t10 * y1 + t20 * y2
                        KL[r0 + 1, col] += t11 * y1 + t21 * y2
                        KL[r0 + 2, col] += t12 * y1 + t22 * y2
                        KL[r0 + 3, col] += t13 * y1 + t23 * y2
        base = 256 * e
        if scatter:
            for m in range(4):
                for ci in range(4):
                    rb = base + 16 * (4 * m + ci)
                    for n in range(4):
                        for cj in range(4):
                            out[inv[rb + 4 * n + cj]] += KL[4 * ci + m, 4 * cj + n]
        else:
            for m in range(4):
                for ci in range(4):
                    rb = base + 16 * (4 * m + ci)
                    for n in range(4):
                        for cj in range(4):
                            out[rb + 4 * n + cj] = KL[4 * ci + m, 4 * cj + n]
    return out


@_jit
def _scatter_kernel(Kflat, inv, data):
    for i in range(data.size):
        data[i] = 0.0
    for i in range(Kflat.size):
        data[inv[i]] += Kflat[i]
    return data


@_jit
def _rotary_mass_kernel(a, Jm, N, dN, wl, inv, data):
    """CSR data of M_rot = sum_g w_g B0^T M_u(r') B0 (Eq. 12/22, kinematics.frame_inertia
    order 0): M_u = J_m [[P + 2 m m^T, 2 m], [2 m^T, 2]], P = I/A - r' r'^T/A^2, A = |r'|^2,
    m = r'_Z/(rho2 |r'|) (-r'_Y, r'_X, 0); B0 rows r' (dN) and phi (N) on element dof 4 m + comp."""
    ne, ng = wl.shape
    for i in range(data.size):
        data[i] = 0.0
    Mu = np.empty((4, 4))
    s = np.empty((4, 4))
    Me = np.empty((16, 16))
    for e in range(ne):
        for i in range(16):
            for j in range(16):
                Me[i, j] = 0.0
        for g in range(ng):
            ax, ay, az = a[e, g, 0], a[e, g, 1], a[e, g, 2]
            _, A, _, _, _, _, f = _frame_scalars(ax, ay, az)
            m0, m1 = -f * ay, f * ax
            aa = (ax, ay, az)
            mm = (m0, m1, 0.0)
            for i in range(3):
                for j in range(3):
                    Mu[i, j] = Jm * ((1.0 / A if i == j else 0.0) - aa[i] * aa[j] / (A * A)
                                     + 2.0 * mm[i] * mm[j])
                Mu[i, 3] = Jm * 2.0 * mm[i]
                Mu[3, i] = Mu[i, 3]
            Mu[3, 3] = 2.0 * Jm
            w = wl[e, g]
            for k in range(4):
                for c in range(3):
                    s[k, c] = dN[e, g, k]
                s[k, 3] = N[e, g, k]
            for k in range(4):
                for c in range(4):
                    wk = w * s[k, c]
                    for l in range(4):
                        for d in range(4):
                            Me[4 * k + c, 4 * l + d] += wk * Mu[c, d] * s[l, d]
        base = e * 256
        for i in range(16):
            for j in range(16):
                data[inv[base + 16 * i + j]] += Me[i, j]
    return data


@_jit
def _rotary_inertia_kernel(a, add, phdd, Jm, N, dN, wl, fr, fpe):
    """M_rot(q) q_tt without the matrix (Eq. 12/22): per Gauss point f_u = w M_u(r') u_tt,
    u_tt = (r'_tt, phi_tt) = (add, phdd), M_u as in _rotary_mass_kernel, mapped back with the
    B0 rows (r': dN, phi: N) onto the element's Hermite functions."""
    ne, ng = wl.shape
    for e in range(ne):
        for m in range(4):
            fr[e, m, 0] = 0.0
            fr[e, m, 1] = 0.0
            fr[e, m, 2] = 0.0
            fpe[e, m] = 0.0
        for g in range(ng):
            ax, ay, az = a[e, g, 0], a[e, g, 1], a[e, g, 2]
            _, A, _, _, _, _, f = _frame_scalars(ax, ay, az)
            m0, m1 = -f * ay, f * ax
            u0, u1, u2, u3 = add[e, g, 0], add[e, g, 1], add[e, g, 2], phdd[e, g]
            # M_u u = J_m [P u_r + 2 m (m.u_r + u_phi), 2 (m.u_r + u_phi)], P = I/A - r' r'^T/A^2
            s = (ax * u0 + ay * u1 + az * u2) / (A * A)
            w2 = 2.0 * (m0 * u0 + m1 * u1 + u3)
            w = wl[e, g] * Jm
            f0 = w * (u0 / A - ax * s + m0 * w2)
            f1 = w * (u1 / A - ay * s + m1 * w2)
            f2 = w * (u2 / A - az * s)
            f3 = w * w2
            for k in range(4):
                d1 = dN[e, g, k]
                fr[e, k, 0] += d1 * f0
                fr[e, k, 1] += d1 * f1
                fr[e, k, 2] += d1 * f2
                fpe[e, k] += N[e, g, k] * f3
    return fr, fpe


@_jit
def _force_kernel(a, c, p, ad, cd, pd, phd, moving, Cbc, Qd, zB, Jm, N, dN, ddN, wl, z_tol,
                  fr, fpe):
    """fr (ne, 4, 3), fpe (ne, 4): the LHS force before gather (``torsion_coupling.local_forces``
    mapped)."""
    ne, ng = wl.shape
    for e in range(ne):
        for m in range(4):
            fr[e, m, 0] = 0.0
            fr[e, m, 1] = 0.0
            fr[e, m, 2] = 0.0
            fpe[e, m] = 0.0
        for g in range(ng):
            ax, ay, az = a[e, g, 0], a[e, g, 1], a[e, g, 2]
            cx, cy = c[e, g, 0], c[e, g, 1]
            rho2 = ax * ax + ay * ay
            A = rho2 + az * az
            if rho2 <= z_tol * A:
                raise ValueError("ANCF16LC frame singular: tangent r' (nearly) along the "
                                 "fields' Z axis (the chart's singular axis, Eq. 8)")
            L = np.sqrt(A)
            iL = 1.0 / L
            k = az / (rho2 * L)
            u = ax * cy - ay * cx
            gx = -k * (2 / rho2 + 1 / A)
            gz = iL / A
            eps = L - 1.0
            tau = p[e, g] + u * k
            dgax = cy * k + u * gx * ax
            dgay = -cx * k + u * gx * ay
            dgaz = u * gz
            dgcx, dgcy = -ay * k, ax * k
            sig_e = Cbc * tau
            sig_t = Cbc * eps + Qd * tau
            fphi = 0.0
            qx = qy = qz = 0.0
            if moving:
                adx, ady, adz = ad[e, g, 0], ad[e, g, 1], ad[e, g, 2]
                ed = (ax * adx + ay * ady + az * adz) * iL
                td = (pd[e, g] + dgax * adx + dgay * ady + dgaz * adz + dgcx * cd[e, g, 0]
                      + dgcy * cd[e, g, 1])
                sig_e = sig_e + zB * Cbc * td
                sig_t = sig_t + zB * (Cbc * ed + Qd * td)
                if Jm != 0.0:
                    # f_qv (torsion_coupling.quadratic_velocity_local), Eq. 12/22
                    phdv = phd[e, g]
                    sd = ax * adx + ay * ady + az * adz
                    mx, my = -ay * k, ax * k
                    w = phdv + mx * adx + my * ady
                    wv_ad = -ay * adx + ax * ady
                    gk_ad = gx * (sd - az * adz) + gz * adz
                    aGa = wv_ad * gk_ad
                    c1 = -2 * sd / (A * A)
                    c2 = sd / A
                    qx = Jm * (c1 * (adx - c2 * ax) + 2 * aGa * mx
                               + 2 * w * (-ay * gk_ad - gx * ax * wv_ad - 2 * k * ady))
                    qy = Jm * (c1 * (ady - c2 * ay) + 2 * aGa * my
                               + 2 * w * (ax * gk_ad - gx * ay * wv_ad + 2 * k * adx))
                    qz = Jm * (c1 * (adz - c2 * az) + 2 * w * (-gz * wv_ad))
                    fphi = 2 * Jm * aGa
            se = sig_e * iL
            fax = se * ax + sig_t * dgax + qx
            fay = se * ay + sig_t * dgay + qy
            faz = se * az + sig_t * dgaz + qz
            fcx = sig_t * dgcx
            fcy = sig_t * dgcy
            wg = wl[e, g]
            for m in range(4):
                d1 = dN[e, g, m] * wg
                d2 = ddN[e, g, m] * wg
                fr[e, m, 0] += d1 * fax + d2 * fcx
                fr[e, m, 1] += d1 * fay + d2 * fcy
                fr[e, m, 2] += d1 * faz
                fpe[e, m] += d1 * sig_t + (N[e, g, m] * wg) * fphi
    return fr, fpe


@_jit
def _gather_kernel(fr, fpe, idx, out):
    for i in range(out.size):
        out[i] = 0.0
    ne = fr.shape[0]
    for e in range(ne):
        for m in range(4):
            out[idx[e, 4 * m]] += fr[e, m, 0]
            out[idx[e, 4 * m + 1]] += fr[e, m, 1]
            out[idx[e, 4 * m + 2]] += fr[e, m, 2]
            out[idx[e, 4 * m + 3]] += fpe[e, m]
    return out


@_jit
def _row_times(x0, x1, x2, R):
    """The row vector (x0, x1, x2) times R (3, 3)."""
    return (x0 * R[0, 0] + x1 * R[1, 0] + x2 * R[2, 0],
            x0 * R[0, 1] + x1 * R[1, 1] + x2 * R[2, 1],
            x0 * R[0, 2] + x1 * R[1, 2] + x2 * R[2, 2])


@_jit
def _fields_kernel(x, v, idx, N, dN, ddN, R, rotate, a, c, p, ad, cd, pd, phd, moving):
    """TorsionOperators.fields: a = dN Xr, c = ddN Xr, p = dN Xp (+ rates, phi_dot = N Vp),
    Xr[e, m, :] = x[idx[e, 4 m + 0..2]], Xp[e, m] = x[idx[e, 4 m + 3]]; rotate: the r-parts
    in row form times R (Xr @ R, the chart rotation of TorsionOperators.nodal)."""
    ne, ng = p.shape
    for e in range(ne):
        for g in range(ng):
            a0 = a1 = a2 = c0 = c1 = c2 = sp_ = 0.0
            v0 = v1 = v2 = w0 = w1 = w2 = s1 = s0 = 0.0
            for m in range(4):
                d1 = dN[e, g, m]
                d2 = ddN[e, g, m]
                i0 = idx[e, 4 * m]
                x0, x1, x2 = x[i0], x[idx[e, 4 * m + 1]], x[idx[e, 4 * m + 2]]
                a0 += d1 * x0
                a1 += d1 * x1
                a2 += d1 * x2
                c0 += d2 * x0
                c1 += d2 * x1
                c2 += d2 * x2
                sp_ += d1 * x[idx[e, 4 * m + 3]]
                if moving:
                    y0, y1, y2 = v[i0], v[idx[e, 4 * m + 1]], v[idx[e, 4 * m + 2]]
                    v0 += d1 * y0
                    v1 += d1 * y1
                    v2 += d1 * y2
                    w0 += d2 * y0
                    w1 += d2 * y1
                    w2 += d2 * y2
                    y3 = v[idx[e, 4 * m + 3]]
                    s1 += d1 * y3
                    s0 += N[e, g, m] * y3
            if rotate:
                a0, a1, a2 = _row_times(a0, a1, a2, R)
                c0, c1, c2 = _row_times(c0, c1, c2, R)
                v0, v1, v2 = _row_times(v0, v1, v2, R)
                w0, w1, w2 = _row_times(w0, w1, w2, R)
            a[e, g, 0], a[e, g, 1], a[e, g, 2] = a0, a1, a2
            c[e, g, 0], c[e, g, 1], c[e, g, 2] = c0, c1, c2
            p[e, g] = sp_
            if moving:
                ad[e, g, 0], ad[e, g, 1], ad[e, g, 2] = v0, v1, v2
                cd[e, g, 0], cd[e, g, 1], cd[e, g, 2] = w0, w1, w2
                pd[e, g] = s1
                phd[e, g] = s0


# ---------------------------------------------------------------------------- public wrappers
_NO_INV = np.zeros(0, dtype=np.int64)
_EYE3 = np.eye(3)


def _f3(x):
    return np.ascontiguousarray(x, dtype=np.float64)


def _prep(z, moving, N, dN, ddN, wl):
    """Contiguous float64 fields and operators, shapes checked (the kernels do no bounds
    checks); dummies (never read) for the rates when not moving, so one compiled
    specialisation serves both cases."""
    a, c, p = _f3(z[0]), _f3(z[1]), _f3(z[2])
    if moving:
        ad, cd, pd, phd = _f3(z[3]), _f3(z[4]), _f3(z[5]), _f3(z[6])
    else:
        ad, cd, pd, phd = a, c, p, p
    N, dN, ddN, wl = _f3(N), _f3(dN), _f3(ddN), _f3(wl)
    ne, ng = wl.shape
    for x, shape in ((a, (ne, ng, 3)), (c, (ne, ng, 3)), (p, (ne, ng)), (ad, (ne, ng, 3)),
                     (cd, (ne, ng, 3)), (pd, (ne, ng)), (phd, (ne, ng)), (N, (ne, ng, 4)),
                     (dN, (ne, ng, 4)), (ddN, (ne, ng, 4))):
        if x.shape != shape:
            raise ValueError(f"torsion_kernel: array of shape {x.shape}, expected {shape}")
    return (a, c, p, ad, cd, pd, phd), (N, dN, ddN, wl)


def jacobian_blocks(z, moving, Cbc, Q_d, zeta_B, J_m, fK, fD, N, dN, ddN, wl, out=None):
    """Element blocks fK K + fD D (ne, 16, 16), K = d lhs/dq, D = d lhs/dq_t (LHS sign), equal
    to the NumPy oracle's (tests/oracles/torsion.py ``numpy_jacobians``) before the rotation back to
    global components (fK = 1, fD = 0: K alone).

    Implements the Hessian of the Eq. 13/25 coupling + torsion energy c Q_bc eps tau
    + 1/2 Q_d tau^2 (engineering eps = |r'| - 1), of its zeta_B damping (Eq. 13/23), and the
    q / q_dot Jacobians of the rotary-inertia quadratic-velocity force of Eq. 12/22.
    z, moving: ``fields(x, v, ...)``; Cbc = coupling_factor * Q_bc; operators
    N, dN, ddN (ne, ng, 4), wl (ne, ng) of a TorsionOperators. out: optional
    (ne, 16, 16) float64 C-contiguous array to fill."""
    zz, ops = _prep(z, moving, N, dN, ddN, wl)
    ne = ops[3].shape[0]
    if out is None:
        out = np.empty((ne, 16, 16))
    elif out.shape != (ne, 16, 16) or out.dtype != np.float64 or not out.flags.c_contiguous:
        raise ValueError("torsion_kernel: out must be a C-contiguous float64 (ne, 16, 16) array")
    _jac_core(*zz, bool(moving), float(Cbc), float(Q_d), float(zeta_B), float(J_m), float(fK),
              float(fD), *ops, _NO_INV, out.reshape(-1), False)
    return out


def jacobian_csr_data(z, moving, Cbc, Q_d, zeta_B, J_m, fK, fD, N, dN, ddN, wl, inv, nnz,
                      out=None):
    """CSR data (nnz,) of the assembled fK K + fD D on a TorsionOperators' pattern (inv,
    nnz; the matrix has its indices, indptr): ``jacobian_blocks`` fused with the scatter, equal to
    ``np.bincount(inv, weights=jacobian_blocks(...).ravel(), minlength=nnz)`` (same summation
    order). Only for a frame-free (unrotated) output: a rotation of the element blocks must be
    applied before the scatter (then use jacobian_blocks + scatter_csr). Equations: as
    ``jacobian_blocks`` (Eq. 13/25 energy Hessian, Eq. 12/22 rotary inertia)."""
    zz, ops = _prep(z, moving, N, dN, ddN, wl)
    inv = np.ascontiguousarray(inv, dtype=np.int64).ravel()
    if inv.size != 256 * ops[3].shape[0]:
        raise ValueError(f"torsion_kernel: inv has {inv.size} entries, expected 256 ne")
    if out is None:
        out = np.empty(int(nnz))
    elif out.shape != (int(nnz),) or out.dtype != np.float64:
        raise ValueError("torsion_kernel: out must be a float64 (nnz,) array")
    return _jac_core(*zz, bool(moving), float(Cbc), float(Q_d), float(zeta_B), float(J_m),
                     float(fK), float(fD), *ops, inv, out, True)


def rotary_mass_csr_data(a, J_m, N, dN, wl, inv, nnz, out=None):
    """(nnz,) CSR data of the rotary mass M_rot (Eq. 12/22) on a TorsionOperators' pattern
    (= np.bincount(inv, weights=TorsionCoupling.rotary_mass_blocks(q).ravel(), minlength=nnz)
    without a chart rotation); a = r' at the Gauss points (ne, ng, 3), e.g.
    ``fields(...)[0][0]``."""
    a, N, dN, wl = _f3(a), _f3(N), _f3(dN), _f3(wl)
    ne, ng = wl.shape
    if a.shape != (ne, ng, 3) or N.shape != (ne, ng, 4) or dN.shape != N.shape:
        raise ValueError("torsion_kernel: rotary mass needs a (ne, ng, 3), N, dN (ne, ng, 4)")
    inv = np.ascontiguousarray(inv, dtype=np.int64).ravel()
    if inv.size != 256 * ne:
        raise ValueError(f"torsion_kernel: inv has {inv.size} entries, expected 256 ne")
    if out is None:
        out = np.empty(int(nnz))
    return _rotary_mass_kernel(a, float(J_m), N, dN, wl, inv, out)


def rotary_inertia_elements(a, add, phdd, J_m, N, dN, wl):
    """(fr (ne, 4, 3), fpe (ne, 4)): the rotary inertia force M_rot(q) q_tt (Eq. 12/22) per
    element and Hermite function, without assembling M_rot (= rotary_mass_csr_data's matrix
    times q_tt after ``gather``); a = r', add = r'_tt (ne, ng, 3), phdd = phi_tt (ne, ng) at the
    Gauss points, e.g. ``fields(x, q_tt)``'s z[0], z[3], z[6]. Used by the split mass's
    remainder at every Newton iteration (TorsionCoupling, mass_update "iteration")."""
    a, add, phdd = _f3(a), _f3(add), _f3(phdd)
    N, dN, wl = _f3(N), _f3(dN), _f3(wl)
    ne, ng = wl.shape
    if (a.shape != (ne, ng, 3) or add.shape != a.shape or phdd.shape != (ne, ng)
            or N.shape != (ne, ng, 4) or dN.shape != N.shape):
        raise ValueError("torsion_kernel: rotary inertia needs a, add (ne, ng, 3), phdd (ne, ng), "
                         "N, dN (ne, ng, 4)")
    fr, fpe = np.empty((ne, 4, 3)), np.empty((ne, 4))
    return _rotary_inertia_kernel(a, add, phdd, float(J_m), N, dN, wl, fr, fpe)


def scatter_csr(Ke, inv, nnz, out=None):
    """np.bincount(inv, weights=Ke.ravel(), minlength=nnz) (TorsionOperators.assemble),
    compiled; the same summation order, bitwise equal."""
    Kflat = _f3(Ke).ravel()
    inv = np.ascontiguousarray(inv, dtype=np.int64).ravel()
    if inv.size != Kflat.size:
        raise ValueError("torsion_kernel: inv and Ke differ in size")
    if out is None:
        out = np.empty(int(nnz))
    return _scatter_kernel(Kflat, inv, out)


def force_elements(z, moving, Cbc, Q_d, zeta_B, J_m, N, dN, ddN, wl, z_tol=Z_TOL):
    """(fr (ne, 4, 3), fpe (ne, 4)): the LHS force before ``gather`` -- element
    r-forces and phi-forces per Hermite function (LHS sign: dU/dq + dD/dq_t + f_qv).

    Pointwise ``torsion_coupling.local_forces``: conjugate forces of the Eq. 13/25 coupling + torsion
    energy with engineering strain and its zeta_B damping, plus (moving, J_m != 0) the
    rotary-inertia quadratic-velocity force of Eq. 12/22; integrated with wl and the Hermite
    values. Raises ValueError when r' is (nearly) along Z (rho2 <= z_tol |r'|^2), as lhs."""
    zz, ops = _prep(z, moving, N, dN, ddN, wl)
    ne = ops[3].shape[0]
    fr, fpe = np.empty((ne, 4, 3)), np.empty((ne, 4))
    return _force_kernel(*zz, bool(moving), float(Cbc), float(Q_d), float(zeta_B), float(J_m),
                         *ops, float(z_tol), fr, fpe)


def gather(fr, fpe, idx, n):
    """Object-local (n,) vector from fr (ne, 4, 3), fpe (ne, 4) (TorsionOperators.gather
    without a chart rotation; idx = ops.idx, n = ops.n)."""
    fr, fpe = _f3(fr), _f3(fpe)
    idx = np.ascontiguousarray(idx, dtype=np.int64)
    ne = fr.shape[0]
    if fr.shape != (ne, 4, 3) or fpe.shape != (ne, 4) or idx.shape != (ne, 16):
        raise ValueError("torsion_kernel: gather needs fr (ne, 4, 3), fpe (ne, 4), idx (ne, 16)")
    return _gather_kernel(fr, fpe, idx, np.empty(int(n)))


def force_vector(z, moving, Cbc, Q_d, zeta_B, J_m, N, dN, ddN, wl, idx, n, z_tol=Z_TOL):
    """Object-local LHS force (n,) (TorsionCoupling.lhs without a chart rotation):
    ``force_elements`` + ``gather`` (Eq. 13/25 energy gradient + damping, Eq. 12/22 f_qv)."""
    fr, fpe = force_elements(z, moving, Cbc, Q_d, zeta_B, J_m, N, dN, ddN, wl, z_tol)
    return gather(fr, fpe, idx, n)


def fields(x, v, idx, N, dN, ddN, R=None):
    """(z, moving) = ``TorsionOperators.fields(x, v)`` compiled: x object-local absolute
    coordinates (q + ref), v rates (lists or arrays); idx = ops.idx; R: optional (3, 3) chart
    rotation applied to the r-parts in row form (Xr @ R, ops.R), None = identity.
    moving = any(v != 0); the rates are None when not moving."""
    x, v = _f3(x).ravel(), _f3(v).ravel()
    N, dN, ddN = _f3(N), _f3(dN), _f3(ddN)
    idx = np.ascontiguousarray(idx, dtype=np.int64)
    ne, ng = dN.shape[:2]
    if (N.shape != (ne, ng, 4) or ddN.shape != N.shape or dN.shape != N.shape
            or idx.shape != (ne, 16) or v.shape != x.shape or (idx.size and idx.max() >= x.size)):
        raise ValueError("torsion_kernel: fields needs idx (ne, 16) into x, v and N, dN, ddN "
                         "(ne, ng, 4)")
    moving = bool(np.any(v))
    a, c = np.empty((ne, ng, 3)), np.empty((ne, ng, 3))
    p = np.empty((ne, ng))
    if moving:
        ad, cd = np.empty((ne, ng, 3)), np.empty((ne, ng, 3))
        pd, phd = np.empty((ne, ng)), np.empty((ne, ng))
    else:
        ad, cd, pd, phd = a, c, p, p
    rotate = R is not None
    Rm = _f3(R) if rotate else _EYE3
    if Rm.shape != (3, 3):
        raise ValueError("torsion_kernel: R must be (3, 3)")
    _fields_kernel(x, v, idx, N, dN, ddN, Rm, rotate, a, c, p, ad, cd, pd, phd, moving)
    if not moving:
        return (a, c, p, None, None, None, None), False
    return (a, c, p, ad, cd, pd, phd), True


# ---------------------------------------------------------------------------- on the operators
def coupling_force(ops, x, v):
    """Object-local LHS force (ops.n,) of the torsion object: dU/dq + dD/dq_t + f_qv of the
    Eq. 13/25 coupling + torsion energy (engineering eps), its zeta_B damping and the Eq. 12/22
    rotary-inertia quadratic-velocity force, on a ``TorsionOperators`` ops (material, chart
    psi included: forces rotated back to global components). x: object-local ABSOLUTE
    coordinates (Exudyn's displacements + the reference), v: rates. Raises ValueError for a
    singular frame (r' along the chart's Z axis)."""
    z, moving = fields(x, v, ops.idx, ops.N, ops.dN, ops.ddN, R=ops.R)
    fr, fpe = force_elements(z, moving, ops.Cbc, ops.Q_d, ops.zeta_B, ops.J_m, ops.N, ops.dN,
                             ops.ddN, ops.wl)
    if ops.psi:
        return ops.gather(fr, fpe)
    return gather(fr, fpe, ops.idx, ops.n)


def coupling_jacobian(ops, x, v, fK, fD, csr_data=False):
    """fK K + fD D, K = d lhs/dq, D = d lhs/dq_t of ``coupling_force`` (Hessian of the
    Eq. 13/25 energy, Jacobians of its damping and of the Eq. 12/22 f_qv) on a
    ``TorsionOperators`` ops at absolute x, rates v: element blocks (ne, 16, 16) in global
    components, or with csr_data=True the CSR data (ops.nnz,) on ops' pattern."""
    z, moving = fields(x, v, ops.idx, ops.N, ops.dN, ops.ddN, R=ops.R)
    args = (z, moving, ops.Cbc, ops.Q_d, ops.zeta_B, ops.J_m, fK, fD, ops.N, ops.dN, ops.ddN,
            ops.wl)
    if ops.psi:
        Ke = ops.global_blocks(jacobian_blocks(*args))
        return scatter_csr(Ke, ops.inv, ops.nnz) if csr_data else Ke
    if csr_data:
        return jacobian_csr_data(*args, ops.inv, ops.nnz)
    return jacobian_blocks(*args)


def rotary_mass(ops, x):
    """CSR data (ops.nnz,) of the rotary mass M_rot(q) = int B0^T M_u(r') B0 dx (Eq. 12/22) at
    absolute x. The kernel scatters its blocks directly, so only in the paper's chart
    (ops.psi = 0): ValueError otherwise (the NumPy assembly rotates the blocks)."""
    if ops.psi:
        raise ValueError("torsion_kernel.rotary_mass: only for chart psi = 0")
    x = np.asarray(x, float)
    z, _ = fields(x, np.zeros_like(x), ops.idx, ops.N, ops.dN, ops.ddN)
    return rotary_mass_csr_data(z[0], ops.J_m, ops.N, ops.dN, ops.wl, ops.inv, ops.nnz)


def rotary_inertia(ops, x, q_tt):
    """M_rot(q) q_tt (ops.n,) (Eq. 12/22) at absolute x without assembling M_rot, in any
    chart (the element forces rotated back)."""
    if not np.any(q_tt):
        return np.zeros(ops.n)
    z, _ = fields(x, q_tt, ops.idx, ops.N, ops.dN, ops.ddN, R=ops.R)
    fr, fpe = rotary_inertia_elements(z[0], z[3], z[6], ops.J_m, ops.N, ops.dN, ops.wl)
    if ops.psi:
        return ops.gather(fr, fpe)
    return gather(fr, fpe, ops.idx, ops.n)
