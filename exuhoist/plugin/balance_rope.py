"""Round balance rope (ANCF16LC, MODEL.md s.4) built from native Exudyn items.

Items created by ``add_balance_rope``:
  * NodePointSlope1 per mesh node + ObjectANCFCable per element (plugin/cable.py): translational
    mass rho, gravity (LoadMassProportional, rho g), axial stiffness EA = Q_a on Exudyn's strain
    eps = |r'| - 1, bending EI on Exudyn's curvature (r' x r'')/|r'|^2, Kelvin-Voigt damping
    axialDamping = zeta_B Q_a [N s], bendingDamping = zeta_B EI [N m^2 s] (Exudyn adds
    d_a eps_t and d_b kappa_t to the section force/moment: CObjectANCFCable.cpp, a strain-rate
    damping, i.e. exactly zeta_B times the Q_a / EI parts of the Eq. 13 dissipation).
  * ONE NodeGenericODE2 with 2 n coordinates (phi_i, phi'_i), node-major.
  * ONE ObjectGenericODE2 over [cable nodes..., torsion node] (vectorised user functions of
    ``TorsionCoupling``) adding everything the cable lacks:
      - coupling + torsion energy, per length  Q_bc eps tau + 1/2 Q_d tau^2 (Eq. 13/25,
        Q_bc = (Q_b + Q_c)/2) = kinematics.energy_density(Q_a=0, EI=0, axial='engineering');
        eps = |r'| - 1 is the SAME measure as the cable's, so the total density is the Eq. 25
        form 1/2[Q_a eps^2 + 2 Q_bc eps tau + Q_d tau^2] with the engineering strain. The paper's
        Green strain (r'.r'-1)/2 = eps + eps^2/2 differs by O(eps^2) (~1.5e-7 absolute at the
        top, eps <= 5.4e-4); its conjugate force differs from the true tension by the factor
        |r'| (O(eps) relative, ~5e-4): this is what separates the Green reference's twist from
        this one by 1.1e-2 rad of the 25.9 rad end-to-end twist, positions by 0.23 mm. Against
        the reference run with axial='engineering' the paper U-loop agrees to 0.15 mm and
        1.7e-4 rad (tests). Bending: Exudyn's curvature (r' x r'')/|r'|^2 vs the paper's
        /|r'|^3 makes EI effectively EI |r'|^2 (relative 1e-3) and puts -2 EI kappa^2 instead
        of -3 EI kappa^2 of axial force into the bend: N = Q_a eps + Q_bc tau at the loop bottom
        differs from the reference by EI kappa^2 ~ 70 N (kappa = 1.16 1/m), nowhere else.
      - rotary inertia 1/2 J_m (|n_dot|^2 + |b_dot|^2) (Eq. 12): q-dependent mass
        M_rot(q) = int B0^T M_u(r') B0 (kinematics.frame_inertia), by default split
        (mass='split', plugin/split_mass.py): M0 = M_rot(q0) as the object's constant massMatrix
        and (M_rot(q) - M0) q_tt in the force callback, so that Exudyn's system mass matrix
        stays constant (mass='callback': a massMatrixUserFunction; the same residual), and the
        quadratic-velocity force f_qv = dM/dt q_dot - d/dq (1/2 q_dot^T M q_dot) (Lagrange; the
        term Eq. 20 omits) in the forceUserFunction, with its exact q and q_dot Jacobians.
      - damping zeta_B of the coupling/torsion part, dissipation
        zeta_B int (Q_bc eps_dot tau_dot + 1/2 Q_d tau_dot^2) dx (together with the cable's
        zeta_B Q_a eps_dot: the full Eq. 13 form, positive definite since Q_a Q_d > Q_bc^2).
    Jacobian: exact sparse fODE2 dLHS/dq + fODE2_t dLHS/dq_t (LHS = minus the returned force),
    returned as scipy CSR on a precomputed pattern. The derivative of
    M_rot(q) q_ddot w.r.t. q is left out (Exudyn gives the callback no q_ddot; it is
    O(J_m |q_ddot|), ~1e-4 of the translational inertia terms; modified Newton anyway).
    Rotary mass (split remainder or callback): mass_update 'iteration' (the default on the
    cable path; the whole-rope object's is 'step'; exact: M_rot of every Newton iterate; with the split mass the remainder (M_rot(q) - M0) q_tt of the
    residual is evaluated matrix-free, torsion_kernel.rotary_inertia_elements, so it costs
    about what 'step' costs; the Jacobian's fM (M_rot - M0) once per Jacobian; with
    mass='callback' each call costs Exudyn a re-assembly of the system mass matrix), 'step'
    (M_rot evaluated once per time step, at the step's first evaluation = the predictor
    q_pred, and kept for its Newton iterations: the residual carries the error
    (M_rot(q_pred) - M_rot(q_n+1)) q_tt, quadratic in the accelerations since
    q_n+1 - q_pred = beta h^2 q_tt; for the stiff torsion modes, whose inertia is J_m alone and
    which no practical h resolves, beta h^2 q_tt does not shrink with h while q_tt grows like
    1/h^2, so the error grows as h shrinks; without numerical dissipation (rho_inf = 1) it
    adds energy (docs/design.md "Energy at rho_inf = 1"), with rho_inf < 1 and the rope
    damping it is far below the Newton tolerance), 'constant' (M_rot(q0) as a constant sparse massMatrix, no
    remainder: only for small motions about the initial state: NOT for a trip, where the
    material runs through the loop and M_rot(r') turns with the tangent). f_qv is always the
    exact Lagrange term of M_rot(q).

Evaluation: ONE path, the closed forms of ``local_forces`` (force) and
``TorsionCoupling.lhs_jacobians`` (the exact Hessian of the energy, the exact Jacobians of the
damping and of f_qv) on the data of a ``TorsionOperators`` (plugin/torsion_operators.py:
Hermite tables, weights, index maps, CSR pattern, material, chart). numba is a runtime
dependency and Exudyn's callbacks run these closed forms compiled (plugin/torsion_kernel.py);
where numba cannot be imported (``torsion_kernel.AVAILABLE`` False) the same formulas run in
NumPy (``lhs``, ``lhs_jacobians``, ``rotary_mass_blocks``; ``TorsionCoupling.use_kernel``
False), equal to round-off (benchmarks/bench_torsion_kernel.py times both). Independent evaluators of
the same force and Jacobian (the kinematics.py kernel with its analytic Hessians, complex
steps of ``local_forces``) are the tests' oracles (plugin/torsion_oracles.py), not run paths.

Object-local coordinates: cable node i at 6i..6i+5 (r, r'), torsion coordinates at 6n + 2i
(phi_i), 6n + 2i + 1 (phi'_i); ``cable.ancf16_permutation`` maps them to the project's 8-per-node
order [r, phi, r', phi'] (docs/CONVENTIONS.md). Exudyn hands displacements to the user
functions; the nodes' reference coordinates are added here.
Signs: the force returned to Exudyn is the generalized applied force (right-hand side),
-(dU/dq + dD/dq_dot + f_qv); ``TorsionCoupling.internal_force`` keeps the last LHS (object-local)
for the RBRSD stick/slip criterion (the internal twisting torque at an end phi is its row).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import exudyn as exu
import exudyn.itemInterface as eii

from .. import kinematics as kin
from . import torsion_kernel as tk
from .cable import CableItems, add_cable
from .torsion_operators import TorsionOperators
from .split_mass import (check_solver_start, current_accelerations, mass_container,
                         newton_mass_factor)

__all__ = ["TorsionCoupling", "TorsionOperators", "BalanceRopeItems", "add_balance_rope",
           "rebase_rotary_mass", "default_J_m", "local_forces", "quadratic_velocity_local"]


def default_J_m(rho, d=0.04):
    """Rotary inertia per length and bending axis of a solid round section: rho d^2 / 16 [kg m]."""
    return rho * d * d / 16.0


def _operator(name, doc, settable=False):
    """A TorsionCoupling attribute that is the operators' field ``name`` (one copy of the data:
    a remesh or an in-place update of the tables is seen by every evaluator)."""
    def get(self):
        return getattr(self.operators, name)

    def put(self, value):
        setattr(self.operators, name, value)
    return property(get, put if settable else None, doc=doc)


def local_forces(a, c, p, ad, cd, pd, phd, Cbc, Q_d, zeta_B, J_m, moving=True):
    """Pointwise generalized forces (LHS sign) conjugate to the local variables
    (r', r'', phi', phi): returns fa (3 components), fc (2) [r''_X, r''_Y], fp, fphi.

    Strain part (MODEL.md Eq. 13/25, engineering eps): eps = |r'| - 1, tau = phi' + g,
    g = u k, u = r'_X r''_Y - r'_Y r''_X, k = r'_Z/(rho2 |r'|) (kinematics.py); stresses
    sig_e = Cbc tau + zeta_B Cbc tau_dot, sig_t = Cbc eps + Q_d tau
    + zeta_B (Cbc eps_dot + Q_d tau_dot) (Cbc = coupling_factor Q_bc).
    Rotary inertia (Eq. 12/22): f_qv of ``quadratic_velocity_local``.
    Inputs component-first (a = (r'_X, r'_Y, r'_Z) arrays of any common shape); complex-safe
    (no abs, no branches on values): the complex-step oracle differentiates it.
    """
    ax, ay, az = a
    cx, cy = c[0], c[1]
    rho2 = ax * ax + ay * ay
    A = rho2 + az * az
    L = np.sqrt(A)
    iL = 1.0 / L
    k = az / (rho2 * L)
    u = ax * cy - ay * cx
    gx = -k * (2 / rho2 + 1 / A)                       # grad k = (gx ax, gx ay, gz)
    gz = iL / A
    eps = L - 1.0
    tau = p + u * k
    dgax, dgay, dgaz = cy * k + u * gx * ax, -cx * k + u * gx * ay, u * gz
    dgcx, dgcy = -ay * k, ax * k                       # d g / d(r''_X, r''_Y)
    sig_e = Cbc * tau
    sig_t = Cbc * eps + Q_d * tau
    fphi = 0.0
    if moving:
        adx, ady, adz = ad
        ed = (ax * adx + ay * ady + az * adz) * iL
        td = pd + dgax * adx + dgay * ady + dgaz * adz + dgcx * cd[0] + dgcy * cd[1]
        sig_e = sig_e + zeta_B * Cbc * td
        sig_t = sig_t + zeta_B * (Cbc * ed + Q_d * td)
    se = sig_e * iL
    fa = [se * ax + sig_t * dgax, se * ay + sig_t * dgay, se * az + sig_t * dgaz]
    fc = [sig_t * dgcx, sig_t * dgcy]
    if moving and J_m != 0.0:
        qa, fphi = quadratic_velocity_local(a, ad, phd, J_m)
        fa = [fa[i] + qa[i] for i in range(3)]
    return fa, fc, sig_t, fphi


def quadratic_velocity_local(a, ad, phd, J_m):
    """Pointwise quadratic-velocity force f_qv (LHS sign) of T_rot = J_m/2 (r'_dot^T P r'_dot
    + 2 w^2) (MODEL.md Eq. 12/22; w = phi_dot + m.r'_dot, m = k (-r'_Y, r'_X, 0),
    kinematics.frame_inertia), the Lagrange term f_qv = dM/dt q_dot - d/dq (1/2 q_dot^T M q_dot)
    in u = (r', phi), closed form: f_qv,phi = 2 J_m r'_dot^T G r'_dot,
    f_qv,r' = J_m [-2 s/A^2 (r'_dot - s r'/A) + 2 (r'_dot^T G r'_dot) m + 2 w (G - G^T) r'_dot],
    G = dm/dr', s = r'.r'_dot, A = |r'|^2. Component-first lists in, (fa (3), fphi) out."""
    ax, ay, az = a
    adx, ady, adz = ad
    rho2 = ax * ax + ay * ay
    A = rho2 + az * az
    L = np.sqrt(A)
    k = az / (rho2 * L)
    gx = -k * (2 / rho2 + 1 / A)
    gz = 1.0 / (L * A)
    sd = ax * adx + ay * ady + az * adz
    mx, my = -ay * k, ax * k
    w = phd + mx * adx + my * ady
    wv_ad = -ay * adx + ax * ady
    gk_ad = gx * (sd - az * adz) + gz * adz          # grad k . r'_dot
    aGa = wv_ad * gk_ad
    J = J_m
    c1 = -2 * sd / (A * A)
    c2 = sd / A
    # (G - G^T) r'_dot = wv (gk.ad) - gk (wv.ad) + 2 k (-ad_y, ad_x, 0)
    fa = [J * (c1 * (adx - c2 * ax) + 2 * aGa * mx
               + 2 * w * (-ay * gk_ad - gx * ax * wv_ad - 2 * k * ady)),
          J * (c1 * (ady - c2 * ay) + 2 * aGa * my
               + 2 * w * (ax * gk_ad - gx * ay * wv_ad + 2 * k * adx)),
          J * (c1 * (adz - c2 * az) + 2 * w * (-gz * wv_ad))]
    return fa, 2 * J * aGa


class TorsionCoupling:
    """Vectorised forces, Jacobian and rotary mass of the torsion object (module docstring).

    element_lengths (ne,); ref (8 n,) reference coordinates in OBJECT-LOCAL order (cable nodes'
    referenceCoordinates, then zeros for the torsion node). Q_bc = (Q_b + Q_c)/2.
    All functions take object-local displacement vectors q, q_t (lists or arrays).
    ``operators``: the TorsionOperators (tables, pattern, material, chart) every evaluator
    reads; ``use_kernel``: True when numba is there (the compiled kernels), False = the NumPy
    evaluation of the same closed forms (``lhs``, ``lhs_jacobians``).
    """

    def __init__(self, element_lengths, ref, Q_bc, Q_d, J_m, zeta_B, n_gauss=5,
                 jacobian_format="csr", mass_update="iteration"):
        self.operators = TorsionOperators.build(element_lengths, Q_bc, Q_d, J_m, zeta_B,
                                                n_gauss)
        self.ref = np.asarray(ref, float).ravel().copy()
        if self.ref.shape != (self.n,):
            raise ValueError(f"ref must have {self.n} entries, got {self.ref.size}")
        self._numpy_operators()
        self.jacobian_format = jacobian_format
        self.stats = {"force": 0, "jacobian": 0, "mass": 0}
        self.internal_force = None                            # last -force (LHS), object-local
        self.mass_update = mass_update
        self._mass_cache, self._mass_t = None, None
        # split mass (plugin/split_mass.py): Exudyn holds the constant M0 (CSR data _M0 on the
        # pattern), the force/jacobian callbacks the remainder M_rot(q) - M0
        self.mass_split, self._M0, self._dM, self._ltg = False, None, None, None
        self._M0_csr = None             # CSR matrix of _M0 (built on first use)
        self._dM_csr = None             # (the _dM it was built from, its CSR matrix)
        self.mass_base_time = 0.0       # the solver start M0 is the base for (check_solver_start)
        self.nan_on_singular = False   # True: singular frame -> NaN force (static line search)
        self.use_kernel = tk.AVAILABLE  # compiled callbacks (plugin/torsion_kernel.py, numba)

    # the operators' fields under the names the evaluators of this class use
    le = _operator("le", "element lengths (ne,) [m]", settable=True)
    xi = _operator("xi", "Gauss abscissae (ng,) on [0, 1]")
    ne = _operator("ne", "number of elements")
    nn = _operator("nn", "number of nodes")
    n = _operator("n", "object-local coordinates (8 per node)")
    perm = _operator("perm", "object-local -> project order (cable.ancf16_permutation)")
    idx = _operator("idx", "(ne, 16) object-local index of element dof 4 m + comp")
    wl = _operator("wl", "(ne, ng) integration weights le * Gauss weights", settable=True)
    nnz = _operator("nnz", "entries of the CSR pattern")
    _N = _operator("N", "(ne, ng, 4) Hermite values at the Gauss points", settable=True)
    _dN = _operator("dN", "(ne, ng, 4) their first derivatives d/ds", settable=True)
    _ddN = _operator("ddN", "(ne, ng, 4) their second derivatives", settable=True)
    _inv = _operator("inv", "(256 ne,) CSR data position of element-block entries")
    _indices = _operator("indices", "CSR column indices")
    _indptr = _operator("indptr", "CSR row pointers")
    _R = _operator("R", "chart rotation (3, 3) or None")
    psi = _operator("psi", "chart of phi [rad] (kinematics.py, Charts); set with set_chart")
    Q_bc = _operator("Q_bc", "(Q_b + Q_c)/2 [N m]")
    Q_d = _operator("Q_d", "torsion stiffness [N m^2]")
    J_m = _operator("J_m", "rotary inertia per length and bending axis [kg m]")
    zeta_B = _operator("zeta_B", "Kelvin-Voigt damping time [s]")
    coupling_factor = _operator("coupling_factor", "homotopy factor on Q_bc (static "
                                "continuation only; 1 otherwise)", settable=True)

    def _numpy_operators(self):
        """The precomputed weighted operators of the NumPy evaluation (from the operators'
        Hermite tables): N, dN, ddN times the weights (force), the strain operator B
        (w = (r', r'', phi')), the frame operator B0 (u = (r', phi)) and Bo = rows
        (r', r'', phi', phi) with their weighted forms (Jacobian, rotary mass)."""
        ops = self.operators
        N, dN, ddN, wl = ops.N, ops.dN, ops.ddN, ops.wl
        self._NwT, self._dNwT, self._ddNwT = (np.ascontiguousarray(np.swapaxes(F * wl[..., None], 1, 2))
                                              for F in (N, dN, ddN))
        self.B = kin.strain_operator(dN, ddN)                 # (ne, ng, 7, 16): w = (r', r'', phi')
        self.B0 = kin.frame_operator(N, dN)                   # (ne, ng, 4, 16): u = (r', phi)
        self._Bo = np.concatenate([self.B, self.B0[:, :, 3:4]], axis=2)   # (r', r'', phi', phi)
        self._Bow = self._Bo * wl[..., None, None]
        self._BowT_flat = np.ascontiguousarray(self._Bow.transpose(0, 3, 1, 2).reshape(self.ne, 16, -1))
        self.Bw = self.B * wl[..., None, None]
        self.B0w = self.B0 * wl[..., None, None]

    def set_chart(self, psi):
        """Evaluate the frame in chart psi (kinematics.py, "Charts"): r, r' enter the pointwise
        functions rotated by -psi about Y and the forces, Jacobian and mass blocks are rotated
        back, so only the meaning of the phi coordinates changes (kinematics.remap_chart carries
        a state across). The rotary-mass cache is cleared."""
        self.operators.psi = float(psi)
        self._mass_cache, self._mass_t, self._dM = None, None, None

    def set_element_lengths(self, element_lengths):
        """New element lengths with the same element count (loop-following remesh): recompute
        every length-dependent precomputed operator (Hermite values at the Gauss points,
        strain / frame operators and their weighted forms); the sparsity pattern, ref and the
        material parameters stay; the rotary-mass cache is cleared."""
        self.operators.set_element_lengths(element_lengths)
        self._numpy_operators()
        self._mass_cache, self._mass_t, self._dM = None, None, None

    # ------------------------------------------------------------------ helpers
    def _elem(self, q, with_ref=True):
        """Element coordinates (ne, 16) in the chart (r, r' rotated into it)."""
        x = np.asarray(q, float)
        if with_ref:
            x = x + self.ref
        return kin.to_chart(x[self.idx], self.psi)

    def _csr(self, Ke):
        return self._csr_data(self._data(Ke))

    @staticmethod
    def _map_mat(BwL, Kw, BR):
        X = np.matmul(np.swapaxes(BwL, -1, -2), Kw)           # (ne, ng, 16, k)
        ne, ng, _, k = X.shape
        X = X.transpose(0, 2, 1, 3).reshape(ne, 16, ng * k)
        Y = BR.reshape(ne, ng * BR.shape[2], 16)
        return X @ Y

    def _map_o(self, Ko):
        """sum_g w_g Bo^T Ko Bo -> (ne, 16, 16), with the transposed weighted operator
        precomputed as (ne, 16, ng*8) (two batched matmuls, no copies)."""
        Y = Ko @ self._Bo                                               # (E, G, 8, 16)
        return self._BowT_flat @ Y.reshape(self.ne, -1, 16)

    # ------------------------------------------------------------------ physics (NumPy)
    def lhs(self, q, q_t):
        """dU/dq + dD/dq_t + f_qv (object-local, 8n): the object's left-hand-side force of the
        Eq. 13/25 coupling + torsion energy (engineering eps), its zeta_B damping and the
        Eq. 12/22 rotary f_qv (``local_forces`` at the Gauss points), NumPy; the compiled
        torsion_kernel.coupling_force is the same to round-off."""
        ops = self.operators
        z, moving = ops.fields(np.asarray(q, float) + self.ref, np.asarray(q_t, float))
        a = z[0]
        rho2 = a[..., 0] ** 2 + a[..., 1] ** 2
        if np.any(rho2 <= kin.Z_TOL * (rho2 + a[..., 2] ** 2)):
            raise ValueError("ANCF16LC frame singular: tangent r' (nearly) along the chart's "
                             f"axis (Eq. 8; chart psi = {np.degrees(self.psi):.0f} deg about Y)")
        zc = [np.moveaxis(v, -1, 0) if (v is not None and v.ndim == 3) else v for v in z]
        fa, fc, fp, fphi = local_forces(*zc, ops.Cbc, ops.Q_d, ops.zeta_B, ops.J_m,
                                        moving=moving)
        fr = self._dNwT @ np.stack(fa, -1)
        fr[..., :2] += self._ddNwT @ np.stack(fc, -1)
        fpe = (self._dNwT @ fp[..., None])[..., 0]
        if moving and self.J_m != 0.0:
            fpe += (self._NwT @ fphi[..., None])[..., 0]
        return ops.gather(fr, fpe)

    def end_phi_lhs(self, q, q_t):
        """(2,) the rows of ``lhs`` at the phi of the first and last node, from the two end
        elements only (the RBRSD's internal torque, asked for after every step: the whole lhs
        would cost 400 elements for two numbers)."""
        ops = self.operators
        x = np.asarray(q, float) + self.ref
        v = np.asarray(q_t, float)
        out = np.empty(2)
        moving = bool(np.any(v))
        R = ops.R
        for k, (e, j) in enumerate(((0, 0), (self.ne - 1, 2))):
            xe, ve = x[self.idx[e]].reshape(4, 4), v[self.idx[e]].reshape(4, 4)
            Xr = xe[:, :3].copy()
            Vr = ve[:, :3].copy()
            if R is not None:
                Xr, Vr = Xr @ R, Vr @ R
            Xp, Vp = xe[:, 3], ve[:, 3]
            N, dN, ddN = ops.N[e], ops.dN[e], ops.ddN[e]                 # (ng, 4)
            a, c, p = (dN @ Xr).T, (ddN @ Xr).T, dN @ Xp
            ad, cd, pd, phd = (dN @ Vr).T, (ddN @ Vr).T, dN @ Vp, N @ Vp
            _, _, fp, fphi = local_forces(list(a), list(c), p, list(ad), list(cd), pd, phd,
                                          ops.Cbc, ops.Q_d, ops.zeta_B, ops.J_m, moving=moving)
            val = self._dNwT[e][j] @ fp
            if moving and self.J_m != 0.0:
                val += self._NwT[e][j] @ fphi
            out[k] = val
        return out

    def lhs_jacobians(self, q, q_t, factors=None):
        """Element blocks (K, D) (ne, 16, 16) of d lhs/dq, d lhs/dq_t, NumPy, closed form over
        w = (r', r'', phi') (the Hessian of the Eq. 13/25 energy and the Jacobians of its
        damping); with factors = (fK, fD) the single combined block fK K + fD D, mapped once:
        Kw = J^T Dc J + S_e H_eps + S_t H_tau + zeta_B (Dc J)^T (H wd), Cw = zeta_B J^T Dc J
        (J = d(eps, tau)/dw, S = stresses incl. damping, H_eps = (I - t t^T)/|r'|,
        H_tau = H_g, g = u k: u H_k + du dk^T + dk du^T + k H_u, H_k analytic); the Jacobians of
        the small Eq. 12/22 f_qv by complex steps of ``quadratic_velocity_local`` (exact to
        round-off). The compiled torsion_kernel.coupling_jacobian is the same to round-off."""
        ops = self.operators
        z, moving = ops.fields(np.asarray(q, float) + self.ref, np.asarray(q_t, float))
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
        Cbc, Qd, zB = ops.Cbc, self.Q_d, self.zeta_B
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
        Cw = zB * JDJ
        if moving and zB != 0.0:
            # zeta_B (Dc J)^T (H wd): rows Dc J = (Cbc dtau, Cbc deps + Qd dtau)
            Hw0 = np.zeros((E, G, 7))
            Hw1 = np.zeros((E, G, 7))
            Hw0[..., :3] = (Heps @ ad[..., None])[..., 0]
            Hw1[..., :3] = (Htau_aa @ ad[..., None])[..., 0] + (Htau_ac @ cd[..., :2, None])[..., 0]
            Hw1[..., 3:5] = (np.swapaxes(Htau_ac, -1, -2) @ ad[..., None])[..., 0]
            Kw += zB * (outer(Cbc * dt, Hw0) + outer(Cbc * de + Qd * dt, Hw1))
        if moving:
            phd = z[6]
        h = 1e-30
        # local blocks over o = (r', r'', phi', phi) (the rows of self._Bo)
        Ko = np.zeros((E, G, 8, 8))
        Do = np.zeros((E, G, 8, 8))
        Ko[..., :7, :7] = Kw
        Do[..., :7, :7] = Cw
        if moving and self.J_m != 0.0:
            # complex steps: r' perturbed with real rates (3), rates perturbed with real r' (4)
            ac = np.empty((3, 3, E, G), complex)
            ac[:] = np.moveaxis(a, -1, 0)[:, None]
            ac[np.arange(3), np.arange(3)] += 1j * h
            adT = np.moveaxis(ad, -1, 0)
            fa, fphi = quadratic_velocity_local(list(ac), list(adT), phd, self.J_m)
            Oa = np.stack(list(fa) + [fphi], -1).imag / h               # (3 in, E, G, 4 out)
            vc = np.empty((4, 4, E, G), complex)
            vc[:3] = adT[:, None]
            vc[3] = phd
            vc[np.arange(4), np.arange(4)] += 1j * h
            fa, fphi = quadratic_velocity_local(list(np.moveaxis(a, -1, 0)), list(vc[:3]), vc[3],
                                                self.J_m)
            Ov = np.stack(list(fa) + [fphi], -1).imag / h               # (4 in, E, G, 4 out)
            Ka = np.moveaxis(Oa, 0, -1)                                 # (E, G, 4 out, 3 in)
            Dv = np.moveaxis(Ov, 0, -1)                                 # (E, G, 4 out, 4 in)
            # u = (r', phi) sits at o-indices (0, 1, 2, 7)
            Ko[..., 0:3, 0:3] += Ka[..., 0:3, :]
            Ko[..., 7, 0:3] += Ka[..., 3, :]
            Do[..., 0:3, 0:3] += Dv[..., 0:3, 0:3]
            Do[..., 0:3, 7] += Dv[..., 0:3, 3]
            Do[..., 7, 0:3] += Dv[..., 3, 0:3]
            Do[..., 7, 7] += Dv[..., 3, 3]
        if factors is not None:
            return ops.global_blocks(self._map_o(factors[0] * Ko + factors[1] * Do))
        return ops.global_blocks(self._map_o(Ko)), ops.global_blocks(self._map_o(Do))

    def rotary_mass_blocks(self, q):
        """Element blocks of M_rot(q) = int B0^T M_u(r') B0 dx (Eq. 12, 22), NumPy."""
        a = np.einsum("egij,ej->egi", self.B0[..., :3, :], self._elem(q))
        Mu = kin.frame_inertia(a, self.J_m, 0)
        return self.operators.global_blocks(self._map_mat(self.B0w, Mu, self.B0))

    def strain_energy(self, q):
        """int Q_bc eps tau + 1/2 Q_d tau^2 dx (the object's potential; the cable holds the rest)."""
        w = np.einsum("egij,ej->egi", self.B, self._elem(q))
        W = kin.local_energy_density(w, 0.0, self.operators.Cbc, self.Q_d, 0.0,
                                     "engineering", order=0)
        return float(np.sum(self.wl * W))

    def section_strains(self, q, xi=None):
        """(eps, tau) (ne, npts) at the Gauss points (default) or at xi in [0, 1]."""
        qe = self._elem(q)
        if xi is None:
            w = np.einsum("egij,ej->egi", self.B, qe)
        else:
            N, dN, ddN = kin.hermite(self.le, np.atleast_1d(xi))
            w = np.einsum("egij,ej->egi", kin.strain_operator(dN, ddN), qe)
        s = kin.local_strains(w, "engineering", 0)
        return s[..., 0], s[..., 1]

    # ------------------------------------------------------------------ Exudyn callbacks
    def uf_force(self, mbs, t, itemNumber, q, q_t):
        """Applied force -lhs (torsion_kernel.coupling_force when ``use_kernel``, else
        ``lhs``); with the split mass also -(M_rot(q) - M0) q_tt (plugin/split_mass.py; not
        part of internal_force)."""
        self.stats["force"] += 1
        try:
            if self.use_kernel:
                f = tk.coupling_force(self.operators, np.asarray(q, float) + self.ref,
                                      np.asarray(q_t, float))
            else:
                f = self.lhs(q, q_t)
        except ValueError:   # frame singular in a diverging Newton iterate: let Newton fail
            if not self.nan_on_singular:
                raise
            f = np.full(self.n, np.nan)
        self.internal_force = f
        if self.mass_split:
            check_solver_start(mbs, t, self.mass_base_time, "the balance rope",
                               "rebase_rotary_mass(mbs, rope_items, t)")
            acc = current_accelerations(mbs, self._object_ltg(mbs, itemNumber))
            if acc.any():
                if self.mass_update == "iteration":
                    # exact remainder at this iterate, matrix-free: M_rot(q) q_tt - M0 q_tt
                    return -f - (self.rotary_inertia(q, acc) - self._M0_matrix() @ acc)
                dM = self._mass_remainder(q, t)
                if self._dM_csr is None or self._dM_csr[0] is not dM:
                    self._dM_csr = (dM, self._csr_data(dM))
                return -f - self._dM_csr[1] @ acc
        return -f

    def uf_jacobian(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        """fODE2 dLHS/dq + fODE2_t dLHS/dq_t (+ the split mass's fM (M_rot - M0)) in
        ``jacobian_format``: torsion_kernel.coupling_jacobian when ``use_kernel``, else
        ``lhs_jacobians``."""
        self.stats["jacobian"] += 1
        fM = newton_mass_factor(fODE2, fODE2_t) if self.mass_split else 0.0
        if self.use_kernel:
            data = tk.coupling_jacobian(self.operators, np.asarray(q, float) + self.ref,
                                        np.asarray(q_t, float), fODE2, fODE2_t, csr_data=True)
        else:
            data = self._data(self.lhs_jacobians(q, q_t, (fODE2, fODE2_t)))
        if fM:
            data = data + fM * self._mass_remainder(q, t)
        return self._out_data(data)

    def uf_mass(self, mbs, t, itemNumber, q, q_t):
        """M_rot(q); mass_update 'iteration': every call (exact), 'step': once per time t (the
        first call of a step, i.e. at the predictor), 'constant': once (first call)."""
        self.stats["mass"] += 1
        mode = self.mass_update
        if self._mass_cache is None or mode == "iteration" or (mode == "step" and t != self._mass_t):
            self._mass_cache = self._out_data(self._rotary_mass_data(q))
            self._mass_t = t
            self.stats["mass_evaluations"] = self.stats.get("mass_evaluations", 0) + 1
        return self._mass_cache

    # ------------------------------------------------------------------ split mass
    def _object_ltg(self, mbs, itemNumber):
        if self._ltg is None:
            self._ltg = np.asarray(mbs.systemData.GetObjectLTGODE2(itemNumber), int)
        return self._ltg

    def _mass_remainder(self, q, t):
        """CSR data (nnz,) of M_rot(q) - M0, evaluated as uf_mass would (mass_update 'step':
        once per time t; 'iteration': every call)."""
        if (self._dM is None or self.mass_update == "iteration" or t != self._mass_t):
            self._dM = self._rotary_mass_data(q) - self._M0
            self._mass_t = t
            self.stats["mass_evaluations"] = self.stats.get("mass_evaluations", 0) + 1
        return self._dM

    def rebase_mass(self, mbs, obj, q=None, data=None):
        """Split mass: M0 = M_rot(q) (object-local displacements q), or the given CSR data of
        an earlier M0 (a resumed run continues with the base its solver had), written to the
        object's constant massMatrix; call before (re)initialising a solver (Exudyn's initial
        accelerations see M0 only)."""
        if data is None:
            data = self._rotary_mass_data(np.asarray(q, float))
        data = np.asarray(data, float)
        if data.shape != (self.nnz,):
            raise ValueError(f"rotary mass base: {self.nnz} CSR entries needed, got {data.size}")
        self._M0, self._M0_csr = data, None
        self._dM, self._mass_t, self._ltg = None, None, None
        mbs.SetObjectParameter(obj, "massMatrix", mass_container(self._csr_data(self._M0)))

    def mass_base(self):
        """The split mass's base in use, as ``rebase_mass(data=...)`` takes it back: a dict
        with "data", the CSR data of M0 (a resumed run restores it)."""
        return {"data": np.array(self._M0, float)}

    def forget_time(self):
        """Forget what was evaluated once per time t (the mass remainder of mass_update
        "step"): the trip's forcing at t changed, as at a jump of its acceleration."""
        self._mass_t = None

    def _M0_matrix(self):
        if self._M0_csr is None:
            self._M0_csr = self._csr_data(self._M0)
        return self._M0_csr

    def rotary_inertia(self, q, q_tt):
        """M_rot(q) q_tt (object-local, Eq. 12/22) without assembling M_rot: the compiled
        kernel (torsion_kernel.rotary_inertia_elements) or the assembled matrix times q_tt."""
        acc = np.asarray(q_tt, float)
        if self.J_m == 0.0 or not acc.any():
            return np.zeros(self.n)
        if self.use_kernel:
            return tk.rotary_inertia(self.operators, np.asarray(q, float) + self.ref, acc)
        return self._csr_data(self._rotary_mass_data(q)) @ acc

    def rotary_mass_matrix(self, q):
        """M_rot(q) (n, n) scipy CSR at object-local displacements q (Eq. 12/22)."""
        return self._csr_data(self._rotary_mass_data(q))

    def _rotary_mass_data(self, q):
        """CSR data (nnz,) of M_rot(q) (``rotary_mass_blocks``; the compiled kernel when
        ``use_kernel`` and no chart rotation)."""
        if self.use_kernel and not self.psi:
            return tk.rotary_mass(self.operators, np.asarray(q, float) + self.ref)
        return self._data(self.rotary_mass_blocks(q))

    def _data(self, Ke):
        return self.operators.assemble(Ke)

    def _csr_data(self, data):
        return self.operators.csr(data)

    def _out_data(self, data):
        if self.jacobian_format == "dense":
            return self._csr_data(data).toarray()
        if self.jacobian_format == "container":
            mc = exu.MatrixContainer()
            ops = self.operators
            mc.SetWithSparseMatrix(np.column_stack([ops.rows, ops.cols, data]),
                                   self.n, self.n, useDenseMatrix=False)
            return mc
        return self._csr_data(data)


@dataclass
class BalanceRopeItems:
    """Exudyn items of one balance rope (numbers as plain ints; see ``add_balance_rope``)."""
    cable: CableItems
    torsion_node: int
    torsion_object: int
    coupling: TorsionCoupling
    element_lengths: np.ndarray
    node_s: np.ndarray
    phi_markers: dict = field(default_factory=dict)

    @property
    def cable_nodes(self):
        return self.cable.nodes

    @property
    def cable_objects(self):
        return self.cable.objects

    @property
    def n_nodes(self):
        return len(self.cable.nodes)

    def phi_marker(self, mbs, node_index):
        """MarkerNodeCoordinate on phi of mesh node ``node_index`` (cached; -1 = last node)."""
        i = int(node_index) % self.n_nodes
        if i not in self.phi_markers:
            self.phi_markers[i] = int(mbs.AddMarker(eii.MarkerNodeCoordinate(
                nodeNumber=self.torsion_node, coordinate=2 * i)))
        return self.phi_markers[i]

    def position_marker(self, mbs, node_index):
        """MarkerNodePosition of a cable node (new marker)."""
        return int(mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=self.cable.nodes[node_index])))

    def phi_index(self, mbs, node_index):
        """Global ODE2 index of phi_i (after Assemble)."""
        return int(mbs.GetNodeODE2Index(self.torsion_node)) + 2 * (int(node_index) % self.n_nodes)

    def ltg(self, mbs):
        """Object-local -> global ODE2 index map of the torsion object (after Assemble)."""
        return np.asarray(mbs.systemData.GetObjectLTGODE2(self.torsion_object), int)

    def object_coordinates(self, mbs, q=None, configuration=None):
        """Object-local displacements (8n,) from a global ODE2 vector q or the system state."""
        if q is None:
            cfg = exu.ConfigurationType.Current if configuration is None else configuration
            q = mbs.systemData.GetODE2Coordinates(configuration=cfg)
        return np.asarray(q, float)[self.ltg(mbs)]

    def coordinates(self, mbs, q=None, configuration=None):
        """(n, 8) absolute coordinates [r, phi, r', phi'] (exuhoist order) of a state vector q
        (global ODE2, displacements) or of mbs.systemData (default: current configuration)."""
        x = self.object_coordinates(mbs, q, configuration) + self.coupling.ref
        return x[self.coupling.perm].reshape(self.n_nodes, 8)

    def velocities(self, mbs, q_t=None, configuration=None):
        """(n, 8) time derivatives in exuhoist order from a global q_t or the system state."""
        if q_t is None:
            cfg = exu.ConfigurationType.Current if configuration is None else configuration
            q_t = mbs.systemData.GetODE2Coordinates_t(configuration=cfg)
        return np.asarray(q_t, float)[self.ltg(mbs)][self.coupling.perm].reshape(self.n_nodes, 8)

    def global_vector(self, mbs, coords, q_template=None):
        """Global ODE2 displacement vector with the rope part set from (n, 8) absolute coords."""
        q = (np.array(mbs.systemData.GetODE2Coordinates(), float) if q_template is None
             else np.array(q_template, float))
        x = np.empty(self.coupling.n)
        x[self.coupling.perm] = np.asarray(coords, float).ravel()
        q[self.ltg(mbs)] = x - self.coupling.ref
        return q

    def node_section_forces(self, mbs, q=None, Q_a=None):
        """(N, M_t) (n,) at the nodes: mean of the two adjacent element end values (the same
        definition as the reference's static output); N = Q_a eps + Q_bc tau is the tension
        (engineering strain), M_t = Q_bc eps + Q_d tau."""
        c = self.coupling
        e, t = c.section_strains(self.object_coordinates(mbs, q), xi=np.array([0.0, 1.0]))
        if Q_a is None:
            Q_a = mbs.GetObjectParameter(self.cable.objects[0], "axialStiffness")
        N, M = Q_a * e + c.Q_bc * t, c.Q_bc * e + c.Q_d * t
        return _node_mean(N[:, 0], N[:, 1]), _node_mean(M[:, 0], M[:, 1])

    def section_forces(self, mbs, q=None, Q_a=None):
        """(s_gauss, N, M_t) at the Gauss points: N = Q_a eps + Q_bc tau, M_t = Q_bc eps + Q_d tau."""
        c = self.coupling
        e, t = c.section_strains(self.object_coordinates(mbs, q))
        if Q_a is None:
            Q_a = mbs.GetObjectParameter(self.cable.objects[0], "axialStiffness")
        s_g = self.node_s[:-1, None] + c.xi[None, :] * c.le[:, None]
        return s_g, Q_a * e + c.Q_bc * t, c.Q_bc * e + c.Q_d * t


def _node_mean(v0, v1):
    """Node values from element end values v0 (xi = 0), v1 (xi = 1), each (ne,): ends as they
    are, inner nodes the mean of the two adjacent element ends (tau jumps between C1 elements)."""
    out = np.empty(v0.size + 1)
    out[0], out[-1] = v0[0], v1[-1]
    out[1:-1] = 0.5 * (v1[:-1] + v0[1:])
    return out


def _inverse(perm):
    inv = np.empty_like(perm)
    inv[perm] = np.arange(perm.size)
    return inv


def add_balance_rope(mbs, element_lengths, Q_a, Q_b, Q_c, Q_d, EI, rho, J_m, zeta_B, g,
                     initial_coordinates, reference_coordinates=None, initial_velocities=None,
                     strain_relative_to_reference=0.0, n_gauss=5, jacobian_format="csr",
                     mass_update=None, mass="split", show=True,
                     element="cable", motion=None):
    """Add the ANCF16LC balance rope (module docstring) to ``mbs``.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system the rope's items are added to.
    element_lengths : array_like, shape (ne,)
        Element arc lengths [m].
    Q_a : float
        Axial stiffness [N].
    Q_b : float
        Axial-torsion coupling coefficient [N m] (the model uses Q_bc = (Q_b + Q_c) / 2).
    Q_c : float
        Axial-torsion coupling coefficient [N m].
    Q_d : float
        Torsional stiffness [N m^2].
    EI : float
        Bending stiffness [N m^2].
    rho : float
        Mass per length [kg/m].
    J_m : float or None
        Rotary inertia per length and bending axis [kg m] (None: rho d^2/16, d = 40 mm).
    zeta_B : float
        Kelvin-Voigt damping time [s] (the dampings are zeta_B times the stiffnesses).
    g : float
        Gravity [m/s^2], acting along -g e_Y.
    initial_coordinates : array_like, shape (n, 8)
        Absolute nodal [r, phi, r', phi'] (exuhoist order) of the initial state.
    reference_coordinates : array_like, shape (n, 8), default None
        The cable nodes' reference (None: = initial_coordinates); stress free when
        strain_relative_to_reference = 1. The torsion reference is 0 (the coupling/torsion
        energy is always measured from the absolute eps = 0, tau = 0).
    initial_velocities : array_like, shape (n, 8), default None
        Initial nodal velocities in the same order (None: zeros).
    strain_relative_to_reference : float, default 0.0
        The cable elements' strainIsRelativeToReference (1: the reference is stress free).
    n_gauss : int, default 5
        Gauss points of the torsion object (the cable uses Exudyn's own rules).
    jacobian_format : {'csr', 'container', 'dense'}, default 'csr'
        The torsion object's Jacobian as handed to Exudyn: scipy CSR, an Exudyn
        MatrixContainer or a dense array.
    mass_update : {'iteration', 'step', 'constant'} or None, default None
        When the rotary mass M_rot is evaluated (module docstring). None: 'iteration' for
        element 'cable' (M_rot exact at every Newton iterate: energy-consistent at
        rho_inf = 1), 'step' for element 'kernel' (M_rot and the moving mesh's translational
        mass once per step, at the predictor).
    mass : {'split', 'callback'}, default 'split'
        The rotary mass with mass_update 'step' or 'iteration'. 'split': constant massMatrix
        M0 = M_rot(q0) and the remainder (M_rot(q) - M0) q_tt in the force callback
        (plugin/split_mass.py), so that Exudyn keeps the system mass matrix constant; call
        ``rebase_rotary_mass`` before re-initialising a solver after a remesh or a chart
        switch. 'callback': massMatrixUserFunction; Exudyn re-assembles the system mass
        matrix at every residual evaluation. The same residual either way.
    show : bool, default True
        Exudyn's renderer draws the cable elements (element 'cable').
    element : {'cable', 'kernel'}, default 'cable'
        'cable': Exudyn's ObjectANCFCable per element + the torsion object. 'kernel': the
        whole rope in one object (plugin/rope_element.py): the same discretisation on a fixed
        mesh, and the axially moving mesh ``motion``; split mass only.
    motion : moving_mesh.MeshMotion, default None
        The axially moving mesh (element 'kernel' only), whose mesh has these element
        lengths; None: a fixed mesh.

    Returns
    -------
    BalanceRopeItems
        The rope's Exudyn items (cable nodes and elements, torsion node and object) and its
        ``coupling`` (TorsionCoupling; RopeElement for element 'kernel').

    Raises
    ------
    ValueError
        For an unknown element, mass or mass_update, a motion without element 'kernel', or
        mass_update 'constant' with element 'kernel'.
    """
    if mass_update is None:
        mass_update = "step" if element == "kernel" else "iteration"
    if element == "kernel":
        # the whole-rope object has one form of these: refuse others instead of ignoring them
        fixed = dict(mass=(mass, "split"), n_gauss=(n_gauss, 5),
                     jacobian_format=(jacobian_format, "csr"),
                     strain_relative_to_reference=(strain_relative_to_reference, 0.0))
        other = [f"{k}={v!r}" for k, (v, default) in fixed.items() if v != default]
        if other:
            raise ValueError(f"add_balance_rope(element='kernel') takes no {', '.join(other)}: "
                             "the whole-rope object has the split mass, 5 Gauss points, CSR "
                             "Jacobians and strains from the unstretched state; use "
                             "element='cable' (with a moving mesh off: moving_mesh=False)")
        return _add_rope_object(mbs, element_lengths, Q_a, Q_b, Q_c, Q_d, EI, rho, J_m, zeta_B,
                                g, initial_coordinates, reference_coordinates,
                                initial_velocities, mass_update, motion)
    if element != "cable":
        raise ValueError(f"element must be 'cable' or 'kernel', got {element!r}")
    if motion is not None:
        raise ValueError("a moving mesh needs element='kernel'")
    if mass not in ("split", "callback"):
        raise ValueError(f"mass must be 'split' or 'callback', got {mass!r}")
    if mass_update not in ("iteration", "step", "constant"):
        raise ValueError(f"mass_update must be 'iteration', 'step' or 'constant', got {mass_update!r}")
    le = np.asarray(element_lengths, float).ravel()
    nn = le.size + 1
    X0 = np.asarray(initial_coordinates, float).reshape(nn, 8)
    R0 = X0 if reference_coordinates is None else np.asarray(reference_coordinates, float).reshape(nn, 8)
    V0 = np.zeros((nn, 8)) if initial_velocities is None else np.asarray(initial_velocities, float).reshape(nn, 8)
    J_m = default_J_m(rho) if J_m is None else float(J_m)
    cable = add_cable(mbs, le, R0[:, 0:3], R0[:, 4:7], rho, Q_a, EI,
                      axial_damping=zeta_B * Q_a, bending_damping=zeta_B * EI,
                      gravity=(0.0, -g, 0.0), strain_relative_to_reference=strain_relative_to_reference,
                      initial_positions=X0[:, 0:3], initial_slopes=X0[:, 4:7], show=show)
    if initial_velocities is not None:
        for i, nd in enumerate(cable.nodes):
            mbs.SetNodeParameter(nd, "initialVelocities", list(V0[i, [0, 1, 2, 4, 5, 6]]))
    tn = int(mbs.AddNode(eii.NodeGenericODE2(
        numberOfODE2Coordinates=2 * nn, referenceCoordinates=[0.0] * (2 * nn),
        initialCoordinates=list(X0[:, [3, 7]].ravel()),
        initialCoordinates_t=list(V0[:, [3, 7]].ravel()))))
    ref = np.concatenate([R0[:, [0, 1, 2, 4, 5, 6]].ravel(), np.zeros(2 * nn)])
    tc = TorsionCoupling(le, ref, 0.5 * (Q_b + Q_c), Q_d, J_m, zeta_B, n_gauss, jacobian_format,
                         mass_update)
    kw = dict(nodeNumbers=cable.nodes + [tn], forceUserFunction=tc.uf_force,
              jacobianUserFunction=tc.uf_jacobian,
              visualization=eii.VObjectGenericODE2(show=False))
    q0 = np.asarray(X0.ravel(), float)[_inverse(tc.perm)] - ref     # object-local displacements
    if J_m > 0 and mass_update == "constant":
        # frozen rotary mass M_rot(q0) as a constant sparse massMatrix (no per-iteration
        # callback; f_qv is still evaluated exactly in the force user function)
        kw["massMatrix"] = mass_container(tc._csr(tc.rotary_mass_blocks(q0)))
    elif J_m > 0 and mass == "split":
        tc.mass_split = True
        tc._M0 = tc._rotary_mass_data(q0)
        kw["massMatrix"] = mass_container(tc._csr_data(tc._M0))
    elif J_m > 0:
        kw["massMatrixUserFunction"] = tc.uf_mass
    obj = int(mbs.AddObject(eii.ObjectGenericODE2(**kw)))
    return BalanceRopeItems(cable=cable, torsion_node=tn, torsion_object=obj, coupling=tc,
                            element_lengths=le, node_s=np.concatenate([[0.0], np.cumsum(le)]))


def rebase_rotary_mass(mbs, items, t=None):
    """Re-base the split rotary mass of a balance rope (add_balance_rope(mass="split")).

    M0 = M_rot of the current configuration (and, for element="kernel", the translational
    mass of the element lengths at time t), so that the remainder vanishes there. Call it
    before (re)initialising a solver at t, e.g. after a remesh or a chart switch: Exudyn's
    initial accelerations see M0 only, and a start at another time raises
    split_mass.MassBaseError. No-op for other masses.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The assembled system holding the rope.
    items : BalanceRopeItems
        What add_balance_rope returned.
    t : float, default None
        The time [s] of the solver start (None: the current configuration's time).

    Returns
    -------
    None
    """
    tc = items.coupling
    if not tc.mass_split:
        return
    if isinstance(tc, TorsionCoupling) and hasattr(tc, "motion"):
        tc.rebase_mass(mbs, items.torsion_object, items.object_coordinates(mbs), t)
    else:
        tc.rebase_mass(mbs, items.torsion_object, items.object_coordinates(mbs))
    tc.mass_base_time = float(mbs.systemData.GetTime(exu.ConfigurationType.Current)
                              if t is None else t)


def _add_rope_object(mbs, element_lengths, Q_a, Q_b, Q_c, Q_d, EI, rho, J_m, zeta_B, g,
                     initial_coordinates, reference_coordinates, initial_velocities,
                     mass_update, motion):
    """add_balance_rope(element='kernel'): NodePointSlope1 nodes, the torsion node and ONE
    ObjectGenericODE2 with the whole rope (plugin/rope_element.py)."""
    from .cable import add_cable_nodes
    from .rope_element import RopeElement
    if mass_update not in ("iteration", "step"):
        raise ValueError(f"element='kernel' takes mass_update 'iteration' or 'step', got "
                         f"{mass_update!r}")
    le = np.asarray(element_lengths, float).ravel()
    nn = le.size + 1
    X0 = np.asarray(initial_coordinates, float).reshape(nn, 8)
    R0 = X0 if reference_coordinates is None else np.asarray(reference_coordinates, float).reshape(nn, 8)
    V0 = np.zeros((nn, 8)) if initial_velocities is None else np.asarray(initial_velocities, float).reshape(nn, 8)
    J_m = default_J_m(rho) if J_m is None else float(J_m)
    cable = add_cable_nodes(mbs, le, R0[:, 0:3], R0[:, 4:7], X0[:, 0:3], X0[:, 4:7],
                            V0[:, [0, 1, 2, 4, 5, 6]])
    tn = int(mbs.AddNode(eii.NodeGenericODE2(
        numberOfODE2Coordinates=2 * nn, referenceCoordinates=[0.0] * (2 * nn),
        initialCoordinates=list(X0[:, [3, 7]].ravel()),
        initialCoordinates_t=list(V0[:, [3, 7]].ravel()))))
    ref = np.concatenate([R0[:, [0, 1, 2, 4, 5, 6]].ravel(), np.zeros(2 * nn)])
    tc = RopeElement(le, ref, Q_a, 0.5 * (Q_b + Q_c), Q_d, EI, rho, g, J_m, zeta_B,
                     mass_update=mass_update, motion=motion)
    q0 = np.asarray(X0.ravel(), float)[_inverse(tc.perm)] - ref
    obj = int(mbs.AddObject(eii.ObjectGenericODE2(
        nodeNumbers=cable.nodes + [tn], forceUserFunction=tc.uf_force,
        jacobianUserFunction=tc.uf_jacobian, massMatrix=tc.initial_mass(q0),
        visualization=eii.VObjectGenericODE2(show=False))))
    return BalanceRopeItems(cable=cable, torsion_node=tn, torsion_object=obj, coupling=tc,
                            element_lengths=le, node_s=np.concatenate([[0.0], np.cumsum(le)]))
