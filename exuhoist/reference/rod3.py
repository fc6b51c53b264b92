"""Variable-length 3-node rod element of a hoisting rope (MODEL.md s.3, paper Eqs. 1-6).

Coordinates and signs (docs/CONVENTIONS.md): x from the sheave contact point downward,
0 <= x <= l(t); w(x,t) the dynamic longitudinal displacement, positive DOWNWARD, relative to the
rigid hoisting motion; v = l_dot (> 0: rope paying out / lengthening), a = l_ddot. The rope has
n equal elements, l_e = l/n, nodes at the fixed fractions s_j = j/(2n) of l (2n+1 nodal dofs,
node 0 at the sheave, node 2n at the conveyance, q_C = q[2n]).

Equations (derived and checked exactly in ``derivations/rod3_sympy.py``):
  nodes at fixed s = x/l give, with beta = 1 - x/l,
    Dw/Dt   = N q_dot + v beta N_x q                                   (K1)
    D2w/Dt2 = N q_ddot + 2 v beta N_x q_dot + [(a - 2v^2/l) beta N_x + v^2 beta^2 N_xx] q  (K2)
  field equation  rho (D2w/Dt2 + a) - Q_a (w_x + zeta_v Deps/Dt)_x = rho g,
  conveyance      M_C (q_C_ddot + a) = M_C g - Q_a (w_x + zeta_v Deps/Dt)(l).
  Its weak Galerkin form equals Lagrange's equations of T = 1/2 rho int (Dw/Dt + v)^2 dx
  + 1/2 M_C (q_C_dot + v)^2, U = 1/2 Q_a int w_x^2 dx, V = -rho g int w dx - M_C g q_C, minus the
  momentum flux rho v u(0) carried over the sheave (extended Hamilton principle); the two
  differ only in the row of the top node, i.e. only in the sheave reaction.
Element i (1..n), xi in [0,1], beta = b0 - xi/n, b0 = 1 - (i-1)/n:
  Me = rho l_e int N N^T                        = rho l_e/30 [[4,2,-1],[2,16,2],[-1,2,4]]
  Ce = 2 rho v G + zeta_v Q_a/l_e K0,           G  = int beta N N_xi^T,  K0 = int N_xi N_xi^T
  Ke = Q_a/l_e K0 + rho a G - rho v^2/l_e H + zeta_v Q_a v/l_e^2 (Gam - K0/n)
       [+ element 1: -rho v^2/l_e e0 N_xi(0)^T],  H = int beta^2 N_xi N_xi^T,
       Gam = int gamma N_xi N_xi_xi^T
  Fe = (g - a) rho l_e int N                    = (g - a) rho l_e [1/6, 2/3, 1/6]
  end mass: M[-1,-1] += M_C, F[-1] += M_C (g - a).
Damping: Kelvin-Voigt stress zeta_v Q_a Deps/Dt with the MATERIAL rate (gamma = beta, default:
a material point keeps its strain during steady pay-out, so steady hoisting is not damped);
``damping_rate="spatial"`` uses d/dt at fixed x as in the paper's Eq. 5 (gamma = beta - 1).
All integrals use 4-point Gauss-Legendre quadrature (exact: integrands have degree <= 4).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse

__all__ = ["HoistingRope", "natural_frequencies", "shape_functions"]

_XG, _WG = np.polynomial.legendre.leggauss(4)
_XG = 0.5 * (_XG + 1.0)
_WG = 0.5 * _WG


def shape_functions(xi):
    """N, dN/dxi, d2N/dxi2 of the quadratic Lagrange element (Eq. 2), shape (..., 3)."""
    xi = np.asarray(xi, dtype=float)
    N = np.stack([1 - 3 * xi + 2 * xi**2, 4 * (xi - xi**2), 2 * xi**2 - xi], axis=-1)
    dN = np.stack([-3 + 4 * xi, 4 - 8 * xi, 4 * xi - 1], axis=-1)
    ddN = np.broadcast_to(np.array([4.0, -8.0, 4.0]), dN.shape)
    return N, dN, ddN


_N, _DN, _DDN = shape_functions(_XG)
_M0 = np.einsum("g,gi,gj->ij", _WG, _N, _N)          # int N N^T
_K0 = np.einsum("g,gi,gj->ij", _WG, _DN, _DN)        # int N_xi N_xi^T
_F0 = np.einsum("g,gi->i", _WG, _N)                  # int N
_NNX = np.einsum("g,gi,gj->gij", _WG, _N, _DN)       # weighted N N_xi^T per point
_NXNX = np.einsum("g,gi,gj->gij", _WG, _DN, _DN)
_NXNXX = np.einsum("g,gi,gj->gij", _WG, _DN, _DDN)
_DN0 = np.array([-3.0, 4.0, -1.0])                   # N_xi(0)


class HoistingRope:
    """One hoisting rope of time-varying length on 2n+1 nodal dofs (see module docstring).

    Parameters: Q_a axial stiffness EA [N], rho mass per length [kg/m], zeta_v Kelvin-Voigt
    time constant [s], n_elements, g [m/s^2], end_mass M_C lumped on the last node (0: rope
    alone, the caller couples the conveyance), damping_rate "material" | "spatial",
    flux "extended" (control volume, default) | "lagrange" (closed-system Lagrange; differs in
    the top-node row only)."""

    def __init__(self, Q_a, rho, zeta_v=0.0, n_elements=10, g=9.81, end_mass=0.0,
                 damping_rate="material", flux="extended"):
        if damping_rate not in ("material", "spatial"):
            raise ValueError("damping_rate must be 'material' or 'spatial'")
        if flux not in ("extended", "lagrange"):
            raise ValueError("flux must be 'extended' or 'lagrange'")
        if n_elements < 1:
            raise ValueError("n_elements must be >= 1")
        self.Q_a, self.rho, self.zeta_v = float(Q_a), float(rho), float(zeta_v)
        self.n = int(n_elements)
        self.g, self.end_mass = float(g), float(end_mass)
        self.damping_rate, self.flux = damping_rate, flux
        n = self.n
        self.b0 = 1.0 - np.arange(n) / n                         # beta at element starts
        self.beta = self.b0[:, None] - _XG[None, :] / n         # (n, ng)
        gamma = self.beta if damping_rate == "material" else self.beta - 1.0
        self._G = np.einsum("eg,gij->eij", self.beta, _NNX)
        self._H = np.einsum("eg,gij->eij", self.beta**2, _NXNX)
        self._Gam = np.einsum("eg,gij->eij", gamma, _NXNXX)
        self.dofs = 2 * np.arange(n)[:, None] + np.arange(3)[None, :]   # (n, 3)
        self._rows = np.repeat(self.dofs, 3, axis=1).ravel()
        self._cols = np.tile(self.dofs, (1, 3)).ravel()

    @property
    def ndof(self) -> int:
        return 2 * self.n + 1

    top_dof = 0
    """Sheave node: the caller imposes q[0] = e(t) (Eq. 17), e.g. via :meth:`constrained`."""

    def node_positions(self, l):
        """x_j = j l / (2n), j = 0..2n."""
        return np.linspace(0.0, l, self.ndof)

    # element level ------------------------------------------------------------------------
    def element_matrices(self, l, l_dot=0.0, l_ddot=0.0):
        """(Me, Ce, Ke, Fe), shapes (n,3,3) x3 and (n,3); end mass not included."""
        n, rho, Qa, z = self.n, self.rho, self.Q_a, self.zeta_v
        le, v, a = l / n, l_dot, l_ddot
        Me = np.broadcast_to(rho * le * _M0, (n, 3, 3)).copy()
        Ce = 2 * rho * v * self._G + (z * Qa / le) * _K0
        Ke = ((Qa / le) * _K0 + rho * a * self._G - (rho * v * v / le) * self._H
              + (z * Qa * v / le**2) * (self._Gam - _K0 / n))
        Ke[0, 0, :] -= rho * v * v / le * _DN0
        Fe = np.broadcast_to((self.g - a) * rho * le * _F0, (n, 3)).copy()
        if self.flux == "lagrange":          # closed-system Lagrange: + rho v u(0) in row 0
            Ce[0, 0, 0] += rho * v
            Ke[0, 0, :] += rho * v * v / le * _DN0
            Fe[0, 0] -= rho * v * v
        return Me, Ce, Ke, Fe

    # global level -------------------------------------------------------------------------
    def _assemble(self, Ae, sparse):
        if sparse:
            return scipy.sparse.csr_matrix((Ae.ravel(), (self._rows, self._cols)),
                                           shape=(self.ndof, self.ndof))
        A = np.zeros((self.ndof, self.ndof))
        np.add.at(A, (self._rows, self._cols), Ae.ravel())
        return A

    def matrices(self, l, l_dot=0.0, l_ddot=0.0, sparse=False):
        """Global (M, C, K, F) of M q'' + C q' + K q = F [+ e_0 lambda at the sheave]."""
        Me, Ce, Ke, Fe = self.element_matrices(l, l_dot, l_ddot)
        M, C, K = (self._assemble(A, sparse) for A in (Me, Ce, Ke))
        F = np.zeros(self.ndof)
        np.add.at(F, self.dofs.ravel(), Fe.ravel())
        if self.end_mass:
            if sparse:
                M = M + scipy.sparse.csr_matrix(([self.end_mass], ([self.ndof - 1],
                                                 [self.ndof - 1])), shape=M.shape)
            else:
                M[-1, -1] += self.end_mass
            F[-1] += self.end_mass * (self.g - l_ddot)
        return M, C, K, F

    def constrained(self, l, l_dot, l_ddot, e=0.0, e_dot=0.0, e_ddot=0.0):
        """Reduced system for the free dofs 1..2n with the sheave excitation q_0 = e(t):
        M_ff q_f'' + C_ff q_f' + K_ff q_f = F_f - M_f0 e'' - C_f0 e' - K_f0 e."""
        M, C, K, F = self.matrices(l, l_dot, l_ddot)
        Ff = F[1:] - M[1:, 0] * e_ddot - C[1:, 0] * e_dot - K[1:, 0] * e
        return M[1:, 1:], C[1:, 1:], K[1:, 1:], Ff

    def top_reaction(self, q, q_dot, q_ddot, l, l_dot=0.0, l_ddot=0.0):
        """Generalized force lambda the sheave exerts on node 0 (downward positive) so that
        row 0 holds; the rope's top tension is about -lambda."""
        M, C, K, F = self.matrices(l, l_dot, l_ddot)
        return float(M[0] @ q_ddot + C[0] @ q_dot + K[0] @ q - F[0])

    def static_displacement(self, l, e=0.0):
        """Static q (v = a = 0) with q_0 = e: K_ff q_f = F_f - K_f0 e."""
        _, _, K, F = self.constrained(l, 0.0, 0.0, e, 0.0, 0.0)
        return np.concatenate([[e], np.linalg.solve(K, F)])

    def interpolate(self, q, l, x, derivative=0):
        """w(x) (derivative=0) or w_x(x) (derivative=1) of the nodal vector q, vectorised."""
        x = np.asarray(x, dtype=float)
        le = l / self.n
        i = np.clip(np.floor(x / le).astype(int), 0, self.n - 1)
        xi = x / le - i
        N, dN, _ = shape_functions(xi)
        qe = np.asarray(q)[self.dofs[i]]
        if derivative == 0:
            return np.sum(N * qe, axis=-1)
        if derivative == 1:
            return np.sum(dN * qe, axis=-1) / le
        raise ValueError("derivative must be 0 or 1")


def natural_frequencies(l, Q_a, rho, M_C, n=10, n_modes=2):
    """Longitudinal natural circular frequencies [rad/s] of a rope of length l, fixed at the
    sheave, with end mass M_C, v = 0: eigh(K_ff, M_ff) of the 3-node rod model."""
    rope = HoistingRope(Q_a, rho, 0.0, n, end_mass=M_C)
    M, _, K, _ = rope.matrices(l, 0.0, 0.0)
    lam = scipy.linalg.eigh(K[1:, 1:], M[1:, 1:], eigvals_only=True,
                            subset_by_index=[0, n_modes - 1])
    return np.sqrt(lam)
