"""What the reference hoist's state says at an output: rope end tensions, conveyance
accelerations, the balance rope's attachment forces, velocities and section forces."""
from __future__ import annotations

import numpy as np

from ..model.tension import rope_end_tensions
from ..results.sections import section_forces

__all__ = ["rope_channels", "section_channels"]


def rope_channels(S, ga):
    """(sheave tensions (2,), conveyance tensions (2,), conveyance accelerations (2,) positive
    up, attachment forces (2, 3)) of the integrator's current state. Tensions: exuhoist/model/tension.py
    on each rope's w and w_t; accelerations -(l_ddot + q_C_tt) (the conveyance hangs l(t) + q_C
    below the sheave); attachment force of the balance rope on each conveyance, global X, Y, Z:
    the multipliers of g5-g7 / g8-g10 (M acc + f + G^T lam = ..., G = +1 on the rope end's
    coordinates: the conveyance holds the rope with -lam, the rope pulls it with +lam)."""
    hr = S.scenario.hoisting_ropes
    t = ga.t
    l, l_dot, l_ddot = S.lengths(t)
    Ts, Tc = np.zeros(2), np.zeros(2)
    for k, (sl, Qa) in enumerate(((S.iL, hr.Q_a_left), (S.iR, hr.Q_a_right))):
        Ts[k], Tc[k] = rope_end_tensions(ga.q[sl], ga.v[sl], l[k], l_dot[k], Qa, hr.zeta_v)
    acc = -(l_ddot + ga.acc[S.i_conv])
    lam = np.asarray(ga.lam, float)
    F = np.stack([lam[2:5], lam[5:8]]) if lam.size >= 8 else np.full((2, 3), np.nan)
    if hasattr(S, "attachment_force"):     # several balance ropes: the sum over the ropes
        F = S.attachment_force(lam)
    return Ts, Tc, acc, F


def section_channels(S, ga):
    """The balance rope's per-node channels of the integrator's current state (run/driver.py
    ROPE_CHANNELS): its velocity (n, 3) (the mesh is fixed between remeshes: the nodal rates
    are material rates) and the section forces recovered from the element equilibrium with the
    reference's own measures, damping and the true accelerations ``ga.acc`` of t_{n+1}
    (results/sections.py; a rope-rope contact force at a node is split between its sides)."""
    el, nn = S.el, S.el.n_nodes
    X = ga.q[S.iB].reshape(nn, 8)
    V = ga.v[S.iB].reshape(nn, 8)
    A = ga.acc[S.iB].reshape(nn, 8)
    sf = section_forces(X, el.le, el, el.g, V=V, A=A, measures="paper", axial=el.axial,
                        n_gauss=el.n_gauss, kappa0=el.kappa0, psi=el.psi)
    return dict(velocity=V[:, 0:3].copy(), **sf.fields())
