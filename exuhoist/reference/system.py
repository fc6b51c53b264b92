"""The whole coupled hoist as one DAE for the NumPy reference (MODEL.md s.1-6, paper Eqs. 17-20).

Coordinates x = [w_L (2n+1), w_R (2n+1), q_B (8 n_nodes)]:
  w_L, w_R  hoisting-rope nodal displacements (rod3.HoistingRope, positive DOWN, relative to the
            rigid hoisting motion); the last entry is the conveyance, q_CL = w_L[2n],
            q_CR = w_R[2n] (``end_mass`` = the conveyance mass, MODEL.md s.3);
  q_B       balance rope, ANCF16LC, node-major [r(3), phi, r'(3), phi'] (docs/CONVENTIONS.md).

Equations (genalpha.DAEModel form  M(x,t) xdd + f(x, xd, t) + G^T lam = W_T^T lam_T):
  ropes      f = C(t) w' + K(t) w - F(t), matrices of rod3 with l(t) from the Trip:
             left rope pays IN:  l = l_L0 - s, l_dot = -v, l_ddot = -a (rod3: l_dot > 0 pays out),
             right rope pays OUT: l = l_R0 + s, l_dot = +v, l_ddot = +a;
  balance    f = f_el + f_damp + f_qv - f_grav (ancf16lc; f_qv the quadratic-velocity terms of
             the q-dependent rotary mass, Eq. 22, which the paper's Eq. 20 omits);
  g1, g3     w_L[0] = e(t), w_R[0] = e(t)  (sheave excitation, same sign, Eq. 17);
  g5..g7     r_B(left end)  = (0,   s(t) - (q_CL - q_CL0), 0)        (MODEL.md s.5),
  g8..g10    r_B(right end) = (S_c, H - s(t) - (q_CR - q_CR0), 0),
             q_C0 the conveyances' displacements in the t = 0 static state, so that at t = 0
             the attachments are where the balance-rope static solve put them. The Y rows
             contain +q_C, so the balance-rope end force enters the conveyance rows through
             G^T lam (the rope hanging below pulls the conveyance down).
All constraints are linear, g = B x - c(t): G = B (constant), constraint_dt = -c_dot,
constraint_acc_rhs = c_ddot (exact).
RBRSD (Eqs. 19, 26-28): Coulomb friction on the two end twist angles, bound mu |T_m|
(``friction()``).

``couple_balance_rope=False`` (a test/diagnostic mode): the balance-rope ends follow the rigid
hoisting motion only (no q_C in g6, g9) and each conveyance carries instead the constant static
balance-rope load P of the t = 0 state; the hoisting ropes are then exactly the rod3 model.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..model.contact import ContactParameters, RopeContact, assemble_blocks
from ..model.mesh import balance_rope_mesh
from ..model.trip import Trip
from .friction import CoulombFriction
from .rod3 import HoistingRope, natural_frequencies
from .static import balance_rope_elements, solve_static

__all__ = ["HoistSystem", "InitialState", "resonance_crossings", "first_frequency", "block_diag"]


def block_diag(blocks):
    """Block-diagonal CSR of square sparse blocks by concatenating their CSR arrays (cheaper
    than scipy.sparse.block_diag, which goes through COO)."""
    data, indices, indptr = [], [], [np.zeros(1, np.int64)]
    off = nnz = 0
    for b in blocks:
        b = b.tocsr() if sp.issparse(b) else sp.csr_matrix(b)
        data.append(b.data)
        indices.append(b.indices.astype(np.int64) + off)
        indptr.append(b.indptr[1:].astype(np.int64) + nnz)
        off += b.shape[0]
        nnz += b.indptr[-1]
    return sp.csr_matrix((np.concatenate(data), np.concatenate(indices), np.concatenate(indptr)),
                         shape=(off, off))


class InitialState:
    """Static state at t = 0 (see HoistSystem.initial_state)."""

    def __init__(self, q, v, static, P, q_C0, end_torques, friction_state):
        self.q, self.v, self.static = q, v, static
        self.P = P                      # (2,) balance-rope load on each conveyance, downward [N]
        self.q_C0 = q_C0                # (2,) conveyance static displacements [m]
        self.end_torques = end_torques  # (2,) static RBRSD torque on the rope ends [N m]
        self.friction_state = friction_state  # (2,) genalpha codes: 0 stick, +-1 slip


class HoistSystem:
    """DAEModel of the coupled hoist (module docstring).

    HoistSystem(scenario, trip=None, static=None, couple_balance_rope=True,
                quadratic_velocity=True, mass_jacobian=True)
      trip     object with s, v, a, excitation, excitation_rate, excitation_acceleration
               (default exuhoist.model.trip.Trip(scenario)); l(t) = l_0 -/+ s(t);
      static   a StaticSolution of the balance rope (default: reference.static.solve_static);
      quadratic_velocity=False drops f_qv (Eq. 22's dM/dt terms), mass_jacobian=False drops
      d(M acc)/dq from the iteration matrix (both to measure whether they matter: for the
      paper's J_m = 6.4e-4 kg m they change the state by less than the Newton tolerance).
    Call initial_state() before integrating (it sets q_C0 and P used by the constraints).
    """

    mass_constant = False
    separate_ropes = False      # hoisting_ropes.tension_balancing = false: HoistRopeSetSystem

    def __init__(self, scenario, trip=None, static=None, couple_balance_rope=True,
                 quadratic_velocity=True, mass_jacobian=True):
        self.scenario = sc = scenario
        self.trip = Trip(scenario) if trip is None else trip
        hr, cv = sc.hoisting_ropes, sc.conveyances
        if not hr.tension_balancing and not self.separate_ropes:
            raise ValueError("separate hoisting ropes (hoisting_ropes.tension_balancing = "
                             "false): use reference.hoisting_rope_set.HoistRopeSetSystem")
        self.rope_L = HoistingRope(hr.Q_a_left, hr.rho_left, hr.zeta_v, hr.n_elements, sc.g,
                                   end_mass=cv.M_left)
        self.rope_R = HoistingRope(hr.Q_a_right, hr.rho_right, hr.zeta_v, hr.n_elements, sc.g,
                                   end_mass=cv.M_right)
        self.mesh = balance_rope_mesh(sc)
        self.el = balance_rope_elements(sc, self.mesh)
        self.nw = self.rope_L.ndof
        nw, nb = self.nw, self.el.ndof
        self.n = 2 * nw + nb
        self.iL, self.iR, self.iB = slice(0, nw), slice(nw, 2 * nw), slice(2 * nw, 2 * nw + nb)
        self.i_top = np.array([0, nw])                     # sheave nodes
        self.i_conv = np.array([nw - 1, 2 * nw - 1])       # q_CL, q_CR
        nn = self.el.n_nodes
        self.i_endL = 2 * nw + np.arange(3)                # r of the left end node
        self.i_endR = 2 * nw + 8 * (nn - 1) + np.arange(3)
        self.i_twist = np.array([2 * nw + 3, 2 * nw + 8 * (nn - 1) + 3])   # phi at both ends
        self.couple = bool(couple_balance_rope)
        self.use_qv = bool(quadratic_velocity)
        self.use_mass_jacobian = bool(mass_jacobian)
        if not mass_jacobian:
            self.mass_jacobian = None                     # genalpha: absent -> zero
        self._static = static
        self.q_C0 = np.zeros(2)
        self.P = np.zeros(2)
        self._f_grav = self.el.gravity_force()
        ct = sc.contact
        self.contact = (RopeContact(self.mesh.node_s, ContactParameters.of_scenario(ct))
                        if ct.enabled else None)
        self._cache = {}
        self.time_side = 0          # -1: read the trip acceleration as its left limit (run.py)
        # constraint matrix B (8, n): rows g1, g3, left end XYZ, right end XYZ
        rows = [0, 1, 2, 3, 4, 5, 6, 7]
        cols = [0, nw, *self.i_endL, *self.i_endR]
        vals = [1.0] * 8
        if self.couple:
            rows += [3, 6]
            cols += [nw - 1, 2 * nw - 1]
            vals += [1.0, 1.0]
        self.B = sp.csr_matrix((vals, (rows, cols)), shape=(8, self.n))
        self.m = 8

    def set_balance_rope_mesh(self, mesh):
        """Replace the balance-rope mesh by ``mesh`` with the same node count (loop-following
        remesh, reference/run.py): rebuilds the element chain and its gravity force; all
        index sets, B and the constraints are unchanged (the nodes keep their numbers)."""
        if mesh.n_nodes != self.el.n_nodes:
            raise ValueError(f"the new mesh has {mesh.n_nodes} nodes, the system "
                             f"{self.el.n_nodes}")
        self.mesh = mesh
        psi = self.el.psi
        self.el = balance_rope_elements(self.scenario, mesh)
        self.el.set_chart(psi)
        self._f_grav = self.el.gravity_force()
        if self.contact is not None:
            self.contact.set_arc(mesh.node_s)

    def set_chart(self, psi):
        """Evaluate the balance rope's frame in chart psi (kinematics.py "Charts"); the caller
        remaps the state (kinematics.remap_chart)."""
        self.el.set_chart(psi)

    # ------------------------------------------------------------------ kinematics of the trip
    def _ta(self, t):
        """Time at which the piecewise-constant trip acceleration is read: t, or just before t
        when ``time_side = -1`` (the left limit, for a step that ends on a jump of a(t))."""
        return t - 1e-9 * max(1.0, abs(t)) if self.time_side < 0 else t

    def lengths(self, t):
        """(l, l_dot, l_ddot) of the left and right ropes at t, each (2,)."""
        tr, sp_ = self.trip, self.scenario.trip
        s, v, a = float(tr.s(t)), float(tr.v(t)), float(tr.a(self._ta(t)))
        return (np.array([sp_.l_left_0 - s, sp_.l_right_0 + s]), np.array([-v, v]),
                np.array([-a, a]))

    def rope_matrices(self, t):
        """rod3 (M, C, K, F) of both ropes at t (sparse), cached for the last few times."""
        key = (float(t), self.time_side)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        l, ld, ldd = self.lengths(t)
        out = (self.rope_L.matrices(l[0], ld[0], ldd[0], sparse=True),
               self.rope_R.matrices(l[1], ld[1], ldd[1], sparse=True))
        if len(self._cache) > 8:
            self._cache.clear()
        self._cache[key] = out
        return out

    def _c(self, t, order=0):
        """c(t) of g = B x - c(t) (order 0), c_dot (1) or c_ddot (2)."""
        tr, geo = self.trip, self.scenario.geometry
        c = np.zeros(8)
        if order == 0:
            e, s = float(tr.excitation(t)), float(tr.s(t))
            c[[0, 1]] = e
            c[3] = s + (self.q_C0[0] if self.couple else 0.0)
            c[5] = geo.S_c
            c[6] = geo.H - s + (self.q_C0[1] if self.couple else 0.0)
        elif order == 1:
            c[[0, 1]] = float(tr.excitation_rate(t))
            v = float(tr.v(t))
            c[3], c[6] = v, -v
        else:
            ta = self._ta(t)
            c[[0, 1]] = float(tr.excitation_acceleration(ta))
            a = float(tr.a(ta))
            c[3], c[6] = a, -a
        return c

    # ------------------------------------------------------------------ DAEModel protocol
    def mass(self, q, t):
        """M(x, t) = diag(M_L(l_L), M_R(l_R), M_B(q_B)) (rod3 with end masses; Eq. 22)."""
        (ML, *_), (MR, *_) = self.rope_matrices(t)
        return block_diag((ML, MR, self.el.mass_matrix(q[self.iB])))

    def _rope_force(self, el, qb, vb, f_grav):
        """One balance rope's f_el + f_damp + f_qv - f_grav (MODEL.md Eq. 22 without contact;
        f_qv dropped with quadratic_velocity=False)."""
        fb = el.elastic_force(qb) - f_grav
        if el.zeta_B:
            fb += el.damping_force(qb, vb)
        if self.use_qv:
            fb += el.quadratic_velocity_force(qb, vb)
        return fb

    def _rope_jacobians(self, el, qb, vb):
        """(K, C) of _rope_force: d/dq and d/dv, exact, CSR (C zero without damping and f_qv)."""
        _, Kb = el.elastic_force_and_stiffness(qb)
        Cb = None
        if el.zeta_B:
            Kd, Cb = el.damping_jacobians(qb, vb)
            Kb = Kb + Kd
        if self.use_qv:
            Kq, Cq = el.inertia_jacobians(qb, vb, np.zeros_like(vb))
            Kb = Kb + Kq
            Cb = Cq if Cb is None else Cb + Cq
        return Kb, (sp.csr_matrix(Kb.shape) if Cb is None else Cb)

    def force(self, q, v, t):
        """f = f_int - f_ext (rod3: C w' + K w - F; balance rope: f_el + f_damp + f_qv - f_grav)."""
        (_, CL, KL, FL), (_, CR, KR, FR) = self.rope_matrices(t)
        f = np.empty(self.n)
        f[self.iL] = CL @ v[self.iL] + KL @ q[self.iL] - FL
        f[self.iR] = CR @ v[self.iR] + KR @ q[self.iR] - FR
        qb, vb = q[self.iB], v[self.iB]
        fb = self._rope_force(self.el, qb, vb, self._f_grav)
        if self.contact is not None:      # applied contact forces on the node positions
            nn = self.el.n_nodes
            Fc = self.contact.forces(qb.reshape(nn, 8)[:, :3], vb.reshape(nn, 8)[:, :3])
            fb.reshape(nn, 8)[:, :3] -= Fc
        f[self.iB] = fb
        if not self.couple:
            f[self.i_conv] -= self.P
        return f

    def force_jacobians(self, q, v, t):
        """(K, C) = (df/dq, df/dv), exact, CSR."""
        (_, CL, KL, _), (_, CR, KR, _) = self.rope_matrices(t)
        qb, vb = q[self.iB], v[self.iB]
        Kb, Cb = self._rope_jacobians(self.el, qb, vb)
        if self.contact is not None:
            nn = self.el.n_nodes
            self.contact.forces(qb.reshape(nn, 8)[:, :3], vb.reshape(nn, 8)[:, :3])
            blocks = self.contact.jacobian_blocks()
            if blocks is not None:
                nodes, Kx, Kv = blocks
                Kb = Kb - assemble_blocks(nodes, Kx, 8, Kb.shape[0])
                Cb = Cb - assemble_blocks(nodes, Kv, 8, Kb.shape[0])
        return block_diag((KL, KR, Kb)), block_diag((CL, CR, Cb))

    def mass_jacobian(self, q, acc, t):
        """d(M(q) acc)/dq (only the balance rope's rotary mass depends on q)."""
        qb = q[self.iB]
        Ka, _ = self.el.inertia_jacobians(qb, np.zeros_like(qb), acc[self.iB])
        Z = sp.csr_matrix((2 * self.nw, 2 * self.nw))
        return block_diag((Z, Ka))

    def constraint(self, q, t):
        """g1, g3, g5-g10 (module docstring)."""
        return self.B @ q - self._c(t, 0)

    def constraint_jacobian(self, q, t):
        return self.B

    def constraint_dt(self, q, t):
        """partial g / partial t = -c_dot(t) (exact)."""
        return -self._c(t, 1)

    def constraint_acc_rhs(self, q, v, t):
        """c with g_ddot = G acc - c: here c = c_ddot(t) (linear constraints)."""
        return self._c(t, 2)

    # ------------------------------------------------------------------ friction, state
    def friction_bound(self):
        rb = self.scenario.rbrsd
        return rb.mu * abs(rb.T_m)

    def friction(self):
        """CoulombFriction on the two end twist angles (RBRSD, Eqs. 19, 26-28)."""
        return CoulombFriction.on_coordinates(self.i_twist, self.n, self.friction_bound(),
                                              names=["left RBRSD", "right RBRSD"])

    def static_solution(self):
        if self._static is None:
            self._static = solve_static(self.scenario)
        return self._static

    def initial_state(self) -> InitialState:
        """Static equilibrium at t = 0 with zero velocities.

        Balance rope: reference.static.solve_static; its attachment support forces
        f_support = f_el - f_grav at the end dofs give the downward load P on each conveyance
        (P = support force on the rope, Y component). Hoisting ropes: rod3 static solve
        (v = a = 0, w_0 = e(0)) with M_C g + P on the conveyance node. Sets self.q_C0, self.P.
        """
        st = self.static_solution()
        qb = np.asarray(st.balance_rope.q, float)
        if qb.shape != (self.el.ndof,):
            raise ValueError("the static solution does not belong to this scenario's mesh")
        support = self.el.elastic_force(qb) - self._f_grav
        P = np.array([support[self.i_endL[1] - 2 * self.nw], support[self.i_endR[1] - 2 * self.nw]])
        l, _, _ = self.lengths(0.0)
        e0 = float(self.trip.excitation(0.0))
        q = np.zeros(self.n)
        for k, (rope, sl) in enumerate(((self.rope_L, self.iL), (self.rope_R, self.iR))):
            _, _, K, F = rope.constrained(l[k], 0.0, 0.0, e0, 0.0, 0.0)
            F = F.copy()
            F[-1] += P[k]
            q[sl] = np.concatenate([[e0], np.linalg.solve(K, F)])
        q[self.iB] = qb
        self.P = P
        self.q_C0 = q[self.i_conv].copy()
        T = np.array([support[self.i_twist[0] - 2 * self.nw],
                      support[self.i_twist[1] - 2 * self.nw]])
        bound = self.friction_bound()
        # static RBRSD state: an end at its limit torque is slipping (torque = -bound sign(w))
        fs = np.zeros(2, int)
        at_limit = (bound > 0) & (np.abs(np.abs(T) - bound) <= 1e-6 * max(bound, 1.0))
        fs[at_limit] = np.where(T[at_limit] < 0, 1, -1)
        return InitialState(q, np.zeros(self.n), st, P, self.q_C0.copy(), T, fs)

    # ------------------------------------------------------------------ energies (tests)
    def energy(self, q, v, t):
        """Mechanical energy at fixed rope lengths (v = a = 0): kinetic + strain + gravity
        potential of ropes, conveyances and balance rope (for the conservation check)."""
        (ML, _, KL, FL), (MR, _, KR, FR) = self.rope_matrices(t)
        E = 0.0
        for M, K, F, sl in ((ML, KL, FL, self.iL), (MR, KR, FR, self.iR)):
            E += 0.5 * v[sl] @ (M @ v[sl]) + 0.5 * q[sl] @ (K @ q[sl]) - F @ q[sl]
        qb, vb = q[self.iB], v[self.iB]
        E += (self.el.kinetic_energy(qb, vb) + self.el.strain_energy(qb)
              + self.el.gravity_potential(qb))
        if not self.couple:
            E -= self.P @ q[self.i_conv]
        return E


# ---------------------------------------------------------------------- resonance estimate
def first_frequency(scenario, side, t, trip=None, include_balance_rope_mass=True):
    """First longitudinal circular frequency [rad/s] of the left (side 0) or right (1) hoisting
    rope at time t (rod3.natural_frequencies at l(t), v = 0). With include_balance_rope_mass the
    end mass is M_C + rho_B x (hanging balance-rope branch carried by that conveyance), the
    branch from the attachment to the loop at s_loop(t) = (l_B - H)/2 + s(t) (axially stiff:
    it moves with the conveyance in the rope's first mode)."""
    tr = Trip(scenario) if trip is None else trip
    hr, cv, br, geo = scenario.hoisting_ropes, scenario.conveyances, scenario.balance_rope, \
        scenario.geometry
    s = float(tr.s(t))
    s_loop = 0.5 * (br.length - geo.H) + s
    if side == 0:
        l, Qa, rho, M = scenario.trip.l_left_0 - s, hr.Q_a_left, hr.rho_left, cv.M_left
        branch = s_loop
    else:
        l, Qa, rho, M, branch = (scenario.trip.l_right_0 + s, hr.Q_a_right, hr.rho_right,
                                 cv.M_right, br.length - s_loop)
    if include_balance_rope_mass:
        M = M + br.rho * branch
    return float(natural_frequencies(l, Qa, rho, M, hr.n_elements, 1)[0])


def resonance_crossings(scenario, include_balance_rope_mass=True, n_samples=2000):
    """Times [s] at which the excitation k v(t) / R crosses each rope's first natural frequency
    along the trip (MODEL.md s.1, s.8): dict {"left": [...], "right": [...]}."""
    from scipy.optimize import brentq
    tr = Trip(scenario)
    sh = scenario.sheave
    T = tr.duration
    out = {}
    for side, name in ((0, "left"), (1, "right")):
        d = lambda t: sh.k * float(tr.v(t)) / sh.R - first_frequency(
            scenario, side, t, tr, include_balance_rope_mass)
        ts = np.linspace(0.0, T, n_samples + 1)
        ds = np.array([d(t) for t in ts])
        idx = np.flatnonzero(np.sign(ds[1:]) * np.sign(ds[:-1]) < 0)
        out[name] = [float(brentq(d, ts[i], ts[i + 1], xtol=1e-6)) for i in idx]
    return out
