"""Planar extensible elastica of the hanging U-loop, solved as a boundary-value problem.

An independent reference for the static balance rope with twist released (mu = 0): no finite
elements, no ANCF. Unknowns along the reference arc length s in [0, L]:
x, y (position), theta (tangent angle), F = (Fx, Fy) (force the part beyond s exerts on the
part before), m (bending moment). Equilibrium and constitutive laws:

    x' = lam cos(theta),  y' = lam sin(theta),  theta' = lam m / EI,
    Fx' = 0,  Fy' = rho g,  m' = -(x' Fy - y' Fx),
    lam = 1 + N / EA with N = Fx cos(theta) + Fy sin(theta)   (engineering strain),

pinned ends (m = 0) at (0, 0) and (S_c, H). EA is the twist-released stiffness
Q_a - ((Q_b + Q_c)/2)^2 / Q_d when the rope is free to untwist.
"""
import numpy as np
from scipy.integrate import solve_bvp


def solve_u_loop(L, S_c, H, EA, EI, rho, g, guess_s, guess_xy_theta, tol=1e-8, max_nodes=200000):
    """Solve the elastica BVP from a guess (s (k,), [x, y, theta] (3, k)).

    Returns (s, Y) with Y rows x, y, theta, Fx, Fy, m on the solver's mesh.
    """
    def ode(s, Y):
        x, y, th, Fx, Fy, m = Y
        N = Fx * np.cos(th) + Fy * np.sin(th)
        lam = 1.0 + N / EA
        dx, dy = lam * np.cos(th), lam * np.sin(th)
        return np.vstack([dx, dy, lam * m / EI, np.zeros_like(s), np.full_like(s, rho * g),
                          -(dx * Fy - dy * Fx)])

    def bc(a, b):
        return np.array([a[0], a[1], a[5], b[0] - S_c, b[1] - H, b[5]])

    s = np.asarray(guess_s, float)
    x, y, th = guess_xy_theta
    # force guess: vertical equilibrium of the rope below/above the lowest point
    Fy = rho * g * (s - s[np.argmin(y)])
    Y0 = np.vstack([x, y, th, np.zeros_like(s), Fy, np.zeros_like(s)])
    sol = solve_bvp(ode, bc, s, Y0, tol=tol, max_nodes=max_nodes, verbose=0)
    if not sol.success:
        raise RuntimeError(f"elastica BVP did not converge: {sol.message}")
    return sol
