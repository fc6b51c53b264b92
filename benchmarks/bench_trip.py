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

``--whole`` runs the whole paper trip (moving mesh, the default settings) and measures CPU
seconds (``time.process_time``, not wall: the machines are shared), in one process:

    python benchmarks/bench_trip.py --whole [--t-end 158] [--window 2] [--work DIR]
        [--yardstick-dir /work/shared/bench]
    python benchmarks/bench_trip.py --residual WORK/whole/at_50

1. the yardstick (yardstick.py ``plain_cable_s_per_s``: a plain Exudyn cable of the rope's
   section refactorised every step, its solve CPU-timed) before every segment of 2. and after
   the last: each window is compared with the mean of the yardsticks before and after it;
2. the trip, integrated in segments that end at the window starts (0, 50, 70, 110, 117, 125
   s): each segment resumes the last one's checkpoint (the same run: tests/plugin/
   test_resume.py), whose rope state is kept for 3.; the integration's CPU time (the solver's
   steps and restarts), Newton iterations and Jacobians are read at every output
   (Solution.info["wall_at_output"]);
3. the plain cable doing the trip's own motion: the plain cable of ``--from-run`` started in
   the balance rope's state at each window start, ends moving with the trip, for
   ``--window`` s (CPU-timed).
Printed: per window Newton iterations and Jacobians per step, CPU s per simulated s, its
share of the trip's integration, and its ratios to the yardstick and to the plain cable;
then the whole trip's ratio to the yardstick (integration CPU / (t_end x yardstick)) and to
the plain cable (the windows' plain-cable costs weighted by their lengths).
``--residual RUN_DIR``: the CPU time of one residual evaluation and of its parts (each
object's force callback alone, Exudyn's own share) one output after that run's checkpoint.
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


WHOLE_WINDOWS = ((0.0, 50.0), (50.0, 70.0), (70.0, 110.0), (110.0, 117.0), (117.0, 125.0),
                 (125.0, 158.0))


def cpu_timed(module):
    """A stand-in for ``module.time`` whose perf_counter is the process's CPU clock: the
    module's own wall timing (yardstick.py, bench_hoist.py) then measures CPU seconds."""
    import types
    saved = module.time
    module.time = types.SimpleNamespace(perf_counter=time.process_time)
    return saved


def yardstick_cpu(directory, runs=1):
    """CPU s per simulated s of the yardstick (median of ``runs``)."""
    import sys
    sys.path.insert(0, str(directory))
    try:
        import yardstick
    except ImportError:
        raise SystemExit(f"no yardstick.py in {directory} (--yardstick-dir)")
    saved = cpu_timed(yardstick)
    try:
        return float(np.median([yardstick.plain_cable_s_per_s() for _ in range(runs)]))
    finally:
        yardstick.time = saved


def rope_state(sc, run_dir):
    """(t, X, V, element lengths) of the balance rope in the checkpoint of a moving-mesh run."""
    from exuhoist.plugin.checkpoint import restore_state
    from exuhoist.plugin.run import build_hoist
    from exuhoist.run.driver import RunState
    snap, meta, _ = read_checkpoint(run_dir)
    _, mbs, items = build_hoist(sc, moving_mesh=bool(meta.get("moving_mesh", True)))
    restore_state(mbs, items, snap, RunState.from_meta(meta, snap))
    br = items.balance_rope
    return (float(snap["t"]), br.coordinates(mbs), br.velocities(mbs),
            np.asarray(snap["element_lengths"], float))


def plain_cable_cpu(sc, t0, X, V, le, window):
    """CPU s per simulated s of the plain cable (bench_hoist.plain_cable_travel) from the rope
    state X, V at t0."""
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_hoist as bh
    saved = cpu_timed(bh)
    try:
        return bh.plain_cable_travel(sc, t0, X, V, le, window)[0]
    finally:
        bh.time = saved


def whole_trip(sc, t_end, work, yardstick_dir):
    """The trip 0 -> t_end in segments ending at the window starts (each resumed from the last
    one's checkpoint; a copy of it kept per window start in work), the yardstick measured
    before every segment and after the last; returns the rows of info["wall_at_output"] of
    all segments, their column names, the checkpoint folders {t0: folder} and the
    yardsticks {t: CPU s per simulated s} at the segment ends (0 included)."""
    work = Path(work)
    run = work / "trip"
    shutil.rmtree(run, ignore_errors=True)
    static = exuhoist.solve_static(sc, backend="exudyn")
    stops = sorted({t for t, _ in WHOLE_WINDOWS if 0.0 < t < t_end} | {t_end})
    rows, folders, yard = [], {}, {0.0: yardstick_cpu(yardstick_dir)}
    for k, t in enumerate(stops):
        if k == 0:
            sol = exuhoist.simulate(sc, t_end=t, out_dir=run, progress=False, static=static,
                                    save_every=1e9)
        else:
            sol = resume(run, t_end=t, progress=False, static=static, save_every=1e9)
        rows.append(np.asarray(sol.info["wall_at_output"], float))
        cols = str(sol.info["wall_at_output_columns"]).split()
        if t < t_end:
            folders[t] = work / f"at_{t:g}"
            shutil.rmtree(folders[t], ignore_errors=True)
            shutil.copytree(run, folders[t])
        yard[t] = yardstick_cpu(yardstick_dir)
        print(f"  trip to {t:g} s integrated (yardstick {yard[t]:.3f} CPU s/s)", flush=True)
    return np.concatenate(rows), cols, folders, yard


def whole(a):
    sc = exuhoist.Scenario.paper()
    t_end = float(a.t_end) if a.t_end else float(sc.t_end)
    work = Path(a.work) / "whole"
    work.mkdir(parents=True, exist_ok=True)
    w, cols, folders, yard = whole_trip(sc, t_end, work, a.yardstick_dir)
    ic = {c: cols.index(c) for c in ("t", "newton_iterations", "jacobians", "cpu")}
    h = sc.solver.h
    total = float(w[-1, ic["cpu"]])
    static = exuhoist.solve_static(sc, backend="exudyn")
    X0 = np.asarray(static.balance_rope.q, float).reshape(-1, 8)
    print(f"\nthe paper trip 0-{t_end:g} s (moving mesh, default settings); yardstick "
          f"{min(yard.values()):.3f}-{max(yard.values()):.3f} CPU s per simulated s (each "
          f"window against the mean of the yardsticks before and after it)")
    print(f"  {'window':>11s} {'it/step':>8s} {'Jac/step':>8s} {'CPU s/s':>8s} {'share':>6s} "
          f"{'/yardstick':>10s} {'/plain cable':>12s}")
    plain_weighted = yard_weighted = 0.0
    for t0, t1 in WHOLE_WINDOWS:
        if t0 >= t_end:
            continue
        t1 = min(t1, t_end)
        i0 = np.flatnonzero(w[:, ic["t"]] <= t0 + 1e-9)
        A = w[i0[-1]] if i0.size else np.zeros(w.shape[1])
        B = w[np.flatnonzero(w[:, ic["t"]] <= t1 + 1e-9)[-1]]
        d = B - A
        steps = (t1 - t0) / h
        cpu = d[ic["cpu"]] / (t1 - t0)
        if t0 <= 0:
            le = exuhoist.balance_rope_mesh(sc).element_lengths
            plain = plain_cable_cpu(sc, 0.0, X0, np.zeros_like(X0), le, a.window)
        else:
            _, X, V, le = rope_state(sc, folders[t0])
            plain = plain_cable_cpu(sc, t0, X, V, le, a.window)
        y = 0.5 * (yard[t0] + yard[t1])
        plain_weighted += plain * (t1 - t0)
        yard_weighted += y * (t1 - t0)
        print(f"  {t0:5g}-{t1:<5g} {d[ic['newton_iterations']] / steps:8.2f} "
              f"{d[ic['jacobians']] / steps:8.2f} {cpu:8.2f} {d[ic['cpu']] / total:6.0%} "
              f"{cpu / y:10.2f} {cpu / plain:12.2f}", flush=True)
    steps = t_end / h
    print(f"  {'whole trip':>11s} {w[-1, ic['newton_iterations']] / steps:8.2f} "
          f"{w[-1, ic['jacobians']] / steps:8.2f} {total / t_end:8.2f} {1:6.0%} "
          f"{total / yard_weighted:10.2f} {total / plain_weighted:12.2f}")
    print(f"\nwhole trip: {total / yard_weighted:.2f} yardstick-trips (integration "
          f"{total:.0f} CPU s), {total / plain_weighted:.2f} times the plain cable doing the "
          f"trip's motion")


def _cpu_per_call(f, n):
    f()
    c0 = time.process_time()
    for _ in range(n):
        f()
    return (time.process_time() - c0) / n


def residual_parts(run_dir, n=200):
    """CPU ms of one residual evaluation (Exudyn's ODE2 right-hand side with every user
    function) and of each part, at the state one output after the checkpoint of run_dir:
    each object's force callback called alone with the same arguments, and Exudyn's own share
    (every force callback replaced by one returning its stored vector)."""
    import exudyn as exu
    import exuhoist.plugin.stepper as stepper
    out = {}
    advance = stepper.ExudynStepper.advance

    def profiled(self, t_target):
        advance(self, t_target)
        if out:
            return
        mbs, solver, items = self.mbs, self.solver, self.items
        sd = mbs.systemData
        cur = exu.ConfigurationType.Current
        t = float(solver.it.currentTime)
        q = np.array(sd.GetODE2Coordinates(configuration=cur))
        qt = np.array(sd.GetODE2Coordinates_t(configuration=cur))
        out["t"] = t
        out["residual (all)"] = _cpu_per_call(lambda: solver.ComputeODE2RHS(mbs), n)
        objs = {"balance rope": items.balance_rope.torsion_object,
                "hoisting rope left": items.rope_left.object,
                "hoisting rope right": items.rope_right.object}
        if items.contact is not None:
            objs["rope-rope contact"] = items.contact.object
            out["touching pairs"] = items.contact.contact.state(
                items.balance_rope.coordinates(mbs)[:, :3])[0]
        saved = {}
        for name, obj in objs.items():
            F = mbs.GetObjectParameter(obj, "forceUserFunction")["function"]
            ltg = np.asarray(sd.GetObjectLTGODE2(obj), int)
            qo, qto = list(q[ltg]), list(qt[ltg])
            out[name] = _cpu_per_call(lambda: F(mbs, t, obj, qo, qto), n)
            saved[obj] = (F, np.asarray(F(mbs, t, obj, qo, qto), float).copy())
        for obj, (F, val) in saved.items():
            mbs.SetObjectParameter(obj, "forceUserFunction", lambda m, tt, i, a, b, v=val: v)
        out["Exudyn's own (loads, constraints, lists)"] = _cpu_per_call(
            lambda: solver.ComputeODE2RHS(mbs), n)
        for obj, (F, _) in saved.items():
            mbs.SetObjectParameter(obj, "forceUserFunction", F)

    stepper.ExudynStepper.advance = profiled
    try:
        snap, _, _ = read_checkpoint(run_dir)
        with tempfile.TemporaryDirectory() as tmp:
            run = Path(tmp) / "run"
            shutil.copytree(run_dir, run)
            (run / "run.lock").unlink(missing_ok=True)
            resume(run, t_end=float(snap["t"]) + 0.05, progress=False)
    finally:
        stepper.ExudynStepper.advance = advance
    print(f"\none residual evaluation at t = {out.pop('t'):.2f} s ({out.pop('touching pairs', 0)} "
          f"touching pairs), CPU ms:")
    for k, v in out.items():
        print(f"  {k:42s} {1e3 * v:7.3f}")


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
    ap.add_argument("--whole", action="store_true",
                    help="the whole trip's CPU time against the yardstick, per window")
    ap.add_argument("--t-end", type=float, default=None,
                    help="with --whole: the trip's end (default: the whole trip)")
    ap.add_argument("--yardstick-dir", default="/work/shared/bench",
                    help="with --whole: the folder of yardstick.py")
    ap.add_argument("--residual", default=None, metavar="RUN_DIR",
                    help="the CPU time of one residual and of its parts, one output after the "
                         "checkpoint of RUN_DIR (e.g. WORK/whole/at_50 of --whole)")
    a = ap.parse_args(argv)
    if a.residual:
        return residual_parts(a.residual)
    if a.whole:
        if a.window == 1.0:
            a.window = 2.0
        return whole(a)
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
