"""simulate(): the NumPy reference trip dynamics (MODEL.md s.6) -> exuhoist.solution.Solution.

The coupled hoist (system.HoistSystem) is started from its static equilibrium at t = 0 (zero
velocities, the static RBRSD state) and integrated by the reference generalized-alpha
(genalpha.GeneralizedAlpha, GGL index-2 stabilised form, semismooth Coulomb friction on the two
end twist angles). Solver settings come from scenario.solver (h, rho_inf, Newton tolerances),
the output interval from scenario.output.interval.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from ..solution import BalanceRopeHistory, Solution
from .genalpha import GeneralizedAlpha, NewtonOptions
from .system import HoistSystem

__all__ = ["simulate", "make_integrator"]

PARTIAL_NAME = "solution.partial.npz"


def make_integrator(scenario, system=None, initial=None, *, h=None, rho_inf=None,
                    reuse_jacobian=False, formulation="ggl", initial_friction="static",
                    **system_options):
    """(system, integrator, initial state) ready to run from the static state at t = 0.

    The friction state is set to the static RBRSD state (both ends slipping at -+mu|T_m| when
    the static solve found them at the limit) and the consistent accelerations are recomputed
    for it (a zero-rate end at its limit is stick/slip ambiguous; the static path decides)."""
    S = HoistSystem(scenario, **system_options) if system is None else system
    ini = S.initial_state() if initial is None else initial
    sv = scenario.solver
    newton = NewtonOptions(rtol=sv.newton_rtol, atol=sv.newton_atol,
                           max_iter=sv.newton_max_iterations, reuse_jacobian=reuse_jacobian)
    ga = GeneralizedAlpha(S, sv.h if h is None else h, sv.rho_inf if rho_inf is None else rho_inf,
                          friction=S.friction(), newton=newton, formulation=formulation)
    if initial_friction == "static" and np.any(ini.friction_state != 0):
        # the static RBRSD state: ends at the limit slip, with the limit torque as a known force
        bound = S.friction_bound()
        lamT = -bound * ini.friction_state.astype(float)
        acc, lam = _acceleration(S, ini.q, ini.v, 0.0, lamT)
        am, af = ga.params[:2]
        s = (am - af) * ga.h                       # perturbed start (genalpha.initialize)
        a0, _ = _acceleration(S, ini.q + s * ini.v + 0.5 * s * s * acc, ini.v + s * acc, s, lamT)
        ga.initialize(ini.q, ini.v, 0.0, acc0=acc, lam0=lam, a0=a0)
        ga.friction_state = ini.friction_state.copy()
        ga.lam_T = lamT
    elif initial_friction in ("static", "consistent"):
        ga.initialize(ini.q, ini.v, 0.0)           # stick test |lam_T| <= mu |T_m| at t = 0
    else:
        raise ValueError("initial_friction must be 'static' or 'consistent'")
    return S, ga, ini


def _acceleration(S, q, v, t, lamT):
    """Consistent (acc, lam) for a known friction torque lamT on the end twists:
    [M G^T; G 0] [acc; lam] = [-f + W_T^T lamT; c]."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    M = S.mass(q, t)
    rhs_q = -S.force(q, v, t)
    rhs_q[S.i_twist] += lamT
    A = sp.bmat([[M, S.B.T], [S.B, None]], format="csc")
    x = spla.splu(A).solve(np.concatenate([rhs_q, S.constraint_acc_rhs(q, v, t)]))
    return x[:S.n], x[S.n:]


class _Progress:
    """One-line progress bar on stderr: simulated time, wall time, ETA."""

    def __init__(self, enabled):
        self.enabled = enabled

    def __call__(self, t, t_end, wall):
        if not self.enabled:
            return
        frac = min(1.0, t / t_end) if t_end > 0 else 1.0
        eta = wall * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
        sys.stderr.write(f"\r[{bar}] t = {t:8.3f} / {t_end:g} s | wall {wall:8.1f} s | "
                         f"ETA {eta:8.1f} s ")
        if frac >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()


def simulate(scenario, t_end, progress=True, out_dir=None, output_interval=None, *,
             h=None, rho_inf=None, reuse_jacobian=False, partial_every=60.0, system=None,
             initial=None, initial_friction="static", **system_options) -> Solution:
    """Integrate the hoist from the static state at t = 0 to t_end; returns a Solution.

    output_interval defaults to scenario.output.interval; h / rho_inf override scenario.solver;
    reuse_jacobian: modified Newton (keep the LU while it converges); out_dir: write
    ``solution.partial.npz`` there every ``partial_every`` wall seconds (an interrupted run keeps
    what it computed); system_options go to HoistSystem (e.g. quadratic_velocity=False).
    Solution.conveyance is the total q_C (= w[2n]: static + dynamic, positive down, relative to
    the rigid hoisting motion); info holds q_CL0/q_CR0 (static part), wall time, steps, Newton
    statistics and wall seconds per simulated second.
    """
    wall0 = time.perf_counter()
    S, ga, ini = make_integrator(scenario, system, initial, h=h, rho_inf=rho_inf,
                                 reuse_jacobian=reuse_jacobian, initial_friction=initial_friction,
                                 **system_options)
    t_static = time.perf_counter() - wall0
    dt_out = scenario.output.interval if output_interval is None else float(output_interval)
    nn = S.el.n_nodes
    iB = S.iB
    rec = {k: [] for k in ("t", "conv", "wl", "wr", "r", "phi", "rate", "slip", "torque")}
    out_dir = Path(out_dir) if out_dir is not None else None
    last_write = [time.perf_counter()]

    def build(info):
        qb_r = np.array(rec["r"]) if rec["r"] else np.zeros((0, nn, 3))
        return Solution(scenario=scenario, t=np.array(rec["t"]), conveyance=np.array(rec["conv"]),
                        balance_rope=BalanceRopeHistory(S.mesh.node_s.copy(), qb_r,
                                                        np.array(rec["phi"])),
                        end_twist_rate=np.array(rec["rate"]), rbrsd_slip=np.array(rec["slip"]),
                        rbrsd_torque=np.array(rec["torque"]), hoisting_left=np.array(rec["wl"]),
                        hoisting_right=np.array(rec["wr"]), backend="numpy", info=info)

    def callback(g):
        q, v = g.q, g.v
        qb = q[iB].reshape(nn, 8)
        rec["t"].append(g.t)
        rec["conv"].append(q[S.i_conv].copy())
        rec["wl"].append(q[S.iL].copy())
        rec["wr"].append(q[S.iR].copy())
        rec["r"].append(qb[:, 0:3].copy())
        rec["phi"].append(qb[:, 3].copy())
        rec["rate"].append(v[S.i_twist].copy())
        rec["slip"].append((g.friction_state != 0).astype(float))
        rec["torque"].append(g.lam_T.copy())
        if out_dir is not None and time.perf_counter() - last_write[0] >= partial_every:
            out_dir.mkdir(parents=True, exist_ok=True)
            build(dict(partial=True, t_reached=float(g.t))).save(out_dir / PARTIAL_NAME)
            last_write[0] = time.perf_counter()

    res = ga.run(t_end, output_interval=dt_out, output_callback=callback, store=(),
                 progress=_Progress(progress))
    wall = time.perf_counter() - wall0
    st = res.stats
    steps = max(st["steps"], 1)
    info = dict(wall_time=wall, wall_time_static=t_static, wall_time_integration=st["wall"],
                wall_per_simulated_second=st["wall"] / max(t_end, 1e-300),
                steps=int(st["steps"]), newton_iterations=int(st["newton_iterations"]),
                newton_iterations_per_step=st["newton_iterations"] / steps,
                factorizations=int(st["factorizations"]), halvings=int(st["halvings"]),
                max_iterations_in_step=int(st["max_iterations_in_step"]),
                h=float(ga.h), rho_inf=float(ga.rho_inf), n_coordinates=int(S.n),
                q_CL0=float(ini.q_C0[0]), q_CR0=float(ini.q_C0[1]),
                balance_load_left=float(ini.P[0]), balance_load_right=float(ini.P[1]),
                static_end_torque_left=float(ini.end_torques[0]),
                static_end_torque_right=float(ini.end_torques[1]),
                formulation=ga.formulation, t_end=float(t_end))
    sol = build(info)
    if out_dir is not None:
        partial = out_dir / PARTIAL_NAME
        if partial.exists():
            partial.unlink()
    return sol
