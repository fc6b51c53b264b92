"""The NumPy backend's checkpoint: everything a generalized-alpha step depends on, so that a
resumed run repeats the uninterrupted one (docs/design.md "Checkpoints and resume")."""
from __future__ import annotations

import numpy as np

from ..model.mesh import BalanceRopeMesh, shifted_mesh
from ..run.driver import read_checkpoint as _read_checkpoint

__all__ = ["snapshot_state", "restore_state", "read_checkpoint"]


# ---------------------------------------------------------------------- checkpoints (resume)
#: GeneralizedAlpha.stats entries a checkpoint carries (the resumed run's totals go on)
_GA_STATS = ("steps", "newton_iterations", "factorizations", "halvings",
             "max_iterations_in_step")


#: the arrays of a checkpoint of this backend (read_checkpoint: without one it is damaged)
_SNAP_ARRAYS = ("q", "v", "acc", "a", "lam", "lam_T", "friction_state", "friction_r", "mscale",
                "ga_stats", "node_s", "element_lengths", "element_part", "part_lengths",
                "part_elements", "psi", "q_C0", "P", "events")


_META_KEYS = ("backend", "t_end", "h", "output_interval", "rho_inf", "reuse_jacobian",
              "loop_following", "remesh_interval", "remesh_acceleration", "chart_following",
              "system_options", "finished", "remeshes", "counts", "next_check", "next_save",
              "wall_integration", "rbrsd_switches")


def snapshot_state(S, ga, t, k_out, events):
    """What the next step depends on, at the output k_out (time t; after that output's chart
    switch and remesh), as arrays: the generalized-alpha state (q, v, the true acceleration acc,
    the algorithmic acceleration a, the multipliers lam, the RBRSD torques lam_T and stick/slip
    codes friction_state, the friction parameter r of the semismooth stick test (friction_r,
    empty before the first step) and the mass scale of the convergence test (mscale), the step
    statistics); the balance-rope mesh (after the loop-following remeshes: node_s,
    element_lengths, element_part, part_lengths, part_elements) and its chart psi; the
    attachment offsets q_C0 and loads P of the static state; the acceleration jumps of the
    trip still ahead (events); the contact's broad-phase cache. The factorised iteration
    matrix is not kept: a resumed run assembles a new one, which changes nothing with
    reuse_jacobian=False (Newton assembles at every iteration), and with reuse_jacobian=True
    the iterates only within the Newton tolerance."""
    m = S.mesh
    snap = dict(t=float(t), k_out=int(k_out), q=ga.q.copy(), v=ga.v.copy(), acc=ga.acc.copy(),
                a=ga.a.copy(), lam=np.asarray(ga.lam, float).copy(),
                lam_T=np.asarray(ga.lam_T, float).copy(),
                friction_state=np.asarray(ga.friction_state, int).copy(),
                friction_r=np.zeros(0) if ga._r is None else np.asarray(ga._r, float).copy(),
                mscale=float(ga._mscale),
                ga_stats=np.array([ga.stats[k] for k in _GA_STATS], float),
                node_s=np.asarray(m.node_s, float).copy(),
                element_lengths=np.asarray(m.element_lengths, float).copy(),
                element_part=np.asarray(m.element_part, int).copy(),
                part_lengths=np.asarray(m.part_lengths, float),
                part_elements=np.asarray(m.part_elements, int),
                psi=float(S.el.psi), q_C0=np.asarray(S.q_C0, float).copy(),
                P=np.asarray(S.P, float).copy(), events=np.asarray(events, float))
    if S.contact is not None:
        snap.update(S.contact.broad_phase_state())
    return snap


def restore_state(S, ga, snap, state):
    """Put a freshly built system S and its integrator ga (make_integrator) into the state of a
    checkpoint (its arrays ``snap`` and its run_loop.RunState): the mesh (checked against the
    scenario's mesh shifted by the recorded remeshes), the chart, the static offsets, the
    contact's broad-phase cache and the integrator's state."""
    if snap["q"].size != S.n:
        raise ValueError(f"resume: checkpoint has {snap['q'].size} coordinates, the hoist built "
                         f"from its scenario {S.n}")
    mesh = BalanceRopeMesh(element_lengths=np.asarray(snap["element_lengths"], float),
                           node_s=np.asarray(snap["node_s"], float),
                           element_part=np.asarray(snap["element_part"], int),
                           part_lengths=tuple(float(x) for x in snap["part_lengths"]),
                           part_elements=tuple(int(k) for k in snap["part_elements"]))
    replay = S.mesh
    for r in state.remeshes:                 # the shifts of the run, one element at a time
        for _ in range(abs(int(r.k))):
            replay = shifted_mesh(replay, int(np.sign(r.k)))
    if (replay.element_lengths.shape != mesh.element_lengths.shape
            or np.max(np.abs(replay.node_s - mesh.node_s)) > 1e-9):
        raise ValueError("resume: the checkpoint's mesh is not the scenario's mesh shifted by "
                         "the recorded remeshes; was the scenario changed?")
    if not (np.array_equal(mesh.node_s, S.mesh.node_s)
            and np.array_equal(mesh.element_lengths, S.mesh.element_lengths)):
        S.set_balance_rope_mesh(mesh)
    S.set_chart(float(snap["psi"]))
    if np.max(np.abs(np.asarray(snap["q_C0"]) - S.q_C0)) > 1e-9 * max(1.0, np.abs(S.q_C0).max()):
        raise ValueError("resume: the static state of the rebuilt hoist is not the run's "
                         "(conveyance offsets q_C0 differ); was the scenario changed?")
    S.q_C0, S.P = np.array(snap["q_C0"], float), np.array(snap["P"], float)
    if S.contact is not None and "contact_pairs" in snap:
        S.contact.set_broad_phase_state(snap)
    ga.set_state(snap["t"], snap["q"], snap["v"], snap["acc"], a=snap["a"], lam=snap["lam"])
    ga.lam_T = np.array(snap["lam_T"], float)
    ga.friction_state = np.array(snap["friction_state"], int)
    ga._r = np.array(snap["friction_r"], float) if np.size(snap["friction_r"]) else None
    ga._mscale = float(snap["mscale"])
    for k, x in zip(_GA_STATS, np.asarray(snap["ga_stats"], float)):
        ga.stats[k] = int(x)
    ga.reset_factorisation()


def read_checkpoint(run_dir):
    """(snapshot dict, meta dict, partial Solution) of a run folder this backend wrote with
    simulate(out_dir=) (run_loop.read_checkpoint); FileNotFoundError / ValueError with the
    reason when it cannot be resumed."""
    snap, meta, part = _read_checkpoint(run_dir, _SNAP_ARRAYS, _META_KEYS,
                                        same_size=("q", "v", "acc", "a"))
    if meta.get("backend") != "numpy" or part.backend != "numpy":
        raise ValueError(f"{run_dir} holds a {part.backend!r} run; resume it with that backend")
    return snap, meta, part
