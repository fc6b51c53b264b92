"""Where a window's Newton iterations go: every iteration's residual, and whether the Newton
matrix is the residual's exact derivative.

    python benchmarks/newton_trace.py RUN_DIR --window 2
    python benchmarks/newton_trace.py RUN_DIR --window 2 --check 118.52 2

RUN_DIR: a run folder with a checkpoint (e.g. WORK/whole/at_117 of ``bench_trip.py --whole``);
it is copied and the copy resumed for ``--window`` simulated seconds, so the folder is left
as it is.

1. The trace: a function in the mbs's PreNewton chain (plugin/predictor.py add_pre_newton)
   reads Exudyn's residual norm (``solver.conv.residual``, that of the iterate before) at
   every Newton iteration. Printed: the steps by their number of iterations, the residual
   rises (an iterate worse than the one before: Newton outside its region of quadratic
   convergence), the iterations of steps that ended in a step reduction, and the iterations
   of the steps with the most.
2. ``--check T K``: at the step ending at T, between iterates K and K + 1 (x_K, x_K+1 =
   x_K + d, the state moved along Exudyn's Newton line: q, q_t, q_tt and the multipliers
   together), the residual r(x_K + s d) against its linear model (1 - s) r(x_K) for
   s = 0.1, 0.01, 0.001 (solver.ComputeNewtonResidual). With the exact Newton matrix
   the difference falls as s^2 down to round-off, with a wrong one as s; its value at s = 1
   is r(x_K+1), so a difference that falls as s^2 means that the iterate's residual is the
   residual's curvature along the step. The check is one of full Newton's iterations (a
   matrix computed at x_K); the modified Newton's kept matrix is no derivative at x_K.
   Printed as well: where the coordinates' increment d lies (the balance rope's positions,
   slopes and torsion coordinates, the other coordinates: shares of its norm) and where
   r(x_K+1) lies (the same rows and the multipliers').
"""
from __future__ import annotations

import argparse
import shutil
import tempfile
from collections import defaultdict
from pathlib import Path

import numpy as np
import exudyn as exu

from exuhoist import resume
from exuhoist.plugin.checkpoint import read_checkpoint
from exuhoist.plugin.predictor import add_pre_newton
import exuhoist.plugin.stepper as stepper

_CUR = exu.ConfigurationType.Current


def _state(sd):
    return [np.array(sd.GetODE2Coordinates(configuration=_CUR)),
            np.array(sd.GetODE2Coordinates_t(configuration=_CUR)),
            np.array(sd.GetODE2Coordinates_tt(configuration=_CUR)),
            np.array(sd.GetAECoordinates(configuration=_CUR))]


def _set_state(sd, x):
    sd.SetODE2Coordinates(x[0], configuration=_CUR)
    sd.SetODE2Coordinates_t(x[1], configuration=_CUR)
    sd.SetODE2Coordinates_tt(x[2], configuration=_CUR)
    sd.SetAECoordinates(x[3], configuration=_CUR)


def _parts(mbs, items):
    """{name: global indices} of the balance rope's positions, slopes and torsion
    coordinates, the other ODE2 coordinates and the multipliers (rows of the residual)."""
    br = items.balance_rope
    table = br.ltg(mbs)[br.coupling.perm].reshape(br.n_nodes, 8)
    n2 = mbs.systemData.ODE2Size()
    parts = dict(positions=table[:, 0:3].ravel(), slopes=table[:, 3:6].ravel(),
                 torsion=table[:, 6:8].ravel())
    rope = np.concatenate(list(parts.values()))
    parts["other coordinates"] = np.setdiff1d(np.arange(n2), rope)
    parts["multipliers"] = np.arange(n2, n2 + mbs.systemData.AEsize())
    return parts


def _shares(v, parts):
    tot = float(np.linalg.norm(v)) or 1.0
    return {k: float(np.linalg.norm(v[i])) / tot for k, i in parts.items() if i.size}


class Tracer:
    """The PreNewton function of the trace and of the check (module docstring)."""

    def __init__(self, check=None):
        self.rows = []                  # (t, Newton it, discontinuous it, residual, step)
        self.check, self.checked = check, None
        self.stepper, self._x, self._busy = None, None, False

    def __call__(self, mbs, t, newton_it, disc_it):
        s = None if self.stepper is None else self.stepper.solver
        if s is None or self._busy or mbs is not self.stepper.mbs:
            return
        self.rows.append((t, newton_it, disc_it, float(s.conv.residual),
                          float(s.it.currentStepSize)))
        if self.check is None or self.checked is not None or disc_it != 0:
            return
        t_check, k = self.check
        if abs(t - t_check) > 1e-7:
            return
        if newton_it == k:
            self._x = _state(mbs.systemData)
        elif newton_it == k + 1 and self._x is not None:
            self._busy = True
            try:
                self.checked = self._line(mbs, s, self._x, _state(mbs.systemData))
            finally:
                self._busy = False

    def _residual(self, mbs, s, x):
        _set_state(mbs.systemData, x)
        s.ComputeNewtonResidual(mbs, self.stepper.ss)
        return np.array(s.GetSystemResidual())

    def _line(self, mbs, s, x0, x1):
        d = [b - a for a, b in zip(x0, x1)]
        r0 = self._residual(mbs, s, x0)
        out = dict(t=float(mbs.systemData.GetTime()), r0=r0)
        out["e"] = {f: float(np.linalg.norm(self._residual(mbs, s, [a + f * b for a, b in
                                                                  zip(x0, d)]) - (1 - f) * r0))
                    for f in (0.1, 0.01, 0.001)}
        r1 = self._residual(mbs, s, x1)          # leaves the state at x1, as Exudyn had it
        parts = _parts(mbs, self.stepper.items)
        ode2 = {k: i for k, i in parts.items() if k != "multipliers"}
        out.update(r1=r1, d_shares=_shares(d[0], ode2), r1_shares=_shares(r1, parts),
                   d_max=float(np.abs(d[0]).max()))
        return out


def trace(run_dir, window, check=None):
    """Resume a copy of run_dir for ``window`` s with a Tracer in the PreNewton chain;
    returns the Tracer."""
    tracer = Tracer(check)
    started = stepper.ExudynStepper._started

    def _started(self, solver):
        if tracer.stepper is None:
            add_pre_newton(self.mbs, tracer)
        tracer.stepper = self
        return started(self, solver)

    stepper.ExudynStepper._started = _started
    try:
        snap, _, _ = read_checkpoint(run_dir)
        with tempfile.TemporaryDirectory() as tmp:
            run = Path(tmp) / "run"
            shutil.copytree(run_dir, run)
            (run / "run.lock").unlink(missing_ok=True)
            resume(run, t_end=float(snap["t"]) + window, progress=False)
    finally:
        stepper.ExudynStepper._started = started
    return tracer


def steps_of(rows):
    """{(t, discontinuous it): [residuals]} and {t: step sizes} from a Tracer's rows: one list
    per Newton solve (a repeated step of the RBRSD's discontinuous iteration is its own)."""
    solves, sizes = defaultdict(list), defaultdict(set)
    for t, it, disc, res, h in rows:
        if it >= 1:
            solves[(round(t, 9), disc)].append(res)
        sizes[round(t, 9)].add(h)
    return solves, sizes


def report(tracer, h):
    solves, sizes = steps_of(tracer.rows)
    n = np.array([len(v) for v in solves.values()])
    rises = sum(int(np.sum(np.diff(v) > 0)) for v in solves.values())
    reduced = [t for t, hs in sizes.items() if min(hs) < h * (1 - 1e-9)]
    print(f"{len(n)} Newton solves, {int(n.sum())} iterations ({n.mean():.2f} per solve); "
          f"iterations per solve: " + ", ".join(f"{k}: {c}" for k, c in
                                                 enumerate(np.bincount(n)) if c))
    print(f"residual rises: {rises} ({rises / max(1, n.sum()):.0%} of the iterations), in "
          f"{sum(1 for v in solves.values() if np.any(np.diff(v) > 0))} solves")
    print(f"steps below the run's step size: {len(reduced)}"
          + (f" (from t = {min(reduced):.3f} s)" if reduced else ""))
    for key in sorted(solves, key=lambda k: -len(solves[k]))[:4]:
        print(f"  t = {key[0]:.3f} s ({len(solves[key])} it): "
              + " ".join(f"{r:.1e}" for r in solves[key][:30]))
    c = tracer.checked
    if tracer.check is not None and c is None:
        print(f"--check {tracer.check}: no such step and iteration in the window")
    elif c is not None:
        print(f"\nNewton line at t = {c['t']:.4f} s, iterates {tracer.check[1]} -> "
              f"{tracer.check[1] + 1}: |r(x_K)| = {np.linalg.norm(c['r0']):.3e}, "
              f"|r(x_K+1)| = {np.linalg.norm(c['r1']):.3e}, max |dq| = {c['d_max']:.3e}")
        print("  |r(x_K + s d) - (1 - s) r(x_K)|: " + ", ".join(
            f"s = {f:g}: {v:.3e}" for f, v in c["e"].items()))
        for name in ("d_shares", "r1_shares"):
            print(f"  {name[:-7]:>2s} by part: " + ", ".join(
                f"{k} {v:.2f}" for k, v in c[name].items()))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("--window", type=float, default=1.0)
    ap.add_argument("--check", nargs=2, type=float, default=None, metavar=("T", "K"))
    a = ap.parse_args(argv)
    check = None if a.check is None else (a.check[0], int(a.check[1]))
    snap, meta, _ = read_checkpoint(a.run_dir)
    report(trace(a.run_dir, a.window, check), float(meta["h"]))


if __name__ == "__main__":
    main()
