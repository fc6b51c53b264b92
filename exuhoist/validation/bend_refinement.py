"""The axially moving mesh against the loop-following mesh as the loop's bend is refined, and
without the rope's Kelvin-Voigt damping: where the two descriptions differ.

    python -m exuhoist.validation.bend_refinement [--t-end 6] [--out DIR] [--only NAME]

A rope flowing round the bend passes through its bending boundary layers, about
sqrt(EI / T) = 0.16 m long at the loop bottom of the paper case. Kelvin-Voigt damping reads the
material strain rate there: on the loop-following mesh the nodes move with the material, on
the moving mesh it is the rate of the element field at a material point that flows through
the elements. The two converge to the same motion when the bend's elements are short against
the boundary layer, and agree at any mesh without the damping (zeta_B = 0). Each case runs
both descriptions over 0-t_end (the trip's acceleration phase, where the difference grows) and
prints the difference of the loop's in-plane extreme (analysis.lateral_extremes, +X) every
second: moving minus loop-following in the same case, and each run against the finest
loop-following run. Runs are kept in DIR and not repeated.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from exuhoist import Scenario
from exuhoist.results.analysis import lateral_extremes
from exuhoist import ExudynBackend

PART_V = {"bend_0.2": 0.2, "bend_0.1": 0.1, "bend_0.05": 0.05}
CASES = {**{k: {"mesh.element_lengths": (3.2, 1.6, 0.8, 0.4, v, 0.4, 0.8, 1.6, 3.2)}
            for k, v in PART_V.items()},
         "no_damping": {"balance_rope.zeta_B": 0.0}}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=6.0)
    ap.add_argument("--out", default="exuhoist-validation/bend_refinement")
    ap.add_argument("--only", choices=CASES, default=None)
    a = ap.parse_args(argv)
    from exuhoist.api import simulate, solve_static
    from exuhoist.results.solution import load
    out = Path(a.out)
    sols = {}
    for name, updates in CASES.items():
        sc = Scenario.paper().with_updates(updates)
        static = None
        for desc, moving in (("loop_following", False), ("moving_mesh", True)):
            path = out / f"{name}_{desc}.npz"
            if path.exists():
                sols[name, desc] = load(path)
                continue
            if a.only and name != a.only:
                continue
            static = static or solve_static(sc, backend="exudyn")
            sol = simulate(sc, a.t_end, static=static, progress=True, backend=ExudynBackend(moving_mesh=moving))
            out.mkdir(parents=True, exist_ok=True)
            sol.save(path)
            sols[name, desc] = sol
    times = np.arange(1.0, a.t_end + 1e-9, 1.0)

    def at_seconds(sol, d):
        return [float(d[np.argmin(np.abs(sol.t[:d.size] - tt))]) for tt in times]

    ext = {k: lateral_extremes(s).x_right for k, s in sols.items()}
    result = {}
    print(f"loop in-plane +X [mm] at {', '.join(f'{x:g}' for x in times)} s")
    print("moving mesh - loop-following mesh, same case:")
    for name in CASES:
        if (name, "moving_mesh") in sols and (name, "loop_following") in sols:
            n = min(ext[name, "moving_mesh"].size, ext[name, "loop_following"].size)
            d = at_seconds(sols[name, "moving_mesh"],
                           ext[name, "moving_mesh"][:n] - ext[name, "loop_following"][:n])
            result[f"{name}: moving - loop_following"] = d
            print(f"  {name:10s} " + " ".join(f"{1e3 * x:6.2f}" for x in d))
    ref = ("bend_0.05", "loop_following")
    if ref in sols:
        print("each run - the 0.05 m loop-following run (with damping):")
        for (name, desc), sol in sols.items():
            if name == "no_damping":
                continue
            n = min(ext[name, desc].size, ext[ref].size)
            d = at_seconds(sol, ext[name, desc][:n] - ext[ref][:n])
            result[f"{name}/{desc} - {ref[0]}/{ref[1]}"] = d
            print(f"  {name:10s} {desc:15s} " + " ".join(f"{1e3 * x:6.2f}" for x in d))
    out.mkdir(parents=True, exist_ok=True)
    from ..files import write_json
    write_json(out / "bend_refinement.json", result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
