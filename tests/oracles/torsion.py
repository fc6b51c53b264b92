"""Independent evaluators of the torsion object's force and Jacobian: TEST ORACLES.

The torsion object (plugin/balance_rope.py) runs one path: the closed forms of
``torsion_coupling.local_forces`` and their exact Jacobians, compiled (plugin/torsion_kernel.py,
numba). The functions here compute the same quantities in other ways, so the tests can check
that path against them; no simulation calls them.

  * ``numpy_force``, ``numpy_jacobians``: the same closed forms evaluated with NumPy arrays
    over all elements and Gauss points (``local_forces`` pointwise, the Hessian of the energy
    written out with array algebra, the f_qv Jacobians by complex steps of
    ``quadratic_velocity_local``): the kernels' truth to round-off;
  * ``force``: the LHS force through the shared kernel of kinematics.py
    (kinematics.local_strains for (eps, tau) and their gradients, kinematics.frame_inertia for
    the rotary mass), mapped with the dense strain / frame operators;
  * ``jacobians_hessian``: (K, D) from the kernel's analytic second derivatives
    (local_strains order 2, frame_inertia order 2);
  * ``jacobians_complex_step``: (K, D) by complex steps (h = 1e-30: no truncation or
    cancellation error, exact to round-off) of the pointwise ``local_forces`` w.r.t. its
    7 + 8 local variables, mapped with the constant Hermite operators.

Physics (MODEL.md s.4): coupling + torsion energy c Q_bc eps tau + 1/2 Q_d tau^2 per length
(Eq. 13/25, engineering eps = |r'| - 1, c = coupling_factor), its Kelvin-Voigt damping
zeta_B (c Q_bc eps_dot tau_dot + 1/2 Q_d tau_dot^2) (Eq. 13), and the Lagrange
quadratic-velocity force f_qv = dM/dt q_dot - d/dq (1/2 q_dot^T M q_dot) of the rotary
inertia T_rot = 1/2 J_m (|n_dot|^2 + |b_dot|^2) (Eq. 12/22). Sign: LHS (dU/dq + dD/dq_t
+ f_qv). Every function takes a ``TorsionOperators`` ops (material and chart included) and
object-local ABSOLUTE coordinates x (displacements + reference) and rates v; vectors are
object-local (ops.n,), element blocks (ne, 16, 16) in global components (assemble them with
``ops.assemble`` / ``ops.csr``).
"""
from __future__ import annotations

import numpy as np

from exuhoist.model import kinematics as kin
from exuhoist.plugin.torsion_coupling import local_forces, quadratic_velocity_local

__all__ = ["numpy_force", "numpy_jacobians", "force", "jacobians_hessian",
           "jacobians_complex_step"]


def _operators(ops):
    """Dense operators of the oracles: B (ne, ng, 7, 16) on w = (r', r'', phi'), B0
    (ne, ng, 4, 16) on u = (r', phi), Bo (ne, ng, 8, 16) on (r', r'', phi', phi), each also
    times the integration weights."""
    B = kin.strain_operator(ops.dN, ops.ddN)
    B0 = kin.frame_operator(ops.N, ops.dN)
    Bo = np.concatenate([B, B0[:, :, 3:4]], axis=2)
    w = ops.wl[..., None, None]
    return B, B0, Bo, B * w, B0 * w, Bo * w


def _elem(ops, x):
    """Element coordinates (ne, 16) in the chart (r, r' rotated into it)."""
    return kin.to_chart(np.asarray(x, float)[ops.idx], ops.psi)


def _vec(ops, fe):
    """Object-local vector from chart element vectors (ne, 16)."""
    fe = kin.from_chart_vector(fe, ops.psi)
    return np.bincount(ops.idx.ravel(), weights=fe.ravel(), minlength=ops.n)


def _map_mat(BwL, Kw, BR):
    """sum_g BwL^T Kw BR per element: (ne, ng, k, 16), (ne, ng, k, l), (ne, ng, l, 16)."""
    X = np.matmul(np.swapaxes(BwL, -1, -2), Kw)           # (ne, ng, 16, l)
    ne, ng, _, k = X.shape
    X = X.transpose(0, 2, 1, 3).reshape(ne, 16, ng * k)
    Y = BR.reshape(ne, ng * BR.shape[2], 16)
    return X @ Y


def _strain_part(ops, D, qe, qde, order):
    """Elastic + damping generalized force (element, LHS sign) and, order 2, its (K, D)
    element blocks, through kinematics.local_strains (engineering strain)."""
    B, _, _, Bw, _, _ = D
    w = np.einsum("egij,ej->egi", B, qe)
    wd = np.einsum("egij,ej->egi", B, qde)
    out = kin.local_strains(w, "engineering", order)
    s, ds = out[0], out[1]
    e, t = s[..., 0], s[..., 1]
    J = ds[..., :2, :]                                    # d(eps, tau)/dw (ne, ng, 2, 7)
    c = ops.Cbc
    Dc = np.array([[0.0, c], [c, ops.Q_d]])
    sig = np.stack([c * t, c * e + ops.Q_d * t], -1)     # dW/d(eps, tau)
    sd = np.einsum("...si,...i->...s", J, wd)             # (eps_dot, tau_dot)
    sigd = ops.zeta_B * sd @ Dc                           # dD/d(eps_dot, tau_dot)
    fw = np.einsum("...si,...s->...i", J, sig + sigd)
    fe = np.einsum("egki,egk->ei", Bw, fw)
    if order == 1:
        return fe, None, None
    H = out[2][..., :2, :, :]
    DJ = np.einsum("st,...ti->...si", Dc, J)
    Kw = (np.einsum("...si,...sj->...ij", J, DJ)          # Q-form of the strain gradients
          + np.einsum("...s,...sij->...ij", sig + sigd, H))
    if ops.zeta_B != 0.0:
        Hw = np.einsum("...sij,...j->...si", H, wd)      # d sdot / dw
        Kw = Kw + ops.zeta_B * np.einsum("...si,...sj->...ij", DJ, Hw)
    Cw = ops.zeta_B * np.einsum("...si,...sj->...ij", J, DJ)
    return fe, _map_mat(Bw, Kw, B), _map_mat(Bw, Cw, B)


def _inertia_part(ops, D, qe, qde, order):
    """Quadratic-velocity force f_qv (element, LHS sign) of T_rot and, order 2, its (K, D)
    element blocks, through kinematics.frame_inertia."""
    _, B0, _, _, B0w, _ = D
    if ops.J_m == 0.0 or not np.any(qde):     # f_qv and its Jacobians vanish at rest
        return 0.0, None, None
    u = np.einsum("egij,ej->egi", B0, qe)
    ud = np.einsum("egij,ej->egi", B0, qde)
    a, ad = u[..., :3], ud[..., :3]
    if order == 2:
        Mu, dM, ddM = kin.frame_inertia(a, ops.J_m, 2)
    else:
        Mu, dM = kin.frame_inertia(a, ops.J_m, 1)
    Mdot = np.einsum("...kij,...k->...ij", dM, ad)
    X = np.einsum("...mij,...j->...mi", dM, ud)           # X[m, i] = (dM_m ud)_i
    f = np.einsum("...ij,...j->...i", Mdot, ud)
    f[..., :3] -= 0.5 * np.einsum("...mi,...i->...m", X, ud)
    fe = np.einsum("egki,egk->ei", B0w, f)
    if order == 1:
        return fe, None, None
    Jd = Mdot.copy()
    Jd[..., :, :3] += np.swapaxes(X, -1, -2)
    Jd[..., :3, :] -= X
    Ja = np.einsum("...nkij,...k,...j->...in", ddM, ad, ud)
    Ja[..., :3, :] -= 0.5 * np.einsum("...nilj,...l,...j->...in", ddM, ud, ud)
    return fe, _map_mat(B0w, Ja, B0[..., :3, :]), _map_mat(B0w, Jd, B0)


def force(ops, x, v):
    """LHS force (ops.n,) through the kinematics.py kernel (module docstring)."""
    D = _operators(ops)
    qe, qde = _elem(ops, x), _elem(ops, v)
    fe, _, _ = _strain_part(ops, D, qe, qde, 1)
    fq, _, _ = _inertia_part(ops, D, qe, qde, 1)
    return _vec(ops, fe + fq)


def jacobians_hessian(ops, x, v):
    """(K, D) element blocks of d lhs/dx, d lhs/dv from the kernel's analytic Hessians
    (kinematics.local_strains order 2, frame_inertia order 2)."""
    D = _operators(ops)
    qe, qde = _elem(ops, x), _elem(ops, v)
    _, K, C = _strain_part(ops, D, qe, qde, 2)
    _, Ka, Ca = _inertia_part(ops, D, qe, qde, 2)
    if Ka is not None:
        K, C = K + Ka, C + Ca
    return ops.global_blocks(K), ops.global_blocks(C)


def jacobians_complex_step(ops, x, v):
    """(K, D) element blocks of d lhs/dx, d lhs/dv: complex-step derivatives of the pointwise
    ``local_forces`` w.r.t. its 7 + 8 local variables (h = 1e-30), mapped with the constant
    operators: K = sum_g w_g Bo^T (dO/dz) Bo[:7], D = sum_g w_g Bo^T (dO/dzdot) Bo,
    Bo = rows (r', r'', phi', phi)."""
    _, _, Bo, _, _, Bow = _operators(ops)
    z, _ = ops.fields(np.asarray(x, float), np.asarray(v, float))
    if z[3] is None:
        zero3 = np.zeros_like(z[0])
        z = z[:3] + (zero3, zero3, np.zeros_like(z[2]), np.zeros_like(z[2]))
    flat = np.concatenate([z[0], z[1], z[2][..., None], z[3], z[4], z[5][..., None],
                           z[6][..., None]], -1)             # (ne, ng, 15)
    act = np.array([0, 1, 2, 3, 4, 6, 7, 8, 9, 10, 11, 13, 14])   # r''_Z, r''_Z_dot: no effect
    npert = act.size
    h = 1e-30
    Z = np.empty((15, npert) + flat.shape[:2], complex)
    Z[:] = np.moveaxis(flat, -1, 0)[:, None]
    Z[act, np.arange(npert)] += 1j * h
    fa, fc, fp, fphi = local_forces(Z[0:3], Z[3:6], Z[6], Z[7:10], Z[10:13], Z[13], Z[14],
                                    ops.Cbc, ops.Q_d, ops.zeta_B, ops.J_m, moving=True)
    zero = np.zeros(Z.shape[1:])
    fphi = zero if np.isscalar(fphi) else fphi
    O = np.stack(list(fa) + list(fc) + [zero, fp, fphi], -1).imag / h   # (npert, ne, ng, 8)
    dO = np.zeros(flat.shape[:2] + (8, 15))
    dO[..., act] = np.moveaxis(O, 0, -1)                       # (ne, ng, 8 out, 15 in)
    Kw = dO[..., 0:7]                                           # inputs r', r'', phi'
    Dw = dO[..., 7:15]                                          # r'_dot, r''_dot, phi'_dot, phi_dot
    return (ops.global_blocks(_map_mat(Bow, Kw, Bo[:, :, :7])),
            ops.global_blocks(_map_mat(Bow, Dw, Bo)))


# ---------------------------------------------------------------------------- NumPy closed forms
def numpy_force(ops, x, v):
    """LHS force (ops.n,) dU/dq + dD/dq_t + f_qv of the Eq. 13/25 coupling + torsion energy
    (engineering eps), its zeta_B damping and the Eq. 12/22 rotary f_qv: ``local_forces`` at
    the Gauss points, integrated with the weighted Hermite tables. ValueError for a singular
    frame (r' along the chart's axis), as the kernel."""
    z, moving = ops.fields(np.asarray(x, float), np.asarray(v, float))
    a = z[0]
    rho2 = a[..., 0] ** 2 + a[..., 1] ** 2
    if np.any(rho2 <= kin.Z_TOL * (rho2 + a[..., 2] ** 2)):
        raise ValueError("ANCF16LC frame singular: tangent r' (nearly) along the chart's axis")
    zc = [np.moveaxis(w, -1, 0) if (w is not None and w.ndim == 3) else w for w in z]
    fa, fc, fp, fphi = local_forces(*zc, ops.Cbc, ops.Q_d, ops.zeta_B, ops.J_m, moving=moving)
    NwT, dNwT, ddNwT = (np.swapaxes(F * ops.wl[..., None], 1, 2) for F in (ops.N, ops.dN, ops.ddN))
    fr = dNwT @ np.stack(fa, -1)
    fr[..., :2] += ddNwT @ np.stack(fc, -1)
    fpe = (dNwT @ fp[..., None])[..., 0]
    if moving and ops.J_m != 0.0:
        fpe += (NwT @ fphi[..., None])[..., 0]
    return ops.gather(fr, fpe)


def _strain_hessian(ops, z, moving):
    """Local blocks (Kw, Cw) (ne, ng, 7, 7) over w = (r', r'', phi') of the strain part:
    Kw = J^T Dc J + S_e H_eps + S_t H_tau + zeta_B (Dc J)^T (H wd), Cw = zeta_B J^T Dc J
    (J = d(eps, tau)/dw, S = stresses incl. damping, H_eps = (I - t t^T)/|r'|,
    H_tau = H_g, g = u k: u H_k + du dk^T + dk du^T + k H_u, H_k analytic)."""
    a, c, p = z[0], z[1], z[2]
    E, G = p.shape
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    cx, cy = c[..., 0], c[..., 1]
    rho2 = ax * ax + ay * ay
    A = rho2 + az * az
    L = np.sqrt(A)
    k = az / (rho2 * L)
    u = ax * cy - ay * cx
    eps, tau = L - 1.0, p + u * k
    t = a / L[..., None]
    beta = 2 / rho2 + 1 / A
    gx = -k * beta
    gz = 1.0 / (L * A)
    zero = np.zeros_like(k)
    dk = np.stack([gx * ax, gx * ay, gz], -1)                       # grad k
    # Hessian of k: H[x|y, i] = delta gx + a_{x|y} dgx_i, H[z, i] = -3 a_i / (L A^2)
    rv = np.stack([ax, ay, zero], -1)
    dgx = -dk * beta[..., None] + k[..., None] * (4 * rv / (rho2 * rho2)[..., None]
                                                 + 2 * a / (A * A)[..., None])
    Hk = np.empty((E, G, 3, 3))
    Hk[..., 0, :] = ax[..., None] * dgx
    Hk[..., 1, :] = ay[..., None] * dgx
    Hk[..., 0, 0] += gx
    Hk[..., 1, 1] += gx
    Hk[..., 2, :] = -3 * a / (L * A * A)[..., None]
    du_a = np.stack([cy, -cx, zero], -1)
    du_c = np.stack([-ay, ax], -1)
    dt_a = k[..., None] * du_a + u[..., None] * dk                   # d tau / d r'
    dt_c = k[..., None] * du_c                                       # d tau / d r''_(X,Y)
    dt = np.zeros((E, G, 7))
    dt[..., :3], dt[..., 3:5], dt[..., 6] = dt_a, dt_c, 1.0
    de = np.zeros((E, G, 7))
    de[..., :3] = t
    Cbc, Qd, zB = ops.Cbc, ops.Q_d, ops.zeta_B
    Se, St = Cbc * tau, Cbc * eps + Qd * tau
    if moving:
        ad, cd, pd = z[3], z[4], z[5]
        ed = (t * ad).sum(-1)
        td = pd + (dt_a * ad).sum(-1) + (dt_c * cd[..., :2]).sum(-1)
        Se = Se + zB * Cbc * td
        St = St + zB * (Cbc * ed + Qd * td)
    outer = lambda x, y: x[..., :, None] * y[..., None, :]
    X = outer(de, dt)
    JDJ = Cbc * (X + np.swapaxes(X, -1, -2)) + Qd * outer(dt, dt)
    Heps = (np.eye(3) - outer(t, t)) / L[..., None, None]
    Y = outer(du_a, dk)
    Htau_aa = u[..., None, None] * Hk + Y + np.swapaxes(Y, -1, -2)
    Htau_ac = outer(dk, du_c)
    Htau_ac[..., 0, 1] += k
    Htau_ac[..., 1, 0] -= k
    Kw = JDJ.copy()
    Kw[..., :3, :3] += Se[..., None, None] * Heps + St[..., None, None] * Htau_aa
    Kw[..., :3, 3:5] += St[..., None, None] * Htau_ac
    Kw[..., 3:5, :3] += St[..., None, None] * np.swapaxes(Htau_ac, -1, -2)
    if moving and zB != 0.0:
        # zeta_B (Dc J)^T (H wd): rows Dc J = (Cbc dtau, Cbc deps + Qd dtau)
        Hw0 = np.zeros((E, G, 7))
        Hw1 = np.zeros((E, G, 7))
        Hw0[..., :3] = (Heps @ ad[..., None])[..., 0]
        Hw1[..., :3] = (Htau_aa @ ad[..., None])[..., 0] + (Htau_ac @ cd[..., :2, None])[..., 0]
        Hw1[..., 3:5] = (np.swapaxes(Htau_ac, -1, -2) @ ad[..., None])[..., 0]
        Kw += zB * (outer(Cbc * dt, Hw0) + outer(Cbc * de + Qd * dt, Hw1))
    return Kw, zB * JDJ


def _qv_jacobians(ops, z):
    """(Ka (ne, ng, 4, 3), Dv (ne, ng, 4, 4)): the q and q_dot Jacobians of the Eq. 12/22
    f_qv over u = (r', phi), by complex steps (h = 1e-30) of ``quadratic_velocity_local``:
    r' perturbed with real rates (3), the rates perturbed with real r' (4)."""
    a, ad, phd = z[0], z[3], z[6]
    E, G = phd.shape
    h = 1e-30
    ac = np.empty((3, 3, E, G), complex)
    ac[:] = np.moveaxis(a, -1, 0)[:, None]
    ac[np.arange(3), np.arange(3)] += 1j * h
    adT = np.moveaxis(ad, -1, 0)
    fa, fphi = quadratic_velocity_local(list(ac), list(adT), phd, ops.J_m)
    Oa = np.stack(list(fa) + [fphi], -1).imag / h               # (3 in, E, G, 4 out)
    vc = np.empty((4, 4, E, G), complex)
    vc[:3] = adT[:, None]
    vc[3] = phd
    vc[np.arange(4), np.arange(4)] += 1j * h
    fa, fphi = quadratic_velocity_local(list(np.moveaxis(a, -1, 0)), list(vc[:3]), vc[3], ops.J_m)
    Ov = np.stack(list(fa) + [fphi], -1).imag / h               # (4 in, E, G, 4 out)
    return np.moveaxis(Oa, 0, -1), np.moveaxis(Ov, 0, -1)


def numpy_jacobians(ops, x, v, factors=None):
    """Element blocks (K, D) (ne, 16, 16) of d lhs/dx, d lhs/dv in global components, NumPy,
    closed form over the local rows o = (r', r'', phi', phi) (``_strain_hessian``: the Hessian
    of the Eq. 13/25 energy and the Jacobians of its damping; ``_qv_jacobians``: the small
    Eq. 12/22 f_qv), mapped with sum_g w_g Bo^T Ko Bo; with factors = (fK, fD) the single
    combined block fK K + fD D."""
    z, moving = ops.fields(np.asarray(x, float), np.asarray(v, float))
    E, G = z[2].shape
    Kw, Cw = _strain_hessian(ops, z, moving)
    Ko = np.zeros((E, G, 8, 8))
    Do = np.zeros((E, G, 8, 8))
    Ko[..., :7, :7] = Kw
    Do[..., :7, :7] = Cw
    if moving and ops.J_m != 0.0:
        Ka, Dv = _qv_jacobians(ops, z)
        # u = (r', phi) sits at o-indices (0, 1, 2, 7)
        Ko[..., 0:3, 0:3] += Ka[..., 0:3, :]
        Ko[..., 7, 0:3] += Ka[..., 3, :]
        Do[..., 0:3, 0:3] += Dv[..., 0:3, 0:3]
        Do[..., 0:3, 7] += Dv[..., 0:3, 3]
        Do[..., 7, 0:3] += Dv[..., 3, 0:3]
        Do[..., 7, 7] += Dv[..., 3, 3]
    _, _, Bo, _, _, Bow = _operators(ops)
    blocks = lambda Mo: ops.global_blocks(_map_mat(Bow, Mo, Bo))
    if factors is not None:
        return blocks(factors[0] * Ko + factors[1] * Do)
    return blocks(Ko), blocks(Do)
