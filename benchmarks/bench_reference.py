"""Wall seconds per simulated second of the NumPy reference on the paper case, with a profile.

    python benchmarks/bench_reference.py [--t0 2] [--t1 5] [--reuse] [--no-mass-jacobian]
                                         [--no-qv] [--top 10]

Integrates the paper case (Tables 1-2) from its static state at t = 0 to t0 (warm-up, timed
separately), then t0 -> t1 under cProfile, and prints wall s / simulated s of both windows,
Newton statistics and the top entries of the profile (cumulative and own time).
Default: the reference's exact settings (full Newton, exact Jacobians incl. the mass Jacobian).
"""
from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time

from exuhoist.reference.run import make_integrator
from exuhoist.model.scenario import Scenario


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--t0", type=float, default=2.0, help="start of the profiled window [s]")
    p.add_argument("--t1", type=float, default=5.0, help="end of the profiled window [s]")
    p.add_argument("--reuse", action="store_true", help="modified Newton (reuse the LU)")
    p.add_argument("--no-mass-jacobian", action="store_true", help="leave d(M acc)/dq out")
    p.add_argument("--no-qv", action="store_true", help="leave the quadratic-velocity terms out")
    p.add_argument("--top", type=int, default=10)
    a = p.parse_args(argv)
    sc = Scenario.paper()
    w0 = time.perf_counter()
    S, ga, _ = make_integrator(sc, reuse_jacobian=a.reuse, mass_jacobian=not a.no_mass_jacobian,
                               quadratic_velocity=not a.no_qv)
    w_setup = time.perf_counter() - w0
    print(f"paper case: {S.n} coordinates ({S.el.ne} balance-rope elements), h = {ga.h}, "
          f"rho_inf = {ga.rho_inf}, reuse = {a.reuse}, mass Jacobian = {not a.no_mass_jacobian}, "
          f"f_qv = {not a.no_qv}; setup (static solve) {w_setup:.1f} s")

    def window(t_end, profile=None):
        st0 = dict(ga.stats)
        t_start, w = ga.t, time.perf_counter()
        if profile:
            profile.enable()
        while ga.t < t_end - 1e-9 * ga.h:
            ga.step(min(ga.h, t_end - ga.t))
        if profile:
            profile.disable()
        wall = time.perf_counter() - w
        d = {k: ga.stats[k] - st0.get(k, 0) for k in ("steps", "newton_iterations",
                                                      "factorizations", "halvings")}
        print(f"  t = {t_start:5.2f} -> {ga.t:5.2f} s: wall {wall:7.1f} s, "
              f"{wall / (ga.t - t_start):6.2f} wall s / sim s, {d['steps']} steps, "
              f"{d['newton_iterations'] / max(d['steps'], 1):.2f} Newton its/step, "
              f"{d['factorizations']} LU, {d['halvings']} halvings"
              + ("  (under cProfile)" if profile else ""))
        return wall

    if a.t0 > 0:
        window(a.t0)
    prof = cProfile.Profile()
    window(a.t1, prof)
    for key in ("cumulative", "tottime"):
        s = io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats(key).print_stats(a.top)
        text = s.getvalue()
        print(f"\n--- profile, top {a.top} by {key} ---")
        print(text[text.find("ncalls"):].rstrip())


if __name__ == "__main__":
    main()
