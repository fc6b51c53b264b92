"""Static equilibrium of the balance rope with Exudyn's static solver (paper Fig. 2).

Same problem, loading history and gauge as the NumPy reference (exuhoist/reference/static.py):
end positions pinned at (0, 0, 0) and (S_c, H, 0) (g5-g10, slopes free), rope hung untwisted;
  * mu = 0: both ends free in twist; the spin null mode (energy depends on phi only through
    phi', MODEL.md s.4) is removed by a CoordinateConstraint phi_0 = 0 during the solve (its
    reaction is checked to vanish) and the result is shifted to zero mean twist over the rope;
  * mu > 0: by spin invariance the two end torques are equal and opposite, so both ends stick
    or both slip. The free (mu = 0) state is loaded with the limiting torque pair
    T_right = -sign(delta phi_free) mu |T_m|, T_left = -T_right (LoadCoordinate on the end phi
    coordinates, continuation in the torque); if the relative end twist phi_R - phi_L does not
    cross zero, the stuck torque would exceed the limit: both ends slip (torques +-mu|T_m|,
    zero mean twist gauge). Otherwise the ends stick: phi_R is driven back to phi_L = 0 by a
    CoordinateConstraint (continuation in its offset) and the end torques are the support
    reactions.
End torques in ``info`` are the support torques applied TO the rope (about its tangent
coordinate phi), as in the reference. Section forces at the nodes (tension, bending and
twisting moments, curvature, shear): recovered from the element equilibrium, as in the
reference (results/sections.py).

Exudyn recipe (docs/design.md "The static start"; the plain cable's in benchmarks/plain_cable.py):
reference = stress-free U (two vertical branches + half circle of diameter S_c),
strainIsRelativeToReference = 1, gravity in load steps (adaptive), then
strainIsRelativeToReference = 0 and a full-load solve; every further solve starts from the
previous state (copied to the initial configuration).
Strain measure: engineering eps = |r'| - 1 throughout (plugin/balance_rope.py docstring).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import exudyn as exu
import exudyn.itemInterface as eii

from ..model.mesh import balance_rope_mesh
from ..model.section import RopeSection
from ..results.sections import section_forces
from ..results.solution import BalanceRopeState, StaticSolution
from .balance_rope import BalanceRopeItems, add_balance_rope
from .cable import pin_end, u_loop_curve
from ..errors import StaticSolveError

__all__ = ["solve_static", "static_system", "StaticSystem", "StaticSolveError", "u_loop_coordinates"]


def u_loop_coordinates(node_s, S_c, H):
    """(n, 8) exuhoist coordinates of the stress-free geometric U through (0,0,0), (S_c,H,0)."""
    curve, _, _ = u_loop_curve(float(node_s[-1]), (0.0, 0.0, 0.0), (S_c, H, 0.0))
    P, S = curve(np.asarray(node_s, float))
    X = np.zeros((len(node_s), 8))
    X[:, 0:3], X[:, 4:7] = P, S
    return X


@dataclass
class StaticSystem:
    """An assembled Exudyn system holding the balance rope (pinned ends, RBRSD stand-ins)."""
    SC: object
    mbs: object
    items: BalanceRopeItems
    gauge: int          # CoordinateConstraint phi_0 = offset (the spin gauge)
    stick: int          # CoordinateConstraint phi_R = offset (inactive unless stuck)
    torque_loads: tuple  # LoadCoordinate on phi_0, phi_R
    ss: object
    iterations: int = 0

    def solve(self, label, load_steps=1, use_load_factor=False, remedy=None):
        """One static solve of the current stage; ``remedy``: what to try when it fails."""
        st = self.ss.staticSolver
        st.numberOfLoadSteps = int(load_steps)
        st.useLoadFactor = bool(use_load_factor)
        solver = exu.MainSolverStatic()
        ok = solver.SolveSystem(self.mbs, self.ss)
        self.iterations += int(solver.it.newtonStepsCount)
        if not ok:
            raise StaticSolveError(f"Exudyn static solver failed in stage '{label}'"
                                   + (f"; {remedy}" if remedy else ""))
        sd = self.mbs.systemData
        sd.SetODE2Coordinates(sd.GetODE2Coordinates(), exu.ConfigurationType.Initial)
        return ok

    def coordinates(self):
        return self.items.coordinates(self.mbs)

    def state(self):
        return np.array(self.mbs.systemData.GetODE2Coordinates())

    def restore(self, q):
        sd = self.mbs.systemData
        sd.SetODE2Coordinates(q, exu.ConfigurationType.Initial)
        sd.SetODE2Coordinates(q, exu.ConfigurationType.Current)

    def continuation(self, apply, lam1, n_steps, label, stop=None, max_cuts=8):
        """Solve along lam = 0 -> lam1 in n_steps equal steps (``apply(lam)`` sets the loads /
        offsets); a failed step is retried from the last converged state with half the
        increment (up to ``max_cuts`` times in a row). ``stop()`` (optional) is checked after each
        converged step: if true, returns (lam, state before that step, True).
        Returns (lam, previous state, stopped)."""
        lam, dl, cuts = 0.0, lam1 / n_steps, 0
        q_prev = self.state()
        while abs(lam1 - lam) > 1e-12 * abs(lam1):
            target = lam + dl if abs(lam + dl) < abs(lam1) else lam1
            q_prev = self.state()
            apply(target)
            try:
                self.solve(f"{label} {target:.6g} (of {lam1:.6g})",
                           remedy="try more steps (torque_steps=, or the scenario's "
                                  "solver.static_load_steps)")
            except StaticSolveError:
                cuts += 1
                if cuts > max_cuts:
                    raise
                self.restore(q_prev)
                apply(lam)
                dl *= 0.5
                continue
            lam, cuts = target, 0
            if stop is not None and stop():
                return lam, q_prev, True
        return lam, q_prev, False

    def set_end_torques(self, T_left, T_right):
        self.mbs.SetLoadParameter(self.torque_loads[0], "load", float(T_left))
        self.mbs.SetLoadParameter(self.torque_loads[1], "load", float(T_right))

    def internal_force(self):
        """LHS force of the torsion object at the current state (object-local; the compiled
        TorsionCoupling.lhs)."""
        q = self.items.object_coordinates(self.mbs)
        return self.items.coupling.lhs(q, np.zeros_like(q))


def static_system(scenario, mesh=None, newton_rtol=1e-6, newton_atol=1e-4, max_iterations=50,
                  verbose=0):
    """Build (not solve) the static model: U reference, strainIsRelativeToReference = 1."""
    mesh = balance_rope_mesh(scenario) if mesh is None else mesh
    geo = scenario.geometry
    X = u_loop_coordinates(mesh.node_s, geo.S_c, geo.H)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_balance_rope(mbs, mesh.element_lengths, RopeSection.from_scenario(scenario), X,
                             g=scenario.g, strain_relative_to_reference=1.0, show=False)
    pin_end(mbs, items.cable.end_markers[0], X[0, 0:3])
    pin_end(mbs, items.cable.end_markers[1], X[-1, 0:3])
    gn = mbs.AddNode(eii.NodePointGround(visualization=eii.VNodePointGround(show=False)))
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    mL, mR = items.phi_marker(mbs, 0), items.phi_marker(mbs, -1)
    gauge = int(mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, mL], offset=0.0,
                              visualization=eii.VCoordinateConstraint(show=False))))
    stick = int(mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, mR], offset=0.0,
                              activeConnector=False,
                              visualization=eii.VCoordinateConstraint(show=False))))
    loads = (int(mbs.AddLoad(eii.LoadCoordinate(markerNumber=mL, load=0.0))),
             int(mbs.AddLoad(eii.LoadCoordinate(markerNumber=mR, load=0.0))))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.show.statistics = False
    ss.show.computationTime = False
    st = ss.staticSolver
    st.verboseMode = verbose
    st.newton.relativeTolerance = newton_rtol
    st.newton.absoluteTolerance = newton_atol
    st.newton.maxIterations = max_iterations
    st.adaptiveStep = True
    st.loadStepGeometric = False
    return StaticSystem(SC, mbs, items, gauge, stick, loads, ss)


def _section_fields(scenario, mesh, X):
    """The state's section forces recovered from the element equilibrium with Exudyn's
    measures (results/sections.py), as BalanceRopeState fields."""
    return section_forces(X, mesh.element_lengths, scenario.balance_rope, scenario.g,
                          measures="exudyn").fields()


def _bend_remedy(scenario, mesh) -> str:
    """What to try when a stage after the stress-free U fails on a mesh coarse at the loop: the
    element length the bend needs. The U's half circle has the diameter S_c; elements of up to
    S_c/3 at the loop converge (measured with 5 m elements elsewhere: at S_c = 2.5 m the release
    of the reference strain converges with 0.9 m at the loop, not with 1.0 m; at S_c = 5 m with
    2.5 m)."""
    s_loop = 0.5 * (scenario.balance_rope.length - scenario.geometry.H)
    k = int(np.clip(np.searchsorted(mesh.node_s, s_loop) - 1, 0, mesh.n_elements - 1))
    le, need = float(mesh.element_lengths[k]), scenario.geometry.S_c / 3.0
    if le > need:
        return (f"the elements at the loop are {le:g} m long, but the bend there (a half circle "
                f"of diameter geometry.S_c = {scenario.geometry.S_c:g} m) needs elements of at "
                f"most about S_c/3 = {need:.3g} m: refine mesh.element_lengths in part V "
                f"(mesh.element_lengths[4]) and the parts next to it")
    return ""


def _stiffness_remedy(scenario) -> str:
    """What to say when the gravity stage fails with a very limp rope: below about 1 N m^2 the
    loop is nearly a string, whose static solve the bending stiffness no longer regularises
    (measured on the paper's hoist: 1 N m^2 converges, 0.1 N m^2 not)."""
    EI = scenario.balance_rope.EI
    if EI >= 1.0:
        return ""
    return (f"balance_rope.EI = {EI:g} N m^2 makes the loop nearly a string, which the static "
            f"solve does not resolve below about 1 N m^2 (real balance ropes: 10-10000 N m^2)")


def _gravity_steps(scenario, mesh, load_steps):
    """(load steps of the gravity stage, what to try when it fails): None gives half the
    scenario's solver.static_load_steps, and the remedy names that key (an explicit count: the
    argument); with the hints of a limp rope and of a loop too coarse for its bend."""
    if load_steps is None:
        n_load = scenario.solver.static_load_steps
        load_steps = max(1, n_load // 2)
        more = f"try more solver.static_load_steps (now {n_load}: {load_steps} for gravity)"
    else:
        more = f"try more load steps (solve_static(load_steps=...), now {load_steps})"
    hints = (_stiffness_remedy(scenario), _bend_remedy(scenario, mesh), more)
    return load_steps, "; ".join(x for x in hints if x)


def solve_static(scenario, load_steps=None, coupling_steps=(0.25, 0.5, 0.75, 1.0), torque_steps=None,
                 newton_rtol=1e-6, newton_atol=1e-4, verbose=0, return_system=False,
                 progress=False):
    """Static equilibrium of the balance rope at t = 0 with Exudyn (module docstring).

    Several balance ropes (balance_rope.count = N > 1, or per-rope overrides): each rope's own
    single-rope scenario is solved (identical ones once) and ``balance_ropes`` holds the states
    shifted to the attachments' Z offsets (exuhoist/model/rope_set.py solve_set_static: gravity along
    -Y, so a Z shift maps an equilibrium onto each rope); ``balance_rope`` is the first.

    Parameters
    ----------
    scenario : Scenario
        The hoist; its balance rope, geometry, RBRSD and solver settings are used.
    load_steps : int, default None
        Static load steps of the gravity stage (adaptive); None: half the scenario's
        solver.static_load_steps (10 of the default 20).
    coupling_steps : sequence of float, default (0.25, 0.5, 0.75, 1.0)
        Homotopy factors of Q_bc after the release of the reference strain.
    torque_steps : int, default None
        Continuation steps of the end-torque pair; None: as the reference,
        max(ceil(mu |T_m| / 1 N m), static_load_steps // 4), capped at 4 static_load_steps
        (scenario.solver.static_load_steps). Failed steps are retried with half the increment.
    newton_rtol : float, default 1e-6
        Relative Newton tolerance of Exudyn's static solver.
    newton_atol : float, default 1e-4
        Absolute Newton tolerance.
    verbose : int, default 0
        Exudyn's staticSolver.verboseMode.
    return_system : bool, default False
        Also return the StaticSystem (its state: the equilibrium, phi_0 = 0 gauge, i.e.
        before the mean shift); single balance rope only.
    progress : bool, default False
        Accepted for API symmetry with the reference (Exudyn prints with verbose > 0).

    Returns
    -------
    StaticSolution or (StaticSolution, StaticSystem)
        The StaticSolution (backend "exudyn") with s, r, phi, q (8n, exuhoist order) and the
        recovered section forces at the nodes; ``info`` as the reference's (end torques,
        RBRSD states, relative_end_twist_free, iterations, wall_time). With return_system, the
        pair.

    Raises
    ------
    StaticSolveError
        When Exudyn's static solver fails in a stage, or the twist gauge carries a torque.
    ValueError
        return_system with several balance ropes (one static system per rope).
    """
    from ..model.rope_set import is_rope_set
    from ..run.static_set import solve_set_static
    if is_rope_set(scenario):
        if return_system:
            raise ValueError("return_system: a set of balance ropes has one static system per "
                             "rope; solve rope_set.rope_scenario(scenario, k) for it")
        return solve_set_static(scenario, lambda sc: solve_static(
            sc, load_steps, coupling_steps, torque_steps, newton_rtol, newton_atol, verbose),
            "exudyn")
    t0 = time.perf_counter()
    mesh = balance_rope_mesh(scenario)
    sys_ = static_system(scenario, mesh, newton_rtol, newton_atol, verbose=verbose)
    sys_.items.coupling.nan_on_singular = True
    X, gauge_torque = _solve_free(sys_, scenario, mesh, load_steps, coupling_steps)
    twist_free = X[-1, 3] - X[0, 3]
    state, torques = _solve_end_torques(sys_, scenario, twist_free, torque_steps)
    X = sys_.coordinates()
    if state[0] != "stick":
        X[:, 3] -= np.trapezoid(X[:, 3], mesh.node_s) / mesh.length
    sys_.items.coupling.nan_on_singular = False
    br = BalanceRopeState(s=mesh.node_s.copy(), r=X[:, 0:3].copy(), phi=X[:, 3].copy(),
                          q=X.ravel().copy(), **_section_fields(scenario, mesh, X))
    stats = sys_.items.coupling.stats
    info = {"iterations": sys_.iterations, "wall_time": time.perf_counter() - t0,
            "end_torque_left": float(torques[0]), "end_torque_right": float(torques[1]),
            "relative_end_twist_free": float(twist_free), "rbrsd_left": state[0],
            "rbrsd_right": state[1], "axial_strain": "engineering",
            "gauge_torque_free": float(gauge_torque),
            "force_calls": stats["force"], "jacobian_calls": stats["jacobian"]}
    sol = StaticSolution(scenario, br, "exudyn", info)
    return (sol, sys_) if return_system else sol


def _end_phi_rows(sys_):
    """Object-local indices of phi at the first and the last node."""
    perm, nn = sys_.items.coupling.perm, sys_.items.n_nodes
    return perm[3], perm[8 * (nn - 1) + 3]


def _solve_free(sys_, scenario, mesh, load_steps, coupling_steps):
    """Stages 1-3 of the free rope (module docstring): gravity on the stress-free U with the
    coupling off, the reference strain released, the coupling Q_bc switched on by
    continuation (homotopy factor 0 -> 1). Returns the coordinates X (n, 8) and the torque
    on the twist gauge (StaticSolveError when it does not vanish)."""
    mbs, items, tc = sys_.mbs, sys_.items, sys_.items.coupling
    tc.coupling_factor = 0.0
    load_steps, remedy = _gravity_steps(scenario, mesh, load_steps)
    bend = _bend_remedy(scenario, mesh)
    sys_.solve("gravity on the stress-free U", load_steps, use_load_factor=True, remedy=remedy)
    for o in items.cable.objects:
        mbs.SetObjectParameter(o, "strainIsRelativeToReference", 0.0)
    sys_.solve("release of the reference strain", remedy=bend or None)
    for c in coupling_steps:
        tc.coupling_factor = float(c)
        sys_.solve(f"coupling continuation {c:g}",
                   remedy=bend or "try finer coupling steps (solve_static(coupling_steps=...))")
    X = sys_.coordinates()
    f = sys_.internal_force()
    gauge_torque = f[_end_phi_rows(sys_)[0]]
    if abs(gauge_torque) > 1e-6 * max(1.0, np.abs(f[6 * items.n_nodes::2]).max()):
        raise StaticSolveError(f"the twist gauge carries a torque {gauge_torque:.3e} N m")
    return X, gauge_torque


def _solve_end_torques(sys_, scenario, twist_free, torque_steps):
    """The RBRSD stage (module docstring): with mu |T_m| > 0 the limiting end-torque pair by
    continuation; both ends slip unless the relative end twist crosses zero, then both
    stick and the stuck twist is released back to phi_R = phi_L. Returns the states
    ("free" | "slip" | "stick", 2) and the support torques (2,) [N m] on the rope ends."""
    mbs = sys_.mbs
    rb = scenario.rbrsd
    limit = rb.mu * abs(rb.T_m)
    if not limit > 0:
        return ("free", "free"), np.zeros(2)
    T_final = -np.sign(twist_free) * limit
    n_steps = torque_steps or min(max(1, int(np.ceil(limit / 1.0)),
                                      scenario.solver.static_load_steps // 4),
                                  4 * scenario.solver.static_load_steps)
    sign_free = np.sign(twist_free)

    def crossed_zero():
        Y = sys_.coordinates()
        return np.sign(Y[-1, 3] - Y[0, 3]) != sign_free

    _, q_prev, crossed = sys_.continuation(lambda T: sys_.set_end_torques(-T, T), T_final,
                                           n_steps, "ends slipping, end torque", crossed_zero)
    if not crossed:
        return ("slip", "slip"), np.array([-T_final, T_final])
    sys_.set_end_torques(0.0, 0.0)
    sys_.restore(q_prev)
    X = sys_.coordinates()
    rel0 = X[-1, 3] - X[0, 3]
    mbs.SetObjectParameter(sys_.stick, "offset", float(rel0))
    mbs.SetObjectParameter(sys_.stick, "activeConnector", True)
    sys_.continuation(lambda lam: mbs.SetObjectParameter(sys_.stick, "offset",
                                                         float(rel0 * (1 - lam))),
                      1.0, 5, "ends stuck, twist released")
    f = sys_.internal_force()
    iL, iR = _end_phi_rows(sys_)
    return ("stick", "stick"), np.array([f[iL], f[iR]])
