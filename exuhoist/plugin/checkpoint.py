"""The Exudyn backend's checkpoint: the whole state a step depends on (docs/design.md
"Checkpoints and resume"), written with the run's bookkeeping (run/driver.py) and restored
into a freshly built hoist, so that a resumed run repeats the uninterrupted one."""
from __future__ import annotations

import numpy as np
import exudyn as exu

from ..model.mesh import shifted_mesh
from ..run.driver import read_checkpoint as _read_checkpoint
from . import lu_pattern
from .adapt import set_mesh, set_moving_mesh
from .solver import mass_bases

__all__ = ["snapshot_state", "restore_state", "read_checkpoint"]


# ---------------------------------------------------------------- checkpoints (--resume)
def snapshot_state(mbs, items, t, k_out, solver=None, policy=None):
    """The state needed to continue a run from output k_out at time t (Current configuration:
    the converged step, or the remapped state right after a remesh): coordinates, velocities,
    accelerations, data coordinates, mesh, chart, RBRSD states (stick, direction, stick
    offset); with the solver its integrator state (algorithmic accelerations a_alg, the exact
    time it.currentTime, the step size it.maxStepSize, the split-mass bases M0); the Newton
    policy's state; the contact's broad-phase cache (candidate pairs and the positions they
    were found at); the kept LU analysis's growing pattern (plugin/lu_pattern.py). Everything a step depends on (docs/design.md "Checkpoints and resume"), so that a resumed
    run repeats the uninterrupted one."""
    import json
    sd = mbs.systemData
    cur = exu.ConfigurationType.Current
    devs = [d for d in (items.rbrsd_left, items.rbrsd_right)]
    snap = dict(t=float(t), k_out=int(k_out),
                q=np.array(sd.GetODE2Coordinates(configuration=cur), float),
                q_t=np.array(sd.GetODE2Coordinates_t(configuration=cur), float),
                q_tt=np.array(sd.GetODE2Coordinates_tt(configuration=cur), float),
                data=np.array(sd.GetDataCoordinates(configuration=cur), float),
                element_lengths=np.asarray(items.mesh.element_lengths, float).copy(),
                psi=float(items.balance_rope.coupling.psi),
                stick=np.array([1.0 if d is None or d.stick else 0.0 for d in devs]),
                direction=np.array([1.0 if d is None else d.direction for d in devs]),
                stick_offset=np.array([0.0 if d is None else
                                       float(mbs.GetObjectParameter(d.constraint, "offset"))
                                       for d in devs]),
                **_motion_snapshot(items))
    if solver is not None:
        snap.update(a_alg=np.asarray(solver.GetAAlgorithmic(), float).copy(),
                    t_solver=float(solver.it.currentTime), max_step=float(solver.it.maxStepSize),
                    **mass_bases(items))
    if policy is not None:
        snap["newton_policy"] = np.array(json.dumps(policy.state()))
    if items.contact is not None:
        snap.update(items.contact.contact.broad_phase_state())
    snap.update(lu_pattern.snapshot(items))
    return snap


def _motion_snapshot(items):
    """The moving mesh's reference, if any: node material coordinates, element and part
    lengths and part counts as they are (a mesh rebuilt from the nodes alone differs in the
    last bits, and with it every step after a resume), the coarse length and c_ref."""
    motion = getattr(items.balance_rope.coupling, "motion", None)
    if motion is None:
        return {}
    m = motion.mesh
    return dict(motion_node_s=np.asarray(m.node_s, float).copy(),
                motion_parts=np.asarray(m.part_elements, int),
                motion_element_lengths=np.asarray(m.element_lengths, float).copy(),
                motion_part_lengths=np.asarray(m.part_lengths, float),
                motion_coarse=float(motion.coarse), motion_c_ref=float(motion.c_ref),
                **items.balance_rope.coupling.motion_cache())


def _restore_motion(items, snap):
    """The moving mesh of a checkpoint (the hoist built with moving_mesh=True)."""
    from ..model.mesh import BalanceRopeMesh
    from ..model.moving_mesh import MeshMotion, pattern_weights
    br = items.balance_rope
    motion = br.coupling.motion
    if motion is None or "motion_node_s" not in snap:
        raise ValueError("resume: the checkpoint and the rebuilt hoist disagree on the moving "
                         "mesh")
    s = np.asarray(snap["motion_node_s"], float)
    n = tuple(int(k) for k in snap["motion_parts"])
    if s.size != motion.mesh.n_nodes or sum(n) != motion.mesh.n_elements:
        raise ValueError("resume: the checkpoint's moving mesh does not fit the scenario's mesh")
    le = np.asarray(snap.get("motion_element_lengths", np.diff(s)), float)
    part = np.repeat(np.arange(9), n)
    lengths = (tuple(float(x) for x in snap["motion_part_lengths"])
               if "motion_part_lengths" in snap else
               tuple(float(le[part == k].sum()) for k in range(9)))
    m = BalanceRopeMesh(element_lengths=le, node_s=s, element_part=part, part_lengths=lengths,
                        part_elements=n)
    new = MeshMotion(m, pattern_weights(m), motion.travel, float(snap["motion_c_ref"]),
                     float(snap.get("motion_coarse", motion.coarse)))
    br.coupling.set_motion(new)
    br.coupling.set_motion_cache(snap)
    set_moving_mesh(items, new.mesh_at(float(snap["t"])))


def read_checkpoint(run_dir):
    """(snapshot dict, meta dict, partial Solution) of a run folder written by simulate(out_dir=)
    (an interrupted run: solution.partial.npz; a finished one: solution.npz). Raises
    FileNotFoundError / ValueError with the reason when the folder cannot be resumed."""
    return _read_checkpoint(
        run_dir, arrays=("q", "q_t", "q_tt", "a_alg", "data", "element_lengths", "stick",
                         "direction"),
        meta_keys=("t_end", "h", "output_interval", "remeshes", "counts", "next_check",
                   "next_save", "wall_integration", "rbrsd_switches", "loop_following",
                   "remesh_interval"),
        same_size=("q", "q_t", "q_tt", "a_alg"))




def restore_state(mbs, items, snap, state):
    """Put an assembled, freshly built hoist into the state of a checkpoint (its arrays
    ``snap`` and its run_loop.RunState): the mesh after the recorded remesh shifts (or the
    moving mesh), the coordinates, velocities and data coordinates, the RBRSD states."""
    sd = mbs.systemData
    if snap["q"].size != sd.ODE2Size():
        raise ValueError(f"resume: checkpoint has {snap['q'].size} coordinates, the hoist built "
                         f"from its scenario {sd.ODE2Size()}")
    if state.settings.get("moving_mesh"):
        _restore_motion(items, snap)
    else:
        K = int(sum(int(r["k"]) for r in state.remeshes))
        m = shifted_mesh(items.mesh, K) if K else items.mesh
        le = np.asarray(snap["element_lengths"], float)
        if m.element_lengths.shape != le.shape or np.max(np.abs(m.element_lengths - le)) > 1e-9:
            raise ValueError("resume: the checkpoint's mesh is not the scenario's mesh shifted by "
                             f"the recorded remeshes (k = {K}); was the scenario changed?")
        set_mesh(mbs, items, m)
    items.balance_rope.coupling.set_chart(float(snap.get("psi", 0.0)))
    mbs.Assemble()
    for cfg in (exu.ConfigurationType.Initial, exu.ConfigurationType.Current):
        sd.SetODE2Coordinates(list(snap["q"]), configuration=cfg)
        sd.SetODE2Coordinates_t(list(snap["q_t"]), configuration=cfg)
        if snap["data"].size:
            sd.SetDataCoordinates(list(snap["data"]), configuration=cfg)
    items.cache.clear()
    offsets = snap.get("stick_offset", np.full(2, np.nan))
    for d, st, dr, off in zip((items.rbrsd_left, items.rbrsd_right), snap["stick"],
                              snap["direction"], offsets):
        if d is not None:
            d.invalidate()
            d.set_stick(mbs, bool(st), direction=float(dr))
            if np.isfinite(off):          # the stick position (position-level constraint)
                mbs.SetObjectParameter(d.constraint, "offset", float(off))
    if items.contact is not None and "contact_pairs" in snap:
        items.contact.contact.set_broad_phase_state(snap)
    lu_pattern.restore(items, snap)
