"""Several balance ropes side by side in the NumPy reference (exuhoist/model/rope_set.py): the hoist
of reference/system.py with N ANCF16LC ropes (MODEL.md s.4) on the same two conveyances.

Coordinates x = [w_L (2n+1), w_R (2n+1), q_B0, q_B1, .., q_B(N-1)]: rope k is the element
chain of its own single-rope scenario (rope_set.rope_scenario: length offset, lay, RBRSD
friction), node-major [r(3), phi, r'(3), phi'] as in system.py; the ropes' blocks follow each
other, so the balance-rope part of x is the node-major vector of all ropes' nodes one rope
after the other (the node order of contact.RopeContact.of_ropes).

Equations (genalpha.DAEModel form, as system.py):
  ropes      the rod3 hoisting ropes of system.py, each conveyance loaded by all balance ropes
             through the attachment multipliers;
  balance    f_k = f_el + f_damp + f_qv - f_grav of each rope (ancf16lc, Eq. 20 with the
             quadratic-velocity terms of Eq. 22), minus the applied contact forces of one
             contact over all ropes (contact.py: each rope with itself and every pair of ropes
             with the same frictionless penalty law and grid broad phase);
  g1, g3     w_L[0] = e(t), w_R[0] = e(t) (Eq. 17);
  rope k     r_k(left end)  = (0,   s(t) - (q_CL - q_CL0), z_k),
             r_k(right end) = (S_c, H - s(t) - (q_CR - q_CR0), z_k)   (MODEL.md s.5),
             z_k the rope's Z offset (rope_set.rope_offsets); rows 2 + 6k .. 7 + 6k of B, so
             rope 0 keeps the rows of system.py.
RBRSD (Eqs. 19, 26-28): Coulomb friction on the 2N end twist angles [L0, R0, L1, R1, ..],
rope k's bound mu_k |T_m|.
The static state of each rope is rope_set.rope_set_states of the set's static solution
(reference.static.solve_static, which solves each rope's single-rope scenario); each
conveyance carries the sum of the ropes' loads.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..model.clearance import set_clearance, set_linking
from ..model.contact import ContactParameters, RopeContact, assemble_blocks
from ..model.kinematics import twist_in_chart
from ..model.mesh import balance_rope_mesh
from ..model.rope_set import rope_offsets, rope_scenario, rope_set_states, static_overlap_message
from ..model.trip import Trip
from .friction import CoulombFriction
from .static import balance_rope_elements
from .system import HoistSystem, InitialState, block_diag

__all__ = ["BalanceRopeSetSystem", "RopeView"]


class RopeView:
    """Rope j of a BalanceRopeSetSystem seen as a single-rope system: ``iB``, ``el``, ``mesh``,
    ``i_endL``, ``i_endR`` and ``set_chart`` / ``set_balance_rope_mesh`` of that rope, every
    other attribute (mass, force, constraints, friction) the whole set's. reference/run.py's
    switch_chart and remesh_loop_following act on one rope through it."""

    def __init__(self, system, j):
        self._system, self.rope = system, j

    def __getattr__(self, name):
        return getattr(self._system, name)

    @property
    def iB(self):
        return self._system.iBs[self.rope]

    @property
    def el(self):
        return self._system.els[self.rope]

    @property
    def mesh(self):
        return self._system.meshes[self.rope]

    @property
    def i_endL(self):
        return self._system.i_ends[self.rope][0]

    @property
    def i_endR(self):
        return self._system.i_ends[self.rope][1]

    def set_chart(self, psi):
        self._system.set_chart(psi, rope=self.rope)

    def set_balance_rope_mesh(self, mesh):
        self._system.set_balance_rope_mesh(mesh, rope=self.rope)


class BalanceRopeSetSystem(HoistSystem):
    """DAEModel of the hoist with a set of balance ropes (module docstring); the arguments of
    HoistSystem. ``iB``, ``el``, ``mesh``, ``i_endL``, ``i_endR`` are rope 0's (the first rope
    of the set, Solution.balance_rope); ``iBs``, ``els``, ``meshes``, ``i_ends`` every rope's;
    ``rope_views`` one RopeView per rope."""

    def __init__(self, scenario, trip=None, static=None, couple_balance_rope=True,
                 quadratic_velocity=True, mass_jacobian=True):
        self.z = rope_offsets(scenario)
        N = self.n_ropes = len(self.z)
        self.rope_scenarios = [rope_scenario(scenario, k) for k in range(N)]
        super().__init__(self.rope_scenarios[0], Trip(scenario) if trip is None else trip,
                         static, couple_balance_rope, quadratic_velocity, mass_jacobian)
        self.scenario = sc = scenario
        self.meshes = [self.mesh] + [balance_rope_mesh(s) for s in self.rope_scenarios[1:]]
        self.els = [self.el] + [balance_rope_elements(s, m)
                                for s, m in zip(self.rope_scenarios[1:], self.meshes[1:])]
        self._f_gravs = [el.gravity_force() for el in self.els]
        nw = self.nw
        off = 2 * nw + np.cumsum([0] + [el.ndof for el in self.els])
        self.iBs = [slice(int(a), int(b)) for a, b in zip(off[:-1], off[1:])]
        self.iBB = slice(int(off[0]), int(off[-1]))      # all ropes' nodes, rope after rope
        self.n = int(off[-1])
        self.i_ends = [(a + np.arange(3), a + 8 * (el.n_nodes - 1) + np.arange(3))
                       for a, el in zip(off[:-1], self.els)]
        self.i_twist = np.concatenate([[L[0] + 3, R[0] + 3] for L, R in self.i_ends])
        ct = sc.contact
        self.contact = (RopeContact.of_ropes([m.node_s for m in self.meshes],
                                             ContactParameters.of_scenario(ct))
                        if ct.enabled else None)
        # constraint matrix B (2 + 6N, n): g1, g3, then left end XYZ, right end XYZ of each rope
        rows, cols = [0, 1], [0, nw]
        for k, (L, R) in enumerate(self.i_ends):
            rows += list(2 + 6 * k + np.arange(6))
            cols += [*L, *R]
        vals = [1.0] * len(rows)
        if self.couple:
            for k in range(N):
                rows += [3 + 6 * k, 6 + 6 * k]
                cols += [nw - 1, 2 * nw - 1]
                vals += [1.0, 1.0]
        self.m = 2 + 6 * N
        self.B = sp.csr_matrix((vals, (rows, cols)), shape=(self.m, self.n))
        self.rope_views = [RopeView(self, j) for j in range(N)]

    # ------------------------------------------------------------------ meshes and charts
    def set_balance_rope_mesh(self, mesh, rope=0):
        """Replace rope ``rope``'s mesh by ``mesh`` with the same node count (loop-following
        remesh of that rope, reference/run.py): its element chain (in its current chart) and
        gravity force are rebuilt, the contact's node arc lengths updated; index sets, B and
        the constraints are unchanged."""
        el = self.els[rope]
        if mesh.n_nodes != el.n_nodes:
            raise ValueError(f"the new mesh has {mesh.n_nodes} nodes, rope {rope} "
                             f"{el.n_nodes}")
        new = balance_rope_elements(self.rope_scenarios[rope], mesh)
        new.set_chart(el.psi)
        self.meshes[rope], self.els[rope] = mesh, new
        self._f_gravs[rope] = new.gravity_force()
        if rope == 0:
            self.mesh, self.el, self._f_grav = mesh, new, self._f_gravs[0]
        if self.contact is not None:
            self.contact.set_arc(np.concatenate([m.node_s for m in self.meshes]))

    def set_chart(self, psi, rope=None):
        """Evaluate rope ``rope``'s frame in chart psi (None: every rope's; kinematics.py
        "Charts"); the caller remaps the state (kinematics.remap_chart)."""
        for k in (range(self.n_ropes) if rope is None else [rope]):
            self.els[k].set_chart(psi)

    # ------------------------------------------------------------------ constraints
    def _c(self, t, order=0):
        """c(t) of g = B x - c(t) (order 0), c_dot (1) or c_ddot (2): system.py's rows of the
        sheave nodes and of one attachment pair, repeated for every rope with its Z offset."""
        c0 = super()._c(t, order)
        c = np.empty(self.m)
        c[:2] = c0[:2]
        for k, z in enumerate(self.z):
            c[2 + 6 * k:8 + 6 * k] = c0[2:8]
            if order == 0:
                c[4 + 6 * k] = c[7 + 6 * k] = z
        return c

    # ------------------------------------------------------------------ DAEModel protocol
    def _contact_nodes(self, q, v):
        """(positions, velocities) (n_all, 3) of all ropes' nodes, rope after rope."""
        X, V = q[self.iBB].reshape(-1, 8), v[self.iBB].reshape(-1, 8)
        return X[:, :3], V[:, :3]

    def mass(self, q, t):
        """M(x, t) = diag(M_L(l_L), M_R(l_R), M_B0(q_B0), .., M_B(N-1)) (rod3; Eq. 22)."""
        (ML, *_), (MR, *_) = self.rope_matrices(t)
        return block_diag((ML, MR, *[el.mass_matrix(q[i]) for el, i in zip(self.els, self.iBs)]))

    def force(self, q, v, t):
        """f = f_int - f_ext: rod3 C w' + K w - F of the hoisting ropes; of each balance rope
        f_el + f_damp + f_qv - f_grav, minus the contact forces on the node positions."""
        (_, CL, KL, FL), (_, CR, KR, FR) = self.rope_matrices(t)
        f = np.empty(self.n)
        f[self.iL] = CL @ v[self.iL] + KL @ q[self.iL] - FL
        f[self.iR] = CR @ v[self.iR] + KR @ q[self.iR] - FR
        for el, i, fg in zip(self.els, self.iBs, self._f_gravs):
            f[i] = self._rope_force(el, q[i], v[i], fg)
        if self.contact is not None:
            Fc = self.contact.forces(*self._contact_nodes(q, v))
            f[self.iBB].reshape(-1, 8)[:, :3] -= Fc      # a view: iBB is one slice
        if not self.couple:
            f[self.i_conv] -= self.P
        return f

    def force_jacobians(self, q, v, t):
        """(K, C) = (df/dq, df/dv), exact, CSR."""
        (_, CL, KL, _), (_, CR, KR, _) = self.rope_matrices(t)
        Ks, Cs = [], []
        for el, i in zip(self.els, self.iBs):
            Kb, Cb = self._rope_jacobians(el, q[i], v[i])
            Ks.append(Kb)
            Cs.append(Cb)
        KB, CB = block_diag(Ks), block_diag(Cs)
        if self.contact is not None:
            self.contact.forces(*self._contact_nodes(q, v))
            blocks = self.contact.jacobian_blocks()
            if blocks is not None:
                nodes, Kx, Kv = blocks
                KB = KB - assemble_blocks(nodes, Kx, 8, KB.shape[0])
                CB = CB - assemble_blocks(nodes, Kv, 8, KB.shape[0])
        return block_diag((KL, KR, KB)), block_diag((CL, CR, CB))

    def mass_jacobian(self, q, acc, t):
        """d(M(q) acc)/dq (the balance ropes' rotary mass depends on q)."""
        Z = sp.csr_matrix((2 * self.nw, 2 * self.nw))
        return block_diag((Z, *[el.inertia_jacobians(q[i], np.zeros(el.ndof), acc[i])[0]
                                for el, i in zip(self.els, self.iBs)]))

    # ------------------------------------------------------------------ friction, state
    def friction_bound(self):
        """(2N,) RBRSD limits mu_k |T_m| of the ends [L0, R0, L1, R1, ..]."""
        return np.repeat([s.rbrsd.mu * abs(s.rbrsd.T_m) for s in self.rope_scenarios], 2)

    def friction(self):
        """CoulombFriction on the 2N end twist angles (RBRSD, Eqs. 19, 26-28)."""
        names = [f"{side} RBRSD{'' if k == 0 else ' ' + str(k)}"
                 for k in range(self.n_ropes) for side in ("left", "right")]
        return CoulombFriction.on_coordinates(self.i_twist, self.n, self.friction_bound(),
                                              names=names)

    def initial_state(self) -> InitialState:
        """Static equilibrium at t = 0 with zero velocities: each rope in its static state
        (rope_set.rope_set_states), its attachment support forces f_el - f_grav giving its load
        on the conveyances, P the sum over the ropes; the hoisting ropes in their rod3 static
        state under M_C g + P (as HoistSystem.initial_state). end_torques, friction_state: (2N,)
        [L0, R0, L1, R1, ..]."""
        st = self.static_solution()
        states = rope_set_states(st, self.scenario)
        if self.contact is not None:
            why = static_overlap_message(states, self.scenario)
            if why:
                import warnings
                warnings.warn(why, stacklevel=2)
        q = np.zeros(self.n)
        P, T = np.zeros(2), []
        for k, (state, el, i, fg) in enumerate(zip(states, self.els, self.iBs, self._f_gravs)):
            qb = np.asarray(state.q, float)
            if qb.shape != (el.ndof,):
                raise ValueError(f"the static state of balance rope {k} does not belong to "
                                 f"its mesh ({qb.size} coordinates, the mesh {el.ndof})")
            support = el.elastic_force(qb) - fg
            nn = el.n_nodes
            P += support[[1, 8 * (nn - 1) + 1]]
            T.extend(support[[3, 8 * (nn - 1) + 3]])
            q[i] = qb
        T = np.array(T)
        l, _, _ = self.lengths(0.0)
        e0 = float(self.trip.excitation(0.0))
        for k, (rope, sl) in enumerate(((self.rope_L, self.iL), (self.rope_R, self.iR))):
            _, _, K, F = rope.constrained(l[k], 0.0, 0.0, e0, 0.0, 0.0)
            F = F.copy()
            F[-1] += P[k]
            q[sl] = np.concatenate([[e0], np.linalg.solve(K, F)])
        self.P = P
        self.q_C0 = q[self.i_conv].copy()
        bound = self.friction_bound()
        fs = np.zeros(T.size, int)
        at_limit = (bound > 0) & (np.abs(np.abs(T) - bound) <= 1e-6 * np.maximum(bound, 1.0))
        fs[at_limit] = np.where(T[at_limit] < 0, 1, -1)
        return InitialState(q, np.zeros(self.n), st, P, self.q_C0.copy(), T, fs)

    def energy(self, q, v, t):
        """Mechanical energy at fixed rope lengths (as HoistSystem.energy, every rope; the
        contact's penalty energy is not included)."""
        (ML, _, KL, FL), (MR, _, KR, FR) = self.rope_matrices(t)
        E = 0.0
        for M, K, F, sl in ((ML, KL, FL, self.iL), (MR, KR, FR, self.iR)):
            E += 0.5 * v[sl] @ (M @ v[sl]) + 0.5 * q[sl] @ (K @ q[sl]) - F @ q[sl]
        for el, i in zip(self.els, self.iBs):
            E += el.kinetic_energy(q[i], v[i]) + el.strain_energy(q[i]) + el.gravity_potential(q[i])
        if not self.couple:
            E -= self.P @ q[self.i_conv]
        return E

    # ------------------------------------------------------------------ outputs
    def attachment_force(self, lam):
        """(2, 3) force of all balance ropes on each conveyance [N], global X, Y, Z: the sum
        over the ropes of the multipliers of their attachment rows (system.py: the rope pulls
        the conveyance with +lam)."""
        lam = np.asarray(lam, float).reshape(-1)
        F = lam[2:].reshape(self.n_ropes, 2, 3)
        return F.sum(axis=0)

    def rope_set_row(self, q, v):
        """(others, clearance) of one output: for ropes 1..N-1 (r (n, 3), phi (n,) in the
        paper's chart, node arc lengths (n,)), and clearance.set_clearance + set_linking of all
        ropes (distances, heights, linking integrals per pair of clearance.rope_pairs)."""
        Rs, others = [], []
        for k, (el, i, m) in enumerate(zip(self.els, self.iBs, self.meshes)):
            X, V = q[i].reshape(-1, 8), v[i].reshape(-1, 8)
            Rs.append(X[:, :3].copy())
            if k:
                others.append((X[:, :3].copy(), twist_in_chart(X, V, el.psi)[0],
                               np.asarray(m.node_s, float).copy()))
        return others, set_clearance(Rs) + (set_linking(Rs),)

    def contact_state(self, q, v):
        """contact.RopeContact.state over all ropes' nodes."""
        return self.contact.state(*self._contact_nodes(q, v))
