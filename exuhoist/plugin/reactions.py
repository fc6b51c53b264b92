"""Reaction forces of constraints, from their Lagrange multipliers.

A constraint C(q, t) = 0 of an Exudyn system acts on the ODE2 coordinates with the generalized
force r = +-B lambda, lambda its algebraic coordinates (the multipliers of the current
configuration: what the last static or dynamic solve left) and B the block of the system
Jacobian that Exudyn assembles for its solvers (ComputeJacobianAE) coupling the multipliers
into the ODE2 equations. Exudyn's static and dynamic solvers store lambda with opposite signs,
so the sign is the one with which the multipliers' forces balance the applied minus inertial
forces, f - M q_tt + r = 0 (the residual of the solved state is the Newton tolerance, the
wrong sign leaves twice the reactions). Taken this way, one rule holds for every constraint
type (SphericalJoint of ``pin_end``, the CoordinateConstraints of ``attach_cable_end`` and
``prescribe_coordinate``, coupled ones with a factor) without reading each object's own sign
convention. For a cable node (NodePointSlope1) or a point node, coordinates 0..2 of r are the
force [N] in global X, Y, Z that the support exerts on the rope (a rope hanging from a pin at
rest: +rho g L along +Y).
"""
from __future__ import annotations

import numpy as np

__all__ = ["reaction_force"]


def _settings():
    import exudyn as exu
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.solution.sensors.active = False      # a solver's initialisation would clear their data
    ss.solution.sensors.append = True
    ss.staticSolver.verboseMode = 0
    ss.show.statistics = False
    ss.show.computationTime = False
    return ss


def _constraint_forces(mbs):
    """(R, lambda): R (n_ode2, n_ae) the force of each multiplier on the ODE2 coordinates
    (column j: +-B[:, j] lambda_j, the sign of the solver that left lambda) at the current
    configuration; the system's state and time are restored afterwards (a solver's
    initialisation resets them to the initial ones)."""
    import exudyn as exu
    sd = mbs.systemData
    configs = (exu.ConfigurationType.Current, exu.ConfigurationType.StartOfStep)
    saved = [(cfg, sd.GetSystemState(cfg), sd.GetTime(cfg)) for cfg in configs]
    lam = np.asarray(sd.GetAECoordinates(configuration=configs[0]), float)
    q_tt = np.asarray(sd.GetODE2Coordinates_tt(configuration=configs[0]), float)

    def restore():
        for cfg, state, t in saved:
            sd.SetSystemState(state, cfg)
            sd.SetTime(t, cfg)

    ss = _settings()
    solver = exu.MainSolverStatic()
    solver.InitializeSolver(mbs, ss)
    try:
        restore()
        n2, n1 = solver.GetODE2size(), solver.GetODE1size()
        solver.ComputeODE2RHS(mbs)
        f = np.array(solver.GetSystemResidual(), float)[:n2]
        solver.ComputeMassMatrix(mbs)
        Ma = np.asarray(solver.GetSystemMassMatrix())[:n2, :n2] @ q_tt
        solver.ComputeJacobianAE(mbs, scalarFactor_ODE2=1.0, scalarFactor_ODE2_t=0.0,
                                 scalarFactor_ODE1=0.0, velocityLevel=False)
        B = np.asarray(solver.GetSystemJacobian())[:n2, n2 + n1:] * lam[None, :]
    finally:
        solver.FinalizeSolver(mbs, ss)
        restore()
    return B * _sign(f - Ma, B.sum(axis=1)), lam


#: a residual [N] (2-norm over the ODE2 equations) below which a state counts as solved
SOLVED = 1e-3


def _sign(unbalanced, r):
    """+1 or -1: the sign with which the multipliers' forces r balance the applied minus
    inertial forces, f - M q_tt + sign r = 0. Exudyn's static and dynamic solvers store the
    multipliers with opposite signs, so the equations decide. ValueError when neither sign
    balances them to a tenth of the forces (and SOLVED): the multipliers are not those of a
    solved current state."""
    e_plus = np.linalg.norm(unbalanced + r)
    e_minus = np.linalg.norm(unbalanced - r)
    scale = max(np.linalg.norm(r), np.linalg.norm(unbalanced))
    if min(e_plus, e_minus) > max(0.1 * scale, SOLVED):
        raise ValueError(f"reaction_force: the multipliers do not balance the forces of the "
                         f"current configuration (residual {min(e_plus, e_minus):.3g} against "
                         f"forces of {scale:.3g}): solve the system (SolveStatic, SolveDynamic) "
                         f"before asking for its reactions")
    return 1.0 if e_plus <= e_minus else -1.0


def reaction_force(mbs, constraints, node=None, coordinates=(0, 1, 2)):
    """The generalized force that ``constraints`` exert on the coordinates of ``node`` in the
    current configuration, from their Lagrange multipliers (module docstring).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The assembled system, after a solve (the multipliers are its algebraic coordinates).
    constraints : int or sequence of int
        Constraint object numbers, e.g. the joint of ``pin_end`` (its third item), the three
        constraints ``attach_cable_end`` returns, or the constraint of ``prescribe_coordinate``;
        their forces are summed.
    node : int, default None
        The node whose coordinates are asked for (e.g. ``CableItems.nodes[0]``); None: the
        whole ODE2 vector.
    coordinates : sequence of int, default (0, 1, 2)
        The node's local coordinates to return: (0, 1, 2) the position of a cable or point
        node (a force [N] in global X, Y, Z), (0,) a Node1D such as a conveyance's q_C.

    Returns
    -------
    numpy.ndarray
        Shape (len(coordinates),) for a node, (n_ode2,) for node None: force [N] on position
        coordinates (moment [N m] on rotations, generalized force on slopes).

    Raises
    ------
    ValueError
        When mbs is not assembled, a number is not a constraint with multipliers, or a
        coordinate is not one of the node's.
    """
    if not mbs.systemIsConsistent:
        raise ValueError("reaction_force: the system is not assembled (call mbs.Assemble() "
                         "and a solve first)")
    sd = mbs.systemData
    numbers = [int(constraints)] if np.ndim(constraints) == 0 else [int(c) for c in constraints]
    idx = []
    for c in numbers:
        if not 0 <= c < sd.NumberOfObjects():
            raise ValueError(f"reaction_force: object {c} does not exist "
                             f"({sd.NumberOfObjects()} objects)")
        ae = np.asarray(sd.GetObjectLTGAE(c), int)
        if ae.size == 0:
            raise ValueError(f"reaction_force: object {c} ({mbs.GetObject(c)['objectType']}) "
                             f"has no Lagrange multipliers: not a constraint")
        idx.append(ae)
    idx = np.concatenate(idx)
    rows = None
    if node is not None:
        n_node = len(sd.GetNodeLTGODE2(int(node)))
        local = np.asarray(coordinates, int).ravel()
        if local.size == 0 or local.min() < 0 or local.max() >= n_node:
            raise ValueError(f"reaction_force: coordinates {tuple(local)} of node {node}, which "
                             f"has {n_node} ODE2 coordinates")
        rows = mbs.GetNodeODE2Index(int(node)) + local
    r = _constraint_forces(mbs)[0][:, idx].sum(axis=1)
    return r if rows is None else r[rows]
