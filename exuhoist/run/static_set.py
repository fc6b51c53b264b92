"""The static state of a set of balance ropes, from one static solve per distinct rope; shared
by both backends (each passes its own single-rope solve)."""
from __future__ import annotations

import numpy as np

from ..model.clearance import set_clearance
from ..model.rope_set import rope_offsets, rope_scenario, shifted_state
from ..results.solution import StaticSolution

__all__ = ["solve_set_static"]


def solve_set_static(scenario, solve_one, backend):
    """StaticSolution of a rope set: the single-rope scenario of each rope (``rope_scenario``)
    solved by ``solve_one`` (identical ones once), each state moved to its z_k. ``info``: the
    first rope's, with per-rope lists rope_end_torque_left/right [N m] and
    rope_rbrsd_slip_left/right (1: slipping, 0: sticking or free), the summed wall_time and
    the static clearance of every pair of ropes, rope_static_clearance [m] and its height above
    the loop bottom rope_static_clearance_height [m] (clearance.set_clearance; the ropes'
    static states are solved without contact between them: static_overlap_message)."""
    z = rope_offsets(scenario)
    solved, per = [], []
    for k in range(len(z)):
        sc_k = rope_scenario(scenario, k)
        for s_, sol in solved:
            if s_ == sc_k:
                break
        else:
            sol = solve_one(sc_k)
            solved.append((sc_k, sol))
        per.append(sol)
    ropes = [shifted_state(sol.balance_rope, float(dz)) for sol, dz in zip(per, z)]
    info = dict(per[0].info)
    for side in ("left", "right"):
        info[f"rope_end_torque_{side}"] = [float(p.info.get(f"end_torque_{side}", 0.0))
                                           for p in per]
        info[f"rope_rbrsd_slip_{side}"] = [1.0 if p.info.get(f"rbrsd_{side}") == "slip" else 0.0
                                           for p in per]
    info["wall_time"] = float(sum(s.info.get("wall_time", 0.0) for _, s in solved))
    if len(ropes) > 1:
        d, h = set_clearance([np.asarray(r.r, float) for r in ropes])
        info["rope_static_clearance"], info["rope_static_clearance_height"] = d.tolist(), h.tolist()
    return StaticSolution(scenario, ropes[0], backend, info, ropes[1:])
