"""The paper's Fig. 4 tensioned-rope check (MODEL.md s.8) with the Exudyn plugin.

A 50 m rope of the balance-rope type (plugin add_balance_rope: ANCF cable + torsion coordinates
+ Costello coupling, Table 1 stiffnesses Q_a, Q_b, Q_c, Q_d, EI, rho; J_m, zeta_B from the
scenario) hangs vertically (along -Y) with a 10,000 kg point mass at its lower end. The top
node is pinned (slope free), held in twist (phi_0 = 0) and excited longitudinally,
w_top = e(t) = A0 sin(2 pi f t) positive DOWN (r_Y,top = -e), f = 1.8 Hz, A0 = 0.01 m; the
lower end is free in twist (a point mass has no rotary inertia; --bottom-twist fixed holds it).
Start: static equilibrium under gravity (Exudyn SolveStatic), at rest. The first longitudinal
frequency (2.34 Hz, see examples/single_rope.py) is close to 1.8 Hz: a beat-like resonance
(beat period ~ 1 / (2.34 - 1.8) ~ 1.9 s) and, through the coupling Q_bc eps tau, the torsion it
drives. Prints the end (mass) displacement w_end = -(Y - Y_static) (positive down) and the
torsion angle at the lower end (or, with a fixed bottom, at mid-length).

    python examples/fig4_tensioned_rope.py [--t-end 10] [--elements 20] [--h 0.005] [--plot f.png]
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import exudyn as exu
import exudyn.itemInterface as eii

from exuhoist.plugin.balance_rope import add_balance_rope
from exuhoist.plugin.cable import dynamic_settings
from exuhoist.plugin.hoisting_rope import prescribe_coordinate
from exuhoist.scenario import Scenario


def build(L=50.0, n_el=20, M=1.0e4, A0=0.01, f=1.8, bottom_twist="free", scenario=None):
    """(SC, mbs, items, sensors) of the Fig. 4 rope, state = reference (straight, unstrained)."""
    sc = Scenario.paper() if scenario is None else scenario
    br, g = sc.balance_rope, sc.g
    le = np.full(n_el, L / n_el)
    s = np.concatenate([[0.0], np.cumsum(le)])
    X = np.zeros((s.size, 8))
    X[:, 1] = -s
    X[:, 5] = -1.0
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_balance_rope(mbs, le, br.Q_a, br.Q_b, br.Q_c, br.Q_d, br.EI, br.rho, br.J_m,
                             br.zeta_B, g, X)
    top = items.cable.nodes[0]
    gn = mbs.AddNode(eii.NodePointGround(visualization=eii.VNodePointGround(show=False)))
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    w = 2 * np.pi * f
    for i in (0, 2):                                    # top X, Z pinned
        mi = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=top, coordinate=i))
        mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, mi],
                                               visualization=eii.VCoordinateConstraint(show=False)))
    my = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=top, coordinate=1))
    excitation = {"on": False}                          # off for the static solve
    prescribe_coordinate(mbs, my, lambda t: -A0 * np.sin(w * t) if excitation["on"] else 0.0,
                         lambda t: -A0 * w * np.cos(w * t) if excitation["on"] else 0.0)
    mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, items.phi_marker(mbs, 0)],
                                           visualization=eii.VCoordinateConstraint(show=False)))
    if bottom_twist == "fixed":
        mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, items.phi_marker(mbs, -1)],
                                               visualization=eii.VCoordinateConstraint(show=False)))
    # end mass: a mass point pinned to the last cable node
    nm = mbs.AddNode(eii.NodePoint(referenceCoordinates=list(X[-1, 0:3])))
    om = mbs.AddObject(eii.ObjectMassPoint(nodeNumber=nm, mass=M))
    mm = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=nm))
    mbs.AddObject(eii.SphericalJoint(markerNumbers=[items.position_marker(mbs, -1), mm],
                                     visualization=eii.VSphericalJoint(show=False)))
    mbody = mbs.AddMarker(eii.MarkerBodyMass(bodyNumber=om))
    mbs.AddLoad(eii.LoadMassProportional(markerNumber=mbody, loadVector=[0.0, -g, 0.0]))
    sens = {"mass": mbs.AddSensor(eii.SensorNode(nodeNumber=nm, storeInternal=True,
                                                 outputVariableType=exu.OutputVariableType.Displacement)),
            "twist": mbs.AddSensor(eii.SensorNode(nodeNumber=items.torsion_node, storeInternal=True,
                                                  outputVariableType=exu.OutputVariableType.Coordinates))}
    mbs.Assemble()
    return SC, mbs, items, sens, excitation


def run(t_end=10.0, n_el=20, h=0.005, A0=0.01, f=1.8, bottom_twist="free", verbose=True):
    """Static solve, then the excited run; returns dict(t, w_end, phi, static_stretch, ...)."""
    SC, mbs, items, sens, excitation = build(n_el=n_el, A0=A0, f=f, bottom_twist=bottom_twist)
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    st = ss.staticSolver
    st.newton.relativeTolerance, st.newton.absoluteTolerance = 1e-8, 1e-6
    st.numberOfLoadSteps, st.verboseMode = 4, 0
    if not mbs.SolveStatic(ss):
        raise RuntimeError("static solve of the tensioned rope failed")
    sd = mbs.systemData
    q_static = np.array(sd.GetODE2Coordinates())
    sd.SetODE2Coordinates(q_static, exu.ConfigurationType.Initial)
    X0 = items.coordinates(mbs)
    y_static = X0[-1, 1]
    phi_static = X0[:, 3].copy()
    excitation["on"] = True
    ssd = dynamic_settings(h, t_end, spectral_radius=0.8, relative_tolerance=1e-8,
                           absolute_tolerance=1e-6, sensor_period=h)
    ssd.timeIntegration.newton.maxIterations = 25
    wall = time.perf_counter()
    mbs.SolveDynamic(ssd)
    wall = time.perf_counter() - wall
    dm = mbs.GetSensorStoredData(sens["mass"])
    dt = mbs.GetSensorStoredData(sens["twist"])
    nn = items.n_nodes
    j = nn - 1 if bottom_twist == "free" else nn // 2
    t = dm[:, 0]
    u_static = dm[0, 2]                                # static Y displacement of the mass point
    w_end = -(dm[:, 2] - u_static)
    phi = dt[:, 1 + 2 * j]
    out = dict(t=t, w_end=w_end, phi=phi, phi_node=j, y_static=y_static,
               static_twist=phi_static[j], wall=wall)
    if verbose:
        print(f"tensioned rope: 50 m, {n_el} elements, M = 10000 kg, f = {f} Hz, A0 = {A0} m, "
              f"bottom twist {bottom_twist}; t_end = {t_end:g} s, h = {h:g} s, wall {wall:.1f} s")
        print(f"static: end at Y = {y_static:.5f} m (stretch {-y_static - 50.0:.5f} m), "
              f"twist at node {j}: {phi_static[j]:+.5f} rad")
        print(f"{'t [s]':>8} {'w_end [m]':>12} {'phi [rad]':>12}")
        step = max(1, int(round(0.25 / h)))
        for k in range(0, t.size, step):
            print(f"{t[k]:8.3f} {w_end[k]:12.5f} {phi[k]:12.5f}")
        print(f"max |w_end| = {np.abs(w_end).max():.5f} m, phi range "
              f"{phi.min():+.5f} .. {phi.max():+.5f} rad")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=10.0, help="end time [s]")
    ap.add_argument("--elements", type=int, default=20, help="ANCF16LC elements")
    ap.add_argument("--h", type=float, default=0.005, help="time step [s]")
    ap.add_argument("--A0", type=float, default=0.01, help="excitation amplitude [m]")
    ap.add_argument("--frequency", type=float, default=1.8, help="excitation frequency [Hz]")
    ap.add_argument("--bottom-twist", choices=("free", "fixed"), default="free")
    ap.add_argument("--plot", default=None, help="save w_end(t), phi(t) to this image")
    a = ap.parse_args(argv)
    out = run(a.t_end, a.elements, a.h, a.A0, a.frequency, a.bottom_twist)
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
        ax[0].plot(out["t"], out["w_end"])
        ax[0].set_ylabel("end displacement [m]")
        ax[1].plot(out["t"], out["phi"])
        ax[1].set_ylabel("torsion angle [rad]")
        ax[1].set_xlabel("t [s]")
        fig.tight_layout()
        fig.savefig(a.plot, dpi=120)
    return out


if __name__ == "__main__":
    main()
