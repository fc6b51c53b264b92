"""The whole ANCF16LC balance rope as ONE Exudyn user-function object, on a fixed or an axially
moving mesh (exuhoist/model/moving_mesh.py).

Why not Exudyn's ObjectANCFCable: its element length is a constant parameter and its mass
matrix is precomputed, while a mesh whose loop nodes stay with the loop needs element lengths
that change in time, convective inertia terms and material strain rates in the damping. The
compiled kernel (plugin/rope_kernel.py) evaluates the cable's own strain measures and Gauss
rules (axial eps = |r'| - 1 on 5 points, curvature (r' x r'')/|r'|^2 on 3) together with the
coupling, torsion and rotary inertia of TorsionCoupling, so on a fixed mesh the object is the
same discretisation as the native cable plus the torsion object (tests: forces and Jacobians
equal to round-off).

Equations (MODEL.md s.4), LHS form M q_ddot + f = 0 with the Exudyn force callback returning -f:
  * strain energies, damping, rotary f_qv: rope_kernel (Eq. 12-13, 22-25);
  * translational inertia: constant element mass rho int N^T N ds in the object's massMatrix
    (with the rotary M_rot(q0): the split mass of plugin/split_mass.py) and, on a moving mesh,
    the convective terms C q_dot + K q of rope_kernel.moving_mesh_inertia and the remainder
    (M(L(t)) - M(L0)) q_ddot of the elements whose length changes;
  * gravity: rho g int N ds on r_Y (rope_kernel.gravity_vector).
On a moving mesh the rotary inertia keeps the form of the fixed mesh (M_rot(q) on the nodal
accelerations, f_qv on the material rates); its convective terms are left out. They are of
order J_m c_dot^2 kappa^2 on the bending moments (against EI kappa') and J_p c_dot^2 / Q_d on
the torsion: for the paper's rope at 6 m/s round the 1.25 m bend about 5e-4 and 2e-5 of the
elastic terms they join.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..model import kinematics as kin
from . import rope_kernel as rk
from .lu_pattern import pad_zeros
from .torsion_coupling import TorsionCoupling
from .split_mass import (check_solver_start, current_accelerations, mass_container,
                         newton_mass_factor)

__all__ = ["RopeElement"]


class RopeElement(TorsionCoupling):
    """Callbacks of the whole-rope object (module docstring). ``motion``: a MeshMotion (its
    mesh = the current mesh at c_ref) or None for a fixed mesh. The inherited parts (pattern,
    rotary mass, charts, end torques, section strains) work as in TorsionCoupling."""

    def __init__(self, element_lengths, ref, Q_a, Q_bc, Q_d, EI, rho, g, J_m, zeta_B,
                 mass_update="step", motion=None):
        super().__init__(element_lengths, ref, Q_bc, Q_d, J_m, zeta_B, mass_update=mass_update)
        self.Q_a, self.EI, self.rho, self.g = float(Q_a), float(EI), float(rho), float(g)
        self.motion = motion
        self.pad_pattern = False   # True: Jacobian zeros as lu_pattern.PAD (the LU's analysis kept)
        self._rates_t, self._rates = None, None
        self._gravity, self._moving, self._plan = None, None, None
        self._stale = np.zeros(0, int)
        self._mv_scatter = None            # (mv, pos, src) of _moving_scatter
        self._wg = kin.gauss_legendre(self.xi.size)[1]
        self._L0 = self.le.copy()          # element lengths of the translational M0
        self._Mt0 = self._translational_mass_data(self.le)
        self.mass_split = True

    # ------------------------------------------------------------------ mesh
    def set_element_lengths(self, element_lengths):
        """New element lengths (same count): the inherited operators and the cached rates;
        the translational M0 is re-based with the next ``rebase_mass``."""
        super().set_element_lengths(element_lengths)
        self._rates_t, self._gravity, self._plan = None, None, None
        self._stale = np.zeros(0, int)

    def set_motion(self, motion):
        """A new mesh motion (after a re-split): its mesh's element lengths become the
        current ones; M0 must then be re-based (``rebase_mass``)."""
        self.motion = motion
        self.set_element_lengths(motion.mesh.element_lengths if motion is not None else self.le)

    def rates(self, t):
        """MeshRates at t (cached per t), with the time-only terms: the moving mesh's inertia
        blocks and gravity; a fixed mesh: the current lengths, no motion."""
        if self._rates_t == t:
            return self._rates
        if self.motion is None:
            z = np.zeros(self.ne)
            from ..model.moving_mesh import MeshRates
            self._rates, self._rates_t, self._moving = MeshRates(self.le, z, z, z, z), t, None
            if self._gravity is None:
                self._gravity = self._gravity_lhs(self.le)
            return self._rates
        if self._plan is None:
            self._plan_motion()
        r = self.motion.rates(t)
        tr, st, ge, Ps, Ks, We = self._plan
        if tr.size:
            self._update_operators(tr, r.L)
            g_new = rk.gravity_vector(r.L[tr], self.rho, self.g)
            fe = np.zeros((tr.size, 16))
            fe[:, 1::4] = g_new - ge
            self._gravity = self._gravity + np.bincount(
                self.idx[tr].ravel(), weights=fe.ravel(), minlength=self.n)
            self._plan = (tr, st, g_new, Ps, Ks, We)
        c, cd, cdd = self.motion.travel(t)
        blocks = []
        if st.size and (cd != 0.0 or cdd != 0.0):
            w = We[:, None, None]
            blocks.append((st, w * cd * (Ps - np.swapaxes(Ps, 1, 2)),
                           w * cdd * Ps - (w * cd) ** 2 * Ks))
        if tr.size:
            C, K = rk.moving_mesh_inertia(r.L[tr], self.rho, r.s_a_dot[tr], r.L_dot[tr],
                                          r.s_a_ddot[tr], r.L_ddot[tr])
            blocks.append((tr, C, K))
        self._moving = None
        if blocks:
            self._moving = tuple(np.concatenate(x) for x in zip(*blocks))
        self._rates, self._rates_t = r, t
        return r

    def motion_cache(self) -> dict:
        """The moving mesh's gravity vector and its transition elements' last gravity terms:
        ``rates`` updates the vector by the change of those terms at every new time, so it
        is a running sum whose last bits depend on the run's history (a checkpoint keeps it;
        ``set_motion_cache``). Empty on a fixed mesh or before the first ``rates``."""
        if self.motion is None or self._plan is None:
            return {}
        return dict(rope_gravity=self._gravity.copy(), rope_gravity_transition=self._plan[2].copy())

    def set_motion_cache(self, state):
        """Take back ``motion_cache`` (after ``set_motion``): the resumed run adds the same
        terms to the same sum as the uninterrupted one."""
        if self.motion is None or "rope_gravity" not in state:
            return
        if self._plan is None:
            self._plan_motion()
        tr, st, ge, Ps, Ks, We = self._plan
        g, ge_new = (np.array(state[k], float) for k in ("rope_gravity", "rope_gravity_transition"))
        if g.shape != self._gravity.shape or ge_new.shape != ge.shape:
            raise ValueError("resume: the checkpoint's moving-mesh gravity does not fit the mesh")
        self._gravity = g
        self._plan = (tr, st, ge_new, Ps, Ks, We)

    def forget_time(self):
        """Forget the mesh rates, inertia blocks and mass remainder cached for the current t
        (the trip's forcing at t changed: the left and right limits at a jump of its
        acceleration)."""
        super().forget_time()
        self._rates_t = None

    def _plan_motion(self):
        """Split the elements of the moving mesh: transition elements (their length changes,
        all terms per step) and steady moving ones (constant length, node rate w c_dot:
        C = w c_dot (P_B - P_B^T), K = w c_ddot P_B - (w c_dot)^2 K_BB, from blocks computed
        once here); gravity of the reference lengths."""
        m = self.motion
        w = m.weights
        tr = np.flatnonzero(w[1:] != w[:-1])
        st = np.flatnonzero((w[1:] == w[:-1]) & (w[:-1] != 0))
        L = m.mesh.element_lengths
        M, Ps, Ks = rk.kinetic_matrices(L[st], self.rho, np.ones(st.size), np.zeros(st.size))
        self._gravity = self._gravity_lhs(L)
        ge = rk.gravity_vector(L[tr], self.rho, self.g)
        self._plan = (tr, st, ge, Ps, Ks, w[st])

    def _update_operators(self, elements, L):
        """Hermite operators of the inherited parts for the elements whose length changed
        (the Gauss-point values and weights the rotary mass and the end torques use, written
        to the shared torsion_operators.TorsionOperators; the strain and frame operators of
        the NumPy parts are refreshed by ``_refresh_operators`` when asked for)."""
        ops = self.operators
        le = ops.le.copy()
        le[elements] = L[elements]
        ops.le = le
        N, dN, ddN = kin.hermite(le[elements], ops.xi)
        ops.N[elements], ops.dN[elements], ops.ddN[elements] = N, dN, ddN
        ops.wl[elements] = le[elements, None] * self._wg[None, :]
        self._stale = elements if self._stale.size == 0 else np.union1d(self._stale, elements)

    def _refresh_operators(self):
        """The inherited strain / frame operators (B, B0, B0w) of the elements whose length
        changed."""
        el = self._stale
        if el.size == 0:
            return
        N, dN, ddN, wl = self._N[el], self._dN[el], self._ddN[el], self.wl[el]
        self.B[el] = kin.strain_operator(dN, ddN)
        self.B0[el] = B0 = kin.frame_operator(N, dN)
        self.B0w[el] = B0 * wl[..., None, None]
        self._stale = np.zeros(0, int)

    def end_phi_lhs(self, q, q_t, t=None):
        """(2,) the phi rows of the LHS at the first and last node from the two end elements
        (the RBRSD's internal torque; rope_kernel on those elements, with the mesh rates of
        time t when they move)."""
        ends = np.array([0, self.ne - 1])
        x = np.asarray(q, float) + self.ref
        v = np.asarray(q_t, float)
        r = self._rates if (t is None or t == self._rates_t) else self.rates(t)
        sad = None if r is None else r.s_a_dot[ends]
        Ld = None if r is None else r.L_dot[ends]
        L = self.le[ends] if r is None else r.L[ends]
        fe = rk.element_forces(x, v, self.idx[ends], L, self._params(), sad, Ld, self._R,
                               kin.Z_TOL)
        return np.array([fe[0, 3], fe[1, 11]])

    def section_strains(self, q, xi=None):
        self._refresh_operators()
        return super().section_strains(q, xi)

    def strain_energy(self, q):
        self._refresh_operators()
        return super().strain_energy(q)

    def rotary_mass_blocks(self, q):
        self._refresh_operators()
        return super().rotary_mass_blocks(q)

    # ------------------------------------------------------------------ translational part
    def _r_blocks(self, S):
        """(ne, 16, 16) blocks S (ne, 4, 4) (x) I3 on the r components (dof 4 m + c)."""
        Ke = np.zeros((self.ne, 16, 16))
        for c in range(3):
            Ke[:, c::4, c::4] = S
        return Ke

    def _translational_mass_data(self, L):
        return self._data(self._r_blocks(rk.element_mass(L, self.rho)))

    def _gravity_lhs(self, L):
        fe = np.zeros((self.ne, 16))
        fe[:, 1::4] = rk.gravity_vector(L, self.rho, self.g)
        return np.bincount(self.idx.ravel(), weights=fe.ravel(), minlength=self.n)


    def kinetic_energy(self, q, q_t, t=0.0):
        """Translational kinetic energy 1/2 rho int |material velocity|^2 ds of the state
        (object-local q, q_t) at time t on the (moving) mesh (Eq. 12, without J_m)."""
        r = self.rates(t)
        M, P, Kg = rk.kinetic_matrices(r.L, self.rho, r.s_a_dot, r.L_dot)
        x = (np.asarray(q, float) + self.ref)[self.idx].reshape(self.ne, 4, 4)[:, :, :3]
        v = np.asarray(q_t, float)[self.idx].reshape(self.ne, 4, 4)[:, :, :3]
        return float(0.5 * np.einsum("emc,emn,enc->", v, M, v)
                     + np.einsum("emc,emn,enc->", v, P, x)
                     + 0.5 * np.einsum("emc,emn,enc->", x, Kg, x))

    # ------------------------------------------------------------------ split mass
    def _mass_remainder(self, q, t):
        """CSR data of M(q, t) - M0: rotary M_rot(q) - M_rot(q0) and translational
        M(L(t)) - M(L0) (mass_update 'step': once per t)."""
        if self._dM is None or self.mass_update == "iteration" or t != self._mass_t:
            dM = np.zeros(self.nnz)
            if self.J_m > 0:
                dM += self._rotary_mass_data(q) - self._M0
            L = self.rates(t).L
            el = np.flatnonzero(L != self._L0)
            if el.size:
                d = rk.element_mass(L[el], self.rho) - rk.element_mass(self._L0[el], self.rho)
                Ke = np.zeros((el.size, 16, 16))
                for c in range(3):
                    Ke[:, c::4, c::4] = d
                pos = self._inv.reshape(self.ne, 256)[el].ravel()
                np.add.at(dM, pos, Ke.ravel())
            self._dM, self._mass_t = dM, t
            self.stats["mass_evaluations"] = self.stats.get("mass_evaluations", 0) + 1
        return self._dM

    def rebase_mass(self, mbs, obj, q=None, t=None, data=None, L0=None):
        """M0 = M_rot(q) + M(L(t)) written to the object's constant massMatrix (before every
        solver (re)initialisation: Exudyn's initial accelerations see M0 only). A resumed run
        passes the bases its solver had instead: the rotary CSR data and the element lengths
        L0 of the translational part."""
        if data is not None:
            self._M0 = np.asarray(data, float).copy()
            if self._M0.shape != (self.nnz,):
                raise ValueError(f"rotary mass base: {self.nnz} CSR entries needed, got "
                                 f"{self._M0.size}")
            L = self.le if L0 is None else np.asarray(L0, float)
        else:
            L = self.rates(t).L if t is not None else self.le
            self._M0 = self._rotary_mass_data(np.asarray(q, float)) if self.J_m > 0 else \
                np.zeros(self.nnz)
        self._L0 = np.asarray(L, float).copy()
        self._Mt0 = self._translational_mass_data(self._L0)
        self._dM, self._mass_t, self._ltg = None, None, None
        mbs.SetObjectParameter(obj, "massMatrix",
                               mass_container(self._csr_data(self._M0 + self._Mt0)))

    def mass_base(self):
        """The split mass's base in use, as ``rebase_mass(data=..., L0=...)`` takes it back:
        "data", the rotary CSR data of M0, and "L0", the element lengths of its translational
        part."""
        return {"data": np.array(self._M0, float), "L0": self._L0.copy()}

    def initial_mass(self, q):
        """exu MatrixContainer of M0 = M_rot(q) + M(L) for the object's creation."""
        self._M0 = self._rotary_mass_data(np.asarray(q, float)) if self.J_m > 0 else \
            np.zeros(self.nnz)
        return mass_container(self._csr_data(self._M0 + self._Mt0))

    # ------------------------------------------------------------------ callbacks
    def _params(self):
        return (self.Q_a, self.coupling_factor * self.Q_bc, self.Q_d, self.EI, self.zeta_B,
                self.J_m)

    def lhs_total(self, q, q_t, t=0.0):
        """Object-local LHS force without the mass term: strain energies + damping + f_qv
        (kernel) + gravity + the moving mesh's inertia terms."""
        r = self.rates(t)
        x = np.asarray(q, float) + self.ref
        v = np.asarray(q_t, float)
        f = rk.force_vector(x, v, self.idx, r.L, self._params(), r.s_a_dot, r.L_dot, self._R,
                            kin.Z_TOL)
        f += self._gravity
        if self._moving is not None:
            mv, C, K = self._moving
            rk.add_moving_mesh_forces(f, C, K, mv, self.idx, x, v)
        return f

    def uf_force(self, mbs, t, itemNumber, q, q_t):
        self.stats["force"] += 1
        try:
            f = self.lhs_total(q, q_t, t)
        except ValueError:   # frame singular in a diverging Newton iterate: let Newton fail
            if not self.nan_on_singular:
                raise
            f = np.full(self.n, np.nan)
        self.internal_force = f
        check_solver_start(mbs, t, self.mass_base_time, "the balance rope",
                           "rebase_rotary_mass(mbs, rope_items, t)")
        acc = current_accelerations(mbs, self._object_ltg(mbs, itemNumber))
        if acc.any():
            dM = self._mass_remainder(q, t)
            if np.any(dM):
                if self._dM_csr is None or self._dM_csr[0] is not dM:
                    self._dM_csr = (dM, self._csr_data(dM))
                return -f - self._dM_csr[1] @ acc
        return -f

    def _moving_scatter(self, mv):
        """(pos, src): the CSR data positions of the moving-mesh inertia blocks (x I3 on r) of
        the elements mv, in the order of the element blocks (element, row, column), and for
        each the entry of the (len(mv), 4, 4) blocks it takes; kept while mv stays."""
        cached = self._mv_scatter
        if cached is not None and np.array_equal(cached[0], mv):
            return cached[1], cached[2]
        mv = np.asarray(mv, int)
        if np.unique(mv).size != mv.size:
            raise ValueError("moving-mesh inertia: an element listed twice")
        k, m, c, n = np.meshgrid(np.arange(mv.size), np.arange(4), np.arange(3), np.arange(4),
                                 indexing="ij")
        e, i, j = mv[k], 4 * m + c, 4 * n + c
        order = np.lexsort((j.ravel(), i.ravel(), e.ravel()))
        pos = self._inv[(256 * e + 16 * i + j).ravel()[order]]
        src = (16 * k + 4 * m + n).ravel()[order]
        self._mv_scatter = (mv.copy(), pos, src)
        return pos, src

    def uf_jacobian(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        self.stats["jacobian"] += 1
        r = self.rates(t)
        x = np.asarray(q, float) + self.ref
        v = np.asarray(q_t, float)
        try:
            data, _ = rk.jacobian_csr_data(x, v, self.idx, r.L, self._params(), fODE2, fODE2_t,
                                           self._inv, self.nnz, r.s_a_dot, r.L_dot, self._R,
                                           kin.Z_TOL)
        except ValueError:   # singular frame in a diverging iterate: the force callback fails
            if not self.nan_on_singular:
                raise
            data = np.full(self.nnz, np.nan)
        if self._moving is not None:
            mv, C, K = self._moving
            pos, src = self._moving_scatter(mv)
            blocks = (fODE2 * K + fODE2_t * C).ravel()
            data += np.bincount(pos, weights=blocks[src], minlength=self.nnz)
        fM = newton_mass_factor(fODE2, fODE2_t)
        if fM:
            dM = self._mass_remainder(q, t)
            if np.any(dM):
                data = data + fM * dM
        if self.pad_pattern:
            pad_zeros(data)
        return sp.csr_matrix((data, self._indices, self._indptr), shape=(self.n, self.n))
