"""Closed-form natural frequencies of rope components (validation notebook 2).

Independent of exuhoist: NumPy / SciPy only. Continuum models, SI units, all frequencies
returned in Hz.

* rope_end_mass: a rod of length l (EA, rho) fixed at the top with an end mass M, longitudinal
  modes u(x) = sin(beta x / l): EA u'(l) = M omega^2 u(l) gives
      beta tan(beta) = rho l / M,   omega = beta c / l,   c = sqrt(EA / rho).
  M = 0: fixed-free rod, beta = (2j - 1) pi / 2; M -> inf: fixed-fixed, beta = j pi.
* hanging_chain: a chain (string without bending stiffness) of length L hanging from a fixed
  point under its own weight, tension T(z) = rho g z (z up from the free end), lateral modes
  y(z) = J0(2 omega sqrt(z / g)); the fixed top gives J0(2 omega sqrt(L / g)) = 0:
      omega_j = (zeta_j / 2) sqrt(g / L),  zeta_j the zeros of J0 (2.405, 5.520, ...).
  Gravity does not enter the linear axial and torsional modes of a hanging rod (the axial
  pre-stretch is of order rho g L / EA).
* fixed_free_rod / free_free_rod: axial or torsional waves of speed c on a rod of length L,
  f_j = (2j - 1) c / (4 L) (fixed-free), f_j = j c / (2 L) (free-free, j >= 1; plus the rigid
  mode f_0 = 0), c = sqrt(EA / rho) or sqrt(GJ / I_p).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq
from scipy.special import jn_zeros

__all__ = ["rope_end_mass", "hanging_chain", "fixed_free_rod", "free_free_rod"]


def rope_end_mass(l, EA, rho, M, n=2):
    """First n longitudinal natural frequencies [Hz] of a rope fixed at the top with end mass M."""
    mu = rho * l / M if M > 0 else np.inf
    c = np.sqrt(EA / rho)
    out = []
    for j in range(n):
        if not np.isfinite(mu):
            beta = (j + 0.5) * np.pi
        else:
            f = lambda b: b * np.sin(b) - mu * np.cos(b)       # beta tan beta - mu, regular
            beta = brentq(f, j * np.pi + 1e-14, (j + 0.5) * np.pi - 1e-14, xtol=1e-15, rtol=1e-15)
        out.append(beta * c / l / (2 * np.pi))
    return np.array(out)


def hanging_chain(L, g=9.81, n=5):
    """First n lateral (pendulum) frequencies [Hz] of a freely hanging chain of length L."""
    return jn_zeros(0, n) / 2.0 * np.sqrt(g / L) / (2 * np.pi)


def fixed_free_rod(L, c, n=3):
    """f_j = (2j - 1) c / (4 L) [Hz], j = 1..n."""
    return (2 * np.arange(1, n + 1) - 1) * c / (4.0 * L)


def free_free_rod(L, c, n=3):
    """f_j = j c / (2 L) [Hz], j = 1..n (the rigid mode f = 0 left out)."""
    return np.arange(1, n + 1) * c / (2.0 * L)
