"""simulate(): the hoist trip with Exudyn's generalized-alpha (MODEL.md s.6) -> Solution.

The system of plugin/hoist.py (add_hoist) starts from its static equilibrium at t = 0 (zero
velocities, static RBRSD state). Exudyn's implicit second-order solver (generalized-alpha,
spectral radius scenario.solver.rho_inf, step scenario.solver.h, modified Newton with one
Jacobian per step: docs/exudyn_notes.md d) is initialised ONCE and advanced output interval by
output interval (MainSolverImplicitSecondOrder.SolveSteps with it.endTime moved on: the
integrator state, incl. the algorithmic accelerations, carries over exactly -- checked against
one SolveSystem call to round-off). After each interval the outputs are read from the state;
every ``save_every`` simulated seconds the partial Solution is written to out_dir.
Outputs as the NumPy reference (reference/run.py): conveyance = total q_C (static + dynamic,
positive down, relative to the rigid motion); hoisting_left/right = nodal w; balance rope r, phi;
end twist rates; RBRSD slip flags and the friction torque on the rope ends.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import exudyn as exu

from ..solution import BalanceRopeHistory, BalanceRopeState, Solution
from .cable import dynamic_settings
from .hoist import add_hoist
from .hoisting_rope import rope_coordinates
from .rbrsd import configure_settings

__all__ = ["simulate", "build_hoist", "hoist_settings", "PARTIAL_NAME"]

PARTIAL_NAME = "solution.partial.npz"


def hoist_settings(scenario, t_end, h=None, rho_inf=None, newton_rtol=None, newton_atol=1e-4,
                   jacobian_each_step=True, modified_newton=True, verbose=0):
    """SimulationSettings for the hoist: generalized-alpha with the scenario's h, rho_inf,
    relative Newton tolerance and max iterations; absolute tolerance 1e-4 (N-scale residual,
    exudyn_notes d: the scenario's newton_atol is the reference's scaled tolerance); modified
    Newton with a Jacobian update per step (exudyn_notes d, trip); EigenSparse; RBRSD
    discontinuous-iteration settings (rbrsd.configure_settings)."""
    sv = scenario.solver
    ss = dynamic_settings(sv.h if h is None else h, t_end,
                          spectral_radius=sv.rho_inf if rho_inf is None else rho_inf,
                          relative_tolerance=sv.newton_rtol if newton_rtol is None else newton_rtol,
                          absolute_tolerance=newton_atol, jacobian_each_step=jacobian_each_step,
                          modified_newton=modified_newton, verbose=verbose)
    ss.timeIntegration.newton.maxIterations = int(sv.newton_max_iterations)
    ss.timeIntegration.adaptiveStep = True        # halve on Newton failure, as Exudyn does
    configure_settings(ss)
    return ss


def build_hoist(scenario, static=None, **hoist_options):
    """(SC, mbs, HoistItems): a new SystemContainer with the assembled hoist."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_hoist(mbs, scenario, static=static, **hoist_options)
    mbs.Assemble()
    return SC, mbs, items


class _Progress:
    """One line on stderr: simulated time, wall time, ETA."""

    def __init__(self, enabled):
        self.enabled = enabled

    def __call__(self, t, t_end, wall, extra=""):
        if not self.enabled:
            return
        frac = min(1.0, t / t_end) if t_end > 0 else 1.0
        eta = wall * (1 - frac) / frac if frac > 0 else float("nan")
        sys.stderr.write(f"\r[exudyn] t = {t:8.3f} / {t_end:g} s | wall {wall:8.1f} s | "
                         f"ETA {eta:8.1f} s {extra}")
        if frac >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()


def simulate(scenario, t_end, progress=True, out_dir=None, output_interval=None, *, h=None,
             rho_inf=None, newton_atol=1e-4, newton_rtol=None, modified_newton=True,
             static=None, save_every=5.0, verbose=0, hoist_options=None) -> Solution:
    """Integrate the hoist from the static state at t = 0 to t_end with Exudyn; returns a
    Solution (backend "exudyn", same fields as the reference backend).

    output_interval: default scenario.output.interval (rounded to whole steps); h / rho_inf
    override scenario.solver; static: a StaticSolution to start from (default:
    plugin.static.solve_static); out_dir: ``solution.partial.npz`` written every
    ``save_every`` simulated seconds (removed at the end); hoist_options: keywords for add_hoist;
    newton_rtol (default scenario.solver.newton_rtol), newton_atol, modified_newton: Newton
    settings (measured: ~2 iterations/step while the rope is slow, ~5 at 6 m/s travel with the
    modified Newton; full Newton 2.9 iterations/step at about the same wall time).
    info: q_CL0/q_CR0 (static conveyance displacements), balance_load_left/right, static end
    torques, wall times, steps, Newton iterations, wall_per_simulated_second.
    """
    wall0 = time.perf_counter()
    SC, mbs, items = build_hoist(scenario, static=static, **(hoist_options or {}))
    wall_build = time.perf_counter() - wall0
    sv = scenario.solver
    hh = sv.h if h is None else float(h)
    dt_out = scenario.output.interval if output_interval is None else float(output_interval)
    n_per = max(1, int(round(dt_out / hh)))
    dt_out = n_per * hh
    n_out = int(np.ceil(t_end / dt_out - 1e-9))
    ss = hoist_settings(scenario, t_end, h=hh, rho_inf=rho_inf, newton_atol=newton_atol,
                        newton_rtol=newton_rtol, modified_newton=modified_newton, verbose=verbose)
    ss.timeIntegration.numberOfSteps = max(1, int(round(t_end / hh)))
    br = items.balance_rope
    nn = br.n_nodes
    devs = (items.rbrsd_left, items.rbrsd_right)
    rec = {k: [] for k in ("t", "conv", "wl", "wr", "r", "phi", "rate", "slip", "torque")}
    st = items.static.balance_rope
    static_state = BalanceRopeState(s=np.asarray(st.s), r=np.asarray(st.r), phi=np.asarray(st.phi),
                                    q=None if st.q is None else np.asarray(st.q),
                                    axial_force=st.axial_force, twisting_moment=st.twisting_moment)
    out_dir = Path(out_dir) if out_dir is not None else None

    def record(t):
        X = br.coordinates(mbs)
        V = br.velocities(mbs)
        wl = rope_coordinates(mbs, items.rope_left)
        wr = rope_coordinates(mbs, items.rope_right)
        rec["t"].append(float(t))
        rec["conv"].append([wl[-1], wr[-1]])
        rec["wl"].append(wl)
        rec["wr"].append(wr)
        rec["r"].append(X[:, 0:3].copy())
        rec["phi"].append(X[:, 3].copy())
        rec["rate"].append([V[0, 3], V[-1, 3]])
        rec["slip"].append([0.0 if (d is None or d.stick) else 1.0 for d in devs])
        rec["torque"].append([0.0 if d is None else d.friction_torque(mbs, t) for d in devs])

    def build(info):
        return Solution(scenario=scenario, t=np.array(rec["t"]), conveyance=np.array(rec["conv"]),
                        balance_rope=BalanceRopeHistory(br.node_s.copy(),
                                                        np.array(rec["r"]).reshape(-1, nn, 3),
                                                        np.array(rec["phi"]).reshape(-1, nn)),
                        end_twist_rate=np.array(rec["rate"]).reshape(-1, 2),
                        rbrsd_slip=np.array(rec["slip"]).reshape(-1, 2),
                        rbrsd_torque=np.array(rec["torque"]).reshape(-1, 2),
                        hoisting_left=np.array(rec["wl"]), hoisting_right=np.array(rec["wr"]),
                        backend="exudyn", info=info, static=static_state)

    base_info = dict(q_CL0=float(items.q_C0[0]), q_CR0=float(items.q_C0[1]),
                     balance_load_left=float(items.P[0]), balance_load_right=float(items.P[1]),
                     static_end_torque_left=float(items.end_torques[0]),
                     static_end_torque_right=float(items.end_torques[1]),
                     h=hh, rho_inf=float(ss.timeIntegration.generalizedAlpha.spectralRadius),
                     output_interval=dt_out, n_coordinates=int(mbs.systemData.ODE2Size()),
                     wall_time_build=wall_build, t_end=float(t_end))
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, ss)
    record(0.0)
    prog = _Progress(progress)
    wall_int0 = last = time.perf_counter()
    next_save = save_every
    t_now = 0.0
    for k in range(1, n_out + 1):
        t_target = min(k * dt_out, t_end)
        solver.it.endTime = t_target
        ok = solver.SolveSteps(mbs, ss)
        t_now = float(solver.it.currentTime)
        if not ok or t_now < t_target - 1e-9 * max(1.0, t_target):
            solver.FinalizeSolver(mbs, ss)
            if out_dir is not None:
                out_dir.mkdir(parents=True, exist_ok=True)
                build(dict(base_info, partial=True, failed=True, t_reached=t_now)).save(
                    out_dir / PARTIAL_NAME)
            raise RuntimeError(f"Exudyn's time integration failed at t = {t_now:.6g} s "
                               f"(target {t_target:.6g} s): {solver.GetErrorString()}")
        record(t_target)
        now = time.perf_counter()
        if now - last >= 1.0 or k == n_out:
            prog(t_target, t_end, now - wall_int0)
            last = now
        if out_dir is not None and t_target >= next_save - 1e-9 and k < n_out:
            out_dir.mkdir(parents=True, exist_ok=True)
            build(dict(base_info, partial=True, t_reached=t_target)).save(out_dir / PARTIAL_NAME)
            next_save += save_every
    wall_int = time.perf_counter() - wall_int0
    steps = int(round(t_now / hh))
    it = solver.it
    newton = int(it.newtonStepsCount)
    jac = int(it.newtonJacobiCount)
    solver.FinalizeSolver(mbs, ss)
    info = dict(base_info, wall_time=time.perf_counter() - wall0, wall_time_integration=wall_int,
                wall_per_simulated_second=wall_int / max(t_end, 1e-300), steps=steps,
                newton_iterations=newton, newton_iterations_per_step=newton / max(steps, 1),
                jacobians=jac,
                rbrsd_switches=int(sum(len(d.switches) for d in devs if d is not None)),
                force_calls_torsion=int(br.coupling.stats["force"]),
                jacobian_calls_torsion=int(br.coupling.stats["jacobian"]))
    sol = build(info)
    if out_dir is not None:
        partial = out_dir / PARTIAL_NAME
        if partial.exists():
            partial.unlink()
    return sol
