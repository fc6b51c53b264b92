"""The balance rope's torsion object (MODEL.md s.4, Eqs. 12-13, 22-25): everything Exudyn's ANCF
cable lacks, as the vectorised user functions of one ObjectGenericODE2 over [cable nodes...,
torsion node] (or of the whole-rope object, plugin/rope_element.py, which extends it):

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

Evaluation: the closed forms of ``local_forces`` (force) and their exact Jacobians (the
Hessian of the energy, the Jacobians of the damping and of f_qv) on the data of a
``TorsionOperators`` (plugin/torsion_operators.py: Hermite tables, weights, index maps, CSR
pattern, material, chart), compiled by numba (plugin/torsion_kernel.py); Exudyn's force,
Jacobian and rotary-mass callbacks call those kernels. NumPy here: the RBRSD's end torques
(``end_phi_lhs``, two elements), the rotary mass in a rotated chart (``rotary_mass_blocks``:
the kernel scatters unrotated blocks only) and the frozen one of mass_update 'constant', the
section strains and the strain energy (outputs). The tests' truths of the force and the
Jacobian (a NumPy evaluation of the same closed forms, the kinematics.py kernel with its
analytic Hessians, complex steps of ``local_forces``) are in tests/oracles/torsion.py.

Object-local coordinates: cable node i at 6i..6i+5 (r, r'), torsion coordinates at 6n + 2i
(phi_i), 6n + 2i + 1 (phi'_i); ``cable.ancf16_permutation`` maps them to the project's 8-per-node
order [r, phi, r', phi'] (docs/CONVENTIONS.md). Exudyn hands displacements to the user
functions; the nodes' reference coordinates are added here.
Signs: the force returned to Exudyn is the generalized applied force (right-hand side),
-(dU/dq + dD/dq_dot + f_qv); ``TorsionCoupling.internal_force`` keeps the last LHS (object-local)
for the RBRSD stick/slip criterion (the internal twisting torque at an end phi is its row).
"""
from __future__ import annotations

import numpy as np
import exudyn as exu

from ..model import kinematics as kin
from . import torsion_kernel as tk
from .torsion_operators import TorsionOperators
from .split_mass import (check_solver_start, current_accelerations, mass_container,
                         newton_mass_factor)

__all__ = ["TorsionCoupling", "local_forces", "quadratic_velocity_local"]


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
    reads (the compiled kernels of plugin/torsion_kernel.py and the NumPy parts here).
    """

    def __init__(self, element_lengths, ref, Q_bc, Q_d, J_m, zeta_B, n_gauss=5,
                 jacobian_format="csr", mass_update="iteration"):
        self.operators = TorsionOperators.build(element_lengths, Q_bc, Q_d, J_m, zeta_B,
                                                n_gauss)
        self.ref = np.asarray(ref, float).ravel().copy()
        if self.ref.shape != (self.n,):
            raise ValueError(f"ref must have {self.n} entries, got {self.ref.size}")
        self._frame_operators()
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

    def _frame_operators(self):
        """The precomputed operators of the NumPy parts (from the operators' Hermite tables):
        the strain operator B (w = (r', r'', phi'); section strains, strain energy) and the
        frame operator B0 (u = (r', phi)) with its weighted form B0w (rotary mass blocks)."""
        ops = self.operators
        self.B = kin.strain_operator(ops.dN, ops.ddN)        # (ne, ng, 7, 16): w = (r', r'', phi')
        self.B0 = kin.frame_operator(ops.N, ops.dN)          # (ne, ng, 4, 16): u = (r', phi)
        self.B0w = self.B0 * ops.wl[..., None, None]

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
        self._frame_operators()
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

    # ------------------------------------------------------------------ physics
    def lhs(self, q, q_t):
        """dU/dq + dD/dq_t + f_qv (object-local, 8n): the object's left-hand-side force of the
        Eq. 13/25 coupling + torsion energy (engineering eps), its zeta_B damping and the
        Eq. 12/22 rotary f_qv, compiled (torsion_kernel.coupling_force); ValueError for a
        singular frame (r' along the chart's axis, Eq. 8)."""
        return tk.coupling_force(self.operators, np.asarray(q, float) + self.ref,
                                 np.asarray(q_t, float))

    def end_phi_lhs(self, q, q_t):
        """(2,) the rows of ``lhs`` at the phi of the first and last node, from the two end
        elements only, in NumPy (``local_forces``; the RBRSD's internal torque, asked for
        after every step: the whole lhs would cost 400 elements for two numbers)."""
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
            val = (dN[:, j] * ops.wl[e]) @ fp                          # int w_g dN_j fp
            if moving and self.J_m != 0.0:
                val += (N[:, j] * ops.wl[e]) @ fphi
            out[k] = val
        return out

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
        """Applied force -lhs (torsion_kernel.coupling_force); with the split mass also
        -(M_rot(q) - M0) q_tt (plugin/split_mass.py; not part of internal_force)."""
        self.stats["force"] += 1
        try:
            f = tk.coupling_force(self.operators, np.asarray(q, float) + self.ref,
                                  np.asarray(q_t, float))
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
        ``jacobian_format`` (torsion_kernel.coupling_jacobian)."""
        self.stats["jacobian"] += 1
        fM = newton_mass_factor(fODE2, fODE2_t) if self.mass_split else 0.0
        data = tk.coupling_jacobian(self.operators, np.asarray(q, float) + self.ref,
                                    np.asarray(q_t, float), fODE2, fODE2_t, csr_data=True)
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
        """M_rot(q) q_tt (object-local, Eq. 12/22) without assembling M_rot (the compiled
        torsion_kernel.rotary_inertia, in any chart)."""
        acc = np.asarray(q_tt, float)
        if self.J_m == 0.0 or not acc.any():
            return np.zeros(self.n)
        return tk.rotary_inertia(self.operators, np.asarray(q, float) + self.ref, acc)

    def rotary_mass_matrix(self, q):
        """M_rot(q) (n, n) scipy CSR at object-local displacements q (Eq. 12/22)."""
        return self._csr_data(self._rotary_mass_data(q))

    def _rotary_mass_data(self, q):
        """CSR data (nnz,) of M_rot(q): the compiled torsion_kernel.rotary_mass in the paper's
        chart, ``rotary_mass_blocks`` in a rotated one (the kernel scatters unrotated blocks)."""
        if not self.psi:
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
