"""The ``exuhoist`` command: info, static, run, sweep, identify, export, compare, modes, render,
rope, validate."""
from __future__ import annotations

import argparse
import contextlib
import math
import signal
import sys
from pathlib import Path

import numpy as np

from .backends import BACKENDS
from .errors import MissingExtraError, NotBuiltError, StaticSolveError
from .run.progress import SAVE_EVERY, SAVE_EVERY_WALL, check_save_every
from .results.compare import CHANNEL_TOLERANCES
from .model.scenario import Scenario, ScenarioError, derived_sources, iter_fields
from .run.timegrid import time_grid


def _scenario(path) -> Scenario:
    return Scenario.paper() if path is None else Scenario.from_toml(path)


@contextlib.contextmanager
def _output_folder(out, scenario, force=False, need_bytes=0):
    """The checked, claimed and locked output folder of a command (runfolder.py): writable
    (probe file), not holding another scenario's results unless ``force``, locked until the
    command ends. Raises RunFolderError before any work."""
    from . import files
    from .run import runfolder
    out = runfolder.prepare(out, need_bytes=need_bytes)
    with files.run_lock(out):
        removed = runfolder.claim(out, scenario, force=force)
        if removed:
            print(f"exuhoist: --force: removed the other scenario's {', '.join(removed)} from "
                  f"{out}", file=sys.stderr)
        yield out


def _fraction(text):
    """A relative tolerance: a finite number >= 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"expected a relative tolerance >= 0, got {text!r}")
    return v


def _seconds(text):
    """--checkpoint-every: a non-negative, finite number of (simulated) seconds."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"expected a non-negative number of seconds, got {text!r}")
    return v


def cmd_info(args) -> int:
    from .model.mesh import balance_rope_mesh, loop_position_estimate
    from .model.trip import Trip
    sc = _scenario(args.scenario)
    mesh = balance_rope_mesh(sc)
    trip = Trip(sc)
    ph = trip.phases
    n_rope = 2 * sc.hoisting_ropes.n_elements + 1
    print(f"scenario: {sc.name}")
    print("\ndegrees of freedom")
    print(f"  balance rope (ANCF16LC): {mesh.n_elements} elements, {mesh.n_nodes} nodes, "
          f"{mesh.n_coordinates} coordinates (8 per node)")
    print(f"  hoisting ropes: 2 x {sc.hoisting_ropes.n_elements} three-node elements, "
          f"2 x {n_rope} nodal coordinates")
    print("  conveyances: 2 (longitudinal)")
    print(f"  total: {mesh.n_coordinates + 2 * n_rope + 2} coordinates, 10 bilateral constraints "
          f"(g1-g10), 2 friction (RBRSD) torsion boundaries")
    print("\nbalance-rope mesh (Table 2)")
    print("  " + mesh.table().replace("\n", "\n  "))
    print(f"  loop's lowest point estimated at s = {loop_position_estimate(sc):g} m")
    print("\ntrip")
    travel = float(trip.s(trip.duration))          # the profile's own (a stop, a table)
    print(f"  acceleration {ph.t_acc:.4g} s, cruise {ph.t_cruise:.4g} s, deceleration "
          f"{ph.t_dec:.4g} s: {ph.duration:g} s for {travel:g} m at up to {ph.v_peak:.4g} m/s"
          + (" (the cruise read from the table)" if trip.planned_profile.endswith("table")
             else ""))
    print(f"  profile {trip.profile_name}; {trip.stop}")
    print(f"  left rope {sc.trip.l_left_0:g} -> {sc.trip.l_left_0 - travel:g} m, right rope "
          f"{sc.trip.l_right_0:g} -> {sc.trip.l_right_0 + travel:g} m")
    print("  " + format_profile(trip).replace("\n", "\n  "))
    print(f"  excitation e(t) = {sc.sheave.A0:g} sin({sc.sheave.k:g} s(t) / {sc.sheave.R:g}) m; "
          f"omega = k v / R = {sc.sheave.k * ph.v_peak / sc.sheave.R:g} rad/s at cruise")
    print(f"  end time: {sc.t_end:g} s")
    if sc.balance_rope.construction:
        from .model.ropes import costello
        rs = costello(sc.balance_rope.construction)
        print(f"\nbalance rope from its construction {sc.balance_rope.construction!r} "
              f"(`exuhoist rope` for the details)")
        print(f"  diameter {rs.diameter * 1e3:.4g} mm; EI bounds {rs.EI_slip:.4g} (wires "
              f"slipping, used) .. {rs.EI_stick:.4g} N m^2 (stuck); Q_b/Q_c - 1 = "
              f"{100 * rs.asymmetry:+.2f} %")
        if rs.source:
            print(f"  source: {rs.source}")
    late = [t for t in sc.output.configuration_times if t > sc.t_end]
    if late:
        print(f"  output.configuration_times {', '.join(f'{t:g}' for t in late)} s lie after the "
              f"end time: Fig. 9 shows the closest stored time (unless a run goes on longer)")
    print("\nparameters (value, unit, source)")
    default = Scenario()
    defaults = {p: v for p, v, _, _ in iter_fields(default)}
    derived = derived_sources(sc)
    for path, value, f, _ in iter_fields(sc):
        md = f.metadata
        changed = "" if value == defaults.get(path) else "   [changed from the paper case]"
        shown = list(value) if isinstance(value, tuple) else value
        if path in ("balance_rope.ropes", "hoisting_ropes.ropes") and value:
            from .model.scenario import _plain
            shown = _plain(value)
        source = derived.get(path, md.get("source", ""))
        print(f"  {path:34s} {shown!s:>24} {md.get('unit', ''):7s} {source}{changed}")
    return 0


def format_profile(trip) -> str:
    """The trip's speed profile as a small table: phases, then t, s, v, a at their boundaries,
    and a coarse speed-time sketch."""
    src = trip.profile.source
    head = f"profile: {src.get('profile', '')}"
    if src.get("table"):
        head += f" ({src.get('table_kind', '')} table {src['table']}, {src.get('table_rows', '?')} rows)"
    if "emergency_stop_time" in src:
        head += (f"; emergency stop at {src['emergency_stop_time']:g} s, "
                 f"{src['emergency_stop_deceleration']:g} m/s^2")
    lines = [head, "phases: " + ", ".join(f"{n} {a:g}-{b:g} s" for n, a, b in trip.segments),
             f"{'t [s]':>9} {'s [m]':>9} {'v [m/s]':>8} {'a [m/s^2]':>10}"]
    for t, s, v, a in trip.speed_table():
        lines.append(f"{t:9.3f} {s:9.3f} {v:8.3f} {a:10.4f}")
    T = trip.duration
    if T > 0:
        tt = np.linspace(0.0, T, 60)
        v = np.asarray(trip.v(tt), float)
        vmax = max(float(np.max(np.abs(v))), 1e-12)
        rows = 6
        lines.append(f"speed over 0..{T:g} s (top = {vmax:g} m/s):")
        for r in range(rows, 0, -1):
            lines.append("  |" + "".join("#" if abs(x) >= (r - 0.5) / rows * vmax else " "
                                         for x in v))
        lines.append("  +" + "-" * tt.size)
    return "\n".join(lines)


def cmd_export(args) -> int:
    from .results.export import export
    path = export(args.run_dir, fmt=args.format, out=args.out, every=args.every)
    print(f"wrote {path}")
    return 0


def cmd_compare(args) -> int:
    from .results.compare import compare, compare_table, load_run
    run = load_run(args.run_dir)
    csv = str(args.other).lower().endswith(".csv")
    if csv and args.plot:
        raise ValueError("--plot compares two runs (not a CSV)")
    ref = None if csv else load_run(args.other)
    tolerances = dict(force=args.rtol_force, other=args.rtol, slip=args.slip_share)
    tolerances.update(_tolerances(args.tolerance))
    cmp = (compare_table(run, args.other, t_max=args.t_max, tolerances=tolerances) if csv else
           compare(run, ref, t_max=args.t_max))
    print(cmp.table())
    if args.plot:
        from .results.compare import plot
        plot(run, ref, args.plot, t_max=args.t_max,
             labels=(Path(args.run_dir).name, Path(args.other).name))
        print(f"wrote {args.plot}")
    if args.json:
        cmp.save(args.json)
        print(f"wrote {args.json}")
    return 1 if args.check and not cmp.passed else 0


def _tolerances(items):
    """--tolerance CHANNEL=VALUE (repeatable) as {channel: value}."""
    out = {}
    for item in items or ():
        name, sep, value = str(item).partition("=")
        try:
            v = float(value)
        except ValueError:
            v = float("nan")
        if not sep or not name.strip() or not (math.isfinite(v) and v >= 0):
            raise ValueError(f"--tolerance {item!r}: expected CHANNEL=VALUE with a relative "
                             f"tolerance >= 0, e.g. sheave_tension_left=0.01")
        out[name.strip()] = v
    return out


def cmd_validate(args) -> int:
    from .validation.run import validate
    return validate(args.notebooks, fast=args.fast, out=args.out, engine=args.engine)


def cmd_static(args) -> int:
    from .api import solve_static
    from .run.resources import check_run
    from .files import write_json
    from .results.units import units_of
    sc = _scenario(args.scenario)
    check_run(sc, dynamic=False)
    with _output_folder(args.out, sc, force=args.force) as out:
        sol = solve_static(sc, backend=args.backend)
        sol.save(out / "static.npz")
        summary = sol.summary()
        write_json(out / "static_summary.json", summary, units=units_of(summary))
        sol.plot(out / "fig2_static.png")
    for k, v in summary.items():
        print(f"  {k:28s} {v}")
    print(f"wrote {out / 'static.npz'}, {out / 'static_summary.json'}, {out / 'fig2_static.png'}")
    return 0


def cmd_run(args) -> int:
    from .api import resume, simulate
    if args.resume is not None:
        given = [name for name, v in (("SCENARIO", args.scenario),
                                      ("--output-interval", args.output_interval),
                                      ("--backend", args.backend), ("--out", args.out),
                                      ("--force", args.force or None),
                                      ("--set", args.set or None),
                                      ("--moving-mesh", args.moving_mesh or None),
                                      ("--loop-following", args.loop_following or None))
                 if v is not None]
        if given:
            raise ScenarioError(f"--resume continues the run stored in {args.resume} with its own "
                                f"scenario, output interval, backend and folder: leave out "
                                f"{', '.join(given)}")
        if args.t_end is not None:
            _positive_time(args.t_end)
        with _resume_folder(args.resume) as out:
            if (out / "checkpoint.npz").is_file():
                print(f"exuhoist: resuming the run in {out} (from its checkpoint's static "
                      f"equilibrium)", file=sys.stderr)
            return _finish(out, lambda: resume(out, t_end=args.t_end, progress=True,
                                               save_every=args.checkpoint_every,
                                               save_every_wall=args.checkpoint_wall))
    sc = _scenario(args.scenario)
    if args.set:
        from .studies.sweeps import parse_set
        sc = sc.with_updates(parse_set(args.set))
    if args.output_interval is not None:
        sc = sc.with_updates({"output.interval": args.output_interval})
    backend = args.backend or "exudyn"
    grid = time_grid(sc.t_end if args.t_end is None else args.t_end, sc.solver.h,
                     sc.output.interval, warn=False)    # refused before any work
    check_save_every(args.checkpoint_every, grid.h, "--checkpoint-every")
    from .model.trip import plan_profile
    plan_profile(sc.trip)                   # a trip table is read and checked
    from .run.resources import check_run, disk_bytes
    check_run(sc, grid.t_end, grid.output_interval)
    every = dict(save_every=args.checkpoint_every, save_every_wall=args.checkpoint_wall)
    if getattr(args, "moving_mesh", False) and getattr(args, "loop_following", False):
        raise ScenarioError("--moving-mesh and --loop-following exclude each other")
    mesh = {}
    if getattr(args, "moving_mesh", False):
        if backend != "exudyn":
            raise ScenarioError("--moving-mesh needs the exudyn backend")
        mesh["moving_mesh"] = True
    if getattr(args, "loop_following", False):
        if backend != "exudyn":
            raise ScenarioError("--loop-following needs the exudyn backend (the reference "
                                "follows the loop wherever the mesh allows it)")
        mesh["loop_following"] = True
    if mesh:
        from .backends import backend_class
        backend = backend_class(backend)(**mesh)
    with _output_folder(args.out or "exuhoist-run", sc, force=args.force,
                        need_bytes=disk_bytes(sc, grid.t_end, grid.output_interval)) as out:
        print(f"exuhoist: {sc.name}: static equilibrium, then the trip to t = {grid.t_end:g} s "
              f"({args.backend or 'exudyn'} backend) into {out}", file=sys.stderr)
        return _finish(out, lambda: simulate(sc, t_end=args.t_end, backend=backend, progress=True,
                                             out_dir=out, **every))


def _positive_time(t):
    if not (math.isfinite(t) and t > 0):
        raise ValueError(f"--t-end {t!r}: must be a positive, finite number of seconds")


@contextlib.contextmanager
def _resume_folder(path):
    from . import files
    from .run import runfolder
    p = Path(path)
    if not p.is_dir():
        raise FileNotFoundError(f"{p}: no such run folder")
    runfolder.prepare(p)
    with files.run_lock(p):
        yield p


def _finish(out, run) -> int:
    """Run (simulate or resume, which write solution.npz), then the report; a failed run
    reports what it computed (exit 4)."""
    from .errors import SimulationError
    try:
        sol = run()
    except SimulationError as exc:
        partial = exc.partial
        print(f"\nexuhoist: {exc}", file=sys.stderr)
        if partial is None:
            return 4
        if partial.t.size > 2:
            print(f"exuhoist: summary and figures of the run up to t = {partial.t[-1]:g} s:",
                  file=sys.stderr)
            report(partial, out, solution_name="solution.partial.npz")
        return 4
    report(sol, out)
    return 0


def _limits(items):
    """``["min_sheave_slip_margin=1.5"]`` -> {metric: 1.5}; ScenarioError for a bad item."""
    from .studies.metrics import METRICS
    out = {}
    for item in items or ():
        key, sep, text = item.partition("=")
        try:
            value = float(text)
        except ValueError:
            value = None
        if not sep or key.strip() not in METRICS or value is None:
            raise ScenarioError(f"--limit {item!r}: expected METRIC=NUMBER with a metric of "
                                f"results.csv (e.g. min_sheave_slip_margin=1.5)")
        out[key.strip()] = value
    return out


def ensemble_arguments(a):
    """The arguments of ``exuhoist ensemble``."""
    a.add_argument("scenario", metavar="SCENARIO", help="scenario file, or 'paper'")
    a.add_argument("--out", required=True, help="ensemble folder (cases/, statics/, "
                   "results.csv, ensemble/)")
    a.add_argument("--n", type=int, default=16, help="members besides the nominal run "
                   "(default 16)")
    a.add_argument("--perturb", default=None, metavar="KEY=WIDTH[,...]",
                   help="ranges, e.g. sheave.A0=1%%,balance_rope.zeta_B=5%% (a percentage of "
                        "the nominal value, or an absolute half-width)")
    a.add_argument("--distribution", choices=("uniform", "normal"), default="uniform",
                   help="uniform within +-WIDTH (default) or normal with WIDTH as the "
                        "standard deviation")
    a.add_argument("--numerical", action="store_true", help="members differ in their time "
                   "step only (h = output interval / (m + i))")
    a.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    a.add_argument("--t-end", type=float, default=None, help="end time [s] of every member")
    a.add_argument("--divergence", type=float, default=0.5, metavar="METRES",
                   help="distance of the loop positions that marks the divergence time "
                        "(default 0.5 m)")
    a.add_argument("--backend", choices=BACKENDS, default="exudyn")
    a.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="change one field of the nominal scenario; repeatable")
    a.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing Dask scheduler (as for sweep)")
    a.add_argument("--workers", type=int, default=None, help="workers of the local cluster")
    a.add_argument("--force", action="append", nargs="?", const="all", default=[],
                   metavar="CASE", help="run a finished member again (its id, or 'all')")


def cmd_ensemble(args) -> int:
    import signal
    from .studies.ensemble import ensemble
    from .studies.sweeps import parse_set
    sc = Scenario.paper() if args.scenario == "paper" else Scenario.from_toml(args.scenario)
    if args.set:
        sc = sc.with_updates(parse_set(args.set))

    def stop(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    old = signal.signal(signal.SIGTERM, stop)
    try:
        res = ensemble(sc, n=args.n, perturb=args.perturb, t_end=args.t_end, out_dir=args.out,
                       seed=args.seed, distribution=args.distribution,
                       numerical=args.numerical, divergence_distance=args.divergence,
                       backend=args.backend, workers=args.workers, scheduler=args.scheduler,
                       force=args.force)
    except KeyboardInterrupt:
        print(f"exuhoist: ensemble interrupted; finished members are kept in {args.out}/cases, "
              f"running ones continue from their checkpoints when the same command is started "
              f"again", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, old)
    s = res.summary()
    print(f"{s['members']} members (nominal included) to {s['t_end']:g} s")
    div = s["divergence_time_s"]
    print(f"  loops part by {s['divergence_distance_m']:g} m: "
          + (f"at {div:.2f} s" if math.isfinite(div) else "not in the window"))
    q = s["peak_swing_in_plane_m"]
    print(f"  peak in-plane swing: median {q['p50']:.3g} m, 5-95 % {q['p5']:.3g}-{q['p95']:.3g} m "
          f"(nominal {s['peak_swing_in_plane_nominal_m']:.3g} m)")
    print(f"  P(rope-rope contact by {s['t_end']:g} s) = {s['contact_probability_at_end']:.2f}")
    print(f"wrote {Path(args.out) / 'ensemble'} (envelopes.npz, summary.json, figures)")
    return 0


def cmd_sweep(args) -> int:
    import signal
    from .studies.sweeps import read_sweep, run_spec
    from .studies.sweeps import parse_set
    spec = read_sweep(args.sweep, set=parse_set(args.set), grid=parse_set(args.grid),
                      t_end=args.t_end)

    def stop(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    old = signal.signal(signal.SIGTERM, stop)       # a kill closes the cluster as Ctrl-C does
    try:
        df = run_spec(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                      force=args.force, limits=_limits(args.limit))
    except KeyboardInterrupt:
        print(f"exuhoist: sweep interrupted; finished cases are kept in {args.out}/cases, running "
              f"ones continue from their checkpoints when the same command is started again",
              file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, old)
    counts = df["status"].value_counts().to_dict()
    print(f"{len(df)} cases: " + ", ".join(f"{counts[s]} {s}" for s in ("ok", "invalid", "failed")
                                           if s in counts))
    for _, row in df[df["status"] != "ok"].iterrows():
        print(f"  {row['case']} {row['status']}: {row['message']}")
    print(f"wrote {Path(args.out) / 'results.csv'} and the maps in {Path(args.out) / 'maps'}")
    return 0


def identify_arguments(a):
    """The arguments of ``exuhoist identify``."""
    a.add_argument("scenario", metavar="SCENARIO", help="scenario file, or 'paper'")
    a.add_argument("measured", metavar="MEASURED", help="record: CSV (time [s], then channels "
                   "named as 'exuhoist export --format csv' names them, each with its unit in "
                   "brackets, e.g. 'sheave_tension_right [kN]') or netCDF")
    a.add_argument("--params", required=True, help="comma-separated scenario keys to fit, e.g. "
                   "sheave.A0,hoisting_ropes.zeta_v")
    a.add_argument("--bounds", action="append", default=[], metavar="KEY=LO:HI",
                   help="a parameter's range in the scenario's units (default: the field's "
                        "minimum to 4 times its value); repeatable or comma-separated")
    a.add_argument("--window", default=None, metavar="T0:T1",
                   help="fit the samples in this trip-time window [s] (default: the whole record)")
    a.add_argument("--noise", action="append", default=[], metavar="CHANNEL=SIGMA",
                   help="a channel's noise (standard deviation), a number in the model's unit "
                        "or with its own (\"sheave_tension_right=0.2 kN\"); default: estimated "
                        "from the record; repeatable")
    a.add_argument("--start", action="append", default=[], metavar="KEY=VALUE",
                   help="the first starting point (default: the scenario's values); repeatable")
    a.add_argument("--starts", type=_positive_int, default=1, help="starting points "
                   "(multi-start; the others are Halton points of the bounds; default 1)")
    a.add_argument("--out", default="exuhoist-identify", help="the fit's folder: runs, results, "
                   "figure, fitted scenario (default: %(default)s); the same command again "
                   "reuses its runs")
    a.add_argument("--backend", choices=BACKENDS, default="exudyn", help="default: %(default)s")
    a.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing Dask scheduler (as for sweep)")
    a.add_argument("--workers", type=int, default=None, help="workers of the local cluster "
                   "(default: the core count)")
    a.add_argument("--diff-step", type=float, default=1e-3, help="Jacobian's difference step, a "
                   "fraction of each range (default: %(default)g)")
    a.add_argument("--max-runs", type=_positive_int, default=40, help="residual evaluations per "
                   "start, the Jacobian's runs not counted (default: %(default)s)")
    a.add_argument("--force", action="store_true", help="replace another fit's results in the "
                   "folder (its runs are kept and reused)")


def cmd_identify(args) -> int:
    import warnings
    from .errors import IdentifiabilityWarning, IdentificationError
    from .studies.identify import identify, parse_bounds
    from .studies.sweeps import parse_set
    window = None
    if args.window is not None:
        t0, sep, t1 = args.window.partition(":")
        try:
            window = (float(t0), float(t1))
            if not sep:
                raise ValueError
        except ValueError:
            raise ScenarioError(f"--window {args.window!r}: expected T0:T1 in seconds, e.g. "
                                f"0:70") from None
    noise = {k: (str(v) if not isinstance(v, (int, float)) else float(v))
             for k, v in parse_set(args.noise).items()}

    def stop(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    old = signal.signal(signal.SIGTERM, stop)       # a kill closes the cluster as Ctrl-C does
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentifiabilityWarning)    # in the table below
            res = identify(args.scenario,
                           args.measured, args.params, bounds=parse_bounds(args.bounds),
                           window=window, noise=noise, start=parse_set(args.start),
                           starts=args.starts, out_dir=args.out, backend=args.backend,
                           scheduler=args.scheduler, workers=args.workers,
                           diff_step=args.diff_step, max_runs=args.max_runs, force=args.force)
    except IdentificationError as exc:
        print(f"exuhoist: cannot identify: {exc}", file=sys.stderr)
        return 4
    except KeyboardInterrupt:
        print(f"exuhoist: identification interrupted; finished runs are kept in "
              f"{args.out}/cases, running ones continue from their checkpoints when the same "
              f"command is started again", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, old)
    print(res.table())
    out = Path(args.out)
    print(f"wrote {out / 'result.json'}, {out / 'fit.png'}, {out / 'evaluations.csv'} and "
          f"{out / 'fitted_scenario.toml'} (exuhoist run {out / 'fitted_scenario.toml'})")
    return 0


def report(sol, out: Path, solution_name="solution.npz"):
    """Summary (JSON + printed table) and the paper's figures of a solution, into ``out``."""
    from .results.analysis import format_summary, summary
    from .results.plots import plot_all
    summ = summary(sol)
    if sol.info.get("failed"):
        summ.update(failed=True, t_failed=sol.info.get("t_failed"), error=sol.info.get("error"))
    from .files import write_json
    from .results.units import units_of
    write_json(out / "summary.json", summ, units=units_of(summ))
    print(format_summary(summ))
    paths = plot_all(sol, out)
    print(f"wrote {out / solution_name}, {out / 'summary.json'} and {len(paths)} figures in {out}")
    return summ, paths


# ---------------------------------------------------------------------------------- modes
def _float_list(text):
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers, got {text!r}") from None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"expected comma-separated finite numbers, got {text!r}")
    return vals


def _positive_int(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def modes_arguments(parser):
    """Command-line arguments of ``exuhoist modes``."""
    from .modes.linear import ENDS
    parser.add_argument("scenario", nargs="?", help="scenario TOML (default: the paper's case)")
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--t", type=float, default=None, help="trip time [s] (default 0)")
    g.add_argument("--H", type=float, default=None,
                   help="attachment height difference H = H0 - 2 s [m] instead of a time")
    parser.add_argument("--n", type=_positive_int, default=30,
                        help="number of lowest modes to list (default %(default)s)")
    parser.add_argument("--table", type=_float_list, default=None, metavar="H1,H2,...",
                        help="frequency-versus-H table (Fig. 3) at these H values [m]")
    parser.add_argument("--ends", choices=ENDS, default="auto",
                        help="RBRSD end twist: free, stuck, or as the static state (default)")
    parser.add_argument("--backend", choices=("exudyn", "numpy"), default="exudyn",
                        help="exudyn (the plugin, default) or numpy (the reference)")
    parser.add_argument("--out", default=None, help="output folder (modes.npz / table CSV, figure)")


def cmd_modes(args) -> int:
    """``exuhoist modes``: the modes at one trip state (table, families, excitation), or with
    --table the Fig. 3 frequency table versus H; with --out the files."""
    from .modes import frequency_table, natural_frequencies
    sc = _scenario(args.scenario)
    out = Path(args.out) if args.out else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    if args.table is not None:
        tab = frequency_table(sc, H_values=args.table, backend=args.backend, ends=args.ends)
        print(f"first two longitudinal natural frequencies versus H ({args.backend} backend, "
              f"RBRSD {tab.ends}; {tab.wall_time:.1f} s)")
        print(tab.to_text())
        if out is not None:
            tab.save_csv(out / "frequency_table.csv")
            tab.plot(out / "fig3_frequencies.png")
            print(f"wrote {out / 'frequency_table.csv'}, {out / 'fig3_frequencies.png'}")
        return 0
    m = natural_frequencies(sc, t=args.t, H=args.H, n=max(args.n, 20), backend=args.backend,
                            ends=args.ends, keep_shapes=out is not None)
    s = m.state
    print(f"modes of the hoist at t = {s.t:.3f} s: H = {s.H:.2f} m, l_left = {s.l_left:.2f} m, "
          f"l_right = {s.l_right:.2f} m ({args.backend} backend, RBRSD ends {m.ends}; "
          f"{m.info['n_reduced']} unconstrained coordinates, {m.info['wall_time']:.1f} s)")
    print(m.table(args.n))
    summ = m.summary()
    print(f"\nfirst two families per class [Hz] (every mode up to "
          f"{summ['complete_up_to_Hz']:.3f} Hz was computed; beyond that, the searched "
          f"longitudinal families):")
    for c in ("hoisting_left", "hoisting_right", "balance_longitudinal"):
        print(f"  {c:22s} {summ[c + '_1_Hz']:10.5f} {summ[c + '_2_Hz']:10.5f}   (energy shares "
              f"{summ[c + '_1_share']:.2f}, {summ[c + '_2_share']:.2f})")
    print(f"  {'balance_torsional':22s} {summ['balance_torsional_1_Hz']:10.5f} "
          f"{summ['balance_torsional_2_Hz']:10.5f}")
    print(f"  excitation omega/2pi = {summ['excitation_omega_Hz']:.4f} Hz, 2 omega/2pi = "
          f"{summ['excitation_2omega_Hz']:.4f} Hz")
    if out is not None:
        m.save(out / "modes.npz")
        from .files import write_json
        write_json(out / "modes_summary.json", summ)      # units in the keys (_Hz)
        print(f"wrote {out / 'modes.npz'}, {out / 'modes_summary.json'}")
    return 0


def _image_size(text):
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size {text!r}: expected WIDTHxHEIGHT, e.g. 600x1000")
    if w < 16 or h < 16:
        raise argparse.ArgumentTypeError(f"size {text!r}: at least 16x16 pixels")
    return (w, h)


def render_arguments(parser):
    """Command-line arguments of ``exuhoist render``."""
    from .render import VIEWS
    parser.add_argument("solution", help="solution.npz / solution.partial.npz / static.npz of "
                        "exuhoist run or static, or the folder holding it")
    parser.add_argument("--out", default=None,
                        help="output folder (default: render/ next to the solution)")
    parser.add_argument("--view", choices=VIEWS, default="loop",
                        help="view preset: shaft (whole shaft), loop (lowest ~40 m, front), bend "
                        "(U bend close-up), loop_side (Z-Y: out-of-plane swing), loop_3d "
                        "(oblique); default %(default)s")
    parser.add_argument("--times", type=float, nargs="+", default=None, metavar="T",
                        help="render the stored outputs nearest to these times [s]")
    parser.add_argument("--t-start", type=float, default=None, help="first frame time [s]")
    parser.add_argument("--t-end", type=float, default=None, help="last frame time [s]")
    parser.add_argument("--every", type=float, default=None, metavar="DT",
                        help="simulated seconds between frames (default: the output interval, "
                        "widened to at most --max-frames frames)")
    parser.add_argument("--max-frames", type=int, default=200,
                        help="upper limit on the frame count without --every (default %(default)s)")
    parser.add_argument("--fps", type=float, default=10.0,
                        help="GIF frames per second (default %(default)s)")
    parser.add_argument("--exaggerate", type=float, default=1.0, metavar="F",
                        help="draw lateral displacements (X from the static shape, and Z) F times "
                        "larger (default %(default)s)")
    parser.add_argument("--size", type=_image_size, default=None, metavar="WxH",
                        help="image size in pixels (default per view, e.g. 600x1000 for loop)")
    parser.add_argument("--threads", type=int, default=None,
                        help="ray-tracer threads (default: all cores)")
    parser.add_argument("--font-size", type=float, default=12.0, help="text size [px]")
    parser.add_argument("--multisampling", type=int, choices=(1, 2, 3, 4), default=2,
                        help="ray-tracer rays per pixel and axis (default %(default)s; 1 is about "
                        "twice as fast)")
    parser.add_argument("--no-gif", action="store_true", help="write the PNG frames only")
    parser.add_argument("--prefix", default=None, help="file name prefix (default: the view)")


def cmd_render(args) -> int:
    """``exuhoist render``: frames (and a GIF) of a stored solution by the ray tracer."""
    from .render import render_solution, resolve_solution_path
    try:
        path = resolve_solution_path(args.solution)
    except FileNotFoundError as exc:
        print(f"exuhoist render: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else path.parent / "render"
    from .results.solution import load
    sol = load(path)
    try:
        res = render_solution(sol, out, view=args.view, times=args.times, t_start=args.t_start,
                              t_end=args.t_end, every=args.every, max_frames=args.max_frames,
                              fps=args.fps, exaggerate=args.exaggerate, size=args.size,
                              threads=args.threads, gif=not args.no_gif, prefix=args.prefix,
                              progress=sys.stdout.isatty(), font_size=args.font_size,
                              multisampling=args.multisampling)
    except ValueError as exc:
        print(f"exuhoist render: {exc}", file=sys.stderr)
        return 2
    cam = res.camera
    print(f"rendered {len(res.frames)} frame(s) of {path} (view {args.view}, "
          f"{cam.size[0]}x{cam.size[1]} px, {cam.px_per_m:.3g} px/m, ray tracer): "
          f"{res.wall_per_frame:.3f} s per frame")
    if len(res.times) > 1:
        span = res.times[-1] - res.times[0]
        print(f"  t = {res.times[0]:g} ... {res.times[-1]:g} s; at {args.fps:g} fps the GIF "
              f"plays {span / max(len(res.times) - 1, 1) * args.fps:.3g} simulated s per second")
    print(f"wrote {res.frames[0].parent}/{res.frames[0].name} ... ({len(res.frames)} PNG)"
          + (f", {res.gif}" if res.gif else ""))
    return 0


def rope_arguments(parser):
    """Command-line arguments of ``exuhoist rope``."""
    parser.add_argument("construction", nargs="?", default=None,
                        help="catalogue name or construction file (TOML); without it: the "
                             "catalogue's names")
    parser.add_argument("--no-poisson", action="store_true",
                        help="leave out the Poisson contraction of the helix radii")
    parser.add_argument("--no-wire-moments", action="store_true",
                        help="leave out the wires' bending and twisting moments")


def cmd_rope(args) -> int:
    """``exuhoist rope NAME|FILE``: the coefficients and the intermediate quantities."""
    from .model.ropes import ConstructionError, catalogue, catalogue_path, costello
    if args.construction is None:
        print(f"catalogue ({catalogue_path()}):")
        for name, con in catalogue().items():
            print(f"  {name:28s} {con.source}")
        return 0
    try:
        rs = costello(args.construction, poisson=not args.no_poisson,
                      wire_moments=not args.no_wire_moments)
    except ConstructionError as exc:
        print(f"exuhoist: {exc}", file=sys.stderr)
        return 2
    print(rs.report())
    return 0


def _export_arguments(a):
    """Command-line arguments of ``exuhoist export``."""
    a.add_argument("run_dir", metavar="RUN_DIR", help="run folder (solution.npz) or a "
                   "solution file (.npz or .nc)")
    a.add_argument("--format", choices=("netcdf", "csv", "vtk"), default="netcdf",
                   help="netcdf: the whole run (solution.nc, which exuhoist.load reads back); "
                        "csv: the scalar channels (channels.csv); vtk: vtk/solution.pvd, a time "
                        "series of .vtp polylines (balance ropes, hoisting ropes, conveyances "
                        "with displacements, velocities, twist and section forces) for "
                        "ParaView (default: %(default)s)")
    a.add_argument("--out", default=None, help="output file, for vtk a folder (default: next "
                   "to the solution)")
    a.add_argument("--every", type=_positive_int, default=1, metavar="K",
                   help="vtk: every K-th output (and the last; default %(default)s)")


def _compare_arguments(a):
    """Command-line arguments of ``exuhoist compare``."""
    a.add_argument("run_dir", metavar="RUN_DIR", help="run folder (solution.npz) or a "
                   "solution file (.npz or .nc)")
    a.add_argument("other", metavar="REFERENCE", help="another run folder or solution file "
                   "(.npz or .nc), or a .csv: first column time [s], then channels named as "
                   "'exuhoist export --format csv' names them, each with its unit in brackets "
                   "if it is not exuhoist's (converted, e.g. 'sheave_tension_left [kN]')")
    a.add_argument("--t-max", type=float, default=None, help="compare up to this time [s]")
    a.add_argument("--json", default=None, metavar="FILE", help="also write the rows as JSON")
    a.add_argument("--plot", default=None, metavar="FILE.png", help="two runs: also draw the "
                   "compared channels of both over the window")
    a.add_argument("--check", action="store_true", help="exit 1 when a measure or a compared "
                   "channel is outside its tolerance (exuhoist/results/compare.py)")
    a.add_argument("--rtol-force", type=_fraction, default=CHANNEL_TOLERANCES["force"],
                   metavar="R", help="against a CSV: relative tolerance of tensions and forces "
                   "(channels in N): largest difference over the window / the reference's "
                   "largest |value| (default %(default)g)")
    a.add_argument("--rtol", type=_fraction, default=CHANNEL_TOLERANCES["other"], metavar="R",
                   help="against a CSV: the same for every other channel (default %(default)g)")
    a.add_argument("--slip-share", type=_fraction, default=CHANNEL_TOLERANCES["slip"],
                   metavar="R", help="against a CSV: largest share of outputs whose RBRSD "
                   "stick/slip state differs (default %(default)g)")
    a.add_argument("--tolerance", action="append", default=[], metavar="CHANNEL=R",
                   help="against a CSV: one channel's own relative tolerance (repeatable)")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="exuhoist", description="Friction (Koepe) hoist with a round "
                                "balance rope: statics and trip dynamics on Exudyn (and a NumPy "
                                "reference). SCENARIO is a TOML file; without it: the paper's case.")
    from . import __version__
    p.add_argument("--version", action="version", version=f"exuhoist {__version__}")
    loud = p.add_mutually_exclusive_group()
    loud.add_argument("-v", "--verbose", action="store_const", const=1, default=0,
                      dest="verbosity", help="say more (the library's debug messages)")
    loud.add_argument("-q", "--quiet", action="store_const", const=-1, dest="verbosity",
                      help="say only warnings and errors")
    sub = p.add_subparsers(dest="command", required=True)
    a = sub.add_parser("info", help="summary of a scenario: DOFs, mesh, trip, parameter sources")
    a.add_argument("scenario", nargs="?")
    a.set_defaults(func=cmd_info)
    a = sub.add_parser("static", help="static equilibrium (the paper's Fig. 2)")
    a.add_argument("scenario", nargs="?")
    a.add_argument("--out", default="exuhoist-static", help="output folder (default: %(default)s)")
    a.add_argument("--backend", choices=BACKENDS, default="exudyn", help="default: %(default)s")
    a.add_argument("--force", action="store_true",
                   help="replace another scenario's results in the output folder")
    a.set_defaults(func=cmd_static)
    a = sub.add_parser("run", help="simulate a trip (the paper's Figs. 5-10)")
    a.add_argument("scenario", nargs="?")
    a.add_argument("--t-end", type=float, default=None, help="end time [s] (default: the whole trip)")
    a.add_argument("--out", default=None, help="output folder (default: exuhoist-run)")
    a.add_argument("--backend", choices=BACKENDS, default=None, help="default: exudyn")
    a.add_argument("--output-interval", type=float, default=None, help="output interval [s]")
    a.add_argument("--force", action="store_true",
                   help="replace another scenario's results in the output folder")
    a.add_argument("--checkpoint-every", type=_seconds, default=SAVE_EVERY, metavar="SECONDS",
                   help="simulated seconds between checkpoints (solution.partial.npz and "
                        "checkpoint.npz, the first at the first output; 0: at every output, "
                        "else at least the time step; default %(default)g)")
    a.add_argument("--checkpoint-wall", type=_seconds, default=SAVE_EVERY_WALL,
                   metavar="SECONDS", help="also checkpoint at the first output after this "
                   "many wall seconds without one (default %(default)g)")
    a.add_argument("--resume", metavar="DIR", default=None,
                   help="continue the interrupted (or extend the finished) run stored in DIR "
                        "(with the backend that wrote it); --t-end sets the new end time")
    a.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="change one scenario field (dotted key, value as TOML, e.g. "
                        "rbrsd.mu=0.05); repeatable")
    a.add_argument("--moving-mesh", action="store_true",
                   help="exudyn backend: the axially moving mesh (the loop's fine part stays "
                        "put while the rope flows through it, exuhoist/model/moving_mesh.py; the "
                        "default for one balance rope whose parts I and IX have equal elements)")
    a.add_argument("--loop-following", action="store_true",
                   help="exudyn backend: Exudyn's cable elements on a mesh re-meshed with the "
                        "loop instead of the moving mesh: slower, closer to a fine mesh on "
                        "the same elements (README, mesh study)")
    a.set_defaults(func=cmd_run)
    a = sub.add_parser("export", help="write a stored run's channels (with units) as netCDF "
                       "or CSV, or the ropes and conveyances as a ParaView time series")
    _export_arguments(a)
    a.set_defaults(func=cmd_export)
    a = sub.add_parser("compare", help="compare a stored run with another run or with external "
                       "results (CSV of time and channels, e.g. from ANSYS or a FEMLC code)")
    _compare_arguments(a)
    a.set_defaults(func=cmd_compare)
    a = sub.add_parser("sweep", help="a parameter study on Dask: one run per case, results.csv "
                       "and maps (backend exudyn unless the sweep file says otherwise)")
    a.add_argument("sweep", metavar="SWEEP.toml", help="sweep file: scenario, [run], [grid], "
                   "[[case]] (examples/sweep_speed.toml)")
    a.add_argument("--out", required=True, help="sweep folder (cases/, results.csv, maps/)")
    a.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://host:8786 (its workers need "
                        "exuhoist installed and --out on a shared file system)")
    a.add_argument("--workers", type=int, default=None, help="workers of the local cluster "
                   "(processes, one thread each; default: the core count)")
    a.add_argument("--force", action="append", nargs="?", const="all", default=[],
                   metavar="CASE", help="run a finished case again: its id (or a unique "
                   "prefix; results.csv's case column) or 'all' (every case of the sweep; "
                   "--force alone means all); repeatable. Without it finished cases are reused")
    a.add_argument("--t-end", type=float, default=None, help="end time [s] of every case "
                   "(overrides [run] t_end)")
    a.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="change one field of the base scenario (every case), as for run; "
                        "repeatable")
    a.add_argument("--grid", action="append", default=[], metavar="KEY=[VALUES]",
                   help="replace (or add) one grid entry, e.g. \"trip.v_max=[4.0, 7.0]\"; "
                        "repeatable")
    a.add_argument("--limit", action="append", default=[], metavar="METRIC=VALUE",
                   help="draw where a metric crosses a level on its map, e.g. "
                        "min_sheave_slip_margin=1.5; repeatable")
    a.set_defaults(func=cmd_sweep)
    a = sub.add_parser("ensemble", help="N runs of a scenario with perturbed parameters (or "
                       "time steps) on Dask: percentile envelopes, contact probability, "
                       "peak-swing distribution, divergence time")
    ensemble_arguments(a)
    a.set_defaults(func=cmd_ensemble)
    a = sub.add_parser("identify", help="fit scenario parameters (A0, damping, friction) to a "
                       "measured record, with standard errors and an identifiability check")
    identify_arguments(a)
    a.set_defaults(func=cmd_identify)
    a = sub.add_parser("modes", help="natural frequencies and mode shapes about the static state "
                       "(the paper's Fig. 3)")
    modes_arguments(a)
    a.set_defaults(func=cmd_modes)
    a = sub.add_parser("render", help="replay a stored solution through Exudyn's renderer "
                       "(PNG frames and an animation)")
    render_arguments(a)
    a.set_defaults(func=cmd_render)
    a = sub.add_parser("rope", help="Q_a..Q_d, EI and rho of a rope from its construction "
                       "(Costello's theory), with the intermediate quantities")
    rope_arguments(a)
    a.set_defaults(func=cmd_rope)
    from .validation import run as validation_run
    a = sub.add_parser("validate", help="run the validation notebooks (exuhoist against "
                       "independent references) and write the report with its checks")
    validation_run.add_arguments(a)
    a.set_defaults(func=cmd_validate)
    args = p.parse_args(argv)
    from .log import configure
    configure(args.verbosity)            # the library's messages (logger "exuhoist") on stderr
    return _run_command(args, as_command=argv is None)


@contextlib.contextmanager
def _notes():
    """exuhoist's own warnings (the classes of exuhoist.errors: a moved end time, an output
    interval longer than the run, a stop that does nothing) as one line each on stderr,
    ``exuhoist: note: ...``, each text once; other warnings as Python shows them."""
    import warnings
    old, seen = warnings.showwarning, set()

    def show(message, category, filename, lineno, file=None, line=None):
        if getattr(category, "__module__", "") != "exuhoist.errors":
            return old(message, category, filename, lineno, file, line)
        text = " ".join(str(message).split())
        if text not in seen:
            seen.add(text)
            print(f"exuhoist: note: {text}", file=sys.stderr)

    warnings.showwarning = show
    try:
        yield
    finally:
        warnings.showwarning = old


def _run_command(args, as_command) -> int:
    """Run the parsed command; map the errors a user can cause to one line and an exit code
    (2 bad input, 3 not built, 4 no static equilibrium, 130 interrupted, 141 broken pipe)."""
    with _interrupts() as interrupted, _notes():
        try:
            return args.func(args)
        except KeyboardInterrupt:
            return _interrupted(as_command)
        except BrokenPipeError:            # the reader went away (exuhoist info | head)
            import os
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 141
        except ScenarioError as exc:
            print(f"exuhoist: {exc}", file=sys.stderr)
            return 2
        except MissingExtraError as exc:     # an optional part of the install: which extra
            print(f"exuhoist: {exc}", file=sys.stderr)
            return 2
        except NotBuiltError as exc:
            print(f"exuhoist: {exc}", file=sys.stderr)
            return 3
        except (OSError, ValueError, RecursionError, RuntimeError) as exc:
            if interrupted():      # Ctrl-C inside a user function: Exudyn re-raises it as its own
                return _interrupted(as_command)
            if isinstance(exc, RuntimeError) and not isinstance(exc, StaticSolveError):
                raise                                      # a bug: keep the traceback
            print(f"exuhoist: {_what(args)}: {_one_line(exc)}", file=sys.stderr)
            return 4 if isinstance(exc, StaticSolveError) else 2
        except Exception:
            if interrupted():
                return _interrupted(as_command)
            raise


def _interrupted(as_command) -> int:
    """Exit 130 with one line. As a command the process ends here, without the interpreter's
    finalization: an interrupt inside numba's compiler leaves LLVM objects half-built, whose
    destructors then print "Exception ignored" tracebacks or abort ("double free") at exit.
    Every file is complete by now (atomic writes) and the folder's lock released."""
    print("\nexuhoist: interrupted", file=sys.stderr)
    if as_command:
        import os
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(130)
    return 130


def _what(args) -> str:
    if args.command == "run":
        return "cannot resume" if getattr(args, "resume", None) is not None else "cannot run"
    return {"static": "cannot solve", "render": "cannot render", "info": "cannot show",
            "modes": "cannot compute the modes"}.get(args.command, f"cannot {args.command}")


def _one_line(exc) -> str:
    """The message of an exception on one line (OSError: the reason and the file)."""
    if isinstance(exc, OSError) and exc.strerror:
        text = f"{exc.strerror}: {exc.filename}" if exc.filename else exc.strerror
    elif isinstance(exc, RecursionError):
        text = "input nested too deeply"
    else:
        text = str(exc) or type(exc).__name__
    if isinstance(exc, StaticSolveError):
        text = f"the static equilibrium was not found: {text}"
        if "try" not in text:
            text += ("; try more solver.static_load_steps, and check that the balance rope "
                     "reaches both attachments with a loop to spare")
    return " ".join(text.split())


@contextlib.contextmanager
def _interrupts():
    """SIGINT/SIGTERM raise KeyboardInterrupt (as Python's default SIGINT does) and are
    remembered, so that one raised inside an Exudyn user function (which Exudyn turns into its
    own error) still ends the command as an interruption (exit 130). Main thread only."""
    import threading
    seen = []
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return

    def handler(signum, frame):
        seen.append(signum)
        raise KeyboardInterrupt(f"signal {signum}")

    old = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    for sig in old:
        signal.signal(sig, handler)
    try:
        yield lambda: bool(seen)
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
