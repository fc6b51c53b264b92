"""The hoist's speeds, measured in one run (wall s per simulated s, h = 0.01 s).

    python benchmarks/bench_hoist.py [--t-end 2] [--reference-t-end 1] [--travel-t0 12]
        [--travel-window 1] [--work DIR]

Start of the trip (t = 0 .. t_end, the hoist accelerating from rest):
1. the plain Exudyn ANCF cable on the Table 2 mesh, ends following the trip start;
2. the full balance rope (cable + torsion/coupling object), same ends;
3. the full hoist through the plugin (exuhoist.simulate(backend="exudyn"), integration only);
4. the NumPy reference on the same hoist (integration only);
At travel speed (6 m/s; --travel-t0 0 skips this part), from the state of one paper-trip run
at t0 (simulated once and kept in --work, default a folder in the temp dir):
5. the plain cable started in the balance rope's state at t0 (same mesh, positions, slopes,
   velocities), its ends moving rigidly with the trip;
6. the full hoist resumed from that run's checkpoint at t0 (exuhoist.resume: a solver
   restart, loop-following remesh and charts as in the run);
each over --travel-window simulated seconds.
And the ratios full-hoist / plain-cable (both windows) and reference / plugin. Speed targets
live here, not in tests: the machines are shared and noisy, so compare numbers from one run.
"""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import exudyn as exu

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_balance_rope as bbr  # noqa: E402

import exuhoist  # noqa: E402
from exuhoist.model.trip import Trip  # noqa: E402


def travel_state(sc, t0, work):
    """(t0, X, V, element lengths) of the balance rope at t0 of the paper trip, from the
    checkpoint of a run kept in work (made once: exuhoist.simulate(out_dir=work))."""
    from exuhoist.plugin.checkpoint import read_checkpoint, restore_state as _restore
    from exuhoist.plugin.run import build_hoist
    work = Path(work)
    try:
        snap, meta, _ = read_checkpoint(work)
        ok = abs(snap["t"] - t0) < 1e-9
    except (FileNotFoundError, ValueError):
        ok = False
    if not ok:
        print(f"making the travel state: paper trip 0 -> {t0:g} s into {work} (once)")
        if work.exists():
            shutil.rmtree(work)
        exuhoist.simulate(sc, t_end=t0, backend="exudyn", out_dir=work, progress=True)
        snap, meta, _ = read_checkpoint(work)
    _, mbs, items = build_hoist(sc)
    _restore(mbs, items, snap, meta)
    br = items.balance_rope
    return snap["t"], br.coordinates(mbs), br.velocities(mbs), np.asarray(snap["element_lengths"])


def plain_cable_travel(sc, t0, X, V, le, window):
    """Wall s / simulated s of the plain cable from the balance-rope state (X, V) at t0, ends
    moving rigidly with the trip (left up, right down), for ``window`` s."""
    from exuhoist.plugin.cable import add_cable, attach_cable_end, dynamic_settings
    from exuhoist.model.trip import Trip
    br, tr = sc.balance_rope, Trip(sc)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_cable(mbs, le, X[:, 0:3], X[:, 4:7], br.rho, br.Q_a, br.EI,
                      axial_damping=br.zeta_B * br.Q_a, bending_damping=br.zeta_B * br.EI,
                      gravity=(0.0, -sc.g, 0.0), show=False)
    for i, nd in enumerate(items.nodes):
        mbs.SetNodeParameter(nd, "initialVelocities", list(V[i, [0, 1, 2, 4, 5, 6]]))
    s0 = tr.s(t0)
    attach_cable_end(mbs, items, 0, lambda t: [0.0, tr.s(t) - s0, 0.0], lambda t: [0.0, tr.v(t), 0.0])
    attach_cable_end(mbs, items, -1, lambda t: [0.0, s0 - tr.s(t), 0.0], lambda t: [0.0, -tr.v(t), 0.0])
    mbs.Assemble()
    ss = dynamic_settings(sc.solver.h, t0 + window, spectral_radius=sc.solver.rho_inf,
                          relative_tolerance=sc.solver.newton_rtol, jacobian_each_step=True)
    ss.timeIntegration.startTime = t0
    ss.timeIntegration.numberOfSteps = int(round(window / sc.solver.h))
    ss.timeIntegration.adaptiveStep = True
    solver = exu.MainSolverImplicitSecondOrder()
    w0 = time.perf_counter()
    solver.SolveSystem(mbs, ss)
    wall = time.perf_counter() - w0
    steps = ss.timeIntegration.numberOfSteps
    return wall / window, solver.it.newtonStepsCount / steps, solver.it.newtonJacobiCount / steps


def hoist_travel(work, t0, window):
    """Wall s / simulated s (integration only), Newton it/step, Jacobians/step of the full
    hoist resumed at t0 from a copy of the run in work."""
    from exuhoist import resume
    from exuhoist.plugin.checkpoint import read_checkpoint
    snap, meta, _ = read_checkpoint(work)
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        shutil.copytree(work, run)
        sol = resume(run, t_end=t0 + window, progress=False)
    wall = sol.info["wall_time_integration"] - meta["wall_integration"]
    steps = round(window / meta["h"])
    nit = (sol.info["newton_iterations"] - meta["counts"][0]) / steps
    njac = (sol.info["jacobians"] - meta["counts"][1]) / steps
    return wall / window, nit, njac


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--reference-t-end", type=float, default=1.0)
    ap.add_argument("--travel-t0", type=float, default=12.0,
                    help="start of the travel-speed window [s] (0: skip it)")
    ap.add_argument("--travel-window", type=float, default=1.0)
    ap.add_argument("--work", default=str(Path(tempfile.gettempdir()) / "exuhoist_bench_travel"),
                    help="folder keeping the paper-trip run that gives the travel state")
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
    print(f"start of the trip (0 .. {a.t_end:g} s; reference 0 .. {a.reference_t_end:g} s), "
          f"h = {h:g} s")
    for k, v in rows.items():
        print(f"  {k:30s} {v:8.3f} wall s / simulated s")
    print(f"  {'full hoist / plain cable':30s} {rows['full hoist (plugin)'] / rows['plain cable']:8.2f}"
          f"   (target <= 2)")
    print(f"  {'reference / plugin':30s} {rows['full hoist (numpy reference)'] / rows['full hoist (plugin)']:8.2f}")
    print(f"  {'faster than real time':30s} {'yes' if rows['full hoist (plugin)'] < 1 else 'no'}"
          f"   (the plain cable: {'yes' if rows['plain cable'] < 1 else 'no'})")
    if a.travel_t0 > 0:
        t0, X, V, le = travel_state(sc, a.travel_t0, a.work)
        w = a.travel_window
        pc = plain_cable_travel(sc, t0, X, V, le, w)
        fh = hoist_travel(Path(a.work), t0, w)
        print(f"travel speed ({t0:g} .. {t0 + w:g} s, v = {Trip(sc).v(t0):g} m/s)")
        for name, (r, nit, njac) in (("plain cable", pc), ("full hoist (plugin)", fh)):
            print(f"  {name:30s} {r:8.3f} wall s / simulated s  ({nit:.2f} Newton it/step, "
                  f"{njac:.2f} Jacobians/step)")
        print(f"  {'full hoist / plain cable':30s} {fh[0] / pc[0]:8.2f}   (target <= 2)")
        print(f"  {'faster than real time':30s} {'yes' if fh[0] < 1 else 'no'}"
              f"   (the plain cable: {'yes' if pc[0] < 1 else 'no'})")


if __name__ == "__main__":
    main()
