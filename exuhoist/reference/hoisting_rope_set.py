"""Separate hoisting ropes in the NumPy reference (exuhoist/model/hoisting_rope_set.py): the hoist of
reference/system.py with N rods per side on each conveyance.

Coordinates x = [w_L0 (2n+1), w_R0 (2n+1), q_B, X_L1 .. X_L(N-1), X_R1 .. X_R(N-1)]: rope 0 of
each side keeps the place (and the conveyance coordinate) of the equivalent rope, ropes
k = 1..N-1 add their nodes w_0..w_2n-1 (X, 2n each); every rope's last node is
w_k(L_k) = q_C - d_k(t) (end compatibility), so in terms of x the rod equation of rope k
(rod3: M w'' + C w' + K w = F, its own length L_k = l + d_k, Q_a/N, rho/N, no end mass) reads

    M x_k'' + C x_k' + K x_k - F - (K e d + C e d_dot + M e d_ddot) = 0,

x_k its nodes with q_C last, e the unit vector of the last node. The conveyances keep their
own mass and load M_C (g - a) with the nominal transport acceleration a = l_ddot. Constraints:
g1, g3 and the attachments as reference/system.py (same rows), then w_0 = e(t) of each extra
rope.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..model.hoisting_rope_set import length_offset_function, rope_count, static_set_displacement
from .rod3 import HoistingRope
from .system import HoistSystem, InitialState, block_diag as _block_diag

__all__ = ["HoistRopeSetSystem"]


class HoistRopeSetSystem(HoistSystem):
    """HoistSystem with hoisting_ropes.tension_balancing = false (module docstring)."""

    separate_ropes = True

    def __init__(self, scenario, *args, **kwargs):
        super().__init__(scenario, *args, **kwargs)
        sc, hr, cv = scenario, scenario.hoisting_ropes, scenario.conveyances
        N = self.n_ropes = rope_count(sc)
        self.M_C = np.array([cv.M_left, cv.M_right])
        self.rods = [[HoistingRope(Qa / N, rho / N, hr.zeta_v, hr.n_elements, sc.g)
                      for _ in range(N)]
                     for Qa, rho in ((hr.Q_a_left, hr.rho_left), (hr.Q_a_right, hr.rho_right))]
        kin = lambda t: (float(self.trip.s(t)), float(self.trip.v(t)),
                         float(self.trip.a(self._ta(t))))
        self.offsets = [[length_offset_function(sc, side, k, kin) for k in range(N)]
                        for side in ("left", "right")]
        nw, n0 = self.nw, self.n
        # global indices of every rope's nodes (last = its side's conveyance coordinate)
        self.rope_index = [[np.arange(nw) + j * nw] for j in range(2)]
        start = n0
        for j in range(2):
            for _ in range(1, N):
                self.rope_index[j].append(np.concatenate([np.arange(start, start + nw - 1),
                                                          [self.i_conv[j]]]))
                start += nw - 1
        self.n = start
        extra_tops = [idx[0] for j in range(2) for idx in self.rope_index[j][1:]]
        rows = np.arange(len(extra_tops)) + self.m
        B = self.B.tocoo()
        self.B = sp.csr_matrix((np.concatenate([B.data, np.ones(len(extra_tops))]),
                                (np.concatenate([B.row, rows]),
                                 np.concatenate([B.col, extra_tops]))),
                               shape=(self.m + len(extra_tops), self.n))
        self.m += len(extra_tops)
        self._sel = [[sp.csr_matrix((np.ones(nw), (np.arange(nw), idx)), shape=(nw, self.n))
                      for idx in side] for side in self.rope_index]

    # ------------------------------------------------------------------ rope matrices
    def set_matrices(self, t):
        """[[(M, C, K, F, (d, d_dot, d_ddot)) of rope k] per side] at t (rod3 sparse, no end
        mass, each rope at its own length l + d_k), cached for the last few times."""
        key = ("set", float(t), self.time_side)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        l, ld, ldd = self.lengths(t)
        out = []
        for j in range(2):
            side = []
            for rod, off in zip(self.rods[j], self.offsets[j]):
                d = off(t)
                side.append((*rod.matrices(l[j] + d[0], ld[j] + d[1], ldd[j] + d[2],
                                           sparse=True), d))
            out.append(side)
        if len(self._cache) > 8:
            self._cache.clear()
        self._cache[key] = out
        return out

    def _conveyance_terms(self, t):
        """(mass (n,), load (n,)) of the two conveyances: M_C on q_C, M_C (g - a) (nominal a)."""
        _, _, ldd = self.lengths(t)
        m, f = np.zeros(self.n), np.zeros(self.n)
        m[self.i_conv] = self.M_C
        f[self.i_conv] = self.M_C * (self.scenario.g - ldd)
        return m, f

    # ------------------------------------------------------------------ DAEModel protocol
    def mass(self, q, t):
        nb = self.el.ndof
        Mb = self.el.mass_matrix(q[self.iB])
        M = _block_diag((sp.csr_matrix((2 * self.nw, 2 * self.nw)), Mb,
                         sp.csr_matrix((self.n - 2 * self.nw - nb,) * 2)))
        for side, sel in zip(self.set_matrices(t), self._sel):
            for (Mk, *_), P in zip(side, sel):
                M = M + P.T @ Mk @ P
        return (M + sp.diags(self._conveyance_terms(t)[0])).tocsr()

    def force(self, q, v, t):
        f = np.zeros(self.n)
        qb, vb = q[self.iB], v[self.iB]
        fb = self._rope_force(self.el, qb, vb, self._f_grav)
        if self.contact is not None:
            nn = self.el.n_nodes
            Fc = self.contact.forces(qb.reshape(nn, 8)[:, :3], vb.reshape(nn, 8)[:, :3])
            fb.reshape(nn, 8)[:, :3] -= Fc
        f[self.iB] = fb
        for side, index in zip(self.set_matrices(t), self.rope_index):
            for (Mk, Ck, Kk, Fk, (d, d_t, d_tt)), idx in zip(side, index):
                fk = Ck @ v[idx] + Kk @ q[idx] - Fk
                fk -= (Kk[:, -1].toarray().ravel() * d + Ck[:, -1].toarray().ravel() * d_t
                       + Mk[:, -1].toarray().ravel() * d_tt)
                np.add.at(f, idx, fk)
        f -= self._conveyance_terms(t)[1]
        if not self.couple:
            f[self.i_conv] -= self.P
        return f

    def force_jacobians(self, q, v, t):
        K, C = super().force_jacobians(q, v, t)       # balance rope block (+ rope 0 blocks)
        nb = self.el.ndof
        pad = sp.csr_matrix((self.n - 2 * self.nw - nb,) * 2)
        Z = sp.csr_matrix((2 * self.nw, 2 * self.nw))
        K = _block_diag((Z, K[2 * self.nw:, 2 * self.nw:], pad))
        C = _block_diag((Z, C[2 * self.nw:, 2 * self.nw:], pad))
        for side, sel in zip(self.set_matrices(t), self._sel):
            for (_, Ck, Kk, _, _), P in zip(side, sel):
                K = K + P.T @ Kk @ P
                C = C + P.T @ Ck @ P
        return K.tocsr(), C.tocsr()

    def mass_jacobian(self, q, acc, t):
        qb = q[self.iB]
        Ka, _ = self.el.inertia_jacobians(qb, np.zeros_like(qb), acc[self.iB])
        nb = self.el.ndof
        return _block_diag((sp.csr_matrix((2 * self.nw, 2 * self.nw)), Ka,
                            sp.csr_matrix((self.n - 2 * self.nw - nb,) * 2)))

    def _c(self, t, order=0):
        c = super()._c(t, order)
        e = (self.trip.excitation, self.trip.excitation_rate,
             self.trip.excitation_acceleration)[order]
        te = self._ta(t) if order == 2 else t
        return np.concatenate([c, np.full(self.m - c.size, float(e(te)))])

    # ------------------------------------------------------------------ state, outputs
    def initial_state(self) -> InitialState:
        """The equivalent rope's initial state (balance rope, P, RBRSD), the hoisting ropes
        replaced by the static split of the set (hoisting_rope_set.static_set_displacement)
        under M_C g + P on each conveyance."""
        base = super().initial_state()
        q = np.zeros(self.n)
        q[:base.q.size] = base.q
        l, _, _ = self.lengths(0.0)
        e0 = float(self.trip.excitation(0.0))
        for j in range(2):
            KF = [rod.matrices(l[j] + off(0.0)[0], 0.0, 0.0)[2:]
                  for rod, off in zip(self.rods[j], self.offsets[j])]
            ws, _ = static_set_displacement(KF, e0, [off(0.0)[0] for off in self.offsets[j]],
                                            self.M_C[j] * self.scenario.g + base.P[j])
            for w, idx in zip(ws, self.rope_index[j]):
                q[idx] = w
        self.q_C0 = q[self.i_conv].copy()
        return InitialState(q, np.zeros(self.n), base.static, base.P, self.q_C0.copy(),
                            base.end_torques, base.friction_state)

    def rope_tensions(self, q, v, t):
        """(2 ends, 2 sides, N) tensions [N] of every rope at the sheave and at the conveyance
        (exuhoist/model/tension.py on each rope's own nodal w = x_k - d e, at its own length)."""
        from ..model.tension import rope_end_tensions
        hr = self.scenario.hoisting_ropes
        l, ld, _ = self.lengths(t)
        out = np.zeros((2, 2, self.n_ropes))
        for j in range(2):
            for k, (rod, off, idx) in enumerate(zip(self.rods[j], self.offsets[j],
                                                    self.rope_index[j])):
                d = off(t)
                w, w_t = q[idx].copy(), v[idx].copy()
                w[-1] -= d[0]
                w_t[-1] -= d[1]
                out[:, j, k] = rope_end_tensions(w, w_t, l[j] + d[0], ld[j] + d[1], rod.Q_a,
                                                 hr.zeta_v)
        return out

    def energy(self, q, v, t):
        raise NotImplementedError("the energy of separate hoisting ropes is not built")
