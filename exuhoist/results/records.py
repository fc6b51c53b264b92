"""Typed records of the events that change the balance rope's discretisation during a run.

Both backends (plugin/run.py, reference/run.py) produce them, Solution.info summarises them
(remesh_info, chart_info) and the Exudyn backend's checkpoint stores them:

- :class:`RemeshRecord`: a loop-following remesh (the fine part V moved by k coarse elements
  onto the U-loop, mesh.shift_and_remap) or a re-split of the axially moving mesh
  (moving_mesh.resplit; s_loop is NaN there);
- :class:`ChartSwitch`: a change of the frame's chart (kinematics.py "Charts").

Each records the balance rope's strain + kinetic energy before and after the state was carried
over (energy_jump = (E_after - E_before) / |E_before|: the remap's energy error) and the
attachment forces of the rope on the conveyances (force_jump = max |F_after - F_before| /
max |F_before|: the restart's force transient). ``to_dict`` gives the plain-dict form written
into checkpoints (JSON) and ``from_dict`` reads it back; keys a file lacks take the field's
default, so checkpoints written before a field existed still load.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

__all__ = ["RemeshRecord", "ChartSwitch", "relative_jump", "force_jump", "node_s_history",
           "remesh_info", "chart_info", "contact_info"]


def relative_jump(before, after) -> float:
    """(after - before) / |before| of a scalar (an energy)."""
    return float((after - before) / abs(before))


def force_jump(before, after) -> float:
    """max |after - before| / max |before| of two force vectors (relative to the larger
    force before; 1e-300 guards a zero force)."""
    before, after = np.asarray(before, float), np.asarray(after, float)
    return float(np.max(np.abs(after - before)) / max(np.max(np.abs(before)), 1e-300))


def _nan2():
    return np.full(2, np.nan)


class _Record:
    """to_dict / from_dict / read access by key for the record dataclasses."""

    def to_dict(self) -> dict:
        """The plain-dict form (arrays as NumPy arrays; optional fields that are None left
        out), as written into checkpoints."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            out[f.name] = np.asarray(v, float).copy() if f.name.startswith("attachment_") else v
        out["energy_jump"] = self.energy_jump
        return out

    @classmethod
    def from_dict(cls, d):
        """The record of a ``to_dict`` form (or the record itself); missing optional keys
        take their defaults, a stored energy_jump is recomputed from the energies."""
        if isinstance(d, cls):
            return d
        names = {f.name for f in dataclasses.fields(cls)}
        kw = {k: v for k, v in dict(d).items() if k in names}
        for k in ("attachment_force_before", "attachment_force_after"):
            if k in kw:
                kw[k] = np.asarray(kw[k], float)
        return cls(**kw)

    def __getitem__(self, key):
        """Read a field by its key in the dict form (``r["k"]`` as ``r.k``)."""
        if key == "energy_jump" or key in {f.name for f in dataclasses.fields(self)}:
            return getattr(self, key)
        raise KeyError(key)

    @property
    def energy_jump(self) -> float:
        """(energy_after - energy_before) / |energy_before|."""
        return relative_jump(self.energy_before, self.energy_after)

    def restarted(self, force_after, wall=None, measured=True):
        """Fill in what the integrator's restart after the event measures: the attachment
        forces of the restarted state and their jump (NaN when the restart carried the
        multipliers over and so measured nothing: ``measured`` False), and the wall time of
        remap + restart."""
        self.attachment_force_after = np.asarray(force_after, float)
        self.force_jump = (force_jump(self.attachment_force_before, force_after) if measured
                           else float("nan"))
        if wall is not None:
            self.wall = float(wall)


@dataclass(eq=False)
class RemeshRecord(_Record):
    """One remesh at time t [s]: k coarse elements shifted (+ towards the right end),
    s_loop [m] the loop's material coordinate that decided it (NaN for a moving-mesh
    re-split), energies [J], attachment forces (2,) [N] left/right; rope: the index of the
    rope in a set of balance ropes (None: the only rope); wall [s]: remap + restart;
    fine_part_centre_after [m]: where the fine part's centre lies after the shift."""
    t: float
    k: int
    s_loop: float
    energy_before: float
    energy_after: float
    attachment_force_before: np.ndarray = field(default_factory=_nan2)
    attachment_force_after: np.ndarray = field(default_factory=_nan2)
    force_jump: float = float("nan")
    rope: int | None = None
    wall: float | None = None
    fine_part_centre_after: float | None = None


@dataclass(eq=False)
class ChartSwitch(_Record):
    """One chart switch at time t [s] from the chart psi_from to psi_to [rad];
    distance_before/after: the smallest |e x t| of the node tangents to the old and the new
    chart's singular axis; energies [J], attachment forces (2,) [N]; rope, wall as in
    :class:`RemeshRecord`."""
    t: float
    psi_from: float
    psi_to: float
    distance_before: float
    distance_after: float
    energy_before: float
    energy_after: float
    attachment_force_before: np.ndarray = field(default_factory=_nan2)
    attachment_force_after: np.ndarray = field(default_factory=_nan2)
    force_jump: float = float("nan")
    rope: int | None = None
    wall: float | None = None


def node_s_history(rows, current):
    """Solution.balance_rope.s: (nt, n) when the node material coordinates changed during the
    run (a loop-following remesh), else (n,) as without remeshing (backward compatible)."""
    if rows and any(not np.array_equal(r, rows[0]) for r in rows[1:]):
        return np.array(rows)
    return np.asarray(rows[0] if rows else current, float).copy()


def remesh_info(active, remeshes):
    """Solution.info entries of the loop-following remeshes (lists: one entry per remesh) from
    records.RemeshRecord (or their dict form)."""
    out = dict(loop_following=bool(active), remesh_count=len(remeshes))
    if not active:
        return out
    rs = [RemeshRecord.from_dict(r) for r in remeshes]
    out.update(remesh_times=[r.t for r in rs], remesh_k=[r.k for r in rs],
               remesh_s_loop=[r.s_loop for r in rs],
               remesh_energy_jump=[r.energy_jump for r in rs],
               remesh_force_jump=[r.force_jump for r in rs],
               remesh_force_before=[list(map(float, r.attachment_force_before)) for r in rs],
               remesh_force_after=[list(map(float, r.attachment_force_after)) for r in rs],
               remesh_max_energy_jump=max((abs(r.energy_jump) for r in rs), default=0.0),
               remesh_max_force_jump=max((r.force_jump for r in rs), default=0.0),
               remesh_wall_time=float(sum(r.wall or 0.0 for r in rs)))
    return out


def chart_info(charts):
    """Solution.info entries of the frame's chart switches (kinematics.py "Charts"; lists,
    one entry per switch; psi in degrees) from records.ChartSwitch (or their dict form)."""
    cs = [ChartSwitch.from_dict(c) for c in charts]
    return dict(chart_switch_count=len(cs),
                chart_switch_times=[float(c.t) for c in cs],
                chart_switch_psi_deg=[float(np.degrees(c.psi_to)) for c in cs],
                chart_switch_distance_before=[float(c.distance_before) for c in cs],
                chart_switch_energy_jump=[float(c.energy_jump) for c in cs],
                chart_switch_force_jump=[float(c.force_jump) for c in cs])


def contact_info(rows):
    """Solution.info entries of the rope-rope contact from per-output rows (count, largest
    overlap [m], total normal force [N]) (exuhoist/model/contact.py); empty when contact is off."""
    if not rows:
        return {}
    a = np.asarray(rows, float).reshape(-1, 3)
    return dict(contact_count=a[:, 0].tolist(), contact_overlap=a[:, 1].tolist(),
                contact_force=a[:, 2].tolist())
