"""FEMLC: a linear longitudinal-torsional coupled rod FEM (paper Fig. 4 reference).

Independent of exuhoist (imports only NumPy/SciPy). The tensioned rope of the paper's Fig. 4:
a vertical rope of length L hangs from the sheave (x = 0, top) with an end mass M at x = L;
x is the reference arc length, downward. Unknowns: the longitudinal displacement u(x, t)
(positive DOWNWARD) and the twist angle phi(x, t) (right-handed about the downward rope axis,
the same sense as ANCF16LC's phi about its tangent r'/|r'| of a rope hanging in -Y).

Linear coupled rod (Costello, symmetrised as in the paper's Eq. 25):

    axial force     N   = Q_a u' + Q_bc phi'
    twisting moment M_t = Q_bc u' + Q_d phi'          Q_bc = (Q_b + Q_c)/2

    rho u_tt  = N'  + rho g
    I_p phi_tt = M_t'                                 I_p = 2 J_m (polar rotary inertia / length)

Boundary conditions (the SAME on all three models of validation notebook 3):
  top  x = 0: u = e(t) = A0 sin(omega t) (sheave excitation, e positive downward), phi = 0;
  bottom x = L: M u_tt = -N + M g (end mass, translation only);
                M_t = 0: the bottom twist is FREE (the end mass does not resist rotation and
                has no rotary inertia), so the stretch drives an end twist.

Discretisation: n_el three-node quadratic Lagrange elements (nodes at 0, le/2, le), 2 dofs per
node ordered [u, phi]; element stiffness kron(int N'^T N', [[Q_a, Q_bc], [Q_bc, Q_d]]) and
consistent mass kron(int N^T N, diag(rho, I_p)), integrated in closed form. Gravity (rho g
per length, M g on the end mass) gives a static pre-stretch; the problem is linear, so the
dynamic response superposes on it (the time integration simply starts from the static state
with gravity kept in the load).

Time integration: Newmark average acceleration (trapezoidal rule, beta = 1/4, gamma = 1/2),
unconditionally stable and non-dissipative; the prescribed top dof uses the exact e, e_dot,
e_ddot. Initial state: the static equilibrium (e(0) = 0) and
  start="rest":   the rope at rest, only the top node moves with e_dot(0) = A0 omega;
  start="sheave": the whole rope moving with the sheave, u_dot = e_dot(0) (at rest relative
                  to the sheave: no velocity jump at the top).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

__all__ = ["RopeParams", "FEMLC", "FEMLCResult"]


@dataclass
class RopeParams:
    """Fig. 4 tensioned rope: Table 1 stiffnesses, 50 m, 10 t end mass. SI units.
    J_m per bending axis (default rho d^2/16, d = 0.04 m); polar I_p = 2 J_m."""
    L: float = 50.0
    rho: float = 6.42
    M: float = 10000.0
    Q_a: float = 1.097e8
    Q_b: float = 2.371e5
    Q_c: float = 2.301e5
    Q_d: float = 2.751e3
    d: float = 0.04
    J_m: float | None = None
    g: float = 9.81

    @property
    def Q_bc(self):
        return 0.5 * (self.Q_b + self.Q_c)

    @property
    def I_p(self):
        Jm = self.rho * self.d ** 2 / 16.0 if self.J_m is None else self.J_m
        return 2.0 * Jm

    @property
    def EA_released(self):
        """Axial stiffness with the twist free (M_t = 0): Q_a - Q_bc^2 / Q_d."""
        return self.Q_a - self.Q_bc ** 2 / self.Q_d

    def static_end(self):
        """Closed-form static end stretch and twist (M_t = 0 along the whole rope statically):
        u(L) = (M g L + rho g L^2 / 2) / EA_released, phi(L) = -Q_bc / Q_d u(L)."""
        uL = (self.M * self.g * self.L + 0.5 * self.rho * self.g * self.L ** 2) / self.EA_released
        return uL, -self.Q_bc / self.Q_d * uL


@dataclass
class FEMLCResult:
    t: np.ndarray
    u: np.ndarray          # (nt, n_nodes) total longitudinal displacement [m], positive down
    phi: np.ndarray        # (nt, n_nodes) twist angle [rad]
    u_static: np.ndarray   # (n_nodes,)
    phi_static: np.ndarray

    @property
    def u_end(self):
        """Dynamic end displacement u(L, t) - u_static(L) [m]."""
        return self.u[:, -1] - self.u_static[-1]

    @property
    def phi_end(self):
        """Dynamic end twist phi(L, t) - phi_static(L) [rad]."""
        return self.phi[:, -1] - self.phi_static[-1]


# closed-form integrals of the quadratic Lagrange functions on [0, le] (nodes 0, le/2, le)
_NN = np.array([[4.0, 2.0, -1.0], [2.0, 16.0, 2.0], [-1.0, 2.0, 4.0]]) / 30.0   # * le
_DD = np.array([[7.0, -8.0, 1.0], [-8.0, 16.0, -8.0], [1.0, -8.0, 7.0]]) / 3.0  # / le
_N1 = np.array([1.0, 4.0, 1.0]) / 6.0                                             # * le


class FEMLC:
    """Coupled longitudinal-torsional rod FEM of the Fig. 4 tensioned rope (module docstring)."""

    def __init__(self, params: RopeParams | None = None, n_el: int = 20):
        self.p = p = params or RopeParams()
        self.n_el = int(n_el)
        self.n_nodes = 2 * self.n_el + 1
        self.ndof = 2 * self.n_nodes
        self.le = p.L / self.n_el
        self.x = np.linspace(0.0, p.L, self.n_nodes)
        C = np.array([[p.Q_a, p.Q_bc], [p.Q_bc, p.Q_d]])
        R = np.diag([p.rho, p.I_p])
        Ke = np.kron(_DD / self.le, C)
        Me = np.kron(_NN * self.le, R)
        fe = np.kron(_N1 * self.le, np.array([p.rho * p.g, 0.0]))
        K = np.zeros((self.ndof, self.ndof))
        Mm = np.zeros((self.ndof, self.ndof))
        f = np.zeros(self.ndof)
        for e in range(self.n_el):
            s = slice(4 * e, 4 * e + 6)        # nodes 2e, 2e+1, 2e+2
            K[s, s] += Ke
            Mm[s, s] += Me
            f[s] += fe
        Mm[-2, -2] += p.M                      # end mass on the bottom u
        f[-2] += p.M * p.g
        self.K, self.M, self.f_grav = K, Mm, f
        self.pres = np.array([0, 1])           # top u (prescribed e(t)), top phi (clamped)
        self.free = np.arange(2, self.ndof)

    # ------------------------------------------------------------------ statics / modes
    def static(self):
        """Static pre-stretch under gravity with the top held at u = phi = 0: (u, phi) nodal."""
        fr = self.free
        q = np.zeros(self.ndof)
        q[fr] = np.linalg.solve(self.K[np.ix_(fr, fr)], self.f_grav[fr])
        return q[0::2].copy(), q[1::2].copy()

    def natural_frequencies(self, n=None):
        """Angular natural frequencies [rad/s] of the rope with top clamped (u = phi = 0)."""
        fr = self.free
        w2 = sla.eigh(self.K[np.ix_(fr, fr)], self.M[np.ix_(fr, fr)], eigvals_only=True)
        w = np.sqrt(np.maximum(w2, 0.0))
        return w if n is None else w[:n]

    # ------------------------------------------------------------------ dynamics
    def simulate(self, A0=0.01, omega=2 * np.pi * 1.8, t_end=20.0, h=1e-3, start="rest",
                 output_every=1):
        """Newmark average-acceleration response to e(t) = A0 sin(omega t) from the static state."""
        if start not in ("rest", "sheave"):
            raise ValueError("start must be 'rest' or 'sheave'")
        fr, pr = self.free, self.pres
        K, M, f = self.K, self.M, self.f_grav
        Kff, Kfp = K[np.ix_(fr, fr)], K[np.ix_(fr, pr)]
        Mff, Mfp = M[np.ix_(fr, fr)], M[np.ix_(fr, pr)]
        e = lambda t: np.array([A0 * np.sin(omega * t), 0.0])
        ed = lambda t: np.array([A0 * omega * np.cos(omega * t), 0.0])
        edd = lambda t: np.array([-A0 * omega ** 2 * np.sin(omega * t), 0.0])

        u_s, phi_s = self.static()
        q = np.zeros(self.ndof)
        q[0::2], q[1::2] = u_s, phi_s
        v = np.zeros(self.ndof)
        if start == "rest":
            v[pr] = ed(0.0)
        else:
            v[0::2] = ed(0.0)[0]
        x, xd = q[fr].copy(), v[fr].copy()
        # initial acceleration of the free dofs from the equations of motion
        a = np.linalg.solve(Mff, f[fr] - Kff @ x - Kfp @ e(0.0) - Mfp @ edd(0.0))
        c0 = 4.0 / h ** 2
        lu = sla.lu_factor(Kff + c0 * Mff)
        nsteps = int(round(t_end / h))
        if abs(nsteps * h - t_end) > 1e-9 * max(1.0, t_end):
            raise ValueError("t_end must be a multiple of h")
        ts, us, ps = [0.0], [q[0::2].copy()], [q[1::2].copy()]
        qf = q.copy()
        for k in range(1, nsteps + 1):
            t = k * h
            rhs = f[fr] - Kfp @ e(t) - Mfp @ edd(t) + Mff @ (c0 * x + (4.0 / h) * xd + a)
            x_new = sla.lu_solve(lu, rhs)
            a_new = c0 * (x_new - x) - (4.0 / h) * xd - a
            xd = xd + 0.5 * h * (a + a_new)
            x, a = x_new, a_new
            if k % output_every == 0 or k == nsteps:
                qf[fr] = x
                qf[pr] = e(t)
                ts.append(t)
                us.append(qf[0::2].copy())
                ps.append(qf[1::2].copy())
        return FEMLCResult(np.array(ts), np.array(us), np.array(ps), u_s, phi_s)
