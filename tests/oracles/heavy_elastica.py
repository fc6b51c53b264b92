"""Independent oracle: the static planar heavy elastica, extensible, between two pins.

Written from the equations of a planar Kirchhoff rod (not from the project's elements), for
checking section forces (MODEL.md s.4: the balance rope's strain energy restricted to the
plane with the twist released; s.1 frame: X right, Y up, gravity -g e_Y).

Unknowns along the unstretched arc length S in [0, L], from the left pin:
  x, y      centre line [m]
  theta     tangent angle from +X, t = (cos theta, sin theta), n = (-sin theta, cos theta)
  Fx, Fy    section force [N]: the force the part beyond S (S+) exerts on the part before it
  M         bending moment about +Z [N m], exerted by S+ on S-
Equations (per unstretched length; w = rho g):
  balance of forces    dF/dS = (0, w)                      (weight -w e_Y on every piece)
  balance of moments   dM/dS = -(dr/dS x F)_Z = -(x' Fy - y' Fx)
  kinematics           dr/dS = (1 + eps) t,   eps = N / EA,   N = F . t   (tension > 0)
  bending              d theta/dS = (1 + eps) M / EI          (M = EI kappa, kappa the
                                                               spatial curvature d theta/ds)
Boundary conditions: x, y given and M = 0 at both pins (6 conditions for 6 unknowns).
Outputs: N = F . t (tension positive), V = F . n (shear), M, kappa = M / EI.

Constitutive choices, and how they relate to the project's element (Eq. 13): the element's
energy 1/2 EI kappa_g^2 per unstretched length with kappa_g = |r' x r''|/|r'|^3 makes the
moment EI kappa_g / |r'| and Exudyn's cable (kappa = |r' x r''|/|r'|^2) EI theta'; the axial
law is eps = N/EA here, Green's (r'.r'-1)/2 = N_G/EA with tension N_G |r'| in the reference.
These differ by relative O(eps) ~ N/EA (1e-5 for the paper's rope): far below every tolerance
the tests use. With the twist released (mu = 0) the axial stiffness to pass is the effective
Q_a - Q_bc^2/Q_d (M_t = 0 gives tau = -Q_bc eps/Q_d).

Scaling: the BVP is solved in the units l0 = (EI/w)^(1/3) (length), w l0 = EI/l0^2 (force),
w l0^2 = EI/l0 (moment), in which EI = w = 1; the solver's relative tolerance then acts on O(1)
quantities.

Closed forms used to verify it (see tests/test_section_forces.py):
  ``straight_hanging`` a vertical rope between two pins on one vertical line: M = V = 0 and
      N(S) = w (L - S) + P, the weight below plus the lower pin's pull P;
  ``elastic_catenary`` the extensible catenary (EI = 0), parametric in S.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_bvp
from scipy.optimize import fsolve

__all__ = ["ElasticaSolution", "solve_heavy_elastica", "u_loop_guess", "straight_hanging",
           "elastic_catenary"]


@dataclass
class ElasticaSolution:
    """A solved heavy elastica. Call ``at(S)`` for the fields at unstretched arc lengths S."""
    L: float
    EA: float
    EI: float
    w: float
    bvp: object               # scipy's solve_bvp result (scaled units)
    l0: float                 # length unit [m]
    tol: float

    def at(self, S):
        """dict of arrays at S [m]: x, y, theta, Fx, Fy, N, V, M, kappa, eps."""
        S = np.asarray(S, float)
        Y = self.bvp.sol(S / self.l0)
        f0, m0 = self.w * self.l0, self.EI / self.l0
        x, y, th = Y[0] * self.l0, Y[1] * self.l0, Y[2]
        Fx, Fy, M = Y[3] * f0, Y[4] * f0, Y[5] * m0
        c, s = np.cos(th), np.sin(th)
        N = Fx * c + Fy * s
        return dict(x=x, y=y, theta=th, Fx=Fx, Fy=Fy, N=N, V=-Fx * s + Fy * c, M=M,
                    kappa=M / self.EI, eps=N / self.EA)

    @property
    def nodes(self):
        """The solver's own mesh [m] (where the collocation residual is controlled)."""
        return self.bvp.x * self.l0

    def bottom(self):
        """(S, fields) at the lowest point (found on a fine sampling, then refined)."""
        S = np.linspace(0.0, self.L, 20001)
        i = int(np.argmin(self.at(S)["y"]))
        lo, hi = S[max(i - 1, 0)], S[min(i + 1, S.size - 1)]
        for _ in range(60):                       # golden-section on y(S)
            a, b = lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo)
            if self.at(a)["y"] < self.at(b)["y"]:
                hi = b
            else:
                lo = a
        Sb = 0.5 * (lo + hi)
        return Sb, self.at(np.array([Sb]))


def u_loop_guess(L, right, S):
    """A stress-free U for the starting guess: two vertical legs hanging from the pins (0, 0)
    and ``right`` = (xR, yR), joined at the bottom by a half circle of diameter xR. Returns
    (x, y, theta, kappa) at S (arrays)."""
    xR, yR = map(float, right)
    R = 0.5 * xR
    aL = 0.5 * (L - np.pi * R - yR)
    if aL <= 0 or aL + yR <= 0:
        raise ValueError("rope too short for a U-loop between these pins")
    S = np.asarray(S, float)
    x, y = np.zeros_like(S), np.zeros_like(S)
    th, k = np.full_like(S, -0.5 * np.pi), np.zeros_like(S)
    leg = S <= aL
    y[leg] = -S[leg]
    arc = (S > aL) & (S < aL + np.pi * R)
    phi = (S[arc] - aL) / R                        # angle travelled along the half circle
    x[arc] = R - R * np.cos(phi)
    y[arc] = -aL - R * np.sin(phi)
    th[arc] = -0.5 * np.pi + phi
    k[arc] = 1.0 / R
    up = S >= aL + np.pi * R
    x[up] = xR
    y[up] = -aL + (S[up] - aL - np.pi * R)
    th[up] = 0.5 * np.pi
    return x, y, th, k


def _rhs(EA):
    def f(S, Y):
        x, y, th, Fx, Fy, M = Y
        c, s = np.cos(th), np.sin(th)
        e = 1.0 + (Fx * c + Fy * s) / EA
        dx, dy = e * c, e * s
        return np.vstack([dx, dy, e * M, np.zeros_like(x), np.ones_like(x), -(dx * Fy - dy * Fx)])
    return f


def solve_heavy_elastica(L, right, EA, EI, rho, g=9.81, tol=1e-8, guess=None, n_guess=4001,
                         max_nodes=2_000_000):
    """Heavy extensible elastica of unstretched length L [m] pinned at (0, 0) and ``right`` =
    (xR, yR) [m]; EA [N], EI [N m^2], rho [kg/m], g [m/s^2]; tol: solve_bvp's relative
    tolerance (in the scaled units of the module docstring).

    guess: None (a U-loop, ``u_loop_guess``, with the hanging-rope tension as force guess),
    an ElasticaSolution (continuation), or a callable S -> (x, y, theta, Fx, Fy, M) [SI].
    Raises RuntimeError when solve_bvp does not converge.
    """
    L, EA, EI, w = float(L), float(EA), float(EI), float(rho) * float(g)
    xR, yR = map(float, right)
    l0 = np.cbrt(EI / w)
    f0, m0 = w * l0, EI / l0
    S = np.linspace(0.0, L, n_guess)
    if guess is None:
        x, y, th, k = u_loop_guess(L, (xR, yR), S)
        Sb = S[np.argmin(y)]
        Fx = np.zeros_like(S)
        Fy = w * (S - Sb)
        M = EI * k
    elif isinstance(guess, ElasticaSolution):
        d = guess.at(S * guess.L / L)
        x, y, th, Fx, Fy, M = d["x"], d["y"], d["theta"], d["Fx"], d["Fy"], d["M"]
    else:
        x, y, th, Fx, Fy, M = guess(S)
    Y0 = np.vstack([x / l0, y / l0, th, Fx / f0, Fy / f0, M / m0])
    ea = EA / f0

    def bc(ya, yb):
        return np.array([ya[0], ya[1], ya[5], yb[0] - xR / l0, yb[1] - yR / l0, yb[5]])

    sol = solve_bvp(_rhs(ea), bc, S / l0, Y0, tol=tol, max_nodes=max_nodes, bc_tol=tol)
    if not sol.success:
        raise RuntimeError(f"heavy elastica: solve_bvp failed ({sol.message})")
    return ElasticaSolution(L, EA, EI, w, sol, l0, tol)


# ---------------------------------------------------------------- closed forms

def straight_hanging(L, depth, EA, rho, g=9.81):
    """Vertical rope of unstretched length L between a pin at (0, 0) and one at (0, -depth)
    (depth > stretched length under its own weight: the lower pin pulls down with P > 0).
    Returns (P, N(S) function, y(S) function): stretch = int N/EA dS = (w L^2/2 + P L)/EA."""
    w = rho * g
    P = (depth - L) * EA / L - 0.5 * w * L
    N = lambda S: w * (L - np.asarray(S, float)) + P                       # noqa: E731
    y = lambda S: -(S + (w * (L * S - 0.5 * S * S) + P * S) / EA)            # noqa: E731
    return P, N, y


def elastic_catenary(L, right, EA, rho, g=9.81):
    """Extensible catenary (EI = 0) of unstretched length L from (0, 0) to ``right``.

    With F = (H, F0 + w S) the section force (module sign convention) and T = |F|:
      x(S) = H S/EA + H/w [asinh((F0 + w S)/H) - asinh(F0/H)],
      y(S) = (F0 S + w S^2/2)/EA + [T(S) - T(0)]/w.
    Returns (H, F0, fields(S) -> dict x, y, N = T)."""
    w = rho * g
    xR, yR = map(float, right)

    def T(S, H, F0):
        return np.hypot(H, F0 + w * S)

    def pos(S, H, F0):
        x = H * S / EA + H / w * (np.arcsinh((F0 + w * S) / H) - np.arcsinh(F0 / H))
        y = (F0 * S + 0.5 * w * S * S) / EA + (T(S, H, F0) - T(0.0, H, F0)) / w
        return x, y

    def res(p):
        H, F0 = np.exp(p[0]), p[1]
        x, y = pos(L, H, F0)
        return [x - xR, y - yR]

    sag = np.sqrt(max(3.0 * xR * (L - xR) / 8.0, 1e-6))
    p = fsolve(res, [np.log(w * xR * xR / (8.0 * sag)), -0.5 * w * L], xtol=1e-14)
    H, F0 = float(np.exp(p[0])), float(p[1])

    def fields(S):
        S = np.asarray(S, float)
        x, y = pos(S, H, F0)
        return dict(x=x, y=y, N=T(S, H, F0))
    return H, F0, fields
