"""One hoisting rope with a conveyance at fixed length (plugin add_hoisting_rope + add_conveyance).

The rope (MODEL.md s.3, w positive down, top node w_0 = 0) carries the conveyance on its last
coordinate q_C. Prints the first longitudinal frequencies from Exudyn's eigenvalue solver and
from a free-vibration run (zero crossings of q_C released from the static stretch under
g + 1 m/s^2) against the closed form of a rod with an end mass, clamped at the top:
beta l tan(beta l) = rho l / M_C, f = beta sqrt(EA / rho) / (2 pi).

    python examples/single_rope.py [--length 50] [--elements 10] [--t-end 3]
"""
from __future__ import annotations

import argparse

import numpy as np
from scipy.optimize import brentq

import exudyn as exu
import exudyn.itemInterface as eii

from exuhoist import Scenario
from exuhoist.plugin import add_conveyance, add_hoisting_rope, dynamic_settings


def closed_form_frequencies(l, EA, rho, M, n_modes=2):
    """Roots of beta l tan(beta l) = rho l / M (top clamped, end mass M), in Hz."""
    r = rho * l / M
    out = []
    for k in range(1, n_modes + 1):
        bl = brentq(lambda x: x * np.tan(x) - r, (k - 1) * np.pi + 1e-12, (k - 0.5) * np.pi - 1e-12)
        out.append(bl / l * np.sqrt(EA / rho) / (2 * np.pi))
    return np.array(out)


def static_stretch(n_elements, l, rho, EA, M, g):
    """The rope's static w at its 2 n + 1 nodes x_k = k l / (2 n) (w positive down, w(0) = 0):
    EA w'(x) = M g + rho g (l - x), the weight below x."""
    x = np.linspace(0.0, l, 2 * n_elements + 1)
    return (M * g * x + rho * g * (l * x - 0.5 * x ** 2)) / EA


def build(l, n, EA, rho, M, g, zeta=0.0, initial_w="static"):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    conv = add_conveyance(mbs, M, g)
    rope = add_hoisting_rope(mbs, EA, rho, zeta, n, lambda t: (l, 0.0, 0.0), g, conveyance=conv,
                             initial_w=initial_w)
    sens = mbs.AddSensor(eii.SensorNode(nodeNumber=conv.node, storeInternal=True,
                                        outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    return SC, mbs, conv, rope, sens


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--length", type=float, default=50.0, help="rope length [m]")
    ap.add_argument("--elements", type=int, default=10, help="3-node elements")
    ap.add_argument("--t-end", type=float, default=3.0, help="free-vibration run [s] (0: skip)")
    ap.add_argument("--h", type=float, default=1e-3, help="time step [s]")
    a = ap.parse_args(argv)
    sc = Scenario.paper()
    EA, rho, M, g = sc.hoisting_ropes.Q_a_left, sc.hoisting_ropes.rho_left, sc.conveyances.M_left, sc.g
    l, n = a.length, a.elements
    f_exact = closed_form_frequencies(l, EA, rho, M, 2)
    SC, mbs, conv, rope, sens = build(l, n, EA, rho, M, g)
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    f_eig, _ = mbs.ComputeODE2Eigenvalues(ss, convert2Frequencies=True)
    print(f"rope l = {l:g} m, {n} elements, EA = {EA:.4g} N, rho = {rho} kg/m, M_C = {M:g} kg")
    print(f"closed form      f1 = {f_exact[0]:.6f} Hz   f2 = {f_exact[1]:.6f} Hz")
    print(f"Exudyn eigen     f1 = {f_eig[0]:.6f} Hz   f2 = {f_eig[1]:.6f} Hz   "
          f"(rel. error {f_eig[0] / f_exact[0] - 1:+.2e}, {f_eig[1] / f_exact[1] - 1:+.2e})")
    result = {"f_exact": f_exact, "f_eigen": np.asarray(f_eig[:2])}
    if a.t_end > 0:
        w0 = static_stretch(n, l, rho, EA, M, g + 1.0)
        SC, mbs, conv, rope, sens = build(l, n, EA, rho, M, g, initial_w=w0)
        ss = dynamic_settings(a.h, a.t_end, spectral_radius=1.0, relative_tolerance=1e-10,
                              absolute_tolerance=1e-10, sensor_period=a.h)
        mbs.SolveDynamic(ss)
        d = mbs.GetSensorStoredData(sens)
        t, y = d[:, 0], d[:, 1] - static_stretch(n, l, rho, EA, M, g)[-1]
        i = np.where((y[:-1] < 0) & (y[1:] >= 0))[0]
        tc = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
        f_run = (len(tc) - 1) / (tc[-1] - tc[0]) if len(tc) > 1 else float("nan")
        print(f"free vibration   f1 = {f_run:.6f} Hz   (rel. error {f_run / f_exact[0] - 1:+.2e}, "
              f"{len(tc) - 1} periods, h = {a.h:g} s)")
        result["f_run"] = f_run
    return result


if __name__ == "__main__":
    main()
