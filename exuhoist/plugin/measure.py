"""What the Exudyn hoist's state says at an output: the balance rope's energy, its forces on
the conveyances, its velocities and section forces, the hoisting ropes' end tensions and the
conveyances' accelerations."""
from __future__ import annotations

import numpy as np
import exudyn as exu

from ..model.kinematics import chain_energy
from ..model.moving_mesh import node_speeds
from ..model.tension import rope_end_tensions
from ..results.sections import material_node_velocity, section_forces
from .hoisting_rope import rope_coordinates

__all__ = ["rope_energy", "attachment_forces", "attachment_force_vectors", "rope_channels",
           "section_channels"]


def rope_energy(mbs, items, X, V):
    """Balance-rope strain + translational kinetic energy of the absolute state X, V ((n, 8),
    exuhoist order) on the CURRENT mesh of items (kinematics.chain_energy: the same functional
    on both sides of a remesh, Green axial strain)."""
    br = (items.rope_scenario or items.scenario).balance_rope
    tc = items.balance_rope.coupling
    if getattr(tc, "motion", None) is not None:
        # the nodal rates are mesh rates: the kinetic energy of the material velocity field
        strain = chain_energy(X, np.zeros_like(V), items.mesh.element_lengths, br.rho, br.Q_a,
                              0.5 * (br.Q_b + br.Q_c), br.Q_d, br.EI, psi=tc.psi)
        x = np.empty(tc.n)
        v = np.empty(tc.n)
        x[tc.perm], v[tc.perm] = np.asarray(X, float).ravel(), np.asarray(V, float).ravel()
        return strain + tc.kinetic_energy(x - tc.ref, v, items.cache.get("t_energy", 0.0))
    return chain_energy(X, V, items.mesh.element_lengths, br.rho, br.Q_a, 0.5 * (br.Q_b + br.Q_c),
                        br.Q_d, br.EI, psi=tc.psi)


def attachment_forces(mbs, items):
    """(2,) Lagrange multipliers of the Y attachment constraints (left, right) in the current
    configuration: the balance rope's end force on each conveyance coupling [N]."""
    sd = mbs.systemData
    ae = np.asarray(sd.GetAECoordinates(configuration=exu.ConfigurationType.Current), float)
    out = []
    for att in (items.attachment_left, items.attachment_right):
        idx = np.asarray(sd.GetObjectLTGAE(att[1]), int)
        out.append(float(ae[idx[0]]) if idx.size else np.nan)
    return np.array(out)


def attachment_force_vectors(mbs, items):
    """(2, 3) force of all balance ropes on each conveyance at their attachments [N] (the sum
    of ``_rope_attachment_force_vectors`` over the ropes of the set)."""
    return np.sum([_rope_attachment_force_vectors(mbs, v) for v in items.views], axis=0)


def _rope_attachment_force_vectors(mbs, items):
    """(2, 3) force of the balance rope on each conveyance at its attachment [N], global X, Y, Z
    (Y up; at rest about (0, -P, 0)): the multipliers lambda of the three CoordinateConstraints
    of cable.attach_cable_end. Exudyn adds C_q^T lambda to the left-hand side, so the
    constraint pushes the rope with -C_q^T lambda: C_q = +1 on the rope's X and Z (ground
    constraints), -1 on its Y (the Y constraint couples q_C with factor -1); the rope pushes
    the conveyance back with the opposite force: (+lambda_X, -lambda_Y, +lambda_Z)."""
    sd = mbs.systemData
    ae = np.asarray(sd.GetAECoordinates(configuration=exu.ConfigurationType.Current), float)
    out = np.full((2, 3), np.nan)
    for k, att in enumerate((items.attachment_left, items.attachment_right)):
        for i, c in enumerate(att):
            idx = np.asarray(sd.GetObjectLTGAE(c), int)
            if idx.size:
                out[k, i] = (-1.0 if i == 1 else 1.0) * float(ae[idx[0]])
    return out


def rope_channels(mbs, items, t, wl, wr):
    """(sheave tensions (2,), conveyance tensions (2,), conveyance accelerations (2,)) at time t
    from the hoisting ropes' nodal w (given) and rates (exuhoist/model/tension.py), and the
    conveyances' absolute vertical accelerations, positive up: -(l_ddot + q_C_tt) (the
    conveyance hangs l(t) + q_C below the sheave)."""
    hr = items.scenario.hoisting_ropes
    sd = mbs.systemData
    qtt = np.asarray(sd.GetODE2Coordinates_tt(configuration=exu.ConfigurationType.Current), float)
    Ts, Tc, acc = np.zeros(2), np.zeros(2), np.zeros(2)
    for k, (rope, w, Qa) in enumerate(((items.rope_left, wl, hr.Q_a_left),
                                       (items.rope_right, wr, hr.Q_a_right))):
        l, l_dot, l_ddot = rope.length_function(t)
        w_t = rope_coordinates(mbs, rope, velocities=True)
        Ts[k], Tc[k] = rope_end_tensions(w, w_t, l, l_dot, Qa, hr.zeta_v)
        conv = (items.conveyance_left, items.conveyance_right)[k]
        acc[k] = -(l_ddot + qtt[mbs.GetNodeODE2Index(conv.node)])
    return Ts, Tc, acc


def section_channels(mbs, items, t, X, V, node_s):
    """The balance rope's per-node channels at time t (run/driver.py ROPE_CHANNELS) from its
    absolute state X, V ((n, 8), exuhoist order) and accelerations (the system's current
    ODE2 accelerations) on the nodes node_s: the material velocity (n, 3) and the section
    forces recovered from the element equilibrium with Exudyn's measures (results/sections.py).
    On the axially moving mesh the nodal rates are mesh rates: the velocity is V_r - s_dot r'
    and the recovery takes the mesh motion (material strain rates and accelerations). A
    rope-rope contact force at a node is split between its sides."""
    tc = items.balance_rope.coupling
    sd = mbs.systemData
    A = items.balance_rope.velocities(
        mbs, sd.GetODE2Coordinates_tt(configuration=exu.ConfigurationType.Current))
    section = (items.rope_scenario or items.scenario).balance_rope
    motion = getattr(tc, "motion", None)
    rates = None if motion is None else motion.rates(t)
    le = np.diff(np.asarray(node_s, float)) if rates is None else rates.L
    sf = section_forces(X, le, section, items.scenario.g, V=V, A=A, measures="exudyn",
                        zeta_B=tc.zeta_B, J_m=tc.J_m, psi=tc.psi, rates=rates)
    speed = None if rates is None else node_speeds(rates)
    return dict(velocity=material_node_velocity(X, V, speed), **sf.fields())
