"""NumPy reference ANCF16LC balance-rope elements (MODEL.md s.4; paper Eqs. 10-16, 22-25).

Global coordinates q: node-major, 8 per node [r(3), phi, r'(3), phi'], element e on nodes e, e+1
(docs/CONVENTIONS.md). Sign convention of every force returned here: it appears on the
left-hand side of

    M(q) q_dd + f_qv(q, q_d) + f_damp(q, q_d) + f_el(q) = f_grav + constraint forces,

so f_el = dU/dq, f_damp = dD/dq_d (D the dissipation function) and f_grav = dW_grav/dq.

Quadrature: ``n_gauss`` Gauss-Legendre points per element (default 5). Five points integrate
the Green axial energy Q_a eps^2 (degree 8 in xi) and the constant translational mass
(degree 6) exactly; the torsion and bending terms are rational in xi and are integrated
approximately with the same points.

Bending damping: the paper's zeta_B EI kappa_dot delta kappa is not differentiable at kappa = 0.
Here the dissipation function uses the regularised rate
    kappa_dot_r = d(kappa^2)/dt / (2 sqrt(kappa^2 + kappa0^2)),
smooth for any state, objective (no damping of rigid motion; it does not depend on phi), equal
to kappa_dot when kappa >> kappa0 (U-loop) and vanishing like kappa^2/kappa0^2 on a straight rope.
"""
import numpy as np
import scipy.sparse as sp

from ..model import kinematics as kin


class BalanceRopeElements:
    """Chain of ANCF16LC elements with vectorised global assembly (scipy.sparse CSR).

    element_lengths (ne,) [m]; Q_a [N], Q_b, Q_c [N m], Q_d, EI [N m^2]; rho [kg/m];
    J_m [kg m] rotary inertia per bending axis (default rho d^2/16, d = 0.04 m); zeta_B [s];
    g [m/s^2] (gravity -g e_Y); axial 'green' | 'engineering'; kappa0 [1/m] bending-damping
    regularisation (module docstring).
    """

    def __init__(self, element_lengths, Q_a, Q_b, Q_c, Q_d, EI, rho, J_m=None, zeta_B=0.0,
                 g=9.81, axial="green", n_gauss=5, kappa0=1e-3, d=0.04):
        if axial not in kin.AXIAL:
            raise ValueError(f"axial must be one of {kin.AXIAL}, got {axial!r}")
        le = np.asarray(element_lengths, float).ravel()
        if le.size == 0 or np.any(le <= 0):
            raise ValueError("element_lengths must be positive")
        self.le = le
        self.ne = le.size
        self.n_nodes = self.ne + 1
        self.ndof = 8 * self.n_nodes
        self.Q_a, self.Q_b, self.Q_c, self.Q_d, self.EI = map(float, (Q_a, Q_b, Q_c, Q_d, EI))
        self.Q_bc = 0.5 * (self.Q_b + self.Q_c)
        self.rho = float(rho)
        self.J_m = self.rho * d * d / 16.0 if J_m is None else float(J_m)
        self.zeta_B, self.g, self.axial = float(zeta_B), float(g), axial
        self.kappa0 = float(kappa0)
        self.n_gauss = int(n_gauss)

        xi, wg = kin.gauss_legendre(self.n_gauss)
        self.xi = xi
        self.N, self.dN, self.ddN = kin.hermite(le, xi)
        self.B = kin.strain_operator(self.dN, self.ddN)       # (ne, ng, 7, 16)
        self.B0 = kin.frame_operator(self.N, self.dN)         # (ne, ng, 4, 16)
        self.S = kin.position_operator(self.N)                # (ne, ng, 4, 16)
        self.wl = le[:, None] * wg[None, :]                   # (ne, ng) quadrature weights * le
        self.Bw = self.B * self.wl[..., None, None]
        self.B0w = self.B0 * self.wl[..., None, None]
        self.dofs = 8 * np.arange(self.ne)[:, None] + np.arange(16)[None, :]

        rows = np.broadcast_to(self.dofs[:, :, None], (self.ne, 16, 16)).ravel()
        cols = np.broadcast_to(self.dofs[:, None, :], (self.ne, 16, 16)).ravel()
        keys, self._inv = np.unique(rows * self.ndof + cols, return_inverse=True)
        self._indices = (keys % self.ndof).astype(np.int32)
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(keys // self.ndof,
                                                                  minlength=self.ndof))]).astype(np.int32)
        self.nnz = keys.size

        St = self.S[..., :3, :]
        self.M_trans_e = self.rho * np.einsum("eg,egci,egcj->eij", self.wl, St, St)
        fg = np.zeros((self.ne, self.n_gauss, 4))
        fg[..., 1] = -self.rho * self.g
        self._f_grav = self.assemble_vector(np.einsum("eg,egc,egci->ei", self.wl, fg, self.S))
        self.D = kin.constitutive_matrix(self.Q_a, self.Q_bc, self.Q_d, self.EI)
        self.psi = 0.0     # chart of phi (kinematics.py "Charts"); set_chart

    def set_chart(self, psi):
        """Evaluate the frame in chart psi: every element function sees r, r' rotated into the
        chart (kinematics.to_chart) and its vectors/matrices are rotated back, so only the
        meaning of phi changes (kinematics.remap_chart carries a state across)."""
        self.psi = float(psi)
        self._fi_cache = None

    # ---------------------------------------------------------------- assembly helpers
    def assemble_vector(self, fe):
        """Global vector from element vectors fe (ne, 16)."""
        return np.bincount(self.dofs.ravel(), weights=np.asarray(fe).ravel(), minlength=self.ndof)

    def assemble_matrix(self, Ke):
        """Global CSR matrix from element matrices Ke (ne, 16, 16) (precomputed pattern)."""
        data = np.bincount(self._inv, weights=np.asarray(Ke).ravel(), minlength=self.nnz)
        return sp.csr_matrix((data, self._indices, self._indptr), shape=(self.ndof, self.ndof))

    def element_coordinates(self, q):
        """qe (ne, 16) from global q (ndof,)."""
        q = np.asarray(q, float)
        if q.shape != (self.ndof,):
            raise ValueError(f"q must have shape ({self.ndof},), got {q.shape}")
        return q[self.dofs]

    def _qe(self, q):
        """Element coordinates in the chart (r, r' rotated into it)."""
        return kin.to_chart(self.element_coordinates(q), self.psi)

    def _w(self, q):
        return np.einsum("egij,ej->egi", self.B, self._qe(q))

    def _u(self, q):
        return np.einsum("egij,ej->egi", self.B0, self._qe(q))

    def _map_vec(self, Bw, fw):
        """Assembled vector of chart element forces sum_g Bw^T fw (rotated back)."""
        return self.assemble_vector(kin.from_chart_vector(np.einsum("egki,egk->ei", Bw, fw),
                                                          self.psi))

    def _map_mat(self, Bw_left, Kw, B_right):
        """Assembled matrix of chart element blocks sum_g Bw^T Kw B (rotated back)."""
        X = np.matmul(np.swapaxes(Bw_left, -1, -2), Kw)            # (ne, ng, 16, k)
        ne, ng, _, k = X.shape
        X = X.transpose(0, 2, 1, 3).reshape(ne, 16, ng * k)
        Y = B_right.reshape(ne, ng * B_right.shape[2], 16)
        return self.assemble_matrix(kin.from_chart_blocks(X @ Y, self.psi))

    # ---------------------------------------------------------------- configurations
    def node_arclength(self):
        """Arc-length coordinate of the nodes in the reference configuration (n_nodes,)."""
        return np.concatenate([[0.0], np.cumsum(self.le)])

    def straight_coordinates(self, direction=(1.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0),
                             stretch=1.0, twist_rate=0.0, phi0=0.0):
        """q of a straight rope: r = origin + stretch x e, r' = stretch e, phi = phi0 + twist_rate x."""
        e = np.asarray(direction, float)
        e = e / np.linalg.norm(e)
        x = self.node_arclength()
        q = np.zeros((self.n_nodes, 8))
        q[:, 0:3] = np.asarray(origin, float) + stretch * x[:, None] * e
        q[:, 3] = phi0 + twist_rate * x
        q[:, 4:7] = stretch * e
        q[:, 7] = twist_rate
        return q.ravel()

    # ---------------------------------------------------------------- elastic part (Eq. 13, 25)
    def strain_energy(self, q):
        """U = sum_e le int W dxi."""
        W = kin.local_energy_density(self._w(q), self.Q_a, self.Q_bc, self.Q_d, self.EI,
                                     self.axial, order=0)
        return float(np.sum(self.wl * W))

    def elastic_force(self, q):
        """f_el = dU/dq (Eq. 25)."""
        _, dW = kin.local_energy_density(self._w(q), self.Q_a, self.Q_bc, self.Q_d, self.EI,
                                         self.axial, order=1)
        return self._map_vec(self.Bw, dW)

    def elastic_force_and_stiffness(self, q):
        """(f_el, K = d f_el / dq as CSR), exact tangent."""
        _, dW, d2W = kin.local_energy_density(self._w(q), self.Q_a, self.Q_bc, self.Q_d, self.EI,
                                              self.axial, order=2)
        return self._map_vec(self.Bw, dW), self._map_mat(self.Bw, d2W, self.B)

    def stiffness(self, q):
        return self.elastic_force_and_stiffness(q)[1]

    def strains(self, q, order=0):
        """kinematics.Strains at the Gauss points (grad/hess over element coordinates if order>0)."""
        return kin.strains(self.element_coordinates(q), self.le, self.xi, self.axial, order,
                           psi=self.psi)

    def section_forces(self, q, xi=None):
        """Axial force N = Q_a eps + Q_bc tau [N] and twisting moment M_t = Q_bc eps + Q_d tau [N m],
        each (ne, npts), at the Gauss points (default; x = x_node[e] + xi_g le[e]) or at xi in [0, 1]."""
        if xi is None:
            s = kin.local_strains(self._w(q), self.axial, 0)
            e, t = s[..., 0], s[..., 1]
        else:
            st = kin.strains(self.element_coordinates(q), self.le, xi, self.axial, 0, psi=self.psi)
            e, t = st.eps, st.tau
        return self.Q_a * e + self.Q_bc * t, self.Q_bc * e + self.Q_d * t

    def gauss_arclength(self):
        """Reference arc length of the Gauss points (ne, n_gauss)."""
        return self.node_arclength()[:-1, None] + self.xi[None, :] * self.le[:, None]

    # ---------------------------------------------------------------- gravity (Eq. 14)
    def gravity_force(self):
        """f_grav = int S_t^T rho (0, -g, 0) dx (constant)."""
        return self._f_grav.copy()

    def gravity_potential(self, q):
        return -float(self._f_grav @ np.asarray(q, float))

    # ---------------------------------------------------------------- inertia (Eq. 12, 22)
    def kinetic_energy(self, q, qd):
        qd = np.asarray(qd, float)
        return 0.5 * float(qd @ (self.mass_matrix(q) @ qd))

    def _frame_inertia(self, a, order):
        """kinematics.frame_inertia(a, J_m, order) as a tuple (M_u, dM_u, ddM_u up to order),
        memoised on the last r' field: one iteration matrix asks for it up to three times
        (mass matrix, inertia force, inertia Jacobians) at the same q."""
        key = (self.J_m, a.shape, a.tobytes())
        c = getattr(self, "_fi_cache", None)
        if c is None or c[0] != key or c[1] < order:
            out = kin.frame_inertia(a, self.J_m, order)
            out = (out,) if order == 0 else tuple(out)
            self._fi_cache = c = (key, order, out)
        return c[2]

    def mass_matrix(self, q):
        """M(q) = rho int S_t^T S_t + int B0^T M_u(r') B0 (kinematics.frame_inertia)."""
        a = self._u(q)[..., :3]
        Mu = self._frame_inertia(a, 0)[0]
        X = np.matmul(np.swapaxes(self.B0w, -1, -2), Mu)
        Me = self.M_trans_e + kin.from_chart_blocks(np.einsum("egik,egkj->eij", X, self.B0), self.psi)
        return self.assemble_matrix(Me)

    def _qv_local(self, u, ud, udd, jac):
        """Rotary inertia force M_u udd + f_qv in u-space and its Jacobians (u-space)."""
        a, ad = u[..., :3], ud[..., :3]
        if jac:
            Mu, dM, ddM = self._frame_inertia(a, 2)
        else:
            Mu, dM = self._frame_inertia(a, 1)[:2]
        Mdot = np.einsum("...kij,...k->...ij", dM, ad)
        X = np.einsum("...mij,...j->...mi", dM, ud)                 # X[m, i] = (dM_m ud)_i
        c = np.einsum("...mi,...i->...m", X, ud)                    # ud^T dM_m ud
        f = np.einsum("...ij,...j->...i", Mdot, ud)
        f[..., :3] -= 0.5 * c
        if udd is not None:
            f = f + np.einsum("...ij,...j->...i", Mu, udd)
        if not jac:
            return f
        Jd = Mdot.copy()
        Jd[..., :, :3] += np.swapaxes(X, -1, -2)
        Jd[..., :3, :] -= X
        Ja = np.einsum("...nkij,...k,...j->...in", ddM, ad, ud)
        Ja[..., :3, :] -= 0.5 * np.einsum("...nilj,...l,...j->...in", ddM, ud, ud)
        if udd is not None:
            Ja += np.einsum("...nij,...j->...in", dM, udd)
        return f, Ja, Jd

    def quadratic_velocity_force(self, q, qd):
        """f_qv(q, qd) = dM/dt qd - d/dq (1/2 qd^T M qd): the Lagrangian terms Eq. 20 omits."""
        f = self._qv_local(self._u(q), self._u(qd), None, False)
        return self._map_vec(self.B0w, f)

    def inertia_force(self, q, qd, qdd):
        """M(q) qdd + f_qv(q, qd)."""
        fe = np.einsum("eij,ej->ei", self.M_trans_e, self.element_coordinates(qdd))
        f = self._qv_local(self._u(q), self._u(qd), self._u(qdd), False)
        return self._map_vec(self.B0w, f) + self.assemble_vector(fe)

    def inertia_jacobians(self, q, qd, qdd):
        """(d/dq, d/dqd) of M(q) qdd + f_qv(q, qd) as CSR (d/dqdd is mass_matrix(q))."""
        _, Ja, Jd = self._qv_local(self._u(q), self._u(qd), self._u(qdd), True)
        return (self._map_mat(self.B0w, Ja, self.B0[..., :3, :]),
                self._map_mat(self.B0w, Jd, self.B0))

    # ---------------------------------------------------------------- damping (Eq. 13, 23)
    def _rate_operators(self, w, order):
        """Strain-rate operators J (..., 3, 7) for (eps, tau, kappa_r) and their w-derivatives."""
        s, ds, d2s = kin.local_strains(w, self.axial, 2)
        S = np.sqrt(np.maximum(s[..., 2], 0.0) + self.kappa0 ** 2)
        J = ds.copy()
        J[..., 2, :] = ds[..., 2, :] / (2 * S[..., None])
        if order == 1:
            return J, None
        H = d2s.copy()
        dk = ds[..., 2, :]
        H[..., 2, :, :] = (d2s[..., 2, :, :] / (2 * S[..., None, None])
                     - dk[..., :, None] * dk[..., None, :] / (4 * S ** 3)[..., None, None])
        return J, H

    def dissipation(self, q, qd):
        """D = 1/2 zeta_B int sdot^T D sdot, sdot = (eps_dot, tau_dot, kappa_dot_r)."""
        J, _ = self._rate_operators(self._w(q), 1)
        sd = np.einsum("...si,...i->...s", J, self._w(qd))
        return 0.5 * self.zeta_B * float(np.sum(self.wl * np.einsum("...s,st,...t->...", sd, self.D, sd)))

    def damping_force(self, q, qd):
        """f_damp = dD/dqd = zeta_B int J^T D J qd (Eq. 13, 23)."""
        J, _ = self._rate_operators(self._w(q), 1)
        sd = np.einsum("...si,...i->...s", J, self._w(qd))
        sig = self.zeta_B * sd @ self.D
        return self._map_vec(self.Bw, np.einsum("...si,...s->...i", J, sig))

    def damping_jacobians(self, q, qd):
        """(d f_damp/dq, d f_damp/dqd = C(q), Eq. 23) as CSR."""
        J, H = self._rate_operators(self._w(q), 2)
        wd = self._w(qd)
        sd = np.einsum("...si,...i->...s", J, wd)
        zD = self.zeta_B * self.D
        sig = sd @ zD
        DJ = np.einsum("st,...ti->...si", zD, J)
        C = np.einsum("...si,...sj->...ij", J, DJ)
        Hw = np.einsum("...sij,...j->...si", H, wd)                 # d sdot_s / dw
        Kq = np.einsum("...s,...sij->...ij", sig, H) + np.einsum("...si,...sj->...ij", DJ, Hw)
        return self._map_mat(self.Bw, Kq, self.B), self._map_mat(self.Bw, C, self.B)

    # ---------------------------------------------------------------- outputs
    def frames(self, q):
        """t, n, b (ne, n_gauss, 3) at the Gauss points."""
        u = np.einsum("egij,ej->egi", self.B0, self.element_coordinates(q))
        return kin.frame(u[..., :3], u[..., 3], self.psi)
