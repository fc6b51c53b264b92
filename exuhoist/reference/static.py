"""Static equilibrium of the balance rope hung between its attachments (paper Fig. 2).

Equilibrium of the ANCF16LC rope (MODEL.md s.4): f_el(q) = f_grav + f_support, with the end
positions pinned (g5-g10: r fixed, slopes free) and the end twist held by the RBRSD (s.5).

Loading history (friction makes statics path dependent): the rope is hung untwisted
(phi = 0 at both ends) and gravity is applied with both ends stuck. An end whose support torque
then exceeds the static limit mu |T_m| slips until its torque equals the limit; the friction
opposes the slip (the support torque on the rope is -mu |T_m| sign(delta phi)). Under this
proportional loading each end torque grows monotonically with the load, so the active set found
at full load is the one reached along the path. With mu = 0 both ends are free in twist; the
uniform spin is then a zero-stiffness mode (the energy depends on phi only through phi'), and
the gauge phi = 0 at the left end removes it (its reaction is checked to vanish).

Solver: Newton with pseudo-transient continuation, (K + sigma M) dq = -R with sigma -> 0 as the
residual falls (switched evolution relaxation), and a backtracking line search on the total
potential U - f_grav q - f_support q (conservative: the support torques are constant).
Start: the geometric U (two straight branches and a half circle of diameter S_c, total length
l_B), unstretched and untwisted.
"""
from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..model.mesh import balance_rope_mesh
from ..results.sections import section_forces
from ..results.solution import BalanceRopeState, StaticSolution
from .ancf16lc import BalanceRopeElements

__all__ = ["solve_static", "equilibrium", "u_loop_guess", "balance_rope_elements", "StaticSolveError"]


import os
from ..errors import StaticSolveError
from ..log import get_logger
_DEBUG = bool(os.environ.get("EXUHOIST_DEBUG"))


def balance_rope_elements(scenario, mesh=None, axial="green") -> BalanceRopeElements:
    """The reference element chain of a scenario's balance rope."""
    br = scenario.balance_rope
    mesh = balance_rope_mesh(scenario) if mesh is None else mesh
    return BalanceRopeElements(mesh.element_lengths, br.Q_a, br.Q_b, br.Q_c, br.Q_d, br.EI, br.rho,
                               J_m=br.J_m, zeta_B=br.zeta_B, g=scenario.g, axial=axial)


def u_loop_guess(node_s, S_c, H):
    """Coordinates (n_nodes, 8) of the unstretched geometric U through (0,0,0) and (S_c,H,0).

    Left branch straight down, a half circle of radius S_c/2 below, right branch straight up.
    """
    s = np.asarray(node_s, float)
    L = s[-1]
    Rc = 0.5 * S_c
    d = 0.5 * (L - H - np.pi * Rc)          # length of the left branch
    if d <= 0:
        raise StaticSolveError(f"rope of {L:g} m is too short for a U between attachments "
                               f"{H:g} m apart in height and {S_c:g} m apart horizontally")
    q = np.zeros((s.size, 8))
    left = s <= d
    arc = (s > d) & (s < d + np.pi * Rc)
    right = s >= d + np.pi * Rc
    q[left, 1] = -s[left]
    q[left, 5] = -1.0
    a = (s[arc] - d) / Rc                    # angle along the half circle, 0..pi
    q[arc, 0] = Rc - Rc * np.cos(a)
    q[arc, 1] = -d - Rc * np.sin(a)
    q[arc, 4] = np.sin(a)
    q[arc, 5] = -np.cos(a)
    q[right, 0] = S_c
    q[right, 1] = -d + (s[right] - d - np.pi * Rc)
    q[right, 5] = 1.0
    return q


def _newton(el, q, free, f_ext, M0, tol, max_iter, label, sigma0=1.0):
    """Minimise the potential U(q) - f_ext q over the free dofs; returns (q, iterations, residual).

    Levenberg-Marquardt / trust-region Newton: (K + sigma M) dq = -R, with sigma adapted by the
    ratio of the actual to the predicted decrease of the potential (the slack U-loop has soft
    out-of-plane modes next to a stiff axial one, so plain Newton steps overshoot into axial
    strain). The actual decrease is computed as U(q) - U(q + dq) + f_ext dq, accurate to
    round-off of U; once the predicted decrease is below that, steps are taken as plain Newton
    steps. Converged when |R| <= tol |f_ext|.
    """
    scale = max(np.linalg.norm(f_ext), 1.0)
    sigma = float(sigma0)
    idx = np.flatnonzero(free)
    M0f = M0.tocsc()[idx][:, idx]
    f, K = el.elastic_force_and_stiffness(q)
    U = el.strain_energy(q)
    for it in range(1, max_iter + 1):
        R = (f - f_ext)[idx]
        rn = np.linalg.norm(R)
        if not np.isfinite(rn):
            raise StaticSolveError(f"{label}: residual is not finite at iteration {it}")
        if rn <= tol * scale:
            return q, it, rn / scale
        Kf = K.tocsc()[idx][:, idx]
        for _ in range(40):
            A = Kf + sigma * M0f if sigma > 0 else Kf
            try:
                dq = -spla.splu(A).solve(R)
            except RuntimeError:  # singular: regularise more
                sigma = max(4 * sigma, 1e-6)
                continue
            pred = -(R @ dq + 0.5 * dq @ (Kf @ dq))
            trial = q.copy()
            trial[idx] += dq
            try:
                f_t, K_t = el.elastic_force_and_stiffness(trial)
                U_t = el.strain_energy(trial)
            except ValueError:  # frame singular (tangent along Z)
                sigma = max(4 * sigma, 1e-6)
                continue
            act = U - U_t + f_ext[idx] @ dq
            noise = 1e-12 * max(abs(U), 1.0)
            rn_t = np.linalg.norm((f_t - f_ext)[idx])
            if pred <= noise:     # the energy cannot judge the step any more: use the residual
                ok = rn_t < rn
                ratio = 1.0 if ok else 0.0
            else:
                ratio = act / pred
                ok = ratio > 1e-3
            if ratio > 0.75:
                sigma = sigma / 4 if sigma > 1e-10 else 0.0
            elif ratio < 0.25:
                sigma = max(4 * sigma, 1e-6)
            if ok:
                q, f, K, U = trial, f_t, K_t, U_t
                break
        else:
            if rn < 1e-5 * scale:   # round-off floor of the stiff axial terms: converged
                return q, it, rn / scale
            raise StaticSolveError(f"{label}: no acceptable step at iteration {it} (residual "
                                   f"{rn / scale:.2e} of the load)")
        if _DEBUG:
            get_logger("reference").debug(f"{label} it {it}: res {rn / scale:.3e} sigma "
                                          f"{sigma:.2e} ratio {ratio:.3g} |dq| "
                                          f"{np.abs(dq).max():.3e}")
    raise StaticSolveError(f"{label}: no convergence in {max_iter} iterations (residual "
                           f"{rn / scale:.2e} of the load; tolerance {tol:.0e}); try more "
                           f"solver.static_load_steps (smaller continuation steps)")


def node_section_forces(el, q):
    """Axial force and twisting moment at the nodes READ FROM THE STRAIN: the mean of the two
    element end values (tau jumps between C1 elements). The axial force is the tension along
    the tangent, N |r'| for the Green strain (whose work-conjugate force is N r') and N for the
    engineering one. A diagnostic: in the loop the strain of the stiff cable is mostly
    interpolation error; the static state's section forces are those of results/sections.py."""
    N0, M0 = el.section_forces(q, xi=np.array([0.0]))
    N1, M1 = el.section_forces(q, xi=np.array([1.0]))

    def at_nodes(a, b):
        out = np.empty(el.n_nodes)
        out[0], out[-1] = a[0, 0], b[-1, 0]
        out[1:-1] = 0.5 * (b[:-1, 0] + a[1:, 0])
        return out

    N, M = at_nodes(N0, N1), at_nodes(M0, M1)
    if el.axial == "green":
        N = N * np.linalg.norm(np.asarray(q).reshape(-1, 8)[:, 4:7], axis=1)
    return N, M


def equilibrium(el, q0, fixed, f_ext, tol=1e-7, max_iterations=400, mass=None):
    """Static equilibrium f_el(q) = f_ext of an element chain with the ``fixed`` dofs held at
    their values in ``q0`` (a boolean mask or an index array). Returns (q, iterations, residual
    relative to |f_ext|). ``mass`` (sparse) scales the Levenberg-Marquardt regularisation;
    default: the chain's mass matrix plus a small twist term.
    """
    q = np.array(q0, float)
    free = np.ones(el.ndof, bool)
    free[np.asarray(fixed)] = False
    if mass is None:
        mass = el.mass_matrix(q) + sp.diags(np.tile([0, 0, 0, el.rho, 0, 0, 0, 0], el.n_nodes) * 1e-2)
    return _newton(el, q, free, np.asarray(f_ext, float), mass, tol, max_iterations, "equilibrium")


def solve_static(scenario, axial="green", tol=1e-7, max_iterations=None, progress=False):
    """Static equilibrium of the balance rope at t = 0 (see module docstring).

    Returns a StaticSolution with s, r, phi, q and the section forces at the nodes recovered
    from the element equilibrium (results/sections.py); ``info`` holds iterations, wall time, end torques and the RBRSD states.
    Several balance ropes (balance_rope.count > 1, or per-rope overrides): each rope's
    single-rope scenario is solved (identical ones once) and ``balance_ropes`` holds the states
    moved to the attachments' Z offsets (exuhoist/model/rope_set.py solve_set_static).
    """
    from ..model.rope_set import is_rope_set
    from ..run.static_set import solve_set_static
    if is_rope_set(scenario):
        return solve_set_static(scenario, lambda sc: solve_static(
            sc, axial, tol, max_iterations, progress), "numpy")
    t0 = time.perf_counter()
    mesh = balance_rope_mesh(scenario)
    el = balance_rope_elements(scenario, mesh, axial)
    geo, rb = scenario.geometry, scenario.rbrsd
    limit = rb.mu * abs(rb.T_m)
    max_iter = max_iterations or 20 * scenario.solver.static_load_steps
    nn = mesh.n_nodes
    q = u_loop_guess(mesh.node_s, geo.S_c, geo.H)
    q[-1, 0:3] = (geo.S_c, geo.H, 0.0)
    q = q.ravel()
    pl, pr = 3, 8 * (nn - 1) + 3            # twist dofs of the two ends
    free = np.ones(el.ndof, bool)
    free[[0, 1, 2]] = False
    free[8 * (nn - 1) + np.arange(3)] = False
    free[pl] = False                         # gauge of the spin mode while solving
    f_grav = el.gravity_force()
    M0 = el.mass_matrix(q) + sp.diags(np.tile([0, 0, 0, el.rho, 0, 0, 0, 0], nn) * 1e-2)

    # 1. ends free in twist (mu = 0): the spin gauge at the left end must carry no torque
    q, iterations, res = _newton(el, q, free, f_grav, M0, tol, max_iter, "static (twist free)")
    f_el = el.elastic_force(q)
    gauge_torque = f_el[pl]
    if abs(gauge_torque) > 1e-6 * max(1.0, np.abs(f_el[3::8]).max()):
        raise StaticSolveError(f"the twist gauge carries a torque {gauge_torque:.3e} N m: the spin "
                               f"null space is not handled")
    twist_free = q[pr] - q[pl]
    state, torques = ("free", "free"), np.zeros(2)
    if limit > 0:
        # 2. friction: the end torques are equal and opposite (spin invariance), so both ends
        # stick or both slip. Load the released rope with the limiting torque pair, directed
        # back towards the untwisted (stuck) ends; if the relative end twist then has not
        # crossed zero, the stuck torque exceeds the limit and this is the slipping state.
        T_final = -np.sign(twist_free) * limit
        n_steps = max(1, int(np.ceil(limit / 1.0)), scenario.solver.static_load_steps // 4)
        n_steps = min(n_steps, 4 * scenario.solver.static_load_steps)
        f_ext = f_grav.copy()
        crossed = False
        for k in range(1, n_steps + 1):          # continuation in the end torque pair
            T = T_final * k / n_steps
            f_ext[pr] = f_grav[pr] + T
            f_ext[pl] = f_grav[pl] - T
            q_prev = q.copy()
            q, it, res = _newton(el, q, free, f_ext, M0, tol, max_iter, "static (ends slipping)")
            iterations += it
            if np.sign(q[pr] - q[pl]) != np.sign(twist_free):
                crossed = True
                q = q_prev
                break
        if not crossed:
            state, torques = ("slip", "slip"), np.array([-T_final, T_final])
        else:
            # 3. the stuck state lies inside the friction cone: prescribe phi = 0 at both ends
            q[3::8] -= q[pl]
            free_s = free.copy()
            free_s[pr] = False
            rel0 = q[pr]
            for k in range(1, 6):                # continuation in the right-end twist
                q[pr] = rel0 * (1 - k / 5)
                q, it, res = _newton(el, q, free_s, f_grav, M0, tol, max_iter, "static (ends stuck)")
                iterations += it
            support = el.elastic_force(q) - f_grav
            torques = np.array([support[pl], support[pr]])
            state = ("stick", "stick")
    if state[0] != "stick":
        # spin gauge: zero mean twist over the rope (conservation of the axial angular momentum
        # of a rope loaded from rest with equal and opposite end torques)
        qn = q.reshape(nn, 8)
        qn[:, 3] -= np.trapezoid(qn[:, 3], mesh.node_s) / mesh.length

    s_node = mesh.node_s
    qn = q.reshape(nn, 8)
    # section forces from the element equilibrium, not from the strain at the nodes
    sf = section_forces(qn, mesh.element_lengths, el, el.g, measures="paper", axial=axial,
                        n_gauss=el.n_gauss)
    br = BalanceRopeState(s=s_node.copy(), r=qn[:, 0:3].copy(), phi=qn[:, 3].copy(), q=q.copy(),
                          **sf.fields())
    info = {"iterations": iterations, "wall_time": time.perf_counter() - t0,
            "residual": float(res), "end_torque_left": float(torques[0]),
            "end_torque_right": float(torques[1]), "relative_end_twist_free": float(twist_free),
            "rbrsd_left": state[0], "rbrsd_right": state[1], "axial_strain": axial}
    return StaticSolution(scenario, br, "numpy", info)
