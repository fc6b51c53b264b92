"""Several hoisting ropes per side, with or without tension balancing (MODEL.md s.1, s.3).

Koepe hoists hang several hoisting ropes per side; the paper (s.2) replaces them by one
equivalent rope, which is exact while a tension-balancing device keeps the tensions equal
(``hoisting_ropes.tension_balancing = true``, the default; ``Q_a`` and ``rho`` are the whole
set's). Without balancing each rope k = 0..N-1 of a side is its own variable-length rod
(plugin/hoisting_rope.py) with

    Q_a,k = Q_a / N,   rho_k = rho / N,                              (per-rope properties)

and its own unstretched hanging length (rope k of the left side and rope k of the right side
are the same rope, in the same groove):

    L_k(t) = l(t) + d_k(t),   d_k(t) = length_offset_k + sigma (dR_k / R) s(t),

(length_offset_k of the side: ``length_offset``, or ``length_offset_left`` / ``_right``)

with l(t) the equivalent rope's length (l_left_0 - s on the left, l_right_0 + s on the
right), s(t) the travel of the sheave's nominal radius R, sigma = -1 on the left (the rope
pays in) and +1 on the right (it pays out): a groove of radius R + dR moves rope at
(R + dR)/R times the sheave speed. Every rope ends at the same rigid conveyance, which hangs
l(t) + q_C below the sheave, so rope k's end displacement from its own rigid motion is

    w_k(L_k) = q_C - d_k(t)                                           (end compatibility)

(w positive down). With all d_k = 0 the N rods add up to the equivalent rope exactly: the rod
equations are linear in Q_a and rho.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["separate_ropes", "rope_count", "rope_overrides", "length_offset_function",
           "static_tension_split", "check_rope_set", "rope_tension_channels",
           "rope_tensions", "rope_set_summary", "static_set_displacement", "SIDES"]

SIDES = ("left", "right")
_SIGMA = {"left": -1.0, "right": 1.0}


def separate_ropes(scenario) -> bool:
    """True when each hoisting rope is its own rod (tension_balancing = false)."""
    return not scenario.hoisting_ropes.tension_balancing


def rope_count(scenario) -> int:
    """Hoisting ropes per side (hoisting_ropes.count)."""
    return int(scenario.hoisting_ropes.count)


def rope_overrides(scenario, side="left"):
    """((N,) length offsets [m] on ``side``, (N,) groove radius offsets [m]) of the ropes."""
    hr = scenario.hoisting_ropes
    if not hr.ropes:
        return np.zeros(hr.count), np.zeros(hr.count)
    return (np.array([o.side_offset(side) for o in hr.ropes], float),
            np.array([o.groove_radius_offset for o in hr.ropes], float))


def length_offset_function(scenario, side, k, kinematics):
    """t -> (d_k, d_k_dot, d_k_ddot) of rope k on ``side`` (module docstring:
    d_k = length_offset_k + sigma (dR_k / R) s(t)); kinematics: t -> (s, v, a) of the travel."""
    off, dR = rope_overrides(scenario, side)
    c = _SIGMA[side] * float(dR[k]) / scenario.sheave.R
    d0 = float(off[k])

    def d(t):
        s, v, a = kinematics(t)
        return d0 + c * s, c * v, c * a
    return d


def static_tension_split(EA, rho, L, W, g):
    """Static tensions of ropes k hanging side by side from the sheave (top fixed) and holding
    one rigid conveyance of weight W [N] (linear rods, w positive down, the parallel-spring
    closed form): rope k of stiffness EA_k, mass per length rho_k and unstretched length L_k
    stretches by T_k L_k / EA_k + rho_k g L_k^2 / (2 EA_k) under the end tension T_k, all ends
    at the common depth y, and sum T_k = W:
        y = (W + sum EA_k + g sum rho_k L_k / 2) / sum (EA_k / L_k),
        T_k = EA_k (y - L_k) / L_k - rho_k g L_k / 2   (at the conveyance),
        T_k + rho_k g L_k                               (at the sheave).
    Returns (y [m], T at the conveyance (N,), T at the sheave (N,)); negative: slack."""
    EA, rho, L = (np.broadcast_to(np.asarray(x, float), np.shape(L)) for x in (EA, rho, L))
    y = (W + EA.sum() + 0.5 * g * (rho * L).sum()) / (EA / L).sum()
    Tc = EA * (y - L) / L - 0.5 * rho * g * L
    return float(y), Tc, Tc + rho * g * L


def static_set_displacement(KF, e0, offsets, end_load):
    """Static nodal state of ropes hanging side by side on one conveyance (v = a = 0): rope i
    with static rod matrices (K_i, F_i) of K_i w_i = F_i over its 2n+1 nodes (no end mass) has
    w_i = [e0, u_i, q_C - d_i] (top at the sheave excitation, last node at the common
    conveyance coordinate less its length offset d_i, the end compatibility above). Unknowns
    u_i (interior) and q_C; equations: the interior rows of every rope, and the sum of the
    ropes' end rows with the downward end load [N] (conveyance weight + balance-rope branch):
    the conveyance's static balance. Returns (list of (2n+1,) vectors [e0, u_i, q_C], q_C)."""
    sizes = [np.shape(F)[0] - 2 for _, F in KF]
    n = sum(sizes) + 1
    A, b = np.zeros((n, n)), np.zeros(n)
    b[-1] = end_load
    start = 0
    for (K, F), m, d in zip(KF, sizes, offsets):
        K, F = np.asarray(K.todense() if hasattr(K, "todense") else K, float), np.asarray(F)
        r = slice(start, start + m)
        A[r, r] = K[1:-1, 1:-1]
        A[r, -1] = K[1:-1, -1]
        b[r] = F[1:-1] - K[1:-1, 0] * e0 + K[1:-1, -1] * d
        A[-1, r] = K[-1, 1:-1]
        A[-1, -1] += K[-1, -1]
        b[-1] += F[-1] - K[-1, 0] * e0 + K[-1, -1] * d
        start += m
    x = np.linalg.solve(A, b)
    out, start = [], 0
    for m in sizes:
        out.append(np.concatenate([[e0], x[start:start + m], [x[-1]]]))
        start += m
    return out, float(x[-1])


def check_rope_set(scenario) -> list[str]:
    """Problems of a set without tension balancing: a groove radius far from the sheave's, a
    rope shorter than trip.l_min at the start or the end of the travel, or a rope that goes
    slack statically there under the conveyance's weight M_C g alone (a lower bound of the
    static load: the balance rope only adds to it). Dynamic slack is not checked here."""
    sc = scenario
    hr, tr, R = sc.hoisting_ropes, sc.trip, sc.sheave.R
    _, dR = rope_overrides(sc)
    out = []
    for k in np.flatnonzero(np.abs(dR) > 0.1 * R):
        out.append(f"hoisting_ropes.ropes[{k}].groove_radius_offset = {dR[k]!r}: at most a "
                   f"tenth of sheave.R = {R:g} m either way (grooves differ by wear, a few mm)")
    if out:
        return out
    N = hr.count
    sides = (("left", tr.l_left_0, -1.0, hr.Q_a_left, hr.rho_left, sc.conveyances.M_left),
             ("right", tr.l_right_0, 1.0, hr.Q_a_right, hr.rho_right, sc.conveyances.M_right))
    for side, l0, sigma, Qa, rho, M in sides:
        off = rope_overrides(sc, side)[0]
        for s, when in ((0.0, "at the start"), (tr.travel, "at the end of the travel")):
            L = l0 + sigma * s + off + sigma * dR / R * s
            short = np.flatnonzero(L < tr.l_min)
            if short.size:
                k = int(short[0])
                out.append(f"hoisting_ropes.ropes[{k}]: the {side} rope would be {L[k]:.4g} m "
                           f"long {when} (length_offset {off[k]:g} m, groove_radius_offset "
                           f"{dR[k]:g} m), below trip.l_min = {tr.l_min:g} m")
                break
            _, Tc, _ = static_tension_split(Qa / N, rho / N, L, M * sc.g, sc.g)
            slack = np.flatnonzero(~(Tc > 0))
            if slack.size:
                k = int(slack[0])
                out.append(f"hoisting_ropes.ropes[{k}]: the {side} rope goes slack {when} "
                           f"(static tension {Tc[k]:.4g} N at the conveyance under the "
                           f"conveyance's weight; length_offset {off[k]:g} m, "
                           f"groove_radius_offset {dR[k]:g} m): a rope {L[k]:.4g} m long "
                           f"stretches only {_stretch(Qa / N, L[k], M * sc.g / N):.3g} m under "
                           f"its share of the load")
                break
    return out


def _stretch(EA, L, T):
    return T * L / EA if math.isfinite(L) else float("nan")


def rope_tension_channels(rows) -> dict:
    """Solution keywords of the per-rope tensions from per-output (2 ends, 2 sides, N) rows
    (ends: sheave, conveyance; sides: left, right): {} without rows (one equivalent rope)."""
    if not len(rows):
        return {}
    a = np.asarray(rows, float)
    return dict(rope_sheave_tension=a[:, 0], rope_conveyance_tension=a[:, 1])


def rope_tensions(solution):
    """(T at the sheave, T at the conveyance), each (nt, 2, N) [N], of every hoisting rope
    (sides left, right): the recorded per-rope tensions of separate ropes, else the equivalent
    rope's shared equally (tension balancing); None without tension channels."""
    Ts = getattr(solution, "rope_sheave_tension", None)
    if Ts is not None:
        return np.asarray(Ts, float), np.asarray(solution.rope_conveyance_tension, float)
    if getattr(solution, "sheave_tension", None) is None:
        return None
    N = rope_count(solution.scenario)
    share = lambda T: np.repeat(np.asarray(T, float)[:, :, None] / N, N, axis=2)
    return share(solution.sheave_tension), share(solution.conveyance_tension)


def rope_slip_margins(solution):
    """(nt, N) Euler-Eytelwein margin of each rope in its own groove (tension.slip_margin of
    rope k's left and right sheave tensions); None without tension channels."""
    T = rope_tensions(solution)
    if T is None:
        return None
    from .tension import slip_margin
    sh = solution.scenario.sheave
    return slip_margin(T[0][:, 0], T[0][:, 1], sh.mu_lining, sh.wrap_angle)


def rope_set_summary(solution) -> dict:
    """Summary entries of a set of separate hoisting ropes (tension_balancing = false): per
    side the largest tension spread max_k T_k / min_k T_k over the run at the sheave and at
    the conveyance (with its time; inf where a rope is slack), and the smallest per-rope slip
    margin (which rope, when). Empty for the equivalent rope."""
    if not separate_ropes(solution.scenario) or rope_tensions(solution) is None:
        return {}
    t = np.asarray(solution.t, float)
    out = {}
    for name, T in zip(("sheave", "conveyance"), rope_tensions(solution)):
        lo, hi = T.min(axis=2), T.max(axis=2)
        with np.errstate(divide="ignore", invalid="ignore"):
            spread = np.where(lo > 0, hi / lo, np.inf)
        for j, side in enumerate(SIDES):
            i = int(np.argmax(spread[:, j]))
            out[f"max_rope_tension_spread_{name}_{side}"] = float(spread[i, j])
            out[f"t_max_rope_tension_spread_{name}_{side}"] = float(t[i])
    m = rope_slip_margins(solution)
    i, k = np.unravel_index(int(np.nanargmin(m)), m.shape)
    out["min_rope_slip_margin"] = float(m[i, k])
    out["t_min_rope_slip_margin"] = float(t[i])
    out["rope_of_min_rope_slip_margin"] = int(k)
    return out
