"""Closed-form modal solution of the linear coupled rod with an end mass under top excitation.

Independent of exuhoist and of femlc.py's discretisation. Same problem as femlc.py (its module
docstring): w = (u, phi)(x, t), x downward from the sheave, mass matrix R = diag(rho, I_p),
stiffness C = [[Q_a, Q_bc], [Q_bc, Q_d]]:

    R w_tt = C w''                 (gravity: static pre-stretch, superposed; linear)
    x = 0:  u = e(t) = A0 sin(omega t), phi = 0
    x = L:  M u_tt = -N = -(C w')_1,   M_t = (C w')_2 = 0   (bottom twist free)

Torsion is treated DYNAMICALLY (no quasi-static reduction): for the Fig. 4 data the
torsion-dominated wave (~1300 m/s) is slower than the axial one (~4200 m/s) and the first
torsional mode (~45 rad/s) is only ~3.4 x the first mode; the twist that follows the stretch
carries rotary inertia, and J_m -> 0 would put omega_1 0.83 % high (the beat period ~6 % off).

Waves: the 2x2 problem C v = c^2 R v gives two wave speeds c_i and R-orthonormal mode
vectors v_i; along the rope w = sum_i v_i a_i with a_i,tt = c_i^2 a_i''.
Eigenfunctions (top clamped): w_n(x) = sum_i v_i A_i sin(k_i x), k_i = omega_n / c_i; the two
bottom conditions

    sum_i A_i [ (C v_i)_1 k_i cos(k_i L) - M omega^2 v_i1 sin(k_i L) ] = 0
    sum_i A_i   (C v_i)_2 k_i cos(k_i L)                               = 0

have a nontrivial (A_1, A_2) where their 2x2 determinant D(omega) vanishes; the roots are
bracketed by sign changes on a fine grid and polished with brentq. The eigenfunctions are
orthogonal in <w, z> = int w^T R z dx + M w_u(L) z_u(L) (self-adjoint with the end mass).

Forced response: w = (1, 0) e(t) + sum_n a_n(t) w_n(x) (the quasi-static part of a top
displacement with a free end is the rigid translation). Projection:

    a_n'' + omega_n^2 a_n = -Gamma_n e''(t),   Gamma_n = <(1, 0), w_n> / <w_n, w_n>

solved exactly for e = A0 sin(omega t), a_n(0) = 0 and
  start="rest":   a_n'(0) = -Gamma_n A0 omega  (the rope at rest, the top moving with e'(0));
  start="sheave": a_n'(0) = 0                  (the rope moving with the sheave).
The modal integrals over the rope use 20-point Gauss-Legendre on panels no longer than a
quarter of the shortest wavelength (exact to round-off for these trigonometric products).

green_prestressed(p): the same rod linearised about the gravity pre-stretch for the Green axial
strain (the tangent coefficients of the paper's strain energy), the like-for-like closed form
for ANCF16LC with axial="green".
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq

__all__ = ["CoupledRodModal", "green_prestressed"]


class CoupledRodModal:
    """Modal solution; L [m], rho [kg/m], I_p [kg m], Q_a [N], Q_bc [N m], Q_d [N m^2], M [kg]."""

    def __init__(self, L, rho, I_p, Q_a, Q_bc, Q_d, M):
        self.L, self.rho, self.I_p, self.M = float(L), float(rho), float(I_p), float(M)
        self.C = np.array([[Q_a, Q_bc], [Q_bc, Q_d]], float)
        self.R = np.diag([rho, I_p])
        c2, V = sla.eigh(self.C, self.R)          # V^T R V = I
        self.c = np.sqrt(c2)                       # wave speeds (ascending)
        self.V = V
        self.CV = self.C @ V                       # column i: C v_i
        self._omega = None

    @classmethod
    def from_params(cls, p):
        """From a femlc.RopeParams-like object (attributes L, rho, I_p, Q_a, Q_bc, Q_d, M)."""
        return cls(p.L, p.rho, p.I_p, p.Q_a, p.Q_bc, p.Q_d, p.M)

    # ------------------------------------------------------------------ eigenproblem
    def _bc_matrix(self, w):
        w = np.asarray(w, float)
        k = w[..., None] / self.c                  # (..., 2)
        s, co = np.sin(k * self.L), np.cos(k * self.L)
        B = np.empty(np.shape(w) + (2, 2))
        B[..., 0, :] = (self.CV[0] * k * co - self.M * w[..., None] ** 2 * self.V[0] * s) / self.C[0, 0]
        B[..., 1, :] = self.CV[1] * k * co / self.C[1, 1]
        return B

    def determinant(self, w):
        """D(omega), the frequency determinant of the two bottom conditions (rows scaled)."""
        B = self._bc_matrix(np.asarray(w, float))
        return B[..., 0, 0] * B[..., 1, 1] - B[..., 0, 1] * B[..., 1, 0]

    def natural_frequencies(self, omega_max=3000.0, d_omega=None):
        """All angular natural frequencies in (0, omega_max] [rad/s] (cached)."""
        if d_omega is None:
            # much finer than the smallest root spacing ~ pi c_min / L / 2
            d_omega = 0.02 * np.pi * self.c[0] / self.L
        grid = np.arange(0.5 * d_omega, omega_max + d_omega, d_omega)
        D = self.determinant(grid)
        idx = np.flatnonzero(np.sign(D[:-1]) * np.sign(D[1:]) < 0)
        roots = np.array([brentq(self.determinant, grid[i], grid[i + 1], xtol=1e-13, rtol=1e-15)
                          for i in idx])
        self._omega = roots
        return roots

    def _coefficients(self, w):
        B = self._bc_matrix(w)
        _, _, Vh = np.linalg.svd(B)
        return Vh[-1]                               # null vector (A_1, A_2)

    def mode_shape(self, w, x):
        """(u_n(x), phi_n(x)) of the mode at angular frequency w (unnormalised)."""
        A = self._coefficients(w)
        S = np.sin(np.outer(np.asarray(x, float), w / self.c))   # (nx, 2)
        W = (S * A) @ self.V.T                                     # (nx, 2): [u, phi]
        return W[:, 0], W[:, 1]

    def _modal_data(self, n_modes, omega_max):
        if self._omega is None or self._omega.size < n_modes or self._omega[-1] < omega_max * 0.999:
            self.natural_frequencies(omega_max)
        w = self._omega[:n_modes]
        # Gauss-Legendre on panels shorter than a quarter of the shortest wavelength
        kmax = w[-1] / self.c[0]
        n_pan = max(4, int(np.ceil(self.L * kmax / (0.5 * np.pi))))
        xg, wg = np.polynomial.legendre.leggauss(20)
        edges = np.linspace(0.0, self.L, n_pan + 1)
        a, b = edges[:-1, None], edges[1:, None]
        x = (0.5 * (b - a) * xg + 0.5 * (a + b)).ravel()
        wx = (0.5 * (b - a) * wg).ravel()
        uL, pL, gam = [], [], []
        for wn in w:
            u, p = self.mode_shape(wn, np.concatenate([x, [self.L]]))
            m = np.sum(wx * (self.rho * u[:-1] ** 2 + self.I_p * p[:-1] ** 2)) + self.M * u[-1] ** 2
            proj = np.sum(wx * self.rho * u[:-1]) + self.M * u[-1]
            gam.append(proj / m)
            uL.append(u[-1])
            pL.append(p[-1])
        return w, np.array(gam), np.array(uL), np.array(pL)

    def participation(self, n_modes=40, omega_max=None):
        """(omega_n, Gamma_n, u_n(L), phi_n(L)) of the first n_modes modes."""
        om = omega_max or self._default_omega_max(n_modes)
        return self._modal_data(n_modes, om)

    def _default_omega_max(self, n_modes):
        # roots are at least ~ pi c_min / (2 L) apart on average -> generous upper bound
        return (n_modes + 2) * np.pi * self.c[1] / self.L

    def response(self, t, A0=0.01, omega=2 * np.pi * 1.8, n_modes=40, start="rest"):
        """Dynamic end displacement u(L, t) - u_s(L) and twist phi(L, t) - phi_s(L) (from the
        static state), by modal superposition of n_modes modes."""
        if start not in ("rest", "sheave"):
            raise ValueError("start must be 'rest' or 'sheave'")
        t = np.asarray(t, float)
        wn, gam, uL, pL = self.participation(n_modes)
        if wn.size < n_modes:
            raise RuntimeError(f"found only {wn.size} modes")
        F = gam * A0 * omega ** 2                                   # a'' + wn^2 a = F sin(omega t)
        ad0 = -gam * A0 * omega if start == "rest" else np.zeros_like(gam)
        st, swt = np.sin(omega * t)[:, None], np.sin(np.outer(t, wn))
        a = F / (wn ** 2 - omega ** 2) * (st - (omega / wn) * swt) + ad0 / wn * swt
        u = A0 * np.sin(omega * t) + a @ uL
        phi = a @ pL
        return u, phi


def green_prestressed(p):
    """The coupled rod linearised about the gravity pre-stretch for the GREEN axial strain
    eps = (lam^2 - 1)/2 (the paper's ANCF16LC), W = 1/2 [Q_a eps^2 + 2 Q_bc eps tau + Q_d tau^2],
    tau = phi' (straight rope). Second derivatives of W in (lam, tau) at the static state:

        W_ll = Q_a lam0^2 + N0,   W_lt = Q_bc lam0,   W_tt = Q_d,

    N0 = Q_a eps0 + Q_bc tau0 = (Q_a - Q_bc^2/Q_d) eps0 (M_t = 0 statically), and the tension
    T = lam0 N0. Evaluated at the rope's mean static tension T = M g + rho g L / 2 (the tension
    varies by 1.6 % along the rope, which changes W_ll by ~2e-5 relative: negligible), this is
    again a constant-coefficient coupled rod. ``p``: femlc.RopeParams-like. Returns
    (CoupledRodModal, lam0)."""
    from scipy.optimize import brentq
    EA_r = p.Q_a - p.Q_bc ** 2 / p.Q_d
    T = p.M * p.g + 0.5 * p.rho * p.g * p.L
    lam0 = brentq(lambda lam: lam * EA_r * 0.5 * (lam * lam - 1.0) - T, 1.0, 1.5, xtol=1e-15)
    N0 = T / lam0
    return CoupledRodModal(p.L, p.rho, p.I_p, p.Q_a * lam0 ** 2 + N0, p.Q_bc * lam0, p.Q_d, p.M), lam0
