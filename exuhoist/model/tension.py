"""Hoisting-rope tension at the sheave and at the conveyance, and the sheave's traction margin.

Both backends record these channels from their own state with the functions here (like
kinematics.twist_in_chart, a formula shared by both; the states it is applied to are each
backend's own).

Rope tension (MODEL.md s.3): the axial force of the Kelvin-Voigt rod,
    T = Q_a (eps + zeta_v Deps/Dt),   eps = w_x,
with w the nodal displacement of the 3-node elements measured from the rigid hoisting motion,
positive down. w holds the WHOLE stretch: the run starts from the static equilibrium
w_static (rope weight, conveyance and the hanging balance-rope branch, MODEL.md s.3 with the
gravity load F), and the dynamic part rides on it; the rigid motion itself carries no strain.
So Q_a w_x is the whole elastic force, the static part included, and nothing is added to it.
(At rest, T(x) = M_C g + P + rho g (l - x) is linear in x, which the quadratic elements
represent exactly: the ends' strain is exact there.) The damping stress uses the MATERIAL
rate of the strain, as the rope model does (plugin/hoisting_rope.py, reference/rod3.py):
with s = x / l and beta = 1 - s,
    Deps/Dt = N_s q_dot / l + v (gamma N_ss - N_s) q / l^2,  gamma = beta ("material") or
    beta - 1 ("spatial", the paper's Eq. 5), v = l_dot.
The end strains come from the end elements' shape functions: at the sheave (s = 0) N_s =
n [-3, 4, -1] on w_0..w_2, at the conveyance (s = 1) N_s = n [1, -4, 3] on w_2n-2..w_2n,
N_ss = n^2 [4, -8, 4].

Traction margin on the sheave (Euler-Eytelwein, the capstan equation): the ropes do not slip
on the lining while T_max / T_min <= exp(mu alpha), mu the rope-lining friction coefficient,
alpha the wrap angle. ``slip_margin`` = exp(mu alpha) / (T_max / T_min): above 1 the ropes
hold, at 1 they start to slip. (The centrifugal term rho v^2 of a rope running over the sheave,
subtracted from both tensions in the belt form of the equation, is left out: 231 N at 6 m/s
against 10^5 N of tension here.)
"""
from __future__ import annotations

import numpy as np

__all__ = ["rope_end_tensions", "slip_margin"]

_NS0 = np.array([-3.0, 4.0, -1.0])      # dN/dxi at xi = 0 (sheave end of element 1)
_NS1 = np.array([1.0, -4.0, 3.0])       # dN/dxi at xi = 1 (conveyance end of element n)
_NSS = np.array([4.0, -8.0, 4.0])       # d2N/dxi2


def rope_end_tensions(w, w_t, l, l_dot, Q_a, zeta_v=0.0, damping_rate="material"):
    """(T_sheave, T_conveyance) [N], tension > 0, of a hoisting rope with nodal displacements
    w (..., 2n+1) and their rates w_t at length l and pay-out rate l_dot = dl/dt (module
    docstring: T = Q_a (w_x + zeta_v Deps/Dt) at x = 0 and x = l). Vectorised over leading
    axes (l, l_dot broadcast against them)."""
    if damping_rate not in ("material", "spatial"):
        raise ValueError("damping_rate must be 'material' or 'spatial'")
    w, w_t = np.asarray(w, float), np.asarray(w_t, float)
    l, v = np.asarray(l, float), np.asarray(l_dot, float)
    n = (w.shape[-1] - 1) // 2
    top, bot = w[..., :3], w[..., -3:]
    top_t, bot_t = w_t[..., :3], w_t[..., -3:]
    ws0, ws1 = n * top @ _NS0, n * bot @ _NS1            # d w / d s at the ends
    wss0, wss1 = n * n * top @ _NSS, n * n * bot @ _NSS
    g0, g1 = (1.0, 0.0) if damping_rate == "material" else (0.0, -1.0)   # gamma at s = 0, 1
    eps0, eps1 = ws0 / l, ws1 / l
    rate0 = n * top_t @ _NS0 / l + v * (g0 * wss0 - ws0) / l ** 2
    rate1 = n * bot_t @ _NS1 / l + v * (g1 * wss1 - ws1) / l ** 2
    return Q_a * (eps0 + zeta_v * rate0), Q_a * (eps1 + zeta_v * rate1)


def slip_margin(T_left, T_right, mu, wrap_angle):
    """exp(mu alpha) / (T_max / T_min) of the two sheave tensions (module docstring); 0 where
    the smaller tension is not positive (a slack rope transmits no traction)."""
    a, b = np.asarray(T_left, float), np.asarray(T_right, float)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    with np.errstate(divide="ignore", invalid="ignore"):
        m = np.exp(mu * wrap_angle) * lo / hi
    return np.where(lo > 0, m, 0.0)
