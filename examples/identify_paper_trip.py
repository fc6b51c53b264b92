"""Identify A0 and zeta_v of the paper's hoist from its conveyance accelerations (the study of
docs/results/identification.md).

A synthetic record is made by the project from known parameters (TRUTH): the paper trip's
first T seconds (default 70) run at those values, both conveyance accelerations sampled at the
output interval (20 Hz) with white noise of NOISE m/s^2 added (seed SEED). Then

1. the information in the record: ``exuhoist.identify`` over the whole record with one
   evaluation at the true values (``max_runs=1``: the run behind the record and one run per
   parameter for the Jacobian), and the linearised standard errors with the record cut at a
   series of end times: how the confidence narrows as the record takes in the right
   conveyance's resonance (near 60 s);
2. the fit: ``exuhoist.identify`` of sheave.A0 and hoisting_ropes.zeta_v from the project's
   defaults (0.01 m, 0.005 s) on the record's first FIT_WINDOW seconds (default 10);
3. the fit over the whole record from those estimates, and its standard errors with the
   record cut at the same end times.

    python examples/identify_paper_trip.py --out identify-paper-trip

(``--part information|fit|whole`` runs one part; information and fit can run at the same
time, the fit then making its own run at the true values to the end of its window; whole
needs both.)

Everything lands in OUT: ``information/`` (a fit folder: the run behind the record in its
``cases/``, the Jacobian runs, result.json), ``record.csv``, ``fit/`` and ``fit_whole/`` (the
fits' folders: runs, result.json, fit.png, fitted_scenario.toml), ``study.json`` and
``narrowing.png``.
Started again, it reuses every finished run.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

TRUTH = {"sheave.A0": 0.015, "hoisting_ropes.zeta_v": 0.003}
BOUNDS = {"sheave.A0": (0.0, 0.04), "hoisting_ropes.zeta_v": (0.0, 0.02)}
CHANNELS = ("conveyance_acceleration_left", "conveyance_acceleration_right")
ENDS = (20.0, 30.0, 40.0, 45.0, 50.0, 55.0, 58.0, 60.0, 62.0, 65.0, 70.0)


def truth_run(folder, t_end):
    """The run at TRUTH to t_end in ``folder`` (reused when it is there); returns it and its
    cost {cpu_s, wall_s} (None when reused)."""
    import exuhoist
    from exuhoist import load
    sc = exuhoist.Scenario.paper().with_updates(TRUTH)
    if (folder / "solution.npz").exists():
        sol = load(folder / "solution.npz")
        if sol.t[-1] >= t_end - 1e-9:
            return sol, None
    folder.mkdir(parents=True, exist_ok=True)
    c0, w0 = time.process_time(), time.perf_counter()
    sol = exuhoist.simulate(sc, t_end, out_dir=folder, force=True, progress=True, save_every=1.0)
    return sol, {"cpu_s": time.process_time() - c0, "wall_s": time.perf_counter() - w0,
                 "t_end": t_end}


def write_record(sol, t_end, record_end, noise, seed, path):
    """The run's conveyance accelerations at its outputs up to ``t_end`` plus white noise;
    the noise of output k is the k-th draw of the seed's sequence over the whole record
    (``record_end``), so that a shorter record is the start of the longer one."""
    import pandas as pd
    df = sol.to_dataframe()
    t = df.index.to_numpy()
    keep = t <= t_end + 1e-9
    n_full = int(round(record_end / (t[1] - t[0]))) + 1
    rng = np.random.default_rng(seed)
    draws = {c: rng.standard_normal(n_full) for c in CHANNELS}
    cols = {"time [s]": t[keep]}
    for c in CHANNELS:
        cols[f"{c} [m/s^2]"] = df[c].to_numpy()[keep] + noise * draws[c][:keep.sum()]
    pd.DataFrame(cols).to_csv(path, index=False, float_format="%.17g")
    return path


def narrowing_plot(ends, se, sol, path):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(7.5, 6.0))
    ax0, ax1, ax2 = fig.subplots(3, 1, sharex=True)
    df = sol.to_dataframe()
    t = df.index.to_numpy()
    for c, col in zip(CHANNELS, ("C0", "C1")):
        ax0.plot(t, df[c].to_numpy(), lw=0.6, color=col, label=c.replace("conveyance_", ""))
    ax0.set_ylabel("acceleration\n[m/s^2]")
    ax0.legend(fontsize=7)
    for ax, (k, v) in zip((ax1, ax2), se.items()):
        ax.semilogy(ends, v, "o-")
        ax.set_ylabel(f"std error\n{k} [{'m' if 'A0' in k else 's'}]", fontsize=8)
        ax.grid(alpha=0.3, which="both")
    ax2.set_xlabel("record end [s] (record from 0)")
    fig.suptitle("paper trip: the standard errors as the record grows", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def information(args, out, common):
    """Part 1: the Jacobian at the true values over the whole record, and the standard errors
    with the record cut at ENDS."""
    import exuhoist
    from exuhoist.studies import run_folder
    from exuhoist.studies import estimate_noise, read_record
    sc = exuhoist.Scenario.paper()
    sol, cost = truth_run(run_folder(out / "information", sc.with_updates(TRUTH)), args.t_end)
    if cost is not None:
        (out / "truth_cost.json").write_text(json.dumps(cost))
    path = write_record(sol, args.t_end, args.t_end, args.noise, args.seed, out / "record.csv")
    rec = read_record(path)
    info = exuhoist.identify(sc, path, list(TRUTH), start=TRUTH, max_runs=1,
                             out_dir=out / "information", **common)
    ends = [e for e in ENDS if e <= args.t_end]
    se = info.standard_errors_until(ends)
    narrowing_plot(ends, se, sol, out / "narrowing.png")
    cost = out / "truth_cost.json"
    return {"estimated_noise": {c: estimate_noise(*rec.samples(c)) for c in CHANNELS},
            "information": info.to_dict(), "record_end_s": ends, "standard_errors_until": se,
            "truth_run": json.loads(cost.read_text()) if cost.exists() else None}


def fit(args, out, common):
    """Part 2: the fit from the project's defaults on the record's first fit_window seconds
    (the run at the true values to that time made here when the whole record is not there)."""
    import exuhoist
    from exuhoist.studies import run_folder
    sc = exuhoist.Scenario.paper()
    long_run = run_folder(out / "information", sc.with_updates(TRUTH)) / "solution.npz"
    if long_run.exists():
        from exuhoist import load
        sol, cost = load(long_run), None
    else:
        sol, cost = truth_run(out / "truth_fit_window", args.fit_window)
    path = write_record(sol, args.fit_window, args.t_end, args.noise, args.seed,
                        out / "record_fit_window.csv")
    res = exuhoist.identify(sc, path, list(TRUTH), out_dir=out / "fit", **common)
    print(res.table())
    return {"fit": res.to_dict(), "fit_truth_run": cost,
            "deviation_in_standard_errors": {k: (res.estimates[k] - v) / res.standard_errors[k]
                                             for k, v in TRUTH.items()}}


def whole(args, out, common):
    """Part 3: the fit over the whole record, from the short window's estimates (a shorter
    window first: its runs are cheap, and the long fit then needs few steps), and the standard
    errors with the record cut at ENDS, at this fit's optimum."""
    import exuhoist
    short = json.loads((out / "fit" / "result.json").read_text())["estimates"]
    res = exuhoist.identify(exuhoist.Scenario.paper(), out / "record.csv", list(TRUTH),
                            start=short, out_dir=out / "fit_whole", **common)
    print(res.table())
    ends = [e for e in ENDS if e <= args.t_end]
    se = res.standard_errors_until(ends)
    return {"fit_whole": res.to_dict(), "standard_errors_until_whole": se,
            "deviation_in_standard_errors_whole": {
                k: (res.estimates[k] - v) / res.standard_errors[k] for k, v in TRUTH.items()}}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="identify-paper-trip")
    p.add_argument("--t-end", type=float, default=70.0, help="record length [s]")
    p.add_argument("--fit-window", type=float, default=10.0, help="the fit's record 0..this [s]")
    p.add_argument("--noise", type=float, default=0.02, help="accelerometer noise [m/s^2]")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--part", choices=("all", "information", "fit", "whole"), default="all",
                   help="every part in turn (default), or one: information and fit can run at "
                        "the same time, whole needs both")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--scheduler", default=None)
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    common = dict(bounds=BOUNDS, noise={c: args.noise for c in CHANNELS}, workers=args.workers,
                  scheduler=args.scheduler)
    w0 = time.perf_counter()
    study = {"truth": TRUTH, "bounds": BOUNDS, "noise_m_per_s2": args.noise, "seed": args.seed,
             "t_end": args.t_end, "fit_window": args.fit_window}
    if args.part in ("all", "information"):
        study.update(information(args, out, common))
    if args.part in ("all", "fit"):
        study.update(fit(args, out, common))
    if args.part in ("all", "whole"):
        study.update(whole(args, out, common))
    study["wall_s"] = time.perf_counter() - w0
    name = "study.json" if args.part == "all" else f"study_{args.part}.json"
    (out / name).write_text(json.dumps(study, indent=2, allow_nan=True))
    print(json.dumps({k: v for k, v in study.items()
                      if k not in ("information", "fit", "fit_whole")}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
