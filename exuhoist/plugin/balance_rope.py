"""Round balance rope (ANCF16LC, MODEL.md s.4) built from native Exudyn items.

Items created by ``add_balance_rope``:
  * NodePointSlope1 per mesh node + ObjectANCFCable per element (plugin/cable.py): translational
    mass rho, gravity (LoadMassProportional, rho g), axial stiffness EA = Q_a on Exudyn's strain
    eps = |r'| - 1, bending EI on Exudyn's curvature (r' x r'')/|r'|^2, Kelvin-Voigt damping
    axialDamping = zeta_B Q_a [N s], bendingDamping = zeta_B EI [N m^2 s] (Exudyn adds
    d_a eps_t and d_b kappa_t to the section force/moment: CObjectANCFCable.cpp, a strain-rate
    damping, i.e. exactly zeta_B times the Q_a / EI parts of the Eq. 13 dissipation).
  * ONE NodeGenericODE2 with 2 n coordinates (phi_i, phi'_i), node-major.
  * ONE ObjectGenericODE2 over [cable nodes..., torsion node] with the vectorised user
    functions of ``TorsionCoupling`` (plugin/torsion_coupling.py: coupling + torsion energy, rotary
    inertia, their damping, exact Jacobians).
The section's coefficients come as one value, a RopeSection (exuhoist/model/section.py).

Object-local coordinates: cable node i at 6i..6i+5 (r, r'), torsion coordinates at 6n + 2i
(phi_i), 6n + 2i + 1 (phi'_i); ``cable.ancf16_permutation`` maps them to the project's 8-per-node
order [r, phi, r', phi'] (docs/CONVENTIONS.md). Exudyn hands displacements to the user
functions; the nodes' reference coordinates are added here.
Signs: the force returned to Exudyn is the generalized applied force (right-hand side),
-(dU/dq + dD/dq_dot + f_qv); ``TorsionCoupling.internal_force`` keeps the last LHS (object-local)
for the RBRSD stick/slip criterion (the internal twisting torque at an end phi is its row).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import exudyn as exu
import exudyn.itemInterface as eii

from ..model.section import RopeSection
from .cable import CableItems, add_cable, add_cable_nodes
from .rope_element import RopeElement
from .torsion_coupling import TorsionCoupling
from .split_mass import mass_container

__all__ = ["BalanceRopeItems", "add_balance_rope", "rebase_rotary_mass"]


@dataclass
class BalanceRopeItems:
    """Exudyn items of one balance rope (numbers as plain ints; see ``add_balance_rope``)."""
    cable: CableItems
    torsion_node: int
    torsion_object: int
    coupling: TorsionCoupling
    element_lengths: np.ndarray
    node_s: np.ndarray
    phi_markers: dict = field(default_factory=dict)

    @property
    def cable_nodes(self):
        return self.cable.nodes

    @property
    def n_nodes(self):
        return len(self.cable.nodes)

    def phi_marker(self, mbs, node_index):
        """MarkerNodeCoordinate on phi of mesh node ``node_index`` (cached; -1 = last node)."""
        i = int(node_index) % self.n_nodes
        if i not in self.phi_markers:
            self.phi_markers[i] = int(mbs.AddMarker(eii.MarkerNodeCoordinate(
                nodeNumber=self.torsion_node, coordinate=2 * i)))
        return self.phi_markers[i]

    def position_marker(self, mbs, node_index):
        """MarkerNodePosition of a cable node (new marker)."""
        return int(mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=self.cable.nodes[node_index])))

    def phi_index(self, mbs, node_index):
        """Global ODE2 index of phi_i (after Assemble)."""
        return int(mbs.GetNodeODE2Index(self.torsion_node)) + 2 * (int(node_index) % self.n_nodes)

    def ltg(self, mbs):
        """Object-local -> global ODE2 index map of the torsion object (after Assemble)."""
        return np.asarray(mbs.systemData.GetObjectLTGODE2(self.torsion_object), int)

    def object_coordinates(self, mbs, q=None, configuration=None):
        """Object-local displacements (8n,) from a global ODE2 vector q or the system state."""
        if q is None:
            cfg = exu.ConfigurationType.Current if configuration is None else configuration
            q = mbs.systemData.GetODE2Coordinates(configuration=cfg)
        return np.asarray(q, float)[self.ltg(mbs)]

    def coordinates(self, mbs, q=None, configuration=None):
        """(n, 8) absolute coordinates [r, phi, r', phi'] (exuhoist order) of a state vector q
        (global ODE2, displacements) or of mbs.systemData (default: current configuration)."""
        x = self.object_coordinates(mbs, q, configuration) + self.coupling.ref
        return x[self.coupling.perm].reshape(self.n_nodes, 8)

    def velocities(self, mbs, q_t=None, configuration=None):
        """(n, 8) time derivatives in exuhoist order from a global q_t or the system state."""
        if q_t is None:
            cfg = exu.ConfigurationType.Current if configuration is None else configuration
            q_t = mbs.systemData.GetODE2Coordinates_t(configuration=cfg)
        return np.asarray(q_t, float)[self.ltg(mbs)][self.coupling.perm].reshape(self.n_nodes, 8)

    def global_vector(self, mbs, coords, q_template=None):
        """Global ODE2 displacement vector with the rope part set from (n, 8) absolute coords."""
        q = (np.array(mbs.systemData.GetODE2Coordinates(), float) if q_template is None
             else np.array(q_template, float))
        x = np.empty(self.coupling.n)
        x[self.coupling.perm] = np.asarray(coords, float).ravel()
        q[self.ltg(mbs)] = x - self.coupling.ref
        return q

    def section_forces(self, mbs, q=None, Q_a=None):
        """(s_gauss, N, M_t) at the Gauss points: N = Q_a eps + Q_bc tau, M_t = Q_bc eps + Q_d tau."""
        c = self.coupling
        e, t = c.section_strains(self.object_coordinates(mbs, q))
        if Q_a is None:
            Q_a = mbs.GetObjectParameter(self.cable.objects[0], "axialStiffness")
        s_g = self.node_s[:-1, None] + c.xi[None, :] * c.le[:, None]
        return s_g, Q_a * e + c.Q_bc * t, c.Q_bc * e + c.Q_d * t


def _node_mean(v0, v1):
    """Node values from element end values v0 (xi = 0), v1 (xi = 1), each (ne,): ends as they
    are, inner nodes the mean of the two adjacent element ends (tau jumps between C1 elements)."""
    out = np.empty(v0.size + 1)
    out[0], out[-1] = v0[0], v1[-1]
    out[1:-1] = 0.5 * (v1[:-1] + v0[1:])
    return out


def _inverse(perm):
    inv = np.empty_like(perm)
    inv[perm] = np.arange(perm.size)
    return inv


def add_balance_rope(mbs, element_lengths, section, initial_coordinates, *, g=9.81,
                     reference_coordinates=None, initial_velocities=None,
                     strain_relative_to_reference=0.0, n_gauss=5, jacobian_format="csr",
                     mass_update=None, mass="split", show=True, element="cable", motion=None):
    """Add the ANCF16LC balance rope (module docstring) to ``mbs``.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system the rope's items are added to.
    element_lengths : array_like, shape (ne,)
        Element arc lengths [m].
    section : RopeSection
        The section coefficients (exuhoist/model/section.py: Q_a [N], Q_b, Q_c [N m],
        Q_d [N m^2], EI [N m^2], rho [kg/m], J_m [kg m] or None for rho d^2/16 with
        d = 40 mm, zeta_B [s]); ``RopeSection.from_scenario(sc)`` reads a scenario's.
    initial_coordinates : array_like, shape (n, 8)
        Absolute nodal [r, phi, r', phi'] (exuhoist order) of the initial state.
    g : float, default 9.81
        Gravity [m/s^2], acting along -g e_Y.
    reference_coordinates : array_like, shape (n, 8), default None
        The cable nodes' reference (None: = initial_coordinates); stress free when
        strain_relative_to_reference = 1. The torsion reference is 0 (the coupling/torsion
        energy is always measured from the absolute eps = 0, tau = 0).
    initial_velocities : array_like, shape (n, 8), default None
        Initial nodal velocities in the same order (None: zeros).
    strain_relative_to_reference : float, default 0.0
        The cable elements' strainIsRelativeToReference (1: the reference is stress free).
    n_gauss : int, default 5
        Gauss points of the torsion object (the cable uses Exudyn's own rules).
    jacobian_format : {'csr', 'container', 'dense'}, default 'csr'
        The torsion object's Jacobian as handed to Exudyn: scipy CSR, an Exudyn
        MatrixContainer or a dense array.
    mass_update : {'iteration', 'step', 'constant'} or None, default None
        When the rotary mass M_rot is evaluated (module docstring). None: 'iteration' for
        element 'cable' (M_rot exact at every Newton iterate: energy-consistent at
        rho_inf = 1), 'step' for element 'kernel' (M_rot and the moving mesh's translational
        mass once per step, at the predictor).
    mass : {'split', 'callback'}, default 'split'
        The rotary mass with mass_update 'step' or 'iteration'. 'split': constant massMatrix
        M0 = M_rot(q0) and the remainder (M_rot(q) - M0) q_tt in the force callback
        (plugin/split_mass.py), so that Exudyn keeps the system mass matrix constant; call
        ``rebase_rotary_mass`` before re-initialising a solver after a remesh or a chart
        switch. 'callback': massMatrixUserFunction; Exudyn re-assembles the system mass
        matrix at every residual evaluation. The same residual either way.
    show : bool, default True
        Exudyn's renderer draws the cable elements (element 'cable').
    element : {'cable', 'kernel'}, default 'cable'
        'cable': Exudyn's ObjectANCFCable per element + the torsion object. 'kernel': the
        whole rope in one object (plugin/rope_element.py): the same discretisation on a fixed
        mesh, and the axially moving mesh ``motion``; split mass only.
    motion : moving_mesh.MeshMotion, default None
        The axially moving mesh (element 'kernel' only), whose mesh has these element
        lengths; None: a fixed mesh.

    Returns
    -------
    BalanceRopeItems
        The rope's Exudyn items (cable nodes and elements, torsion node and object) and its
        ``coupling`` (TorsionCoupling; RopeElement for element 'kernel').

    Raises
    ------
    TypeError
        When section is not a RopeSection.
    ValueError
        For an unknown element, mass or mass_update, a motion without element 'kernel',
        mass_update 'constant' with element 'kernel', or coordinates of another node count
        than the element lengths give.
    """
    if not isinstance(section, RopeSection):
        raise TypeError(f"add_balance_rope takes a RopeSection (exuhoist.model.section), got "
                        f"{type(section).__name__}; RopeSection.from_scenario(sc) gives a "
                        f"scenario's")
    mass_update = _checked_options(element, mass, mass_update, motion, n_gauss,
                                   jacobian_format, strain_relative_to_reference)
    start = _RopeStart.of(element_lengths, initial_coordinates, reference_coordinates,
                          initial_velocities)
    if element == "kernel":
        return _add_rope_object(mbs, start, section, g, mass_update, motion)
    return _add_cable_rope(mbs, start, section, g, strain_relative_to_reference, n_gauss,
                           jacobian_format, mass_update, mass, show,
                           initial_velocities is not None)


def _checked_options(element, mass, mass_update, motion, n_gauss, jacobian_format,
                     strain_relative_to_reference):
    """The mass_update in use (None: 'step' for element 'kernel', else 'iteration'), after
    refusing what the element does not take (ValueError)."""
    if mass_update is None:
        mass_update = "step" if element == "kernel" else "iteration"
    if element == "kernel":
        # the whole-rope object has one form of these: refuse others instead of ignoring them
        fixed = dict(mass=(mass, "split"), n_gauss=(n_gauss, 5),
                     jacobian_format=(jacobian_format, "csr"),
                     strain_relative_to_reference=(strain_relative_to_reference, 0.0))
        other = [f"{k}={v!r}" for k, (v, default) in fixed.items() if v != default]
        if other:
            raise ValueError(f"add_balance_rope(element='kernel') takes no {', '.join(other)}: "
                             "the whole-rope object has the split mass, 5 Gauss points, CSR "
                             "Jacobians and strains from the unstretched state; use "
                             "element='cable' (with a moving mesh off: moving_mesh=False)")
        if mass_update not in ("iteration", "step"):
            raise ValueError(f"element='kernel' takes mass_update 'iteration' or 'step', got "
                             f"{mass_update!r}")
        return mass_update
    if element != "cable":
        raise ValueError(f"element must be 'cable' or 'kernel', got {element!r}")
    if motion is not None:
        raise ValueError("a moving mesh needs element='kernel'")
    if mass not in ("split", "callback"):
        raise ValueError(f"mass must be 'split' or 'callback', got {mass!r}")
    if mass_update not in ("iteration", "step", "constant"):
        raise ValueError(f"mass_update must be 'iteration', 'step' or 'constant', got {mass_update!r}")
    return mass_update


@dataclass
class _RopeStart:
    """Element lengths (ne,) and the (n, 8) initial, reference and velocity coordinates
    (exuhoist order) of a rope to build, with the torsion object's reference ``ref``
    (object-local: the cable nodes' (r, r') reference, then zeros for phi, phi')."""
    le: np.ndarray
    X0: np.ndarray
    R0: np.ndarray
    V0: np.ndarray

    @classmethod
    def of(cls, element_lengths, initial_coordinates, reference_coordinates,
           initial_velocities):
        le = np.asarray(element_lengths, float).ravel()
        nn = le.size + 1
        X0 = np.asarray(initial_coordinates, float)
        if X0.size != 8 * nn:
            raise ValueError(f"initial_coordinates: {8 * nn} numbers (n = {nn} nodes times 8) "
                             f"for {le.size} elements, got {X0.size}")
        X0 = X0.reshape(nn, 8)
        R0 = (X0 if reference_coordinates is None
              else np.asarray(reference_coordinates, float).reshape(nn, 8))
        V0 = (np.zeros((nn, 8)) if initial_velocities is None
              else np.asarray(initial_velocities, float).reshape(nn, 8))
        return cls(le, X0, R0, V0)

    @property
    def nn(self):
        return self.le.size + 1

    @property
    def ref(self):
        return np.concatenate([self.R0[:, [0, 1, 2, 4, 5, 6]].ravel(), np.zeros(2 * self.nn)])

    def object_displacements(self, perm):
        """Object-local initial displacements (x0 in the object's order minus ``ref``)."""
        return np.asarray(self.X0.ravel(), float)[_inverse(perm)] - self.ref

    def add_torsion_node(self, mbs):
        """The NodeGenericODE2 of the 2 n torsion coordinates (phi_i, phi'_i), node-major."""
        nn = self.nn
        return int(mbs.AddNode(eii.NodeGenericODE2(
            numberOfODE2Coordinates=2 * nn, referenceCoordinates=[0.0] * (2 * nn),
            initialCoordinates=list(self.X0[:, [3, 7]].ravel()),
            initialCoordinates_t=list(self.V0[:, [3, 7]].ravel()))))

    def items(self, cable, tn, obj, coupling):
        return BalanceRopeItems(cable=cable, torsion_node=tn, torsion_object=obj,
                                coupling=coupling, element_lengths=self.le,
                                node_s=np.concatenate([[0.0], np.cumsum(self.le)]))


def _add_cable_rope(mbs, start, section, g, strain_relative_to_reference, n_gauss,
                    jacobian_format, mass_update, mass, show, with_velocities):
    """add_balance_rope(element='cable'): Exudyn's cable elements + the torsion object."""
    sec, le, X0, R0, V0 = section, start.le, start.X0, start.R0, start.V0
    J_m = sec.rotary_inertia
    cable = add_cable(mbs, le, R0[:, 0:3], R0[:, 4:7], sec.rho, sec.Q_a, sec.EI,
                      axial_damping=sec.zeta_B * sec.Q_a, bending_damping=sec.zeta_B * sec.EI,
                      gravity=(0.0, -g, 0.0), strain_relative_to_reference=strain_relative_to_reference,
                      initial_positions=X0[:, 0:3], initial_slopes=X0[:, 4:7], show=show)
    if with_velocities:
        for i, nd in enumerate(cable.nodes):
            mbs.SetNodeParameter(nd, "initialVelocities", list(V0[i, [0, 1, 2, 4, 5, 6]]))
    tn = start.add_torsion_node(mbs)
    tc = TorsionCoupling(le, start.ref, sec.Q_bc, sec.Q_d, J_m, sec.zeta_B, n_gauss,
                         jacobian_format, mass_update)
    kw = dict(nodeNumbers=cable.nodes + [tn], forceUserFunction=tc.uf_force,
              jacobianUserFunction=tc.uf_jacobian,
              visualization=eii.VObjectGenericODE2(show=False))
    q0 = start.object_displacements(tc.perm)
    if J_m > 0 and mass_update == "constant":
        # frozen rotary mass M_rot(q0) as a constant sparse massMatrix (no per-iteration
        # callback; f_qv is still evaluated exactly in the force user function)
        kw["massMatrix"] = mass_container(tc._csr(tc.rotary_mass_blocks(q0)))
    elif J_m > 0 and mass == "split":
        tc.mass_split = True
        tc._M0 = tc._rotary_mass_data(q0)
        kw["massMatrix"] = mass_container(tc._csr_data(tc._M0))
    elif J_m > 0:
        kw["massMatrixUserFunction"] = tc.uf_mass
    obj = int(mbs.AddObject(eii.ObjectGenericODE2(**kw)))
    return start.items(cable, tn, obj, tc)


def rebase_rotary_mass(mbs, items, t=None):
    """Re-base the split rotary mass of a balance rope (add_balance_rope(mass="split")).

    M0 = M_rot of the current configuration (and, for element="kernel", the translational
    mass of the element lengths at time t), so that the remainder vanishes there. Call it
    before (re)initialising a solver at t, e.g. after a remesh or a chart switch: Exudyn's
    initial accelerations see M0 only, and a start at another time raises
    split_mass.MassBaseError. No-op for other masses.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The assembled system holding the rope.
    items : BalanceRopeItems
        What add_balance_rope returned.
    t : float, default None
        The time [s] of the solver start (None: the current configuration's time).

    Returns
    -------
    None
    """
    tc = items.coupling
    if not tc.mass_split:
        return
    if isinstance(tc, RopeElement):
        tc.rebase_mass(mbs, items.torsion_object, items.object_coordinates(mbs), t)
    else:
        tc.rebase_mass(mbs, items.torsion_object, items.object_coordinates(mbs))
    tc.mass_base_time = float(mbs.systemData.GetTime(exu.ConfigurationType.Current)
                              if t is None else t)


def _add_rope_object(mbs, start, section, g, mass_update, motion):
    """add_balance_rope(element='kernel'): NodePointSlope1 nodes, the torsion node and ONE
    ObjectGenericODE2 with the whole rope (plugin/rope_element.py)."""
    sec, le, X0, R0, V0 = section, start.le, start.X0, start.R0, start.V0
    cable = add_cable_nodes(mbs, le, R0[:, 0:3], R0[:, 4:7], X0[:, 0:3], X0[:, 4:7],
                            V0[:, [0, 1, 2, 4, 5, 6]])
    tn = start.add_torsion_node(mbs)
    tc = RopeElement(le, start.ref, sec.Q_a, sec.Q_bc, sec.Q_d, sec.EI, sec.rho, g,
                     sec.rotary_inertia, sec.zeta_B, mass_update=mass_update, motion=motion)
    q0 = start.object_displacements(tc.perm)
    obj = int(mbs.AddObject(eii.ObjectGenericODE2(
        nodeNumbers=cable.nodes + [tn], forceUserFunction=tc.uf_force,
        jacobianUserFunction=tc.uf_jacobian, massMatrix=tc.initial_mass(q0),
        visualization=eii.VObjectGenericODE2(show=False))))
    return start.items(cable, tn, obj, tc)
