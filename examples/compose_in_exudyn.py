"""Compose the hoist with your own Exudyn items and solve it with Exudyn's own solver.

A 2 t mass hangs from the left conveyance on a spring-damper (a suspended load, 4 Hz,
30 % damping): it is an Exudyn Node1D/Mass1D with its own sensor, added to the same ``mbs``
as the hoist, which starts in the balance rope's static state solved first
(``exuhoist.plugin.solve_static``). ``add_hoist(..., conveyance_loads=...)`` takes the load's
weight into the static start, so the composed system starts in equilibrium; a PostNewton
function of your own joins the RBRSD friction's (``add_post_newton``) instead of replacing it;
``mbs.SolveDynamic`` runs Exudyn's generalized-alpha solver. With ``--continue-at T`` the
solve stops at T and a new one continues from there with ``exuhoist.plugin.solve_dynamic``,
which re-bases the hoist's split mass matrices for a start at T (a plain ``mbs.SolveDynamic``
there, without ``items.rebase_mass(mbs, T)``, is refused).

    python examples/compose_in_exudyn.py [--t-end 1.0] [--continue-at 0.5]

Prints the spring's stretch q_load - q_C against its quasi-static value m (g + a) / k
(both coordinates relative to the rigid hoisting motion, positive down).
"""
from __future__ import annotations

import argparse

import numpy as np
import exudyn as exu
import exudyn.itemInterface as eii

import exuhoist
from exuhoist.plugin import (add_conveyance, add_hoist, add_post_newton, hoist_settings,
                             solve_dynamic, solve_static)


def build(scenario=None, mass=2000.0, frequency=4.0, damping_ratio=0.3, static=None,
          conveyance_loads=None):
    """(SC, mbs, hoist items, load items, sensor numbers, counter of the user's PostNewton
    calls). ``static`` None: the scenario's static state is solved here; ``conveyance_loads``
    None: the load's weight on the left conveyance."""
    sc = scenario or exuhoist.Scenario.paper()
    static = solve_static(sc) if static is None else static
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    k = mass * (2 * np.pi * frequency) ** 2
    c = 2 * damping_ratio * np.sqrt(k * mass)
    w = mass * sc.g
    items = add_hoist(mbs, sc, static,
                      conveyance_loads=(w, 0.0) if conveyance_loads is None else conveyance_loads)
    trip = items.trip
    # the load: a coordinate relative to the rigid hoisting motion, like the conveyance's, with
    # the left rope's transport acceleration l_ddot = -a(t); it starts at its static stretch
    load = add_conveyance(mbs, mass, sc.g, transport_acceleration=lambda t: -float(trip.a(t)),
                          q0=float(items.q_C0[0]) + w / k)
    mbs.AddObject(eii.CoordinateSpringDamper(
        markerNumbers=[items.conveyance_left.marker, load.marker], stiffness=k, damping=c,
        visualization=eii.VCoordinateSpringDamper(show=False)))
    sensors = {name: mbs.AddSensor(eii.SensorNode(
        nodeNumber=node, storeInternal=True, outputVariableType=exu.OutputVariableType.Coordinates))
        for name, node in (("load", load.node), ("conveyance", items.conveyance_left.node))}
    calls = {"post_newton": 0}

    def my_post_newton(mbs, t):          # e.g. a monitor; [error, recommended step]
        calls["post_newton"] += 1
        return [0.0, -1.0]
    add_post_newton(mbs, my_post_newton)
    mbs.Assemble()
    return SC, mbs, items, load, sensors, calls, k


def run(t_end=1.0, continue_at=None, continue_with=None, **kw):
    """Build, solve with mbs.SolveDynamic (the hoist's settings, plugin.hoist_settings:
    modified Newton; a switch of the RBRSDs to stick asks the solver that SolveDynamic keeps in
    mbs.sys for a new Jacobian) and return a dict: t, q_load, q_conveyance (the left
    conveyance's q_C), stretch = q_load - q_C, its quasi-static value m (g + a) / k, q_C0 and
    the user's PostNewton calls. continue_at: stop there and continue to t_end in a new solve
    from that state, started by ``continue_with(mbs, items, ss)`` (default
    plugin.solve_dynamic)."""
    SC, mbs, items, load, sensors, calls, k = build(**kw)
    rows = {name: [] for name in sensors}
    ends = [0.0, t_end] if continue_at is None else [0.0, continue_at, t_end]
    for i, (t0, t1) in enumerate(zip(ends[:-1], ends[1:])):
        ss = hoist_settings(items.scenario, t1)
        ss.timeIntegration.startTime = t0
        ss.timeIntegration.numberOfSteps = int(round((t1 - t0) / items.scenario.solver.h))
        if i == 0:
            mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
        else:
            # Exudyn starts from the Initial configuration: the state reached at t0
            sd = mbs.systemData
            sd.SetSystemState(sd.GetSystemState(exu.ConfigurationType.Current),
                              exu.ConfigurationType.Initial)
            (continue_with or solve_dynamic)(mbs, items, ss)
        for name, s in sensors.items():
            d = mbs.GetSensorStoredData(s)
            rows[name].append(d if i == 0 else d[1:])     # t0 is the last row of the solve before
    q_load, q_conv = (np.vstack(rows[n]) for n in ("load", "conveyance"))
    t = q_load[:, 0]
    return dict(t=t, q_load=q_load[:, 1], q_conveyance=q_conv[:, 1],
                stretch=q_load[:, 1] - q_conv[:, 1],
                quasi_static=load.mass * (items.scenario.g + items.trip.a(t)) / k,
                q_C0=float(items.q_C0[0]), post_newton_calls=calls["post_newton"], k=k)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--continue-at", type=float, default=None,
                    help="stop the solve there and continue it with plugin.solve_dynamic")
    a = ap.parse_args(argv)
    r = run(a.t_end, continue_at=a.continue_at)
    for i in np.linspace(0, r["t"].size - 1, 6).astype(int):
        print(f"t = {r['t'][i]:5.2f} s   stretch {1e3 * r['stretch'][i]:8.3f} mm   quasi-static "
              f"{1e3 * r['quasi_static'][i]:8.3f} mm")
    print(f"the user's PostNewton function ran {r['post_newton_calls']} times")


if __name__ == "__main__":
    main()
