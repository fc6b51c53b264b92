"""Where one Newton iteration goes: residual, Jacobian and sparse LU of a resumed window, by
part.

    python benchmarks/iteration_profile.py RUN_DIR [--window 1] [--yardstick]
    python benchmarks/iteration_profile.py RUN_DIR --fresh-analysis [--yardstick]
    python benchmarks/iteration_profile.py RUN_DIR --last-accelerations [--window 3]
    python benchmarks/iteration_profile.py RUN_DIR --parts
    python benchmarks/iteration_profile.py RUN_DIR --pattern-changes [--window 2]
    python benchmarks/iteration_profile.py RUN_DIR --check-kept [--window 2]

RUN_DIR: a run folder with a checkpoint (e.g. WORK/whole/at_117 of ``bench_trip.py --whole``);
it is copied and the copy resumed for ``--window`` simulated seconds, so the folder is left
as it is.

1. Exudyn's solver timers over the window (Solution.info["wall_at_output"], TIMER_FIELDS of
   plugin/solver.py; wall seconds, per Newton iteration): residual (ODE2 right-hand side with
   every force and load user function), Jacobian (with the Jacobian user functions),
   factorisation (the sparse LU), Newton increment (the back substitution), PostNewton (the
   RBRSD hook), mass matrix; the window's CPU seconds per simulated second (the integration's
   ``time.process_time``, the cpu column), Newton iterations and Jacobians per step, the
   balance rope's force and Jacobian calls per iteration. ``--yardstick`` adds the yardstick
   (``yardstick.py`` of ``--yardstick-dir``) measured in the same process after the window.
2. ``--fresh-analysis``: the same with a new symbolic analysis of the sparse LU at every
   factorisation (``ExudynBackend(keep_lu_analysis=False)``) instead of the one kept while the
   Newton matrix's pattern stays (plugin/lu_pattern.py), the run's default.
   ``--last-accelerations``: the same with each step's Newton started from the last step's
   accelerations (``ExudynBackend(extrapolate_start=False)``) instead of the linear guess
   from the last two (plugin/predictor.py), the run's default.
3. ``--parts``: CPU ms per call of each part at the first output of the window at which the
   rope-rope contact touches (else at its end): Exudyn's Newton residual, each object's force
   and Jacobian callback called alone with the same arguments, Exudyn's Newton Jacobian (the
   assembly with every callback, without the factorisation) and Exudyn's timers inside it.
4. ``--pattern-changes``: the changes of the contact's Jacobian pattern from one Jacobian to
   the next over the window, and how many of them keep its number of entries outside the
   rope's own band (node pairs two or more nodes apart: those the contact adds to the Newton
   matrix; at an equal number the matrix's count of nonzeros would stay, and a kept analysis
   would not be renewed without plugin/lu_pattern.py's growing pattern, 2.).
5. ``--check-kept``: the window with the LU's analysis kept against the same padded pattern
   analysed afresh at every factorisation: equal bit for bit unless a factorisation was made
   on a stale analysis (``kept_analysis_check``).

A profiler around the resume (cProfile) is no measure here: its cost per Python call (the
contact's and the hooks' NumPy code make many) inflates the callbacks' share several times
over, so 3. times each part alone instead.

Every object of the hoist's Newton matrix has an analytic Jacobian callback (the whole-rope
object, the hoisting ropes and the contact), the rest is Exudyn's own items (coordinate
constraints, spherical joint, masses, loads): no column of the matrix is differentiated
numerically, which the balance rope's force calls per iteration show (about one residual per
iteration, where a numerical Jacobian would take one per column group).
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from exuhoist import ExudynBackend, resume
from exuhoist.plugin.checkpoint import read_checkpoint


def _window_numbers(sol, snap, meta, t0):
    """Newton iterations, Jacobians, Exudyn's timers and the CPU s of the window [t0, end]."""
    w = np.asarray(sol.info["wall_at_output"], float)
    cols = str(sol.info["wall_at_output_columns"]).split()
    last = dict(zip(cols, w[-1]))
    it0, jac0 = meta["counts"][:2]
    out = dict(t_end=last["t"], iterations=last["newton_iterations"] - it0,
               jacobians=last["jacobians"] - jac0,
               cpu=last["cpu"] - float(snap.get("cpu_integration", 0.0)))
    out["timers"] = {c: last[c] for c in cols[4:-1]}   # zero at the resume (a new process)
    out["force_calls_torsion"] = int(sol.info.get("force_calls_torsion", 0))
    out["jacobian_calls_torsion"] = int(sol.info.get("jacobian_calls_torsion", 0))
    return out


def profile_window(run_dir, window, keep_lu_analysis=None, extrapolate_start=None):
    """Resume a copy of run_dir for ``window`` s, Exudyn's timers and counts read.

    Parameters
    ----------
    run_dir : path-like
        A run folder with a checkpoint.
    window : float
        Simulated seconds to integrate after the checkpoint.
    keep_lu_analysis : bool, default None
        ExudynBackend's keep_lu_analysis for the resume (None: as the run stored it; False: a
        new symbolic analysis of the sparse LU at every factorisation).
    extrapolate_start : bool, default None
        ExudynBackend's extrapolate_start for the resume (None: as the run stored it; False:
        each step's Newton started from the last step's accelerations).

    Returns
    -------
    dict
        t0, the step h, the window's end, steps, Newton iterations and Jacobians, Exudyn's
        timers {field: s}, the integration's CPU s, the balance rope's force and Jacobian
        calls, and the resume's wall s (with the model's build).
    """
    snap, meta, _ = read_checkpoint(run_dir)
    t0 = float(snap["t"])
    backend = ExudynBackend.from_meta(meta)
    if keep_lu_analysis is not None:
        backend = replace(backend, keep_lu_analysis=bool(keep_lu_analysis))
    if extrapolate_start is not None:
        backend = replace(backend, extrapolate_start=bool(extrapolate_start))
    out, sol = _resumed(run_dir, t0, window, backend)
    out["h"] = float(meta["h"])
    out.update(_window_numbers(sol, snap, meta, t0))
    out["steps"] = (out["t_end"] - t0) / out["h"]
    return out


def _resumed(run_dir, t0, window, backend=None):
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        shutil.copytree(run_dir, run)
        (run / "run.lock").unlink(missing_ok=True)
        w0 = time.perf_counter()
        sol = resume(run, t_end=t0 + window, progress=False, backend=backend)
        return dict(t0=t0, wall_resume=time.perf_counter() - w0), sol


class _Measured(Exception):
    """Ends the resume once the parts are measured."""


def _cpu_ms(f, n):
    f()
    c0 = time.process_time()
    for _ in range(n):
        f()
    return 1e3 * (time.process_time() - c0) / n


def _objects(items):
    objs = {"whole-rope object": items.balance_rope.torsion_object,
            "hoisting ropes": (items.rope_left.object, items.rope_right.object)}
    if items.contact is not None:
        objs["rope-rope contact"] = items.contact.object
    return objs


def _measure_parts(mbs, solver, ss, items, n):
    """CPU ms of the Newton iteration's parts at the current state (module docstring, 3.)."""
    import exudyn as exu
    sd = mbs.systemData
    cur = exu.ConfigurationType.Current
    t = float(solver.it.currentTime)
    q = np.array(sd.GetODE2Coordinates(configuration=cur))
    qt = np.array(sd.GetODE2Coordinates_t(configuration=cur))
    h = float(solver.it.currentStepSize)       # the factors Exudyn's Newton matrix passes
    fODE2, fODE2_t = float(solver.newmarkBeta) * h * h, float(solver.newmarkGamma) * h
    out = dict(t=t, n_coordinates=int(sd.ODE2Size() + sd.AEsize()))
    if items.contact is not None:
        out["touching pairs"] = int(items.contact.contact.state(
            items.balance_rope.coordinates(mbs)[:, :3])[0])
    out["Newton residual (all)"] = _cpu_ms(lambda: solver.ComputeNewtonResidual(mbs, ss), n)
    for name, obj in _objects(items).items():
        ms_f = ms_j = 0.0
        for o in np.atleast_1d(obj):
            o = int(o)
            F = mbs.GetObjectParameter(o, "forceUserFunction")["function"]
            J = mbs.GetObjectParameter(o, "jacobianUserFunction")["function"]
            ltg = np.asarray(sd.GetObjectLTGODE2(o), int)
            qo, qto = list(q[ltg]), list(qt[ltg])
            ms_f += _cpu_ms(lambda: F(mbs, t, o, qo, qto), n)
            ms_j += _cpu_ms(lambda: J(mbs, t, o, qo, qto, fODE2, fODE2_t), n)
        out[f"residual: {name} callback"] = ms_f
        out[f"Jacobian: {name} callback"] = ms_j
    tm = solver.timer
    fields = ("totalJacobian", "factorization", "jacobianODE2", "jacobianODE2_t", "jacobianAE",
              "massMatrix")
    before = {f: getattr(tm, f) for f in fields}
    c0 = time.process_time()
    for _ in range(n):
        solver.ComputeNewtonJacobian(mbs, ss)
    cpu = time.process_time() - c0
    out["Newton Jacobian (all callbacks and the assembly, no LU)"] = 1e3 * cpu / n
    out["Exudyn's timers in it (wall ms)"] = {f: 1e3 * (getattr(tm, f) - before[f]) / n
                                             for f in fields}
    return out


def measure_parts(run_dir, n=20, window=1.0):
    """CPU ms of one Newton iteration's parts at the first output of a resumed copy of run_dir
    at which the contact touches (else at the window's end).

    Parameters
    ----------
    run_dir : path-like
        A run folder with a checkpoint.
    n : int, default 20
        Repetitions of each call.
    window : float, default 1.0
        Simulated seconds after the checkpoint in which to look for a touching output.

    Returns
    -------
    dict
        The state's time, touching pairs, and CPU ms per call of the Newton residual, each
        object's force and Jacobian callback, the Newton Jacobian without its factorisation, and
        Exudyn's timers (wall ms) inside the latter.
    """
    import exuhoist.plugin.stepper as stepper
    out = {}
    advance = stepper.ExudynStepper.advance
    snap, _, _ = read_checkpoint(run_dir)
    t_end = float(snap["t"]) + window

    def measured(self, t_target):
        advance(self, t_target)
        c = self.items.contact
        touching = c is not None and c.contact.state(
            self.items.balance_rope.coordinates(self.mbs)[:, :3])[0] > 0
        if touching or t_target >= t_end - 1e-9:
            out.update(_measure_parts(self.mbs, self.solver, self.ss, self.items, n))
            raise _Measured

    stepper.ExudynStepper.advance = measured
    try:
        with tempfile.TemporaryDirectory() as tmp:
            run = Path(tmp) / "run"
            shutil.copytree(run_dir, run)
            (run / "run.lock").unlink(missing_ok=True)
            try:
                resume(run, t_end=t_end, progress=False)
            except _Measured:
                pass
    finally:
        stepper.ExudynStepper.advance = advance
    return out


def _off_band_pairs(nodes):
    """Node pairs (a, b), |a - b| >= 2, of the contact's blocks at nodes (m, 4)."""
    nodes = np.asarray(nodes, int)
    a = np.broadcast_to(nodes[:, :, None], (nodes.shape[0], 4, 4)).ravel()
    b = np.broadcast_to(nodes[:, None, :], (nodes.shape[0], 4, 4)).ravel()
    far = np.abs(a - b) >= 2
    return frozenset(zip(a[far].tolist(), b[far].tolist()))


def contact_pattern_changes(run_dir, window):
    """Changes of the contact's Jacobian pattern between consecutive Jacobians of a resumed
    copy of run_dir (module docstring, 4.).

    Parameters
    ----------
    run_dir : path-like
        A run folder with a checkpoint.
    window : float
        Simulated seconds to integrate after the checkpoint.

    Returns
    -------
    dict
        Jacobians, those with touching blocks, pattern changes, those at an equal number of
        off-band entries, and the times of the latter.
    """
    import exuhoist.plugin.contact as plugin_contact
    seen = []
    jacobian = plugin_contact._Callbacks.jacobian

    def recorded(self, mbs, t, *args):
        out = jacobian(self, mbs, t, *args)
        blocks = self.contact.jacobian_blocks()
        seen.append((float(t), frozenset() if blocks is None else _off_band_pairs(blocks[0])))
        return out

    plugin_contact._Callbacks.jacobian = recorded
    try:
        snap, _, _ = read_checkpoint(run_dir)
        _resumed(run_dir, float(snap["t"]), window)
    finally:
        plugin_contact._Callbacks.jacobian = jacobian
    changed = [(t1, len(a) == len(b)) for (_, a), (t1, b) in zip(seen, seen[1:]) if a != b]
    return dict(jacobians=len(seen), touching=sum(1 for _, p in seen if p),
                changes=len(changed), equal_count=sum(1 for _, eq in changed if eq),
                equal_count_times=[t for t, eq in changed if eq])


def kept_analysis_check(run_dir, window):
    """The window resumed twice on the same padded pattern (plugin/lu_pattern.py): with the
    LU's analysis kept, and analysed afresh at every factorisation. An analysis is a function
    of the pattern alone, so the two runs are equal bit for bit unless a factorisation was
    made on the analysis of another pattern, i.e. unless a pattern change left the count of
    nonzeros as it was. Returns {"bit_identical", "iterations" (kept, fresh), "max_dr"}."""
    import exuhoist.plugin.run as plugin_run
    enable = plugin_run.lu_pattern.enable
    sols, its = [], []
    for kept in (True, False):
        def padded(mbs, ss, items, kept=kept):
            markers = enable(mbs, ss, items)
            ss.linearSolver.reuseAnalyzedPattern = kept
            return markers
        plugin_run.lu_pattern.enable = padded
        try:
            snap, meta, _ = read_checkpoint(run_dir)
            t0 = float(snap["t"])
            _, sol = _resumed(run_dir, t0, window)
        finally:
            plugin_run.lu_pattern.enable = enable
        sols.append(sol)
        its.append(_window_numbers(sol, snap, meta, t0)["iterations"])
    a, b = sols
    same = all(np.array_equal(getattr(a.balance_rope, f), getattr(b.balance_rope, f))
               for f in ("r", "phi")) and np.array_equal(a.conveyance, b.conveyance)
    return {"bit_identical": bool(same), "iterations": [float(i) for i in its],
            "max_dr": float(np.abs(a.balance_rope.r - b.balance_rope.r).max())}


def _table(r):
    """Print the window's counts and Exudyn's timers in ms per Newton iteration (wall)."""
    n_it = max(1.0, r["iterations"])
    tm = r["timers"]
    print(f"window {r['t0']:.2f}-{r['t_end']:.2f} s: {r['iterations'] / r['steps']:.2f} it/step, "
          f"{r['jacobians'] / r['steps']:.2f} Jacobians/step, {int(r['iterations'])} iterations; "
          f"CPU {r['cpu'] / (r['t_end'] - r['t0']):.2f} s per simulated s; the balance rope's "
          f"force calls {r['force_calls_torsion'] / n_it:.2f} and Jacobian calls "
          f"{r['jacobian_calls_torsion'] / n_it:.2f} per iteration")
    total = sum(tm.values())
    print(f"  Exudyn's timers, wall ms per iteration (their sum {1e3 * total / n_it:.2f} ms; "
          f"the resume with the model's build {1e3 * r['wall_resume'] / n_it:.2f} ms):")
    for field, s in tm.items():
        print(f"    {field:16s} {1e3 * s / n_it:7.3f} {s / total:6.1%}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("--window", type=float, default=1.0)
    ap.add_argument("--fresh-analysis", action="store_true",
                    help="a new symbolic analysis of the sparse LU at every factorisation")
    ap.add_argument("--last-accelerations", action="store_true",
                    help="each step's Newton started from the last step's accelerations")
    ap.add_argument("--yardstick", action="store_true")
    ap.add_argument("--yardstick-dir", default="/work/shared/bench")
    ap.add_argument("--json", default=None, help="write the numbers to this file")
    ap.add_argument("--parts", action="store_true",
                    help="CPU ms of each part at the first touching output instead")
    ap.add_argument("--check-kept", action="store_true",
                    help="the kept analysis against a fresh one on the same pattern (docstring, 5.)")
    ap.add_argument("--pattern-changes", action="store_true",
                    help="changes of the contact's Jacobian pattern (docstring, 4.)")
    a = ap.parse_args(argv)
    if a.check_kept:
        print(json.dumps(kept_analysis_check(a.run_dir, a.window), indent=1))
        return
    if a.pattern_changes:
        print(json.dumps(contact_pattern_changes(a.run_dir, a.window), indent=1))
        return
    if a.parts:
        out = measure_parts(a.run_dir, window=a.window)
        print(json.dumps(out, indent=1, default=float))
        return
    r = profile_window(a.run_dir, a.window, keep_lu_analysis=False if a.fresh_analysis else None,
                       extrapolate_start=False if a.last_accelerations else None)
    _table(r)
    if a.yardstick:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        import bench_trip
        r["yardstick"] = bench_trip.yardstick_cpu(a.yardstick_dir)
        cps = r["cpu"] / (r["t_end"] - r["t0"])
        print(f"yardstick {r['yardstick']:.3f} CPU s per simulated s: the window costs "
              f"{cps / r['yardstick']:.2f} yardsticks")
    if a.json:
        Path(a.json).write_text(json.dumps(r, default=float, indent=1))


if __name__ == "__main__":
    main()
