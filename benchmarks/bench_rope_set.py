"""Cost of a set of balance ropes: the paper hoist with 1, 2 and 3 ropes 0.6 m apart (wall s
per simulated s over the trip start, h = 0.01 s, Exudyn backend, integration only).

    python benchmarks/bench_rope_set.py [--t-end 1] [--counts 1 2 3]

The static state is solved once (the single rope) and shifted to each rope's Z offset
(exuhoist/model/rope_set.py); each run builds its hoist and integrates from it. Also reported: the
coordinates, Newton iterations per step and the smallest clearance of neighbouring ropes.
The cost should grow about linearly with the number of ropes (the system is N ropes coupled
only through the conveyances and the contact).
"""
from __future__ import annotations

import argparse
import time

from exuhoist import Scenario
from exuhoist.plugin.run import simulate
from exuhoist.plugin.static import solve_static


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--counts", type=int, nargs="+", default=[1, 2, 3])
    a = ap.parse_args(argv)
    sc = Scenario.paper()
    t0 = time.perf_counter()
    st = solve_static(sc)
    print(f"static solve (one rope): {time.perf_counter() - t0:.1f} s")
    base = None
    print("ropes  coordinates  wall/sim s  ratio  Newton it/step  min clearance [m]")
    for n in a.counts:
        scn = sc.with_updates({"balance_rope.count": n, "balance_rope.spacing": 0.6})
        sol = simulate(scn, a.t_end, progress=False, static=st)
        w = sol.info["wall_per_simulated_second"]
        base = w if base is None else base
        clear = sol.summary().get("rope_clearance_min", float("nan"))
        print(f"{n:5d}  {sol.info['n_coordinates']:11d}  {w:10.2f}  {w / base:5.2f}  "
              f"{sol.info['newton_iterations_per_step']:14.2f}  {clear:.4f}")


if __name__ == "__main__":
    main()
