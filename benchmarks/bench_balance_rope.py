"""Wall seconds per simulated second: plain Exudyn ANCF cable vs the full balance rope
(cable + torsion node + vectorised torsion/coupling/rotary-inertia object, plugin/balance_rope.py).

    python benchmarks/bench_balance_rope.py [--t-end 2] [--h 0.01] [--force 5] [--profile]
        [--case pinned|trip] [--mass-update iteration|step|constant]

Both models: the paper's Table 2 mesh (421 elements), hanging in their own static U-loop
(plain: plain_cable.solve_static_u_loop; full: plugin.static.solve_static, mu = 0.1, ends slipping
statically), end positions pinned (--case trip: the ends follow the trip start, a = 0.75 m/s^2,
Jacobian every step); the full rope's end twists are held at their static values
(stuck ends, CoordinateConstraints). Kelvin-Voigt damping zeta_B = 0.005 s in both. A lateral
force F sin(2 pi 0.4 t) in Z at the lowest node keeps Newton busy (F = 0: pure equilibrium).
Generalized-alpha rho_inf = 0.8, h = 0.01, modified Newton (cable.dynamic_settings).
--profile: cProfile of the full-rope run, user-function lines.
"""
from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import numpy as np
import exudyn as exu
import exudyn.itemInterface as eii

from exuhoist.model.mesh import balance_rope_mesh
from exuhoist.model.section import RopeSection
from exuhoist.plugin.balance_rope import add_balance_rope
from exuhoist.plugin.cable import add_cable, attach_cable_end, dynamic_settings, pin_end
from exuhoist.plugin.static import solve_static
from exuhoist.model.scenario import Scenario
from plain_cable import solve_static_u_loop


def lateral_force(mbs, node, F):
    m = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=node))
    mbs.AddLoad(eii.LoadForceVector(markerNumber=m, loadVector=[0, 0, 0],
                                    loadVectorUserFunction=lambda mbs, t, load:
                                    [0.0, 0.0, F * np.sin(2 * np.pi * 0.4 * t)]))


def fix_ends(mbs, items, P0, P1, case, a_max=0.75):
    """'pinned': SphericalJoints at the static end positions; 'trip': the ends follow the trip
    start (left up, right down, s = a t^2 / 2) through CoordinateConstraints."""
    if case == "pinned":
        pin_end(mbs, items.end_markers[0], P0)
        pin_end(mbs, items.end_markers[1], P1)
    else:
        attach_cable_end(mbs, items, 0, lambda t: [0.0, 0.5 * a_max * t * t, 0.0],
                         lambda t: [0.0, a_max * t, 0.0])
        attach_cable_end(mbs, items, -1, lambda t: [0.0, -0.5 * a_max * t * t, 0.0],
                         lambda t: [0.0, -a_max * t, 0.0])


def build_plain(sc, F, case="pinned"):
    br = sc.balance_rope
    le = balance_rope_mesh(sc).element_lengths
    st = solve_static_u_loop(le, right=(sc.geometry.S_c, sc.geometry.H, 0.0),
                             mass_per_length=br.rho, axial_stiffness=br.Q_a,
                             bending_stiffness=br.EI, g=sc.g)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_cable(mbs, le, st.positions, st.slopes, br.rho, br.Q_a, br.EI,
                      axial_damping=br.zeta_B * br.Q_a, bending_damping=br.zeta_B * br.EI,
                      gravity=(0.0, -sc.g, 0.0), show=False)
    fix_ends(mbs, items, st.positions[0], st.positions[-1], case)
    lateral_force(mbs, items.nodes[int(np.argmin(st.positions[:, 1]))], F)
    mbs.Assemble()
    return SC, mbs, None


def build_full(sc, F, jacobian_format="csr", mass_update="iteration", case="pinned"):
    mesh = balance_rope_mesh(sc)
    sol, ssys = solve_static(sc, return_system=True)
    X = ssys.coordinates()                       # phi_0 = 0 gauge (equilibrium state)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_balance_rope(mbs, mesh.element_lengths, RopeSection.from_scenario(sc), X,
                             g=sc.g, jacobian_format=jacobian_format, mass_update=mass_update,
                             show=False)
    fix_ends(mbs, items.cable, X[0, 0:3], X[-1, 0:3], case)
    gn = mbs.AddNode(eii.NodePointGround(visualization=eii.VNodePointGround(show=False)))
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    for i in (0, -1):                            # end twists stuck at their static values
        mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, items.phi_marker(mbs, i)],
                                               offset=float(X[i, 3]),
                                               visualization=eii.VCoordinateConstraint(show=False)))
    lateral_force(mbs, items.cable.nodes[int(np.argmin(X[:, 1]))], F)
    mbs.Assemble()
    return SC, mbs, items


def run(mbs, h, t_end, jac_each_step):
    ss = dynamic_settings(h, t_end, spectral_radius=0.8, jacobian_each_step=jac_each_step)
    solver = exu.MainSolverImplicitSecondOrder()
    t0 = time.perf_counter()
    solver.SolveSystem(mbs, ss)
    wall = time.perf_counter() - t0
    it = solver.it
    return wall, int(it.newtonStepsCount), int(it.newtonJacobiCount)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--h", type=float, default=0.01)
    ap.add_argument("--force", type=float, default=5.0)
    ap.add_argument("--case", default="pinned", choices=("pinned", "trip"))
    ap.add_argument("--jac-each-step", action="store_true",
                    help="Jacobian update every step (default: only for --case trip)")
    ap.add_argument("--format", default="csr", choices=("csr", "container"))
    ap.add_argument("--mass-update", default="iteration", choices=("iteration", "step", "constant"))
    ap.add_argument("--profile", action="store_true")
    a = ap.parse_args()
    sc = Scenario.paper()
    steps = int(round(a.t_end / a.h))
    jac_each = a.jac_each_step or a.case == "trip"
    print(f"case {a.case}, h = {a.h}, t_end = {a.t_end}, F = {a.force} N, mass_update = "
          f"{a.mass_update}, Jacobian each step: {jac_each}")
    SCp, mbs_p, _ = build_plain(sc, a.force, a.case)
    wp, nit_p, njac_p = run(mbs_p, a.h, a.t_end, jac_each)
    print(f"plain cable : {wp / a.t_end:7.3f} wall s / simulated s  ({nit_p / steps:.2f} Newton it/step, "
          f"{njac_p} Jacobians)")
    SCf, mbs_f, items = build_full(sc, a.force, a.format, a.mass_update, a.case)
    items.coupling.stats.update(force=0, jacobian=0, mass=0)
    if a.profile:
        pr = cProfile.Profile()
        pr.enable()
    wf, nit_f, njac_f = run(mbs_f, a.h, a.t_end, jac_each)
    if a.profile:
        pr.disable()
    print(f"full rope   : {wf / a.t_end:7.3f} wall s / simulated s  ({nit_f / steps:.2f} Newton it/step, "
          f"{njac_f} Jacobians; UF calls {items.coupling.stats})")
    print(f"ratio full / plain = {wf / wp:.2f}")
    X = items.coordinates(mbs_f)
    print(f"full rope end state: max |Z| {np.abs(X[:, 2]).max():.3e} m, phi range "
          f"{X[:, 3].min():.3f}..{X[:, 3].max():.3f} rad")
    if a.profile:
        st = pstats.Stats(pr)
        st.sort_stats("tottime").print_stats(15)
        st.sort_stats("cumulative").print_stats("balance_rope", 12)


if __name__ == "__main__":
    main()
