"""Changes of the balance rope's discretisation between two SolveSteps calls: the
loop-following remesh, the re-split of the axially moving mesh and the switch of the frame's
chart. Each writes the carried-over state to the Initial configuration; the caller restarts
the solver (plugin/solver.py)."""
from __future__ import annotations

import numpy as np
import exudyn as exu

from ..model.kinematics import choose_chart, remap_chart, remap_chart_accelerations, singular_distance
from ..model.mesh import loop_coordinate, shift_and_remap, shift_plan
from ..results.records import ChartSwitch, RemeshRecord
from .measure import attachment_forces, rope_energy

__all__ = ["remesh_loop_following", "resplit_moving_mesh", "switch_chart", "set_mesh",
           "set_moving_mesh"]


def remesh_loop_following(mbs, items, t, k=None):
    """Loop-following remesh of the Exudyn hoist at time t (between SolveSteps calls).

    k from the current attachment heights (mesh.loop_coordinate; or the given k);
    if k != 0: the pattern moves by sign(k) one coarse element at a time (mesh.shifted_mesh,
    mesh.remap of the absolute (r, phi, r', phi') and of the velocities), the cables'
    'length' parameters and the torsion object's operators (TorsionCoupling.
    set_element_lengths) are updated and the system is re-assembled; the remapped state is
    written to the Initial configuration (displacements = absolute - the unchanged node
    reference coordinates) together with the unchanged hoisting-rope / conveyance / torsion
    coordinates. The caller re-initialises the solver from it (a consistent restart: Exudyn's
    generalized-alpha computes the initial accelerations of the remapped state).
    Returns None or a records.RemeshRecord, as reference.run.remesh_loop_following (energy: strain +
    kinetic on the reference element chain; attachment force: the Y multipliers of the
    attachment constraints, before = last converged step, after = filled in by simulate() from
    the restarted solver's initial (consistent) multipliers)."""
    br = items.balance_rope
    X, V = br.coordinates(mbs), br.velocities(mbs)
    s_loop = loop_coordinate(items.mesh.length, X[0, 1], X[-1, 1])
    if k is None:
        k = shift_plan(items.mesh, s_loop)
    if k == 0:
        return None
    E0 = rope_energy(mbs, items, X, V)
    F0 = attachment_forces(mbs, items)
    m, (Xn, Vn) = shift_and_remap(items.mesh, np.stack([X, V]), k)
    set_mesh(mbs, items, m)
    _write_rope_state(mbs, items, Xn, Vn, assemble=True)
    E1 = rope_energy(mbs, items, Xn, Vn)
    # attachment_force_after / force_jump: filled in by simulate() after the solver restart
    return RemeshRecord(t=float(t), k=int(k), s_loop=float(s_loop), energy_before=E0,
                        energy_after=E1, attachment_force_before=F0)


def resplit_moving_mesh(mbs, items, t, accelerations=()):
    """Re-split the axially moving mesh (moving_mesh.resplit) at time t when its transition
    elements have changed by half a coarse element; None or a records.RemeshRecord
    (k = +1 / -1, s_loop NaN; energy on the mesh at t before and after).

    accelerations: global ODE2 vectors (the solver's q_tt and algorithmic a_alg) whose rope
    rows are carried to the re-split mesh in place, as the coordinates (mesh.remap: the old
    cubic field at the new nodes; the pattern's nodes keep theirs), for a restart that
    continues with them (solver.start_solver(accelerations=...)). Accelerations solved for
    anew on the re-split mesh are not those of the motion: the remapped state's strain field
    differs from the old one at the pattern's first element by the remap's interpolation
    error, and the stiff, light axial and torsion modes answer that with accelerations of
    1e2-1e3 on the slopes, which generalized-alpha damps only by rho_inf per step and which
    make the modified Newton of the next steps diverge. At the new node the carried
    accelerations are the old field's along the mesh there, not its material ones (the
    velocities are: moving_mesh.resplit), a difference of the order of the convective terms
    of one node."""
    from ..model.mesh import remap
    from ..model.moving_mesh import resplit, resplit_due
    br = items.balance_rope
    motion = br.coupling.motion
    k = resplit_due(motion, t)
    if k == 0:
        return None
    X, V = br.coordinates(mbs), br.velocities(mbs)
    m0 = motion.mesh_at(t)
    items.mesh = m0
    items.cache["t_energy"] = t
    E0 = rope_energy(mbs, items, X, V)
    F0 = attachment_forces(mbs, items)
    new, Xn, Vn = resplit(motion, t, X, V, k)
    _remap_rope_rows(mbs, items, accelerations, lambda A: remap(m0, A, new.mesh))
    br.coupling.set_motion(new)
    set_moving_mesh(items, new.mesh)
    _write_rope_state(mbs, items, Xn, Vn, assemble=False)
    items.cache["t_energy"] = t
    E1 = rope_energy(mbs, items, Xn, Vn)
    return RemeshRecord(t=float(t), k=int(k), s_loop=float(np.nan), energy_before=E0,
                        energy_after=E1, attachment_force_before=F0)


def set_moving_mesh(items, m):
    """Bookkeeping of the current mesh m of a moving-mesh hoist (no Exudyn parameters)."""
    br = items.balance_rope
    br.element_lengths = m.element_lengths.copy()
    br.node_s = m.node_s.copy()
    br.cable.element_lengths = m.element_lengths.copy()
    top = items.owner or items              # a rope of a set: the set's contact object
    if top.contact is not None:
        top.contact.contact.set_arc(_contact_arcs(top))
    items.mesh = m


def switch_chart(mbs, items, t, psi=None, accelerations=()):
    """Move the balance rope's frame to another chart (kinematics.py "Charts") at time t
    (between SolveSteps calls), if the current one comes within 37 degrees (asin 0.6) of a tangent.

    psi None: kinematics.choose_chart over the node slopes (None = no switch); the phi
    coordinates and rates are carried over (kinematics.remap_chart: positions and slopes
    unchanged, the twist tau kept at the nodes), the torsion object evaluates in the new chart
    (TorsionCoupling.set_chart) and the state is written to the Initial and Current
    configurations; the caller restarts the solver, as after a remesh. Returns None or a
    records.ChartSwitch (attachment_force_after filled in by simulate() after the restart).
    accelerations: global ODE2 acceleration vectors (the solver's q_tt and algorithmic a_alg)
    whose rope rows are carried to the new chart with the state
    (kinematics.remap_chart_accelerations), in place, for a restart that continues with them
    (start_solver(accelerations=...)) instead of solving for initial accelerations: the
    remapped twist field differs from the old one between the nodes by the interpolation
    error of the chart offset, and the rope's stiff, light torsion answers that with
    accelerations of 1e4-1e6 m/s^2 on the slopes, which a generalized-alpha start from them
    turns into a diverging first Newton step."""
    if psi is False:
        return None
    br = items.balance_rope
    tc = br.coupling
    X, V = br.coordinates(mbs), br.velocities(mbs)
    if psi is None:
        psi = choose_chart(X[:, 4:7], tc.psi)
        if psi is None:
            return None
    psi0 = tc.psi
    items.cache["t_energy"] = t
    d0 = float(np.min(singular_distance(X[:, 4:7], psi0)))
    E0 = rope_energy(mbs, items, X, V)
    F0 = attachment_forces(mbs, items)
    le = items.mesh.element_lengths
    Xn, Vn = remap_chart(X, V, le, psi0, psi)
    _remap_rope_rows(mbs, items, accelerations,
                     lambda A: remap_chart_accelerations(X, V, A, le, psi0, psi))
    tc.set_chart(psi)
    _write_rope_state(mbs, items, Xn, Vn, assemble=False)
    items.cache["t_energy"] = t
    E1 = rope_energy(mbs, items, Xn, Vn)
    return ChartSwitch(t=float(t), psi_from=float(psi0), psi_to=float(psi), distance_before=d0,
                       distance_after=float(np.min(singular_distance(X[:, 4:7], psi))),
                       energy_before=E0, energy_after=E1, attachment_force_before=F0)


def _remap_rope_rows(mbs, items, vectors, remap_nodal):
    """Replace the balance rope's rows of each global ODE2 vector (in place) by
    remap_nodal(A) of its nodal (n, 8) array A (exuhoist order)."""
    br = items.balance_rope
    ltg, perm, n = br.ltg(mbs), br.coupling.perm, br.n_nodes
    for arr in vectors:
        x = np.asarray(arr, float)[ltg]
        x[perm] = np.asarray(remap_nodal(x[perm].reshape(n, 8)), float).ravel()
        arr[ltg] = x


def _write_rope_state(mbs, items, Xn, Vn, assemble):
    """Write the balance rope's absolute state Xn, Vn ((n, 8), exuhoist order) with the other
    coordinates unchanged to the Initial and Current configurations (after an Assemble if the
    parameters changed) and clear the state caches; the solver is then re-initialised."""
    br = items.balance_rope
    sd = mbs.systemData
    cur = exu.ConfigurationType.Current
    q = np.array(sd.GetODE2Coordinates(configuration=cur), float)
    qt = np.array(sd.GetODE2Coordinates_t(configuration=cur), float)
    ltg = br.ltg(mbs)
    qn = br.global_vector(mbs, Xn, q_template=q)
    qtn = qt.copy()
    x = np.empty(br.coupling.n)
    x[br.coupling.perm] = Vn.ravel()
    qtn[ltg] = x
    data = np.array(sd.GetDataCoordinates(configuration=cur), float)
    if assemble:
        mbs.Assemble()
    ini = exu.ConfigurationType.Initial
    sd.SetODE2Coordinates(list(qn), configuration=ini)
    sd.SetODE2Coordinates_t(list(qtn), configuration=ini)
    sd.SetODE2Coordinates(list(qn), configuration=cur)
    sd.SetODE2Coordinates_t(list(qtn), configuration=cur)
    if data.size:
        sd.SetDataCoordinates(list(data), configuration=ini)
        sd.SetDataCoordinates(list(data), configuration=cur)
    items.cache.clear()
    for d in (items.rbrsd_left, items.rbrsd_right):
        if d is not None:
            d.invalidate()


def set_mesh(mbs, items, m):
    """Give the balance rope of an assembled hoist the element lengths of mesh m (same element
    count): cable 'length' parameters, torsion operators, bookkeeping; the caller assembles."""
    br = items.balance_rope
    le_old = np.asarray(br.element_lengths, float)
    if br.cable.objects:                 # Exudyn's cable elements (element="cable")
        for e in np.flatnonzero(np.abs(m.element_lengths - le_old) > 1e-12):
            mbs.SetObjectParameter(br.cable.objects[e], "length", float(m.element_lengths[e]))
    br.coupling.set_element_lengths(m.element_lengths)
    br.element_lengths = m.element_lengths.copy()
    br.node_s = m.node_s.copy()
    br.cable.element_lengths = m.element_lengths.copy()
    top = items.owner or items              # a rope of a set: the set's contact object
    if top.contact is not None:
        top.contact.contact.set_arc(_contact_arcs(top))
    items.mesh = m


def _contact_arcs(items):
    """Node arc lengths of the ropes the contact object holds, rope after rope (one rope:
    its own)."""
    return np.concatenate([np.asarray(v.balance_rope.node_s, float) for v in items.views])
