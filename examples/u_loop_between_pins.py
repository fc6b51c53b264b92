"""A balance-rope U-loop between two fixed pins, composed from ``exuhoist.plugin``'s public names.

A rope of the paper's balance-rope section (rho, axial stiffness Q_a and EI of
``Scenario.paper()``, as Exudyn's plain ANCF cable: no torsion) of length L hangs between two
pins at the same height, d apart (the paper's S_c by default). The steps a user's own rope
model takes:

1. build: ``add_cable`` on a stress-free U-shaped reference (``u_loop_curve``: two vertical
   branches and a half circle), finer elements at the bottom bend; ``pin_end`` at both ends
   (position held, slope free);
2. static solve (Exudyn's SolveStatic): gravity on the stress-free U in load steps, then the
   strain made relative to the straight rope (``strainIsRelativeToReference`` 1 -> 0), each
   solve starting from the one before (a direct solve from the U fails);
3. a few dynamic steps from the static state (``dynamic_settings``, ``mbs.SolveDynamic``);
4. the pins' reactions from the constraints' multipliers (``reaction_force``);
5. the first natural frequencies about the static state (``linearise``, then
   ``exuhoist.modes.constrained_modes`` with the pins' constraint rows).

Printed with the closed forms they are checked against: the pins carry the rope's weight
rho g L between them (half each: same height), their horizontal pulls are equal and opposite;
the two lowest modes (the loop swinging sideways in its plane and out of it) against the
folded hanging chain, omega = (j_0,1 / 2) sqrt(g / l), l = L / 2 (each branch a chain whose
tension grows from about zero at the bottom as rho g z; Bessel's J0(2 omega sqrt(z / g))),
which ignores the loop's width: within d / L of it (tests/plugin/test_u_loop_example.py).

    python examples/u_loop_between_pins.py [--length 100] [--width 2.5] [--t-end 0.1]
"""
from __future__ import annotations

import argparse

import numpy as np
import exudyn as exu

import exuhoist
from exuhoist.modes import constrained_modes
from exuhoist.plugin import (add_cable, dynamic_settings, linearise, pin_end, reaction_force,
                             u_loop_curve)

#: first zero of the Bessel function J0
J0_1 = 2.404825557695773


def element_lengths(length, fine=0.25, coarse=2.5, fine_half_width=10.0):
    """Element lengths [m]: ``fine`` within ``fine_half_width`` of the bottom (arc L / 2),
    about ``coarse`` on the branches above."""
    half = 0.5 * length
    w = min(fine_half_width, half)
    n_f = int(np.ceil(w / fine))
    upper = half - w
    n_c = int(np.ceil(upper / coarse)) if upper > 0 else 0
    side = [upper / n_c] * n_c + [w / n_f] * n_f
    return np.array(side + side[::-1])


def build(length=100.0, width=None, scenario=None):
    """(SC, mbs, cable items, pin joints, rope section dict) of the U-loop in its stress-free
    U-shaped reference (strain relative to it), assembled."""
    sc = exuhoist.Scenario.paper() if scenario is None else scenario
    br = sc.balance_rope
    d = sc.geometry.S_c if width is None else float(width)
    le = element_lengths(length)
    curve, _, _ = u_loop_curve(length, (0.0, 0.0, 0.0), (d, 0.0, 0.0))
    P, S = curve(np.concatenate([[0.0], np.cumsum(le)]))
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    cable = add_cable(mbs, le, P, S, br.rho, br.Q_a, br.EI, gravity=(0.0, -sc.g, 0.0),
                      strain_relative_to_reference=1.0)
    joints = [pin_end(mbs, cable.end_markers[k], P[i])[2] for k, i in ((0, 0), (1, -1))]
    mbs.Assemble()
    section = dict(rho=br.rho, EA=br.Q_a, EI=br.EI, g=sc.g, length=length, width=d)
    return SC, mbs, cable, joints, section


def solve_static(mbs, cable, load_steps=10):
    """Static U-loop (module docstring, step 2); the result becomes the initial state.
    RuntimeError when a solve does not converge."""
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    st = ss.staticSolver
    st.verboseMode = 0
    st.newton.relativeTolerance, st.newton.absoluteTolerance = 1e-8, 1e-6
    st.newton.maxIterations = 50
    st.adaptiveStep = True
    st.numberOfLoadSteps = load_steps
    sd = mbs.systemData
    for k, relative in enumerate((1.0, 0.0)):
        for o in cable.objects:
            mbs.SetObjectParameter(o, "strainIsRelativeToReference", relative)
        if k > 0:                              # gravity is on: one step, the full load
            st.numberOfLoadSteps, st.useLoadFactor = 1, False
        if not mbs.SolveStatic(ss):
            raise RuntimeError(f"static solve {k + 1} of the U-loop did not converge")
        sd.SetSystemState(sd.GetSystemState(exu.ConfigurationType.Current),
                          exu.ConfigurationType.Initial)


def run(length=100.0, width=None, t_end=0.1, h=0.01, n_modes=4, scenario=None):
    """Build, solve statically, step dynamically, read the reactions and the modes; a dict of
    the results and their closed forms (module docstring)."""
    SC, mbs, cable, joints, sec = build(length, width, scenario)
    solve_static(mbs, cable)
    sd = mbs.systemData
    q_static = np.asarray(sd.GetODE2Coordinates(), float)
    static_reactions = np.array([reaction_force(mbs, j, cable.nodes[i])
                                 for j, i in zip(joints, (0, -1))])
    mbs.SolveDynamic(dynamic_settings(h, t_end), solverType=exu.DynamicSolverType.GeneralizedAlpha)
    t = float(sd.GetTime())
    q_end = np.asarray(sd.GetODE2Coordinates(), float)
    reactions = np.array([reaction_force(mbs, j, cable.nodes[i]) for j, i in zip(joints, (0, -1))])
    lin = linearise(mbs, q=q_end)              # Exudyn's order: lin.coordinates = 0 .. n-1
    f, shapes = constrained_modes(lin.K, lin.M, lin.G, k=n_modes)
    order = np.argsort(f)
    f, shapes = f[order], shapes[:, order]
    # each mode's share of the nodes' displacement in X (in the loop's plane) and Z (out of it)
    pos = np.array([mbs.GetNodeODE2Index(n) for n in cable.nodes])
    sq = {axis: np.sum(shapes[pos + k] ** 2, axis=0) for k, axis in enumerate("XYZ")}
    total = sq["X"] + sq["Y"] + sq["Z"]
    chain = J0_1 / (4.0 * np.pi) * np.sqrt(sec["g"] / (0.5 * length))
    return dict(static_reactions=static_reactions, reactions=reactions,
                weight=sec["rho"] * sec["g"] * length, frequencies=f,
                share_x=sq["X"] / total, share_z=sq["Z"] / total, chain_frequency=chain,
                drift=float(np.max(np.abs(q_end - q_static))), t=t, section=sec,
                n_elements=len(cable.objects))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--length", type=float, default=100.0, help="rope length L [m]")
    ap.add_argument("--width", type=float, default=None, help="pin distance d [m] (S_c)")
    ap.add_argument("--t-end", type=float, default=0.1, help="dynamic steps up to [s]")
    a = ap.parse_args(argv)
    r = run(a.length, a.width, a.t_end)
    s = r["section"]
    print(f"U-loop: L = {s['length']:g} m between pins {s['width']:g} m apart, "
          f"{r['n_elements']} elements, rho = {s['rho']} kg/m, EA = {s['EA']:.4g} N, "
          f"EI = {s['EI']} N m^2")
    for name, R in (("static", r["static_reactions"]), (f"t = {r['t']:g} s", r["reactions"])):
        print(f"{name:>10}: left pin {np.array2string(R[0], precision=3)} N, right pin "
              f"{np.array2string(R[1], precision=3)} N; sum Y {R[:, 1].sum():.4f} N "
              f"(weight rho g L = {r['weight']:.4f} N)")
    print(f"largest coordinate change over the dynamic steps: {r['drift']:.3g}")
    print(f"folded hanging chain j_0,1 / (4 pi) sqrt(2 g / L) = {r['chain_frequency']:.5f} Hz")
    for k, f in enumerate(r["frequencies"]):
        print(f"  mode {k + 1}: {f:.5f} Hz ({f / r['chain_frequency'] - 1:+.2%} of the chain), "
              f"share of X {r['share_x'][k]:.2f}, of Z {r['share_z'][k]:.2f}")
    return r


if __name__ == "__main__":
    main()
