"""Exudyn's generalized-alpha solve of an mbs the user composed with the hoist builders,
started as the plugin starts its own solvers: at t = 0 the static start stretched under the
user's loads on the conveyances (plugin/user_loads.py), the split masses re-based for the
start time (plugin/split_mass.py), the RBRSDs' PostNewton chain checked, and the solver
attached so that a switch to stick can ask it for a new Jacobian (the modified Newton then
stays exact)."""
from __future__ import annotations

import exudyn as exu
import numpy as np

from .rbrsd import attach_solver, check_post_newton

__all__ = ["solve_dynamic"]


def _hoists(items):
    from .hoist import HoistItems
    return [it for it in (items if isinstance(items, (list, tuple)) else [items])
            if isinstance(it, HoistItems)]


def _include_user_loads(mbs, items):
    """The static start of every hoist in ``items`` under the user's conveyance loads
    (user_loads.start_loads), re-stretched where they differ from those it was built with."""
    from .user_loads import start_loads
    for it in _hoists(items):
        loads = start_loads(mbs, it)
        if not np.array_equal(loads, it.conveyance_loads):
            it.set_conveyance_loads(mbs, loads)


def _rebase(mbs, items, t):
    from .balance_rope import BalanceRopeItems, rebase_rotary_mass
    from .hoist import HoistItems
    from .hoisting_rope import HoistingRopeItems, rebase_rope_mass
    for it in (items if isinstance(items, (list, tuple)) else [items]):
        if isinstance(it, HoistItems):
            it.rebase_mass(mbs, t)
        elif isinstance(it, BalanceRopeItems):
            rebase_rotary_mass(mbs, it, t)
        elif isinstance(it, HoistingRopeItems):
            rebase_rope_mass(mbs, it, t)
        else:
            raise TypeError(f"solve_dynamic: items must be HoistItems, BalanceRopeItems or "
                            f"HoistingRopeItems (or a list of them), got {type(it).__name__}")


def solve_dynamic(mbs, items, simulationSettings):
    """Solve mbs with Exudyn's generalized-alpha solver from its Initial configuration at
    ``simulationSettings.timeIntegration.startTime``, the split masses of ``items`` re-based
    for that start first.

    Exudyn computes a new solver's initial accelerations with the constant part M0 of every
    split mass; a start at a time M0 was not based for is refused by the force callbacks
    (split_mass.MassBaseError). This function is ``mbs.SolveDynamic`` with that re-basing
    done. To continue an earlier solve, copy its final state to the Initial configuration and
    set ``startTime`` to its end time, as for any Exudyn solve.

    A start at t = 0 is the static equilibrium under the loads the user added by hand on
    the conveyance coordinates (LoadCoordinate on ``items.conveyance_left.marker`` or
    ``.conveyance_right.marker``), unless add_hoist(conveyance_loads=...) declared the total:
    the hoisting ropes are re-stretched under them (SolveStatic semantics; a plain
    ``mbs.SolveDynamic`` refuses such a start instead, plugin/user_loads.py).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The assembled system holding the items.
    items : HoistItems, BalanceRopeItems or HoistingRopeItems, or a list of them
        What the builders (add_hoist, add_balance_rope, add_hoisting_rope) returned.
    simulationSettings : exudyn.SimulationSettings
        Settings of the solve (e.g. ``plugin.run.hoist_settings``).

    Returns
    -------
    exudyn.MainSolverImplicitSecondOrder
        The finished solver (its ``it``, ``conv`` and ``timer`` hold the statistics).

    Raises
    ------
    exudyn.SolverError
        When the solver does not reach the end time.
    ValueError
        When mbs is not assembled.
    UserLoadError
        At t = 0, a load on an item of the hoist the static start cannot take (a load on a
        hoisting rope or the balance rope, a LoadMassProportional on a conveyance), or a
        LoadCoordinate on a conveyance whose declared conveyance_loads is 0.
    TypeError
        When items are not HoistItems, BalanceRopeItems or HoistingRopeItems.
    RuntimeError
        When mbs.SetPostNewtonUserFunction replaced the RBRSDs' PostNewton chain
        (rbrsd.check_post_newton).
    """
    if not mbs.systemIsConsistent:
        raise ValueError("solve_dynamic: the system is not assembled (call mbs.Assemble() first)")
    sd = mbs.systemData
    ini, cur = exu.ConfigurationType.Initial, exu.ConfigurationType.Current
    t0 = float(simulationSettings.timeIntegration.startTime)
    if t0 == 0.0:
        _include_user_loads(mbs, items)
    sd.SetSystemState(sd.GetSystemState(configuration=ini), configuration=cur)  # the start state
    _rebase(mbs, items, t0)
    check_post_newton(mbs)
    solver = exu.MainSolverImplicitSecondOrder()
    attach_solver(mbs, solver)
    try:
        ok = solver.SolveSystem(mbs, simulationSettings)
    finally:
        attach_solver(mbs, None)
    if not ok:
        raise exu.SolverError(f"solve_dynamic: the solver stopped at t = "
                              f"{solver.it.currentTime:.9g} s before the end time "
                              f"{simulationSettings.timeIntegration.endTime:.9g} s")
    return solver
