"""Speed of the paper trip by phase, measured in one run (wall s per simulated s, h = 0.01 s).

    python benchmarks/bench_trip.py [--phases start,travel,swing] [--window 1]
        [--work DIR] [--baseline]
    python benchmarks/bench_trip.py --from-run RUN_DIR [--fixed-run DIR]

For each phase (start: from t = 0; travel: from 12 s, 6 m/s; swing: from 110 s, where the loop
starts to swing widely) and ``--window`` simulated seconds:
1. the plain Exudyn ANCF cable on the same mesh, refactorised every step (a Jacobian per
   step, modified Newton), started in the balance rope's state at the phase start with its ends
   moving rigidly with the trip: the machine's yardstick;
2. the full hoist as ``exuhoist.simulate`` runs it (moving mesh, whole-rope element), resumed
   from a checkpoint at the phase start of one trip run kept in --work (made once);
3. with --baseline also the fixed-mesh hoist (Exudyn's cable elements, loop-following remesh).
Printed per phase: wall s / simulated s, Newton iterations and Jacobians per step, where the
time goes (Exudyn's timers: residual incl. the force callbacks, Jacobian incl. the Jacobian
callbacks, factorisation, Newton increment, PostNewton = the RBRSD hook; the rest is output,
restarts and Python between the output intervals) and the ratio to the plain cable. Speed
targets live here, not in tests: the machines are shared, so only ratios from one run compare.

``--from-run`` reads a finished (or partial) trip run instead (``exuhoist run --out RUN_DIR``;
its solution stores the wall time, Newton counts and timers at every output) and gives the
same numbers for the issue's phase windows (start 0-1 s, travel 12-14 s, swing 110-125 s)
and the whole run; the plain cable is measured now, from the static state and from the
checkpoint of a fixed-mesh run at the phase start (``--fixed-run``, else made in --work; the
swing's only from ``--fixed-run``, a fixed-mesh run to 110 s being long). The whole trip's
ratio is to the mean of the plain cable's phases.
"""
from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

import exuhoist
from exuhoist import resume
from exuhoist.plugin.checkpoint import read_checkpoint
from exuhoist.plugin.solver import TIMER_FIELDS
from exuhoist import ExudynBackend

PHASES = {"start": 0.0, "travel": 12.0, "swing": 110.0}


def trip_run(sc, t0, work, moving_mesh):
    """A trip run into ``work`` reaching t0 (made once; later calls reuse it)."""
    work = Path(work)
    if t0 <= 0:
        return None
    try:
        snap, _, _ = read_checkpoint(work)
        if snap["t"] >= t0 - 1e-9:
            return work
    except (FileNotFoundError, ValueError):
        pass
    print(f"making the state at t = {t0:g} s into {work} (once)", flush=True)
    if work.exists():
        try:
            snap, _, _ = read_checkpoint(work)
            resume(work, t_end=t0, progress=True)
            return work
        except (FileNotFoundError, ValueError):
            shutil.rmtree(work)
    exuhoist.simulate(sc, t_end=t0, out_dir=work, progress=True, save_every=5.0, backend=ExudynBackend(moving_mesh=moving_mesh))
    return work


def _window(sol, t0):
    w = np.asarray(sol.info["wall_at_output"], float)
    w = w[w[:, 0] > t0 + 1e-9]
    first = np.asarray(sol.info["wall_at_output"], float)
    first = first[first[:, 0] <= t0 + 1e-9]
    base = first[-1] if first.size else np.zeros(w.shape[1])
    return w[-1] - base


def hoist_window(sc, t0, window, work, moving_mesh):
    """(wall/sim, it/step, jac/step, timers dict) of the hoist over [t0, t0 + window]."""
    h = sc.solver.h
    if t0 <= 0:
        sol = exuhoist.simulate(sc, t_end=window, progress=False, backend=ExudynBackend(moving_mesh=moving_mesh))
        d = _window(sol, -1.0)
    else:
        src = trip_run(sc, t0, work, moving_mesh)
        snap, _, _ = read_checkpoint(src)
        with tempfile.TemporaryDirectory() as tmp:
            run = Path(tmp) / "run"
            shutil.copytree(src, run)
            if abs(snap["t"] - t0) > 1e-9:
                raise SystemExit(f"{src}: checkpoint at {snap['t']:g} s, not {t0:g} s")
            sol = resume(run, t_end=t0 + window, progress=False)
        d = _window(sol, t0)
    steps = d[0] / h
    timers = {f: d[4 + j] / d[0] for j, f in enumerate(TIMER_FIELDS)}
    return d[1] / d[0], d[2] / steps, d[3] / steps, timers


def plain_cable(sc, t0, window, work):
    """Wall s / simulated s of the plain cable refactorised every step (bench_hoist's
    plain_cable_travel: from the fixed-mesh run's rope state at t0, or the static state)."""
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_hoist as bh
    if t0 <= 0:
        st = exuhoist.solve_static(sc, backend="exudyn")
        X = np.asarray(st.balance_rope.q, float).reshape(-1, 8)
        V = np.zeros_like(X)
        le = exuhoist.balance_rope_mesh(sc).element_lengths
        return bh.plain_cable_travel(sc, 0.0, X, V, le, window)[0]
    src = trip_run(sc, t0, work, False)
    _, X, V, le = bh.travel_state(sc, t0, src)
    return bh.plain_cable_travel(sc, t0, X, V, le, window)[0]


RUN_WINDOWS = {"start": (0.0, 1.0), "travel": (12.0, 14.0), "swing": (110.0, 125.0)}


def run_windows(sol):
    """{phase: (wall/sim, it/step, jac/step, timers, t0, t1)} of a stored run over RUN_WINDOWS
    and the whole run ("trip"), from its info["wall_at_output"]."""
    w = np.asarray(sol.info["wall_at_output"], float)
    t_end = float(w[-1, 0])
    h = sol.scenario.solver.h
    out = {}
    for name, (t0, t1) in list(RUN_WINDOWS.items()) + [("trip", (0.0, t_end))]:
        if t1 > t_end + 1e-9:
            continue
        i0 = np.flatnonzero(w[:, 0] <= t0 + 1e-9)
        a = w[i0[-1]] if i0.size else np.zeros(w.shape[1])
        b = w[np.flatnonzero(w[:, 0] <= t1 + 1e-9)[-1]]
        d = b - a
        steps = d[0] / h
        out[name] = (d[1] / d[0], d[2] / steps, d[3] / steps,
                     {f: d[4 + j] / d[0] for j, f in enumerate(TIMER_FIELDS)}, t0, float(b[0]))
    return out


def from_run(a):
    from exuhoist.results.compare import load_run
    sol = load_run(a.from_run)
    sc = sol.scenario
    rows = run_windows(sol)
    work = Path(a.work)
    fixed = Path(a.fixed_run) if a.fixed_run else None
    plains = {}
    for name, (t0, _t1) in RUN_WINDOWS.items():
        if name not in rows:
            continue
        if t0 <= 0:
            plains[name] = plain_cable(sc, 0.0, a.window, work / "fixed")
            continue
        src = None
        if fixed is not None:
            try:
                snap, _, _ = read_checkpoint(fixed)
                src = fixed if abs(snap["t"] - t0) < 1e-9 else None
            except (FileNotFoundError, ValueError):
                src = None
        if src is None and name == "swing":
            print(f"swing: no fixed-mesh checkpoint at {t0:g} s (--fixed-run): no plain cable")
            continue
        plains[name] = plain_cable(sc, t0, a.window, src or work / "fixed")
    info = sol.info
    print(f"\nrun {a.from_run}: moving mesh {bool(info.get('moving_mesh'))}, "
          f"0-{rows['trip'][5]:g} s, integration {info.get('wall_time_integration', float('nan')):.0f} s "
          f"of {info.get('wall_time', float('nan')):.0f} s wall")
    for name, (wall, it, jac, tm, t0, t1) in rows.items():
        parts = ", ".join(f"{k} {v:.2f}" for k, v in tm.items() if v > 0.005 * wall)
        plain = plains.get(name, np.mean(list(plains.values())) if name == "trip" and plains
                           else None)
        ratio = "" if plain is None else f"   plain cable {plain:.2f}, ratio {wall / plain:.2f}"
        print(f"  {name:7s} {t0:6.1f}-{t1:6.1f} s {wall:7.2f} wall s/s ({it:.2f} it/step, "
              f"{jac:.2f} Jacobians/step; {parts}){ratio}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phases", default="start,travel")
    ap.add_argument("--window", type=float, default=1.0)
    ap.add_argument("--work", default=str(Path(tempfile.gettempdir()) / "exuhoist_bench_trip"))
    ap.add_argument("--baseline", action="store_true", help="also the fixed-mesh hoist")
    ap.add_argument("--from-run", default=None, metavar="RUN_DIR",
                    help="the phases of a stored trip run (module docstring)")
    ap.add_argument("--fixed-run", default=None, metavar="DIR",
                    help="with --from-run: a fixed-mesh run whose checkpoint is at a phase start")
    a = ap.parse_args(argv)
    if a.from_run:
        return from_run(a)
    sc = exuhoist.Scenario.paper()
    work = Path(a.work)
    rows = []
    for name in a.phases.split(","):
        t0 = PHASES[name]
        t_start = time.perf_counter()
        plain = plain_cable(sc, t0, a.window, work / "fixed")
        hoist = hoist_window(sc, t0, a.window, work / "moving", True)
        base = hoist_window(sc, t0, a.window, work / "fixed", False) if a.baseline else None
        rows.append((name, t0, plain, hoist, base))
        print(f"\n{name} ({t0:g} .. {t0 + a.window:g} s; measured in "
              f"{time.perf_counter() - t_start:.0f} s)")
        print(f"  {'plain cable, refactorised each step':38s} {plain:7.2f} wall s/s")
        for label, r in (("hoist (moving mesh)", hoist), ("hoist (fixed mesh)", base)):
            if r is None:
                continue
            wall, it, jac, tm = r
            parts = ", ".join(f"{k} {v:.2f}" for k, v in tm.items() if v > 0.005 * wall)
            print(f"  {label:38s} {wall:7.2f} wall s/s  ({it:.2f} it/step, {jac:.2f} Jacobians/"
                  f"step; {parts})   ratio to plain cable {wall / plain:.2f}")
    print("\nwall s per simulated s, ratio to the plain cable of the same phase:")
    for name, t0, plain, hoist, base in rows:
        extra = f", fixed mesh {base[0] / plain:.2f}" if base else ""
        print(f"  {name:7s} moving mesh {hoist[0] / plain:.2f}{extra}")


if __name__ == "__main__":
    main()
