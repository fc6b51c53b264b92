"""Independent evaluators of the torsion object's force and Jacobian: TEST ORACLES.

The torsion object (plugin/balance_rope.py) runs one path: the closed forms of
``torsion_coupling.local_forces`` / ``TorsionCoupling.lhs_jacobians``, compiled
(plugin/torsion_kernel.py) or in NumPy. The functions here compute the same quantities in
other ways, so the tests can check that path against them; no simulation calls them.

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

from ..model import kinematics as kin
from .torsion_coupling import local_forces

__all__ = ["force", "jacobians_hessian", "jacobians_complex_step"]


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
