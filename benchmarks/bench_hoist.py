"""All the speeds issue 5 asks for, measured in one run (wall s per simulated s, h = 0.01 s).

    python benchmarks/bench_hoist.py [--t-end 2] [--reference-t-end 1]

1. the plain Exudyn ANCF cable on the Table 2 mesh, ends following the trip start;
2. the full balance rope (cable + torsion/coupling object), same ends;
3. the full hoist through the plugin (exuhoist.simulate(backend="exudyn"), integration only);
4. the NumPy reference on the same hoist (integration only);
and the ratios full-hoist / plain-cable and reference / plugin. Speed targets live here, not in
tests: the machines are shared and noisy, so compare numbers from one run.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_balance_rope as bbr  # noqa: E402

import exuhoist  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--reference-t-end", type=float, default=1.0)
    a = ap.parse_args(argv)
    sc = exuhoist.Scenario.paper()
    h = sc.solver.h
    rows = {}
    _, mbs_p, _ = bbr.build_plain(sc, 5.0, "trip")
    rows["plain cable"] = bbr.run(mbs_p, h, a.t_end, True)[0] / a.t_end
    _, mbs_f, _ = bbr.build_full(sc, 5.0, case="trip")
    rows["full balance rope"] = bbr.run(mbs_f, h, a.t_end, True)[0] / a.t_end
    plug = exuhoist.simulate(sc, t_end=a.t_end, backend="exudyn", progress=False)
    rows["full hoist (plugin)"] = plug.info["wall_per_simulated_second"]
    ref = exuhoist.simulate(sc, t_end=a.reference_t_end, backend="numpy", progress=False)
    rows["full hoist (numpy reference)"] = ref.info["wall_per_simulated_second"]
    for k, v in rows.items():
        print(f"{k:30s} {v:8.3f} wall s / simulated s")
    print(f"{'full hoist / plain cable':30s} {rows['full hoist (plugin)'] / rows['plain cable']:8.2f}"
          f"   (target <= 2)")
    print(f"{'reference / plugin':30s} {rows['full hoist (numpy reference)'] / rows['full hoist (plugin)']:8.2f}")
    print(f"{'faster than real time':30s} {'yes' if rows['full hoist (plugin)'] < 1 else 'no'}")


if __name__ == "__main__":
    main()
