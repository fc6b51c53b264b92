"""Several identical round balance ropes side by side (scenario ``balance_rope.count``).

The paper replaces the set of balance ropes of a Koepe hoist by one equivalent rope (its s.2).
Here each rope of the set is a full ANCF16LC rope (MODEL.md s.4) with its own two RBRSDs
(MODEL.md s.5) on the same two conveyances. The ropes hang in the X-Y plane of MODEL.md s.1
shifted along Z: rope k's attachments sit at Z = z_k,

    z_k = (k - (N - 1) / 2) * spacing,   k = 0 .. N - 1,

centred on the single rope's plane Z = 0 (N = 1: z_0 = 0, the paper). Gravity is along -Y, so
a shift along Z maps an equilibrium (and a motion) of one rope onto another: the static state
of rope k is the single rope's static state moved by z_k e_Z. A rope may differ from the others
(``[[balance_rope.ropes]]``: a length offset, the opposite lay direction, its own RBRSD friction);
its static state is then that of its own single-rope scenario (``rope_scenario``), moved by z_k.
The conveyances carry the sum of the ropes' attachment forces.
"""
from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["rope_offsets", "shifted_state", "rope_set_states", "single_rope_scenario",
           "rope_scenario", "is_rope_set", "rope_static_info",
           "static_overlap_message"]


def is_rope_set(scenario) -> bool:
    """More than one balance rope, or a rope with its own overrides (balance_rope.ropes)."""
    br = scenario.balance_rope
    return br.count > 1 or bool(br.ropes)


def rope_offsets(scenario) -> np.ndarray:
    """(N,) Z offsets z_k [m] of the ropes' attachment points (module docstring), N =
    ``balance_rope.count``."""
    br = scenario.balance_rope
    k = np.arange(br.count, dtype=float)
    return (k - 0.5 * (br.count - 1)) * br.spacing


def single_rope_scenario(scenario):
    """The scenario with one balance rope (``balance_rope.count = 1``, no per-rope overrides):
    the rope each rope of a set without overrides is a Z-shifted copy of."""
    br = scenario.balance_rope
    if br.count == 1 and not br.ropes:
        return scenario
    return scenario.with_updates({"balance_rope.count": 1, "balance_rope.ropes": ()})


def rope_scenario(scenario, k):
    """The single-rope scenario of rope k of the set: ``single_rope_scenario`` with rope k's
    overrides (``balance_rope.ropes[k]``): length + length_offset (an explicit mesh's last part,
    IX, takes the offset), Q_b and Q_c times lay (the coefficients then given explicitly, a
    construction cleared), rbrsd.mu = mu."""
    br = scenario.balance_rope
    if not br.ropes:
        return single_rope_scenario(scenario)
    o = br.ropes[k]
    up = {"balance_rope.count": 1, "balance_rope.ropes": ()}
    if o.length_offset:
        up["balance_rope.length"] = br.length + o.length_offset
        if scenario.mesh.mode == "explicit":
            parts = list(scenario.mesh.part_lengths)
            parts[-1] += o.length_offset
            up["mesh.part_lengths"] = tuple(parts)
    if o.lay == -1:
        up.update({f"balance_rope.{c}": getattr(br, c) for c in ("Q_a", "Q_d", "EI", "rho")})
        up.update({"balance_rope.construction": "", "balance_rope.Q_b": -br.Q_b,
                   "balance_rope.Q_c": -br.Q_c})
    if o.mu is not None:
        up["rbrsd.mu"] = o.mu
    return scenario.with_updates(up)


def shifted_state(state, dz):
    """A BalanceRopeState moved by dz e_Z: r_Z + dz and the Z entries of the full coordinate
    vector q (8 per node, exuhoist order r, phi, r', phi'); twist and section forces unchanged."""
    r = np.array(state.r, float, copy=True)
    r[..., 2] += dz
    q = None
    if state.q is not None:
        q = np.array(state.q, float, copy=True)
        q[2::8] += dz
    return dataclasses.replace(state, r=r, q=q)


def rope_set_states(static, scenario) -> list:
    """The static states of the N ropes of ``scenario`` from a StaticSolution: its own
    ``balance_ropes`` when it holds N of them, else (ropes without overrides) its single rope
    taken as the rope at Z = 0 and shifted to each z_k."""
    z = rope_offsets(scenario)
    ropes = list(getattr(static, "balance_ropes", None) or [static.balance_rope])
    if len(ropes) == len(z):
        return ropes
    if len(ropes) != 1:
        raise ValueError(f"the static solution holds {len(ropes)} balance ropes, the scenario "
                         f"{len(z)} (balance_rope.count)")
    if scenario.balance_rope.ropes:
        raise ValueError("the static solution holds one balance rope, but the scenario's ropes "
                         "differ (balance_rope.ropes): start from the set's own static state "
                         "(solve_static of this scenario)")
    return [shifted_state(ropes[0], float(dz)) for dz in z]


def static_overlap_message(states, scenario):
    """None, or why the static states of a set's ropes overlap (centrelines closer than
    contact.diameter): each rope's static state is its own equilibrium, without contact
    between ropes (twisted loops of opposite lay lean towards or away from each other)."""
    if len(states) < 2:
        return None
    from .clearance import rope_pairs, set_clearance
    d, h = set_clearance([np.asarray(st.r, float) for st in states])
    D = scenario.contact.diameter
    bad = np.flatnonzero(d < D)
    if not bad.size:
        return None
    k = bad[int(np.argmin(d[bad]))]
    i, j = rope_pairs(len(states))[k]
    return (f"the static states of balance ropes {i} and {j} come {d[k]:.4g} m close "
            f"(contact.diameter = {D:g} m), {h[k]:.3g} m above the loop bottom: each rope's "
            f"static state is its own equilibrium, without contact between the ropes, so the "
            f"run starts with a penalty overlap of {D - d[k]:.3g} m there (a larger "
            f"balance_rope.spacing, or the other order of the lay directions, avoids it)")


def rope_static_info(static, k, n):
    """(end torques (2,) [N m], RBRSD states ("slip" | "stick", 2)) of rope k of n from a
    StaticSolution: its per-rope lists (solve_set_static) or, without them, its own values."""
    info = static.info
    if len(info.get("rope_end_torque_left", ())) == n:
        T = np.array([info["rope_end_torque_left"][k], info["rope_end_torque_right"][k]], float)
        modes = tuple("slip" if info[f"rope_rbrsd_slip_{side}"][k] else "stick"
                      for side in ("left", "right"))
        return T, modes
    return (np.array([info.get("end_torque_left", np.nan), info.get("end_torque_right", np.nan)],
                     float),
            (info.get("rbrsd_left", "stick"), info.get("rbrsd_right", "stick")))
