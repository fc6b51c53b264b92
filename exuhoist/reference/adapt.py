"""Changes of the reference balance rope's discretisation at an output (loop-following remesh,
chart switch) and the consistent accelerations they and the trip's acceleration jumps use."""
from __future__ import annotations

import time

import numpy as np

from ..model.kinematics import choose_chart, remap_chart, singular_distance
from ..model.mesh import fine_part_centre, loop_coordinate, shift_and_remap, shift_plan
from ..results.records import ChartSwitch, RemeshRecord

__all__ = ["remesh_loop_following", "switch_chart", "consistent_acceleration",
           "cross_acceleration_jump"]


# ---------------------------------------------------------------------- loop following
def remesh_loop_following(S, ga, *, acceleration="remap", force=False, k=None):
    """Loop-following remesh of the reference system S with integrator ga at its current time.

    k = shift_plan(S.mesh, loop_coordinate(...)) (or the given k); if k != 0 the part
    pattern moves by sign(k) one coarse element at a time (mesh.shifted_mesh; each one-element
    shift refines exactly at the front of the loop and coarsens in the straight rope behind
    it), the balance-rope q, v and the integrator's acc and algorithmic a are remapped
    (mesh.remap, Hermite evaluation: exact at common nodes and where the new mesh refines),
    the element chain is rebuilt (HoistSystem.set_balance_rope_mesh) and the integrator
    continues. acceleration="remap" (default): acc and a remapped like q and v, lam and the
    friction state kept (no restart transient: the remapped fields are the old ones wherever
    the mesh refines); "consistent": restart with the consistent (acc, lam, stuck lam_T) of
    the remapped (q, v) on the new mesh, a = acc.
    Returns None (no shift) or a records.RemeshRecord: energies = balance-rope strain +
    kinetic, attachment forces (2,) = the Y multipliers of the attachment constraints from the
    consistent acceleration problem (the force of the balance rope on each conveyance)."""
    if acceleration not in ("remap", "consistent"):
        raise ValueError("acceleration must be 'remap' or 'consistent'")
    wall0 = time.perf_counter()
    iB, nn = S.iB, S.el.n_nodes
    q, v = ga.q.copy(), ga.v.copy()
    s_loop = loop_coordinate(S.mesh.length, q[S.i_endL[1]], q[S.i_endR[1]])
    if k is None:
        k = shift_plan(S.mesh, s_loop)
    if k == 0 and not force:
        return None
    t = ga.t
    stick = ga.friction_state == 0
    el0 = S.el
    E0 = el0.strain_energy(q[iB]) + el0.kinetic_energy(q[iB], v[iB])
    _, lam0, _ = consistent_acceleration(S, q, v, t, ga.lam_T, stick)
    old = S.mesh
    fields = np.stack([q[iB], v[iB], ga.acc[iB], ga.a[iB]]).reshape(4, nn, 8)
    step_mesh, fields = shift_and_remap(old, fields, k)
    fields = fields.reshape(4, -1)
    q[iB], v[iB] = fields[0], fields[1]
    S.set_balance_rope_mesh(step_mesh)
    el1 = S.el
    E1 = el1.strain_energy(q[iB]) + el1.kinetic_energy(q[iB], v[iB])
    acc1, lam1, lamT1 = consistent_acceleration(S, q, v, t, ga.lam_T, stick)
    if acceleration == "remap":
        acc, a = ga.acc.copy(), ga.a.copy()
        acc[iB], a[iB] = fields[2], fields[3]
        ga.set_state(t, q, v, acc, a=a, lam=ga.lam)
    elif acceleration == "consistent":
        ga.set_state(t, q, v, acc1, a=acc1.copy(), lam=lam1)
        ga.lam_T = lamT1
    ga.reset_factorisation()            # the iteration matrix belongs to the old mesh
    rec = RemeshRecord(t=float(t), k=int(k), s_loop=float(s_loop), energy_before=float(E0),
                       energy_after=float(E1), attachment_force_before=lam0[[3, 6]],
                       fine_part_centre_after=fine_part_centre(step_mesh))
    rec.restarted(lam1[[3, 6]], wall=time.perf_counter() - wall0)
    return rec


def switch_chart(S, ga, psi=None):
    """Move the balance rope's frame to another chart (kinematics.py "Charts") at the
    integrator's current time, if a node tangent came within 37 degrees (asin 0.6) of the current chart's
    singular axis (kinematics.choose_chart; or to the given psi). q, v are carried over by
    kinematics.remap_chart and the integrator restarts with the consistent (acc, lam, stuck
    lam_T) of the new chart. Returns None or a records.ChartSwitch."""
    if psi is False:
        return None
    iB, nn = S.iB, S.el.n_nodes
    q, v = ga.q.copy(), ga.v.copy()
    X, V = q[iB].reshape(nn, 8), v[iB].reshape(nn, 8)
    psi0 = S.el.psi
    if psi is None:
        psi = choose_chart(X[:, 4:7], psi0)
        if psi is None:
            return None
    t = ga.t
    stick = ga.friction_state == 0
    E0 = S.el.strain_energy(q[iB]) + S.el.kinetic_energy(q[iB], v[iB])
    _, lam0, _ = consistent_acceleration(S, q, v, t, ga.lam_T, stick)
    Xn, Vn = remap_chart(X, V, S.mesh.element_lengths, psi0, psi)
    q[iB], v[iB] = Xn.ravel(), Vn.ravel()
    S.set_chart(psi)
    E1 = S.el.strain_energy(q[iB]) + S.el.kinetic_energy(q[iB], v[iB])
    acc1, lam1, lamT1 = consistent_acceleration(S, q, v, t, ga.lam_T, stick)
    ga.set_state(t, q, v, acc1, a=acc1.copy(), lam=lam1)
    ga.lam_T = lamT1
    ga.reset_factorisation()
    rec = ChartSwitch(t=float(t), psi_from=float(psi0), psi_to=float(psi),
                      distance_before=float(np.min(singular_distance(X[:, 4:7], psi0))),
                      distance_after=float(np.min(singular_distance(X[:, 4:7], psi))),
                      energy_before=float(E0), energy_after=float(E1),
                      attachment_force_before=lam0[[3, 6]])
    rec.restarted(lam1[[3, 6]])
    return rec


def consistent_acceleration(S, q, v, t, lamT, stick=None):
    """Consistent (acc, lam, lam_T) for given friction states: slipping ends carry the known
    torque lamT, stuck ends (mask ``stick``) have zero twist acceleration and a reaction torque:
    [M G^T W_s^T; G 0 0; W_s 0 0] [acc; lam; -lam_s] = [-f + W_T^T lamT_slip; c; 0]."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    stick = np.zeros(len(S.i_twist), bool) if stick is None else np.asarray(stick, bool)
    lamT = np.where(stick, 0.0, lamT)
    M = S.mass(q, t)
    rhs_q = -S.force(q, v, t)
    rhs_q[S.i_twist] += lamT
    idx = S.i_twist[stick]
    Ws = sp.csr_matrix((np.ones(idx.size), (np.arange(idx.size), idx)), shape=(idx.size, S.n))
    Gall = sp.vstack([S.B, Ws]).tocsr()
    A = sp.bmat([[M, Gall.T], [Gall, None]], format="csc")
    x = spla.splu(A).solve(np.concatenate([rhs_q, S.constraint_acc_rhs(q, v, t),
                                           np.zeros(idx.size)]))
    lamT = lamT.copy()
    lamT[stick] = -x[S.n + S.m:]
    return x[:S.n], x[S.n:S.n + S.m], lamT


def cross_acceleration_jump(S, ga, t):
    """Carry the integrator across a jump of the trip's acceleration at t (a step has just
    ended on t with the left-limit forcing): add to acc_n, a_n, lam and the stuck friction
    torques the jumps that the forcing's jump causes at the current (q, v) and friction states,
    i.e. the differences of the consistent values for the right and left limits. Keeping the
    left-limit acc_n / a_n costs an O(h) velocity error (measured on the small trip: order 1
    instead of 2 after the jump); a full restart with consistent accelerations would instead
    wake the stiff, light torsional modes that generalized-alpha damps numerically."""
    stick = ga.friction_state == 0
    S.time_side = -1
    try:
        accL, lamL, lamTL = consistent_acceleration(S, ga.q, ga.v, t, ga.lam_T, stick)
    finally:
        S.time_side = 0
    accR, lamR, lamTR = consistent_acceleration(S, ga.q, ga.v, t, ga.lam_T, stick)
    d = accR - accL
    lamT = ga.lam_T + np.where(stick, lamTR - lamTL, 0.0)
    ga.set_state(t, ga.q, ga.v, ga.acc + d, a=ga.a + d, lam=ga.lam + (lamR - lamL))
    ga.lam_T = lamT
