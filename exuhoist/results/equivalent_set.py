"""The set of balance ropes that a single-rope run stands for: the paper's equivalent rope, split.

The paper models the N round balance ropes of a hoist as one equivalent rope (its s.2) and then
warns that neighbours about 0.6 m apart may collide when the loop swings (its Fig. 9
discussion). Every term of the rope's equations (MODEL.md s.4-5) is linear in the section
coefficients Q_a..Q_d, EI, rho, the rotary inertia J_m, the RBRSD torque scale T_m and the
contact penalty (stiffness, damping); zeta_B is a time constant. So N ropes, each with 1/N of
the equivalent rope's coefficients, hung on the same conveyances at Z offsets z_k
(rope_set.rope_offsets), carry the conveyances exactly as the equivalent rope does, and each
moves as the equivalent rope shifted by z_k e_Z, as long as no rope touches another:

    r_k(s, t) = M_k r(s, t) + z_k e_Z,   phi_k = lay_k phi,   M_k = diag(1, 1, lay_k),

where a rope of the opposite lay (lay_k = -1: Q_b, Q_c negated) is the mirror image Z -> -Z of
the equivalent rope (MODEL.md s.4: the reflection negates phi and the torsion tau, and leaves
gravity, the attachments' vertical motion and the RBRSD law as they are). Contact of a rope with
itself is part of that motion (its penalty scales with the rest). The first contact between two
ropes ends the construction: from there each rope is pushed by its neighbour, which the
equivalent rope does not feel.

``equivalent_set(solution, count, ...)`` builds that set's Solution from a single-rope run at no
cost beyond the clearance measures, so that the paper's warning can be measured on any stored
trip; ``equivalent_set_scenario`` is the set's own scenario (for a run of the set itself, which
is needed past the first contact).
"""
from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["SCALED_ROPE", "equivalent_set_scenario", "equivalent_set_static", "equivalent_set",
           "lay_layouts"]

#: balance_rope coefficients that are sums over the ropes of a set (module docstring)
SCALED_ROPE = ("Q_a", "Q_b", "Q_c", "Q_d", "EI", "rho", "J_m")


def _lays(count, lays):
    lays = (1,) * count if lays is None else tuple(int(v) for v in lays)
    if len(lays) != count or any(v not in (1, -1) for v in lays):
        raise ValueError(f"lays = {lays!r}: one lay direction (+1 or -1) per rope ({count})")
    return lays


def lay_layouts(count) -> dict:
    """Named lay patterns of ``count`` ropes (most negative Z first): 'same' (all +1),
    'alternating' (+1, -1, ...) and 'alternating_reversed' (-1, +1, ...)."""
    alt = tuple(1 if k % 2 == 0 else -1 for k in range(count))
    return {"same": (1,) * count, "alternating": alt,
            "alternating_reversed": tuple(-v for v in alt)}


def equivalent_set_scenario(scenario, count, spacing=None, lays=None):
    """The scenario of ``count`` ropes that together are ``scenario``'s single (equivalent)
    balance rope: each with 1/count of SCALED_ROPE, of rbrsd.T_m and of the contact penalty,
    ``spacing`` [m] apart along Z (default balance_rope.spacing), rope k of lay ``lays[k]``
    (default all +1; -1 negates Q_b and Q_c). The contact diameter is kept: it is each real
    rope's."""
    if int(count) != count or count < 1:
        raise ValueError(f"count = {count!r}: a whole number of ropes >= 1")
    count = int(count)
    br, rb, ct = scenario.balance_rope, scenario.rbrsd, scenario.contact
    if br.count != 1 or br.ropes:
        raise ValueError("equivalent_set_scenario splits a single balance rope: the scenario "
                         f"already has balance_rope.count = {br.count} / per-rope overrides")
    lays = _lays(count, lays)
    up = {f"balance_rope.{k}": getattr(br, k) / count for k in SCALED_ROPE}
    up.update({"balance_rope.construction": "", "balance_rope.count": count,
               "rbrsd.T_m": rb.T_m / count, "contact.stiffness": ct.stiffness / count,
               "contact.damping": ct.damping / count})
    if spacing is not None:
        up["balance_rope.spacing"] = float(spacing)
    if any(v == -1 for v in lays):
        up["balance_rope.ropes"] = [{"lay": v} for v in lays]
    return scenario.with_updates(up)


def _state_copy(state, lay, z, count):
    """A BalanceRopeState mirrored (lay -1) and moved by z e_Z (rope_set.shifted_state); section
    forces / count. The coordinate vector q (8 per node: r, phi, r', phi') mirrors in r_Z, phi,
    r'_Z, phi'."""
    from ..model.rope_set import shifted_state
    q = None
    if state.q is not None:
        q = np.array(state.q, float, copy=True)
        for i in (2, 3, 6, 7):
            q[i::8] *= lay
    mirrored = dataclasses.replace(
        state, r=np.asarray(state.r, float) * [1.0, 1.0, lay], q=q,
        phi=lay * np.asarray(state.phi, float),
        axial_force=None if state.axial_force is None else np.asarray(state.axial_force) / count,
        twisting_moment=None if state.twisting_moment is None
        else lay * np.asarray(state.twisting_moment) / count,
        bending_moment=None if getattr(state, "bending_moment", None) is None
        else np.asarray(state.bending_moment) / count,
        shear_force=None if getattr(state, "shear_force", None) is None
        else np.asarray(state.shear_force) / count)
    return shifted_state(mirrored, z)


def equivalent_set_static(static, count, spacing=None, lays=None):
    """StaticSolution of the set of ``count`` ropes that the single-rope StaticSolution
    ``static`` stands for (module docstring; scenario equivalent_set_scenario): each rope's state
    the equivalent rope's, mirrored for lay -1 and moved to z_k, with 1/count of its section
    forces and end torques (per-rope lists as rope_set.solve_set_static writes them)."""
    from ..model.clearance import set_clearance
    from ..model.rope_set import rope_offsets
    from .solution import StaticSolution
    scenario = equivalent_set_scenario(static.scenario, count, spacing, lays)
    lays = _lays(int(count), lays)
    z = rope_offsets(scenario)
    ropes = [_state_copy(static.balance_rope, lay, zk, count) for lay, zk in zip(lays, z)]
    info = dict(static.info)
    for side in ("left", "right"):
        T = float(info.get(f"end_torque_{side}", 0.0))
        info[f"rope_end_torque_{side}"] = [lay * T / count for lay in lays]
        info[f"rope_rbrsd_slip_{side}"] = [1.0 if info.get(f"rbrsd_{side}") == "slip" else 0.0
                                           for _ in lays]
        if f"end_torque_{side}" in info:
            info[f"end_torque_{side}"] = lays[0] * T / count
    if count > 1:
        d, h = set_clearance([r.r for r in ropes])
        info["rope_static_clearance"], info["rope_static_clearance_height"] = d.tolist(), h.tolist()
    return StaticSolution(scenario, ropes[0], static.backend, info, ropes[1:])


_ROPE_FIELDS = ("velocity", "axial_force", "bending_moment", "twisting_moment", "curvature",
                "shear_force")


def _rope_copy(history, lay, z, count=1):
    """A BalanceRopeHistory mirrored (lay -1) and moved by z e_Z; its velocities mirrored,
    its section forces / count (the twisting moment mirrored too, the curvature unchanged)."""
    from .solution import BalanceRopeHistory
    r = np.array(history.r, float, copy=True)
    r[..., 2] = lay * r[..., 2] + z
    extra = {}
    if getattr(history, "velocity", None) is not None:
        extra["velocity"] = np.asarray(history.velocity, float) * [1.0, 1.0, lay]
    for name, scale in (("axial_force", 1.0 / count), ("bending_moment", 1.0 / count),
                        ("twisting_moment", lay / count), ("curvature", 1.0),
                        ("shear_force", 1.0 / count)):
        v = getattr(history, name, None)
        if v is not None:
            extra[name] = scale * np.asarray(v, float)
    return BalanceRopeHistory(np.array(history.s, copy=True), r,
                              lay * np.asarray(history.phi, float), **extra)


def equivalent_set(solution, count, spacing=None, lays=None, until_contact=True, cache=None):
    """Solution of the set of ``count`` ropes that the single-rope ``solution`` stands for
    (module docstring; its scenario is equivalent_set_scenario(solution.scenario, count,
    spacing, lays)). The clearance between the ropes is measured at every output
    (clearance.set_clearance, set_linking: info rope_clearance, rope_clearance_height,
    rope_linking, so that summary() reports it as for a run of the set).

    until_contact: True (default) ends the Solution at the first output where two ropes touch
    (centrelines closer than contact.diameter), the last output where the construction holds
    (info equivalent_set_until: that time, or the run's end); False keeps every output, the
    ropes then passing through each other where the set's run would push them apart (to read
    how often and where the equivalent rope's motion would make them meet). cache: a dict
    shared by calls on the same ``solution`` (other counts or lays), so that a pair of ropes
    of the same lays and Z distance is measured once."""
    from ..model.clearance import rope_pairs, set_clearance, set_linking
    from ..model.rope_set import rope_offsets
    if len(solution.balance_ropes) != 1:
        raise ValueError("equivalent_set needs a single-rope solution")
    scenario = equivalent_set_scenario(solution.scenario, count, spacing, lays)
    lays = _lays(int(count), lays)
    z = rope_offsets(scenario)
    ropes = [_rope_copy(solution.balance_rope, lay, zk, count) for lay, zk in zip(lays, z)]
    nt = len(solution.t)
    D = float(scenario.contact.diameter)
    pairs = rope_pairs(int(count))
    # pairs of the same lays and Z distance have the same clearance: measured once
    keys = [(lays[i], lays[j], round(float(z[j] - z[i]), 9)) for i, j in pairs]
    cache = {} if cache is None else cache
    rows, n = [], nt
    for i in range(nt):
        d, h, lk = np.zeros(len(pairs)), np.zeros(len(pairs)), np.zeros(len(pairs))
        for c, (a, b) in enumerate(pairs):
            got = cache.setdefault(keys[c], {})
            if i not in got:
                A, B = ropes[a].r[i], ropes[b].r[i]
                dd, hh = set_clearance([A, B])
                got[i] = (float(dd[0]), float(hh[0]), float(set_linking([A, B])[0]))
            d[c], h[c], lk[c] = got[i]
        rows.append((d, h, lk))
        if until_contact and count > 1 and np.any(d < D):
            n = i + 1
            break
    cut = slice(0, n)
    ropes = [dataclasses.replace(r, r=r.r[cut], phi=r.phi[cut],
                                 s=r.s if np.ndim(r.s) == 1 else r.s[cut],
                                 **{k: getattr(r, k)[cut] for k in _ROPE_FIELDS
                                    if getattr(r, k) is not None}) for r in ropes]
    info = {}
    for k, v in solution.info.items():       # per-output entries end with the outputs kept
        if not str(k).startswith(("rope_clearance", "rope_linking")):
            info[k] = v[:n] if isinstance(v, np.ndarray) and v.ndim and len(v) == nt else v
    if count > 1:
        info.update(rope_clearance=np.array([r[0] for r in rows]),
                    rope_clearance_height=np.array([r[1] for r in rows]),
                    rope_linking=np.array([r[2] for r in rows]))
    info.update(equivalent_set_of=solution.backend, equivalent_set_lays=list(lays),
                equivalent_set_until=float(solution.t[n - 1]))

    def part(x, scale=1.0):
        return None if x is None else scale * np.asarray(x)[cut]

    static = solution.static
    if static is not None:
        static = _state_copy(static, lays[0], z[0], count)
    return dataclasses.replace(
        solution, scenario=scenario, t=part(solution.t), conveyance=part(solution.conveyance),
        balance_rope=ropes[0], other_balance_ropes=ropes[1:],
        end_twist_rate=part(solution.end_twist_rate, lays[0]),
        rbrsd_slip=part(solution.rbrsd_slip),
        rbrsd_torque=part(solution.rbrsd_torque, lays[0] / count),
        hoisting_left=part(solution.hoisting_left), hoisting_right=part(solution.hoisting_right),
        info=info, static=static, sheave_tension=part(solution.sheave_tension),
        conveyance_tension=part(solution.conveyance_tension),
        conveyance_acceleration=part(solution.conveyance_acceleration),
        attachment_force=None if solution.attachment_force is None else
        np.asarray(solution.attachment_force)[cut] * [1.0, 1.0, np.mean(lays)],
        rope_sheave_tension=part(solution.rope_sheave_tension),
        rope_conveyance_tension=part(solution.rope_conveyance_tension))
