"""Plain ANCF cable (Exudyn ObjectANCFCable + NodePointSlope1) on a non-uniform mesh.

This is the bending/axial part of the balance rope without torsion: the carrier of the
positions/slopes to which the torsion object adds phi, phi' (plugin/balance_rope.py), and the
stress-free U-loop the static solve starts from (``u_loop_curve``, plugin/static.py). The
plain cable's own static U-loop, the 'plain ANCF' baseline of the benchmarks, is
benchmarks/plain_cable.py.

Exudyn's cable (C++ CObjectANCFCable.cpp, checked in 1.13.6):
  axial strain eps = |r'| - 1 (NOT the Green strain of the paper), axial force N = EA (eps - eps0)
  + d_a eps_t; curvature vector kappa = (r' x r'') / |r'|^2, moment EI (kappa - kappa_ref)
  + d_b kappa_t.
  Gauss rules: mass order 7 (4 pts); axial order 9 (5 pts) and bending order 5 (3 pts) by
  default (useReducedOrderIntegration=0); =1: order 7 / order 3; =2: Lobatto 3 / Gauss order 3.
  Jacobian: C++ automatic differentiation (no numerical differentiation).
Node coordinates in Exudyn are *displacements* from the node's reference coordinates
[x, y, z, x', y', z']; user functions see displacements only.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import exudyn as exu
import exudyn.itemInterface as eii


@dataclass
class CableItems:
    """Item numbers created by `add_cable` (Exudyn indices, as plain ints)."""
    nodes: list = field(default_factory=list)          # NodePointSlope1, one per mesh node
    objects: list = field(default_factory=list)        # ObjectANCFCable, one per element
    markers_mass: list = field(default_factory=list)   # MarkerBodyMass per element (gravity)
    loads: list = field(default_factory=list)          # LoadMassProportional per element
    end_markers: list = field(default_factory=list)    # MarkerNodePosition at first, last node
    element_lengths: np.ndarray = None
    arc_nodes: np.ndarray = None                       # arc-length coordinate of each node

    def ode2_indices(self, mbs, node_index):
        """Global ODE2 coordinate indices of one mesh node (6 ints); valid after Assemble()."""
        return mbs.GetNodeODE2Index(self.nodes[node_index]) + np.arange(6)


def u_loop_curve(l_rope, left, right):
    """Stress-free U-shaped curve of length l_rope between two points with the same Z.

    Two vertical straight branches joined by a half circle of diameter |x_right - x_left| at the
    bottom: a reference configuration for a rope hanging in a U-loop (add_cable).

    Parameters
    ----------
    l_rope : float
        Rope length [m].
    left : array_like (3,)
        The left end [m].
    right : array_like (3,)
        The right end [m], at the left end's Z.

    Returns
    -------
    curve : callable
        s -> (positions (n, 3), unit tangents (n, 3)) at arc lengths s [m] from the left end.
    s_bottom : float
        Arc length of the half circle's lowest point [m].
    y_bottom : float
        Its height [m].

    Raises
    ------
    ValueError
        When the rope is too short to reach down the height difference and round the bottom.
    """
    left = np.asarray(left, float)
    right = np.asarray(right, float)
    dx = right[0] - left[0]
    R = 0.5 * abs(dx)
    dy = right[1] - left[1]
    # left branch length a, half circle pi R, right branch a + dy
    a = 0.5 * (l_rope - np.pi * R - dy)
    if a <= 0:
        raise ValueError("rope too short for a U-loop")
    yc = left[1] - a                       # height of the half circle's centre
    xc = left[0] + 0.5 * dx
    sgn = np.sign(dx) if dx != 0 else 1.0

    def curve(s):
        s = np.atleast_1d(np.asarray(s, float))
        p = np.zeros((len(s), 3))
        t = np.zeros((len(s), 3))
        p[:, 2] = left[2]
        b1 = s <= a
        b3 = s >= a + np.pi * R
        b2 = ~(b1 | b3)
        p[b1, 0] = left[0]
        p[b1, 1] = left[1] - s[b1]
        t[b1, 1] = -1.0
        phi = (s[b2] - a) / R              # 0..pi around the bottom
        p[b2, 0] = xc - sgn * R * np.cos(phi)
        p[b2, 1] = yc - R * np.sin(phi)
        t[b2, 0] = sgn * np.sin(phi)
        t[b2, 1] = -np.cos(phi)
        s3 = s[b3] - a - np.pi * R
        p[b3, 0] = right[0]
        p[b3, 1] = yc + s3
        t[b3, 1] = 1.0
        return p, t

    return curve, a + 0.5 * np.pi * R, yc - R


def add_cable(mbs, element_lengths, positions, slopes, mass_per_length, axial_stiffness,
              bending_stiffness, axial_damping=0.0, bending_damping=0.0, gravity=(0.0, -9.81, 0.0),
              reference_axial_strain=0.0, strain_relative_to_reference=0.0,
              reduced_integration=0, initial_positions=None, initial_slopes=None, show=True):
    """Add an ANCF cable with arbitrary (non-uniform) element lengths to mbs.

    Each element gets length = its element length (not the chord).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system the cable's items are added to.
    element_lengths : array_like, shape (n_el,)
        Element lengths [m].
    positions : array_like, shape (n_el+1, 3)
        Reference node positions [m] (the reference configuration).
    slopes : array_like, shape (n_el+1, 3)
        Reference node slopes r' (unit tangents for a stress-free reference).
    mass_per_length : float
        rho [kg/m].
    axial_stiffness : float
        EA [N] on Exudyn's strain eps = |r'| - 1.
    bending_stiffness : float
        EI [N m^2].
    axial_damping : float, default 0.0
        d_a [N s] of the axial force d_a eps_t.
    bending_damping : float, default 0.0
        d_b [N m^2 s] of the moment d_b kappa_t.
    gravity : array_like (3,) or None, default (0.0, -9.81, 0.0)
        Gravity vector [m/s^2] of a LoadMassProportional per element; None: no gravity.
    reference_axial_strain : float, default 0.0
        Exudyn's referenceAxialStrain eps0 (N = EA (eps - eps0)).
    strain_relative_to_reference : float, default 0.0
        Exudyn's strainIsRelativeToReference (1: the reference configuration is stress free).
    reduced_integration : int, default 0
        Exudyn's useReducedOrderIntegration (0, 1 or 2: the Gauss rules of the module
        docstring).
    initial_positions : array_like, shape (n_el+1, 3), default None
        An initial configuration different from the reference (written as initial
        displacement = initial - reference); None: the reference.
    initial_slopes : array_like, shape (n_el+1, 3), default None
        The same for the slopes.
    show : bool, default True
        Exudyn's renderer draws the cable elements.

    Returns
    -------
    CableItems
        The nodes, elements, gravity markers and loads, and the end position markers.

    Raises
    ------
    ValueError
        When positions or slopes do not have shape (n_elements+1, 3).
    """
    le = np.asarray(element_lengths, float)
    P = np.asarray(positions, float)
    S = np.asarray(slopes, float)
    ne = len(le)
    if P.shape != (ne + 1, 3) or S.shape != (ne + 1, 3):
        raise ValueError("positions/slopes must have shape (n_elements+1, 3)")
    P0 = P if initial_positions is None else np.asarray(initial_positions, float)
    S0 = S if initial_slopes is None else np.asarray(initial_slopes, float)
    items = CableItems(element_lengths=le, arc_nodes=np.concatenate([[0.0], np.cumsum(le)]))
    for i in range(ne + 1):
        ref = list(P[i]) + list(S[i])
        ini = list(P0[i] - P[i]) + list(S0[i] - S[i])
        items.nodes.append(int(mbs.AddNode(eii.NodePointSlope1(referenceCoordinates=ref,
                                                                 initialCoordinates=ini))))
    for i in range(ne):
        o = mbs.AddObject(eii.ObjectANCFCable(
            nodeNumbers=[items.nodes[i], items.nodes[i + 1]],
            length=float(le[i]), massPerLength=mass_per_length,
            axialStiffness=axial_stiffness, bendingStiffness=bending_stiffness,
            axialDamping=axial_damping, bendingDamping=bending_damping,
            referenceAxialStrain=reference_axial_strain,
            strainIsRelativeToReference=strain_relative_to_reference,
            useReducedOrderIntegration=reduced_integration,
            visualization=eii.VObjectANCFCable(show=show)))
        items.objects.append(int(o))
        if gravity is not None:
            m = mbs.AddMarker(eii.MarkerBodyMass(bodyNumber=o))
            items.markers_mass.append(int(m))
            items.loads.append(int(mbs.AddLoad(eii.LoadMassProportional(markerNumber=m,
                                                                        loadVector=list(gravity)))))
    for n in (items.nodes[0], items.nodes[-1]):
        items.end_markers.append(int(mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=n))))
    return items


def add_cable_nodes(mbs, element_lengths, positions, slopes, initial_positions=None,
                    initial_slopes=None, initial_velocities=None):
    """The NodePointSlope1 nodes of a cable without its elements (the whole-rope object of
    plugin/rope_element.py supplies the physics); CableItems with nodes and end markers.
    initial_velocities (n, 6) (r_dot, r'_dot) or None."""
    le = np.asarray(element_lengths, float)
    P, S = np.asarray(positions, float), np.asarray(slopes, float)
    P0 = P if initial_positions is None else np.asarray(initial_positions, float)
    S0 = S if initial_slopes is None else np.asarray(initial_slopes, float)
    items = CableItems(element_lengths=le, arc_nodes=np.concatenate([[0.0], np.cumsum(le)]))
    for i in range(le.size + 1):
        kw = dict(referenceCoordinates=list(P[i]) + list(S[i]),
                  initialCoordinates=list(P0[i] - P[i]) + list(S0[i] - S[i]))
        if initial_velocities is not None:
            kw["initialVelocities"] = list(np.asarray(initial_velocities, float)[i])
        items.nodes.append(int(mbs.AddNode(eii.NodePointSlope1(**kw))))
    for n in (items.nodes[0], items.nodes[-1]):
        items.end_markers.append(int(mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=n))))
    return items


def pin_end(mbs, marker, ground_position=None):
    """Pin a cable end (position only, slope free) to ground with a SphericalJoint.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system holding the cable.
    marker : int
        A position marker of the end node (e.g. CableItems.end_markers[0] or [-1]).
    ground_position : array_like (3,), default None
        The ground point [m] the end is held at (None: the origin).

    Returns
    -------
    tuple of int
        (ground object, ground marker, joint).
    """
    gp = [0.0, 0.0, 0.0] if ground_position is None else list(ground_position)
    g = mbs.AddObject(eii.ObjectGround(referencePosition=gp))
    mg = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=g, localPosition=[0, 0, 0]))
    j = mbs.AddObject(eii.SphericalJoint(markerNumbers=[mg, marker], constrainedAxes=[1, 1, 1],
                                          visualization=eii.VSphericalJoint(show=False)))
    return int(g), int(mg), int(j)


def cable_state(mbs, items, configuration=None):
    """Node positions and slopes of a cable (reference + displacement).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The assembled system holding the cable.
    items : CableItems
        The cable (add_cable).
    configuration : exudyn.ConfigurationType, default None
        The configuration to read (None: Current).

    Returns
    -------
    positions, slopes : numpy.ndarray
        Shape (n_nodes, 3) each: r [m] and r' of every node.
    """
    cfg = exu.ConfigurationType.Current if configuration is None else configuration
    q = np.array([mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates, configuration=cfg)
                  for n in items.nodes])
    r = np.array([mbs.GetNodeParameter(n, "referenceCoordinates") for n in items.nodes])
    x = r + q
    return x[:, :3], x[:, 3:]


def ode2_rhs(mbs):
    """Exudyn's ODE2 right-hand side (applied minus internal forces, the sign of its residual
    M q_tt = f) at the current state of an assembled ``mbs``, without a solve: the forces
    Exudyn's solvers see, for checks and support reactions."""
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.staticSolver.verboseMode = 0
    solver = exu.MainSolverStatic()
    solver.InitializeSolver(mbs, ss)
    solver.ComputeODE2RHS(mbs)
    r = np.array(solver.GetSystemResidual(), float)[:mbs.systemData.ODE2Size()]
    solver.FinalizeSolver(mbs, ss)
    return r


def dynamic_settings(h, t_end, spectral_radius=0.8, modified_newton=True, relative_tolerance=1e-6,
                     absolute_tolerance=1e-4, jacobian_each_step=True, sensor_period=None,
                     verbose=0):
    """Exudyn's generalized-alpha settings for a rope (Exudyn 1.13.6 names), as the plugin
    uses them: EigenSparse, modified Newton, no solution file (ss.solution.file.write = False).

    Parameters
    ----------
    h : float
        Time step [s].
    t_end : float
        End time [s] (numberOfSteps = round(t_end / h)).
    spectral_radius : float, default 0.8
        Generalized-alpha spectral radius at infinity rho_inf.
    modified_newton : bool, default True
        newton.useModifiedNewton.
    relative_tolerance : float, default 1e-6
        Relative to the step's initial residual (~6e4 N for the hanging rope); Exudyn's
        default 1e-8 / 1e-10 converges but needs about twice the Newton iterations; 1e-6 /
        1e-4 (0.06 N) is the working setting (docs/design.md).
    absolute_tolerance : float, default 1e-4
        newton.absoluteTolerance.
    jacobian_each_step : bool, default True
        newton.modifiedNewtonJacUpdatePerStep: while the rope runs through the loop the
        element stiffness rotates quickly and a Jacobian kept over several steps makes the
        modified Newton contract badly (4-8 iterations/step, then a Jacobian update anyway);
        one Jacobian per step gives ~1.5 iterations/step, i.e. ~3-5x fewer Python force calls.
    sensor_period : float, default None
        Period of the sensors' storage (storeInternal sensors); None: h.
    verbose : int, default 0
        timeIntegration.verboseMode.

    Returns
    -------
    exudyn.SimulationSettings
        For ``mbs.SolveDynamic(ss)`` (generalized alpha).
    """
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = int(round(t_end / h))
    ti.endTime = t_end
    ti.verboseMode = verbose
    ti.generalizedAlpha.spectralRadius = spectral_radius
    ti.newton.useModifiedNewton = modified_newton
    ti.newton.relativeTolerance = relative_tolerance
    ti.newton.absoluteTolerance = absolute_tolerance
    ti.newton.modifiedNewtonJacUpdatePerStep = jacobian_each_step
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = h if sensor_period is None else sensor_period
    ss.show.statistics = False
    ss.show.computationTime = False
    return ss


def attach_cable_end(mbs, items, end, motion, motion_t, coupling_marker=None, coupled_axis=1):
    """Tie a cable end POSITION (slope free) to a moving point by three CoordinateConstraints.

    Exudyn's CoordinateConstraint is factor1 * q_m1 - q_m0 - UF(t) = 0; uncoupled axes use
    m0 = ground, m1 = node coordinate, factor 1, UF = motion_i; the coupled axis uses
    m0 = node coordinate, m1 = q_C, factor -1, UF = -motion_Y (=> q_Y + q_C = motion_Y).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system holding the cable.
    items : CableItems
        The cable (add_cable; or a balance rope's ``cable``).
    end : int
        0 (first node) or -1 (last node).
    motion : callable
        t -> 3-vector, the prescribed DISPLACEMENT of the end node from its reference
        position [m]; consistent with the initial state at t = 0.
    motion_t : callable
        t -> 3-vector, its rate [m/s].
    coupling_marker : int, default None
        A coordinate marker of a conveyance q_C (positive downward) that adds -q_C to axis
        ``coupled_axis``: q_Y = motion_Y(t) - q_C; None: no coupling.
    coupled_axis : int, default 1
        The axis the coupling acts on (1: Y).

    Returns
    -------
    list of int
        The 3 constraint numbers (X, Y, Z): their reactions are ``reaction_force(mbs,
        constraints, items.nodes[end])``.
    """
    node = items.nodes[end]
    gn = mbs.AddNode(eii.NodePointGround(visualization=eii.VNodePointGround(show=False)))
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    out = []
    for i in range(3):
        mi = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=i))
        if coupling_marker is not None and i == coupled_axis:
            c = mbs.AddObject(eii.CoordinateConstraint(
                markerNumbers=[mi, coupling_marker], factor1=-1.0,
                offsetUserFunction=lambda mbs, t, itemNumber, lOffset, i=i: -motion(t)[i],
                offsetUserFunction_t=lambda mbs, t, itemNumber, lOffset, i=i: -motion_t(t)[i],
                visualization=eii.VCoordinateConstraint(show=False)))
        else:
            c = mbs.AddObject(eii.CoordinateConstraint(
                markerNumbers=[gm, mi],
                offsetUserFunction=lambda mbs, t, itemNumber, lOffset, i=i: motion(t)[i],
                offsetUserFunction_t=lambda mbs, t, itemNumber, lOffset, i=i: motion_t(t)[i],
                visualization=eii.VCoordinateConstraint(show=False)))
        out.append(int(c))
    return out


def ancf16_permutation(n_nodes):
    """Index array `perm` with q_conv = q_obj[perm] for ONE ObjectGenericODE2 spanning
    [n_nodes NodePointSlope1 (6 each: r, r'), one NodeGenericODE2 with 2*n_nodes torsion
    coordinates (phi_i, phi'_i)] -> the project convention (8 per node:
    [r_X, r_Y, r_Z, phi, r'_X, r'_Y, r'_Z, phi'], node-major).  The inverse scatter is
    q_obj[perm] = q_conv.  Remember that user functions receive DISPLACEMENTS: add the nodes'
    reference coordinates (in the same object-local order) before evaluating strains.
    """
    i = np.arange(n_nodes)
    perm = np.empty((n_nodes, 8), dtype=int)
    perm[:, 0:3] = 6 * i[:, None] + np.arange(3)
    perm[:, 3] = 6 * n_nodes + 2 * i
    perm[:, 4:7] = 6 * i[:, None] + 3 + np.arange(3)
    perm[:, 7] = 6 * n_nodes + 2 * i + 1
    return perm.ravel()
