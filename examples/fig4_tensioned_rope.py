"""The paper's Fig. 4 tensioned-rope check (MODEL.md s.8) with the Exudyn plugin.

A 50 m rope of the balance-rope type (plugin add_balance_rope: ANCF cable + torsion coordinates
+ Costello coupling; Q_a, Q_b, Q_c, Q_d, EI, rho, J_m and zeta_B from the scenario, default the
paper's, Table 1) hangs vertically (along -Y) with a 10,000 kg point mass at its lower end. The
top node is pinned (slope free), held in twist (phi_0 = 0) and excited longitudinally,
w_top = e(t) = A0 sin(2 pi f t) positive DOWN (r_Y,top = -e), f = 1.8 Hz, A0 = 0.01 m; the
lower end is free in twist (a swivel: a point mass has no rotary inertia; --bottom-twist fixed
holds it).

Start: the static equilibrium under gravity (Exudyn SolveStatic) with velocities that match
the excitation, e_dot(0) = A0 omega, so that the start satisfies the constraints at velocity
level too:
  * start="sheave" (default): the whole rope and the mass move with the sheave, r_Y,dot =
    -A0 omega everywhere (at rest relative to the top; the start of the closed form's and
    FEMLC's "sheave" case, validation/references/coupled_rod_modal.py). It leaves the fewest
    free vibrations: the modal velocities start at zero;
  * start="rest": the rope and the mass at rest, only the top node moves with -A0 omega (a
    velocity kink at the top element that excites every mode of the mesh).
A start with the top node at rest would violate the velocity-level constraint by A0 omega;
generalized-alpha corrects that with an impulse in the first step, which rho_inf < 1 damps but
rho_inf = 1 keeps ringing (plugin/initial_conditions.py warns then).

The first longitudinal mode with the swivel end is at 2.105 Hz (twist released at the bottom:
the stretch untwists the rope, which softens it); 1.8 Hz excites it near resonance, a beat with
period 1/(2.105 - 1.8) = 3.28 s, and through the coupling Q_bc eps tau the torsion it drives.
With the bottom twist fixed the first mode is at 2.345 Hz (beat 1/(2.345 - 1.8) = 1.84 s).
(Modal solver: ``frequencies()``; closed form: validation/references/coupled_rod_modal.py.)
Prints the end (mass) displacement w_end = -(Y - Y_static) (positive down) and the torsion
angle phi (total, static twist included) at the lower end (or, with a fixed bottom, at
mid-length).

Time step: generalized-alpha at the scenario's rho_inf (0.8) damps the first mode numerically
in proportion to (omega_1 h)^3 per period, which over the 10 s beat matters for the peaks; the
default h = 0.002 s is converged for the end-twist peak to 0.1 % (benchmarks in the README).

    python examples/fig4_tensioned_rope.py [--t-end 10] [--elements 20] [--h 0.002]
                                           [--start sheave|rest] [--rho-inf 0.8] [--plot f.png]
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import exudyn as exu
import exudyn.itemInterface as eii

from exuhoist import Scenario
from exuhoist.plugin import (RopeSection, add_balance_rope, check_consistent_start,
                             dynamic_settings, prescribe_coordinate)

STARTS = ("sheave", "rest")


def build(L=50.0, n_el=20, M=1.0e4, A0=0.01, f=1.8, bottom_twist="free", scenario=None):
    """(SC, mbs, items, sensors, excitation) of the Fig. 4 rope, state = reference (straight,
    unstrained); excitation["on"] switches the top motion on (off for the static solve)."""
    sc = Scenario.paper() if scenario is None else scenario
    le = np.full(n_el, L / n_el)
    s = np.concatenate([[0.0], np.cumsum(le)])
    X = np.zeros((s.size, 8))
    X[:, 1] = -s
    X[:, 5] = -1.0
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_balance_rope(mbs, le, RopeSection.from_scenario(sc), X, g=sc.g)
    top = items.cable.nodes[0]
    gn = mbs.AddNode(eii.NodePointGround(visualization=eii.VNodePointGround(show=False)))
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    w = 2 * np.pi * f
    for i in (0, 2):                                    # top X, Z pinned
        mi = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=top, coordinate=i))
        mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, mi],
                                               visualization=eii.VCoordinateConstraint(show=False)))
    my = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=top, coordinate=1))
    excitation = {"on": False, "A0": A0, "omega": w}    # off for the static solve
    prescribe_coordinate(mbs, my, lambda t: -A0 * np.sin(w * t) if excitation["on"] else 0.0,
                         lambda t: -A0 * w * np.cos(w * t) if excitation["on"] else 0.0)
    mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, items.phi_marker(mbs, 0)],
                                           visualization=eii.VCoordinateConstraint(show=False)))
    if bottom_twist == "fixed":
        mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, items.phi_marker(mbs, -1)],
                                               visualization=eii.VCoordinateConstraint(show=False)))
    elif bottom_twist != "free":
        raise ValueError(f"bottom_twist must be 'free' or 'fixed', got {bottom_twist!r}")
    # end mass: a mass point pinned to the last cable node
    nm = mbs.AddNode(eii.NodePoint(referenceCoordinates=list(X[-1, 0:3])))
    om = mbs.AddObject(eii.ObjectMassPoint(nodeNumber=nm, mass=M))
    mm = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=nm))
    mbs.AddObject(eii.SphericalJoint(markerNumbers=[items.position_marker(mbs, -1), mm],
                                     visualization=eii.VSphericalJoint(show=False)))
    mbody = mbs.AddMarker(eii.MarkerBodyMass(bodyNumber=om))
    mbs.AddLoad(eii.LoadMassProportional(markerNumber=mbody, loadVector=[0.0, -sc.g, 0.0]))
    sens = {"mass": mbs.AddSensor(eii.SensorNode(nodeNumber=nm, storeInternal=True,
                                                 outputVariableType=exu.OutputVariableType.Displacement)),
            "twist": mbs.AddSensor(eii.SensorNode(nodeNumber=items.torsion_node, storeInternal=True,
                                                  outputVariableType=exu.OutputVariableType.Coordinates))}
    excitation["mass_node"] = nm
    mbs.Assemble()
    return SC, mbs, items, sens, excitation


def _solve_static(mbs):
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    st = ss.staticSolver
    st.newton.relativeTolerance, st.newton.absoluteTolerance = 1e-8, 1e-6
    st.numberOfLoadSteps, st.verboseMode = 4, 0
    if not mbs.SolveStatic(ss):
        raise RuntimeError("static solve of the tensioned rope failed")
    sd = mbs.systemData
    sd.SetODE2Coordinates(sd.GetODE2Coordinates(), exu.ConfigurationType.Initial)
    return ss


def frequencies(n_el=20, bottom_twist="free", scenario=None, n_modes=2):
    """The lowest longitudinal-torsional natural frequencies [Hz] of the rope with its end
    mass about the static state: Exudyn's ComputeODE2Eigenvalues with the constraints (top
    held in position and twist), without the lateral modes, which come in equal X / Z pairs
    for the straight vertical rope (pendulum 0.07 Hz, string 1.25 Hz, ...), and without the
    rigid spin of a free bottom (0 Hz). 2.105 Hz with the free (swivel) bottom twist, 2.345 Hz
    with it fixed (20 elements)."""
    SC, mbs, items, sens, excitation = build(n_el=n_el, bottom_twist=bottom_twist,
                                             scenario=scenario)
    ss = _solve_static(mbs)
    f, _ = mbs.ComputeODE2Eigenvalues(ss, convert2Frequencies=True, useSparseSolver=False)
    f = np.sort(np.asarray(f, float))
    f = f[f > 1e-3]
    close = np.abs(np.diff(f)) <= 1e-4 * f[1:]
    paired = np.zeros(f.size, bool)
    paired[1:] |= close
    paired[:-1] |= close
    return f[~paired][:n_modes]


def _start_velocities(mbs, items, excitation, start):
    """Initial velocities that match e_dot(0) = A0 omega (module docstring)."""
    v = excitation["A0"] * excitation["omega"]             # top moves DOWN: r_Y,dot = -v
    sd = mbs.systemData
    qt = np.zeros(sd.ODE2Size())
    nodes = items.cable.nodes if start == "sheave" else items.cable.nodes[:1]
    for nd in nodes:
        qt[mbs.GetNodeODE2Index(nd) + 1] = -v
    if start == "sheave":
        qt[mbs.GetNodeODE2Index(excitation["mass_node"]) + 1] = -v
    for cfg in (exu.ConfigurationType.Initial, exu.ConfigurationType.Current):
        sd.SetODE2Coordinates_t(list(qt), configuration=cfg)


def run(t_end=10.0, n_el=20, h=0.002, A0=0.01, f=1.8, bottom_twist="free", verbose=True,
        scenario=None, start="sheave", rho_inf=None):
    """Static solve, then the excited run; returns dict(t, w_end, phi, static_stretch, ...).

    scenario: the rope's parameters (balance_rope.*, g) and default rho_inf (solver.rho_inf);
    default Scenario.paper() (so damping zeta_B, J_m etc. are set through the scenario, e.g.
    ``Scenario.paper().with_updates({"balance_rope.zeta_B": 0.0})``). start: "sheave" or
    "rest" (module docstring). rho_inf: generalized-alpha spectral radius (None: the
    scenario's); with rho_inf = 1 an inconsistent start is reported (InconsistentStartWarning).
    """
    if start not in STARTS:
        raise ValueError(f"start must be one of {STARTS}, got {start!r}")
    sc = Scenario.paper() if scenario is None else scenario
    rho_inf = sc.solver.rho_inf if rho_inf is None else float(rho_inf)
    SC, mbs, items, sens, excitation = build(n_el=n_el, A0=A0, f=f, bottom_twist=bottom_twist,
                                             scenario=sc)
    _solve_static(mbs)
    X0 = items.coordinates(mbs)
    y_static = X0[-1, 1]
    phi_static = X0[:, 3].copy()
    excitation["on"] = True
    _start_velocities(mbs, items, excitation, start)
    ssd = dynamic_settings(h, t_end, spectral_radius=rho_inf, relative_tolerance=1e-8,
                           absolute_tolerance=1e-6, sensor_period=h)
    ssd.timeIntegration.newton.maxIterations = 25
    wall = time.perf_counter()
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, ssd)
    residuals = check_consistent_start(mbs, solver, rho_inf, where="Fig. 4 rope")
    ok = solver.SolveSteps(mbs, ssd)
    solver.FinalizeSolver(mbs, ssd)
    wall = time.perf_counter() - wall
    if not ok:
        raise RuntimeError(f"time integration failed at t = {solver.it.currentTime:g} s")
    dm = mbs.GetSensorStoredData(sens["mass"])
    dt = mbs.GetSensorStoredData(sens["twist"])
    nn = items.n_nodes
    j = nn - 1 if bottom_twist == "free" else nn // 2
    t = dm[:, 0]
    u_static = dm[0, 2]                                # static Y displacement of the mass point
    w_end = -(dm[:, 2] - u_static)
    phi = dt[:, 1 + 2 * j]
    out = dict(t=t, w_end=w_end, phi=phi, phi_node=j, y_static=y_static,
               static_twist=phi_static[j], wall=wall, start=start, rho_inf=rho_inf,
               start_residuals=residuals)
    if verbose:
        print(f"tensioned rope: 50 m, {n_el} elements, M = 10000 kg, f = {f} Hz, A0 = {A0} m, "
              f"bottom twist {bottom_twist}, start {start}; t_end = {t_end:g} s, h = {h:g} s, "
              f"rho_inf = {rho_inf:g}, wall {wall:.1f} s")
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
    ap.add_argument("--h", type=float, default=0.002, help="time step [s]")
    ap.add_argument("--A0", type=float, default=0.01, help="excitation amplitude [m]")
    ap.add_argument("--frequency", type=float, default=1.8, help="excitation frequency [Hz]")
    ap.add_argument("--bottom-twist", choices=("free", "fixed"), default="free")
    ap.add_argument("--start", choices=STARTS, default="sheave")
    ap.add_argument("--rho-inf", type=float, default=None,
                    help="generalized-alpha spectral radius (default: the scenario's, 0.8)")
    ap.add_argument("--plot", default=None, help="save w_end(t), phi(t) to this image")
    a = ap.parse_args(argv)
    out = run(a.t_end, a.elements, a.h, a.A0, a.frequency, a.bottom_twist, start=a.start,
              rho_inf=a.rho_inf)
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
