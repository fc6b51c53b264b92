"""drive(): a trip integration advanced output by output, the same loop for both backends.

A backend (plugin/run.py: Exudyn's generalized-alpha; reference/run.py: the NumPy
generalized-alpha) supplies a :class:`Stepper`: it advances its integrator to the next output
time (crossing the trip's acceleration jumps on the way), writes the outputs of its state into
a :class:`Recorder`, and adapts its discretisation at an output (re-split of the moving mesh,
chart switch, loop-following remesh: records.RemeshRecord / ChartSwitch). :func:`drive` owns
everything else a long run does between outputs:

- the run's bookkeeping, :class:`RunState` (time, output index, when the next remesh check and
  the next save are due, the remesh and chart records, solver statistics), which is also what
  a checkpoint's meta holds (``to_meta`` / ``from_meta``), so that a resumed run continues the
  interrupted one;
- progress (progress.Progress) and the partial solution / checkpoint at the times of
  progress.SavePolicy;
- failure: a step that fails (:class:`StepFailure`) raises progress.SimulationError with the
  Solution up to the last output kept, also written to out_dir; any other exception writes the
  same partial file and propagates; Ctrl-C / SIGTERM (:class:`StopRequest`) stops after the
  current output interval with the partial file and the checkpoint written.

The :class:`Recorder` is the one definition of the recorded channels and of how they become a
Solution (both backends record the same channels; the Exudyn backend also the other balance
ropes of a set and their clearance).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model.clearance import clearance_info
from ..model.hoisting_rope_set import rope_tension_channels
from .progress import CHECKPOINT_NAME, PARTIAL_NAME, SimulationError
from ..results.records import ChartSwitch, RemeshRecord
from ..results.records import chart_info, contact_info, node_s_history
from ..results.solution import BalanceRopeHistory, Solution
from ..errors import StepFailure
from ..log import get_logger

__all__ = ["RunState", "Recorder", "Stepper", "StepFailure", "StopRequest", "drive",
           "CHANNELS", "ROPE_CHANNELS", "write_checkpoint", "read_checkpoint", "checkpoint_backend",
           "first_outputs"]


# ------------------------------------------------------------------------------ run state
#: meta keys of a checkpoint that RunState itself writes (the rest are the run's settings)
_STATE_KEYS = ("counts", "next_check", "next_save", "remeshes", "chart_switches",
               "wall_integration", "rbrsd_switches", "acceleration_jumps_crossed", "adapted")


def _plain(x):
    """A JSON-able copy of x (arrays and NumPy scalars as lists and numbers)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return x


@dataclass
class RunState:
    """What a run carries from output to output and across a checkpoint.

    t [s], k_out: the last output kept (its time and index, 0 = the start); next_check [s]:
    when the next loop-following remesh check is due; next_save [s]: when the next save is due
    (progress.SavePolicy; None: not started yet); remeshes, charts: the records.RemeshRecord /
    ChartSwitch of the run so far; counts: Newton iterations and Jacobians of the run so far
    (all solvers, also those closed by a restart); wall_integration [s]: wall time of the
    integration so far; rbrsd_switches: stick/slip switches of the friction swivels so far;
    crossed: the times of the trip's acceleration jumps crossed so far; resumed_from [s]: the
    checkpoint time this run continues from (None: a run from t = 0); adapted: the adaptation
    of output k_out is made (False after the last output of a run, which makes none: a run
    extended from there makes it first, as the longer run did at that output).
    settings: the run's settings written into the checkpoint beside the state (t_end, h,
    output_interval, ...: the backend's, read back by its resume); snapshot: the backend's
    state arrays at t (the checkpoint's arrays); records: the Solution of outputs 0..k_out a
    resumed run starts from."""
    t: float = 0.0
    k_out: int = 0
    next_check: float = float("inf")
    next_save: float | None = None
    remeshes: list = field(default_factory=list)
    charts: list = field(default_factory=list)
    counts: list = field(default_factory=lambda: [0, 0])
    wall_integration: float = 0.0
    rbrsd_switches: int = 0
    crossed: list = field(default_factory=list)
    resumed_from: float | None = None
    adapted: bool = True
    settings: dict = field(default_factory=dict)
    snapshot: dict | None = field(default=None, repr=False)
    records: object = field(default=None, repr=False)
    snapshot_meta: dict | None = field(default=None, repr=False)
    extra_arrays: dict = field(default_factory=dict, repr=False)

    def take_snapshot(self, stepper):
        """The backend's state arrays (``stepper.snapshot``, with ``extra_arrays``) and the
        meta that describes them, taken together: a checkpoint written later, even from an
        interrupt in the middle of the next output's bookkeeping (its remesh records, say),
        pairs the two of one output."""
        snapshot = stepper.snapshot(self)
        if snapshot is not None and self.extra_arrays:
            snapshot = {**self.extra_arrays, **snapshot}
        self.snapshot, self.snapshot_meta = snapshot, self.to_meta()

    def checkpoint_meta(self) -> dict:
        """The meta of the last snapshot (``take_snapshot``; without one, or after drive
        ended at its last snapshot, of now)."""
        return self.snapshot_meta if self.snapshot_meta is not None else self.to_meta()

    def to_meta(self) -> dict:
        """The JSON-able meta dict of a checkpoint: the settings plus counts, next_check,
        next_save, remeshes and chart_switches (record dicts), wall_integration,
        rbrsd_switches, acceleration_jumps_crossed."""
        meta = _plain(dict(self.settings))
        meta.update(counts=[int(c) for c in self.counts], next_check=float(self.next_check),
                    next_save=None if self.next_save is None else float(self.next_save),
                    remeshes=[_plain(r.to_dict()) for r in self.remeshes],
                    chart_switches=[_plain(c.to_dict()) for c in self.charts],
                    wall_integration=float(self.wall_integration),
                    rbrsd_switches=int(self.rbrsd_switches),
                    acceleration_jumps_crossed=[float(t) for t in self.crossed],
                    adapted=bool(self.adapted))
        return meta

    @classmethod
    def from_meta(cls, meta, snapshot, records=None) -> "RunState":
        """The state of a checkpoint: its meta dict and its arrays (``snapshot``, holding t and
        k_out), and the Solution of its outputs (``records``). Keys a checkpoint lacks
        (chart_switches, acceleration_jumps_crossed) are empty; resumed_from is the
        checkpoint's t."""
        t = float(snapshot["t"])
        return cls(t=t, k_out=int(snapshot["k_out"]), next_check=float(meta["next_check"]),
                   next_save=float(meta["next_save"]),
                   remeshes=[RemeshRecord.from_dict(r) for r in meta["remeshes"]],
                   charts=[ChartSwitch.from_dict(c) for c in meta.get("chart_switches", [])],
                   counts=[int(c) for c in meta["counts"]],
                   wall_integration=float(meta["wall_integration"]),
                   rbrsd_switches=int(meta["rbrsd_switches"]),
                   crossed=[float(x) for x in meta.get("acceleration_jumps_crossed", [])],
                   resumed_from=t, adapted=bool(meta.get("adapted", True)),
                   settings={k: v for k, v in meta.items() if k not in _STATE_KEYS},
                   snapshot=snapshot, records=records)


# ------------------------------------------------------------------------------ checkpoint file
def write_checkpoint(out_dir, snap, meta):
    """checkpoint.npz in out_dir: the backend's state arrays ``snap`` and a JSON string of the
    run's bookkeeping ``meta`` (RunState.to_meta) with the arrays' shapes and dtypes (a reader
    refuses an array that does not have them: checkpoint_content.check_integrity); written
    atomically, like the solution files."""
    import json
    from ..files import atomic_write
    from .checkpoint_content import array_shapes
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    arrays = {k: np.asarray(v) for k, v in snap.items()}
    meta = dict(meta, arrays=array_shapes(arrays))
    meta_json = np.array(json.dumps(meta, default=_json_default))
    atomic_write(out_dir / CHECKPOINT_NAME,
                 lambda f: np.savez_compressed(f, meta_json=meta_json, **arrays))


def _json_default(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x)}")


def read_checkpoint(run_dir, arrays=(), meta_keys=(), same_size=()):
    """(snapshot dict, meta dict, partial Solution) of a run folder (an interrupted run:
    solution.partial.npz; a finished one: solution.npz); ``arrays`` / ``meta_keys``: the
    snapshot arrays and meta entries the backend needs (their absence: a damaged checkpoint);
    ``same_size``: the state vectors, which must be finite and of the run's coordinate count
    (checkpoint_content.check_integrity). The checkpoint must be the solution file's run
    (checkpoint_content.check_identity). Raises FileNotFoundError / ValueError with the reason
    when the folder cannot be resumed."""
    import json
    from ..errors import SolutionFileError
    from ..results.format import read_npz
    from ..results.solution import load
    from .checkpoint_content import check_identity, check_integrity
    run_dir = Path(run_dir)
    path = run_dir / CHECKPOINT_NAME
    if not path.exists():
        raise FileNotFoundError(f"{path} not found: {run_dir} holds no resumable run (a run "
                                f"writes its checkpoint at its first output, then every "
                                f"save_every simulated seconds, 5 by default)")
    try:
        z = read_npz(path)
        snap = {k: z[k] for k in z if k != "meta_json"}
        meta = json.loads(str(z["meta_json"]))
        if not isinstance(meta, dict):
            raise ValueError("its meta_json is not a table")
        missing = [k for k in arrays if k not in snap] + [k for k in meta_keys if k not in meta]
        if missing:
            raise KeyError(", ".join(missing))
        check_integrity(snap, meta, same_size)
        meta.pop("arrays", None)
    except (SolutionFileError, KeyError, ValueError, TypeError, AttributeError,
            RecursionError, ArithmeticError) as exc:
        why = f"missing {exc.args[0]}" if isinstance(exc, KeyError) else str(exc).replace(f"{path}: ", "")
        kept = [n for n in (PARTIAL_NAME, "solution.npz") if (run_dir / n).exists()]
        raise ValueError(f"{path} is damaged ({why}): this run cannot be resumed; start it "
                         f"again" + (f" (its outputs so far are in {kept[0]})" if kept else "")) \
            from None
    k = snap["k_out"]
    for name in (PARTIAL_NAME, "solution.npz"):
        f = run_dir / name
        if f.exists():
            sol = load(f)
            # the partial file is written just before the checkpoint: after a kill between the
            # two it may already hold outputs past the checkpoint; they are recomputed
            if sol.t.size > k and abs(float(sol.t[k]) - snap["t"]) <= 1e-9 * max(1.0, snap["t"]):
                check_identity(meta, sol.scenario, path, name)
                return snap, meta, first_outputs(sol, k + 1)
    raise ValueError(f"{run_dir}: no solution file holds the outputs up to the checkpoint time "
                     f"t = {snap['t']:g} s (expected {PARTIAL_NAME} or solution.npz)")


def checkpoint_backend(run_dir):
    """The backend ("exudyn" / "numpy") that wrote the run in run_dir: the checkpoint meta's
    ``backend`` (a checkpoint without it is Exudyn's), else the stored solution's; None when
    neither can be read."""
    import json
    from ..results.format import read_member
    run_dir = Path(run_dir)
    try:
        return str(json.loads(str(read_member(run_dir / CHECKPOINT_NAME, "meta_json"))).get(
            "backend", "exudyn"))
    except Exception:              # noqa: BLE001 - a damaged checkpoint: ask the solution files
        pass
    for name in (PARTIAL_NAME, "solution.npz"):
        try:
            return str(read_member(run_dir / name, "backend"))
        except Exception:          # noqa: BLE001
            continue
    return None


def first_outputs(sol, n):
    """The Solution with its first n outputs (itself when it has n)."""
    if sol.t.size == n:
        return sol
    import dataclasses
    s = np.asarray(sol.balance_rope.s)
    b = sol.balance_rope
    br = BalanceRopeHistory(s[:n] if s.ndim == 2 else s, b.r[:n], b.phi[:n],
                            **{k: None if getattr(b, k, None) is None else getattr(b, k)[:n]
                               for k in ROPE_CHANNELS})
    info = dict(sol.info)
    for key in ("contact_count", "contact_overlap", "contact_force"):
        if key in info:
            info[key] = info[key][:n]
    cut = lambda x: None if x is None else x[:n]
    return dataclasses.replace(
        sol, t=sol.t[:n], conveyance=sol.conveyance[:n], balance_rope=br,
        end_twist_rate=sol.end_twist_rate[:n], rbrsd_slip=sol.rbrsd_slip[:n],
        rbrsd_torque=sol.rbrsd_torque[:n], info=info,
        hoisting_left=cut(sol.hoisting_left), hoisting_right=cut(sol.hoisting_right),
        **{name: cut(getattr(sol, name, None)) for name in _TENSION_CHANNELS})


#: the per-output channels of a Solution beside the balance rope's (first_outputs cuts them too)
_TENSION_CHANNELS = ("sheave_tension", "conveyance_tension", "conveyance_acceleration",
                     "attachment_force", "rope_sheave_tension", "rope_conveyance_tension")


# ------------------------------------------------------------------------------ recorder
#: the balance rope's optional per-node channels: its material velocity (n, 3) [m/s] and the
#: section forces recovered from the element equilibrium (results/sections.py FIELDS), each (n,)
ROPE_CHANNELS = ("velocity", "axial_force", "bending_moment", "twisting_moment", "curvature",
                 "shear_force")
#: the recorded channels, one row per output: time; conveyance q_C (2,); hoisting-rope
#: coordinates w left/right; balance-rope node positions r (n, 3), twist phi (n,) and end twist
#: rates (2,) in the paper's chart; RBRSD slip flags (2,) and friction torques (2,); node
#: material coordinates s (n,); contact state; sheave / conveyance tensions (2,), conveyance
#: accelerations (2,), attachment forces (2, 3); per-rope hoisting-rope tensions (2, 2, N);
#: the other balance ropes of a set (list of (r, phi, s)); the set's clearance rows; the
#: balance rope's :data:`ROPE_CHANNELS`
CHANNELS = ("t", "conveyance", "hoisting_left", "hoisting_right", "r", "phi", "end_twist_rate",
            "rbrsd_slip", "rbrsd_torque", "s", "contact", "sheave_tension",
            "conveyance_tension", "conveyance_acceleration", "attachment_force", "rope_tensions",
            "other_balance_ropes", "clearance") + ROPE_CHANNELS
#: the channels every output has (the others only where the model has them)
_REQUIRED = ("t", "conveyance", "hoisting_left", "hoisting_right", "r", "phi", "end_twist_rate",
             "rbrsd_slip", "rbrsd_torque", "s", "sheave_tension", "conveyance_tension",
             "conveyance_acceleration", "attachment_force")


class Recorder:
    """The outputs of a run, channel by channel (:data:`CHANNELS`), and the Solution they make.

    scenario, backend ("exudyn" / "numpy"): stored in the Solution; node_s: the balance rope's
    node material coordinates at the start (balance_rope.s while no remesh changed them);
    static: the static BalanceRopeState (or None); trip: the stored Trip or a function that
    makes it (called once, at the first Solution); other_ropes: (node_s, n_nodes) of the other
    balance ropes of a set (their rows in the "other_balance_ropes" channel)."""

    def __init__(self, scenario, backend, node_s, *, static=None, trip=None, other_ropes=()):
        self.scenario, self.backend = scenario, backend
        self.node_s = np.asarray(node_s, float).copy()
        self.n_nodes = self.node_s.size
        self.static, self._trip = static, trip
        self.other_ropes = [(np.asarray(s, float).copy(), int(n)) for s, n in other_ropes]
        self.rows = {k: [] for k in CHANNELS}

    def __len__(self):
        return len(self.rows["t"])

    def append(self, **row):
        """One output: every channel of :data:`_REQUIRED` and those of the optional ones the
        model has (contact, rope_T, others, clear), all appended together."""
        unknown = set(row) - set(CHANNELS)
        missing = [k for k in _REQUIRED if k not in row]
        if unknown or missing:
            raise KeyError(f"Recorder.append: unknown {sorted(unknown)}, missing {missing}")
        for k, v in row.items():
            self.rows[k].append(v)

    @property
    def trip(self):
        if callable(self._trip):
            self._trip = self._trip()
        return self._trip

    def solution(self, info, n=None, charts=()) -> Solution:
        """The Solution of the first n outputs (all: None) with ``info`` plus the contact,
        chart (``charts``: records.ChartSwitch) and clearance entries of those outputs."""
        R = {key: v[:n] for key, v in self.rows.items()}
        nn = self.n_nodes
        rows_o = R["other_balance_ropes"]
        others = [BalanceRopeHistory(node_s_history([row[j][2] for row in rows_o], s),
                                     np.array([row[j][0] for row in rows_o]
                                              ).reshape(-1, m, 3),
                                     np.array([row[j][1] for row in rows_o]).reshape(-1, m))
                  for j, (s, m) in enumerate(self.other_ropes)]
        # a rope channel that some outputs lack (a model or a stored run without it): left out
        rope = {k: (np.array(R[k], float).reshape((-1, nn, 3) if k == "velocity" else (-1, nn))
                    if R[k] and len(R[k]) == len(R["t"]) else None) for k in ROPE_CHANNELS}
        return Solution(scenario=self.scenario, t=np.array(R["t"]),
                        conveyance=np.array(R["conveyance"]),
                        balance_rope=BalanceRopeHistory(node_s_history(R["s"], self.node_s),
                                                        np.array(R["r"]).reshape(-1, nn, 3),
                                                        np.array(R["phi"]).reshape(-1, nn),
                                                        **rope),
                        end_twist_rate=np.array(R["end_twist_rate"]).reshape(-1, 2),
                        rbrsd_slip=np.array(R["rbrsd_slip"]).reshape(-1, 2),
                        rbrsd_torque=np.array(R["rbrsd_torque"]).reshape(-1, 2),
                        hoisting_left=np.array(R["hoisting_left"]),
                        hoisting_right=np.array(R["hoisting_right"]),
                        backend=self.backend,
                        info=dict(info, **contact_info(R["contact"]), **chart_info(charts),
                                  **clearance_info(R["clearance"])),
                        static=self.static,
                        sheave_tension=np.array(R["sheave_tension"]).reshape(-1, 2),
                        conveyance_tension=np.array(R["conveyance_tension"]).reshape(-1, 2),
                        conveyance_acceleration=np.array(
                            R["conveyance_acceleration"]).reshape(-1, 2),
                        attachment_force=np.array(R["attachment_force"]).reshape(-1, 2, 3),
                        **rope_tension_channels(R["rope_tensions"]),
                        trip=self.trip, other_balance_ropes=others)

    def restore(self, sol, with_contact):
        """Take the outputs of a stored (partial) Solution of one balance rope as the rows so
        far (a resumed run); with_contact: the model has a contact (zero contact rows for a
        file written without contact records). Tension channels a file lacks get NaN rows."""
        nt = sol.t.size
        s = np.asarray(sol.balance_rope.s, float)
        rows = {"t": list(map(float, sol.t)), "conveyance": list(sol.conveyance),
                "hoisting_left": list(sol.hoisting_left),
                "hoisting_right": list(sol.hoisting_right),
                "r": list(sol.balance_rope.r), "phi": list(sol.balance_rope.phi),
                "end_twist_rate": list(sol.end_twist_rate), "rbrsd_slip": list(sol.rbrsd_slip),
                "rbrsd_torque": list(sol.rbrsd_torque),
                "s": list(s) if s.ndim == 2 else [s.copy() for _ in range(nt)]}
        for name, shape in (("sheave_tension", (2,)), ("conveyance_tension", (2,)),
                            ("conveyance_acceleration", (2,)), ("attachment_force", (2, 3))):
            v = getattr(sol, name, None)
            rows[name] = list(v) if v is not None else [np.full(shape, np.nan) for _ in range(nt)]
        for name in ROPE_CHANNELS:        # a file without them: NaN rows before the new ones
            v = getattr(sol.balance_rope, name, None)
            shape = (self.n_nodes, 3) if name == "velocity" else (self.n_nodes,)
            rows[name] = list(v) if v is not None else [np.full(shape, np.nan) for _ in range(nt)]
        rows["other_balance_ropes"] = [[] for _ in range(nt)]
        rows["clearance"] = []
        rows["rope_tensions"] = []
        inf = sol.info
        if "contact_count" in inf:
            rows["contact"] = [tuple(r) for r in zip(inf["contact_count"], inf["contact_overlap"],
                                                    inf["contact_force"])]
        else:                       # a run without contact records (contact off)
            rows["contact"] = [(0, 0.0, 0.0)] * nt if with_contact else []
        for key in self.rows:
            self.rows[key][:] = rows[key]


# ------------------------------------------------------------------------------ the loop
class Stepper:
    """What :func:`drive` asks of a backend (a protocol: subclassing is optional).

    label: the progress label ("exudyn" / "numpy"); resumable: ``checkpoint`` writes a file
    that resume() can continue from; ``t``: the integrator's current time [s].
    advance(t): integrate to the output time t (raise StepFailure where it cannot);
    record(t, recorder): append the outputs of the current state; adapt(t, remesh_due): the
    discretisation changes at an output before the last (remesh_due: the loop-following check
    is due), returning the records.RemeshRecord / ChartSwitch made (the integrator restarted);
    statistics(): RunState fields of the run so far (counts, rbrsd_switches, crossed);
    snapshot(state): the state arrays at the output state.k_out (None: not resumable);
    checkpoint(out_dir, state): write them with state.checkpoint_meta(); observe(state): called at
    every output after the state is updated; failure_message(failure, t_target, t_kept,
    out_dir): the SimulationError's message.

    Around the loop (run/trip_run.py, the shared half of simulate): recorder (the run's
    Recorder), base_info (the Solution info entries known at the start), loop_following (the
    run's); settings(): the backend's entries of a checkpoint's settings; restore(state): put
    the freshly built system into a checkpoint's state (with the recorder's outputs so far);
    begin(state): start the integration at state.t; info(state): the backend's Solution info
    entries at the end (``steps`` among them); close(): release what the run holds, also after
    a failure; static: the StaticSolution the run started from (its checkpoints keep it, so
    that a resume builds from it; None: not known)."""

    label = "run"
    static = None
    resumable = False
    recorder = None
    base_info: dict = {}
    loop_following = False

    def settings(self) -> dict:
        return {}

    def restore(self, state):
        raise ValueError(f"resume: the {self.label} backend keeps no checkpoints")

    def begin(self, state):
        return None

    def info(self, state) -> dict:
        return {}

    def close(self):
        return None

    def statistics(self) -> dict:
        return {}

    def snapshot(self, state):
        return None

    def checkpoint(self, out_dir, state):
        return None

    def observe(self, state):
        return None

    def failure_message(self, failure, t_target, t_kept, out_dir):
        kept = f"results up to t = {t_kept:g} s are kept" + (
            "" if out_dir is None else f" in {Path(out_dir) / PARTIAL_NAME}")
        return f"the time integration failed: {failure.reason}; {kept}"


class StopRequest:
    """Ctrl-C (SIGINT) and kill (SIGTERM) during a run: the first one is remembered and the run
    stops after the current output interval with its checkpoint written (an exception raised
    inside the integrator's own loop, Exudyn's SolveSteps, would surface as whatever error the
    running user function reports); a second one interrupts at once. Only in the main thread."""

    def __init__(self, label="exuhoist"):
        import signal
        import threading
        self.label = label
        self.requested = None
        self._old = {}
        if threading.current_thread() is not threading.main_thread():
            return
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.getsignal(sig)
            signal.signal(sig, self._handler)

    def _handler(self, signum, frame):
        import signal
        if self.requested:
            self.restore()
            raise KeyboardInterrupt(f"signal {signum}")
        self.requested = f"signal {signal.Signals(signum).name}"
        get_logger("run").warning(f"[{self.label}] {self.requested}: stopping after this "
                                  f"output interval (again to stop at once)")

    def restore(self):
        import signal
        for sig, h in self._old.items():
            signal.signal(sig, h)
        self._old = {}


def drive(stepper, recorder, times, state, *, saves, progress, out_dir=None, base_info=None,
          remesh_every=None, signals=False) -> RunState:
    """Advance ``stepper`` through the output times ``times`` (t_1 .. t_n of the whole run;
    output k at times[k-1]) from ``state`` (a fresh RunState, or one of a checkpoint) and return
    the state at the end.

    At each output k > state.k_out: advance to t_k; record; before the last output adapt (with
    remesh_due when remesh_every [s] is given and t_k >= state.next_check, which then moves on
    by remesh_every) and keep the records in state.remeshes / state.charts; update the state
    (t, k_out, statistics, wall time); progress(t, t_n, wall); snapshot; at the times of
    ``saves`` (progress.SavePolicy; not at the last output) write the partial solution and the
    checkpoint to out_dir. The start output is recorded first when the recorder does not hold
    it yet.

    A StepFailure raises progress.SimulationError with the partial Solution (outputs 0..k_out
    of the last snapshot; info base_info + partial, t_reached and the failure's entries),
    written first to out_dir; any other exception writes that partial file (failed, t_failed,
    error) and propagates; KeyboardInterrupt writes it (interrupted) with the checkpoint and
    propagates. signals: install :class:`StopRequest` for the loop (main thread only)."""
    times = [float(t) for t in times]
    n, t_end = len(times), times[-1]
    out_dir = None if out_dir is None else Path(out_dir)
    base_info = dict(base_info or {})
    if len(recorder) == state.k_out:              # the start output is not recorded yet
        stepper.record(state.t, recorder)
    wall_before = state.wall_integration
    wall0 = time.perf_counter()

    def account():
        state.wall_integration = wall_before + time.perf_counter() - wall0
        state.next_save = saves.next_save
        for key, value in stepper.statistics().items():
            setattr(state, key, value)

    def partial(extra):
        return recorder.solution(dict(base_info, partial=True, t_reached=state.t, **extra),
                                 state.k_out + 1, charts=state.charts)

    def save_partial(current=False, **extra):
        """solution.partial.npz (outputs 0..k_out) + the checkpoint of the last snapshot;
        current: the snapshot was just taken, its meta takes the save times too."""
        account()
        if current and state.snapshot is not None:
            state.snapshot_meta = state.to_meta()
        out_dir.mkdir(parents=True, exist_ok=True)
        partial(extra).save(out_dir / PARTIAL_NAME)
        stepper.checkpoint(out_dir, state)

    def adapt(t):
        """The discretisation changes at output time t, with the remesh check when due."""
        due = remesh_every is not None and t >= state.next_check - 1e-9 * max(1.0, t)
        if due:
            state.next_check += remesh_every
        for r in stepper.adapt(t, due):
            (state.charts if isinstance(r, ChartSwitch) else state.remeshes).append(r)

    if not state.adapted and state.k_out < n:
        adapt(state.t)                  # a finished run extended: what its last output skipped
        state.adapted = True
    account()
    state.take_snapshot(stepper)
    stop = StopRequest(stepper.label) if signals else None
    try:
        for k in range(state.k_out + 1, n + 1):
            if stop is not None and stop.requested:
                raise KeyboardInterrupt(stop.requested)
            t = times[k - 1]
            try:
                stepper.advance(t)
            except StepFailure as fail:
                if out_dir is not None:
                    save_partial(**fail.info)
                raise SimulationError(stepper.failure_message(fail, t, state.t, out_dir),
                                      t_failed=fail.t_failed, t_kept=state.t,
                                      partial=partial(fail.info)) from fail.cause
            stepper.record(t, recorder)
            if k < n:
                adapt(t)
            state.t, state.k_out, state.adapted = t, k, k < n
            account()
            stepper.observe(state)
            progress(t, t_end, time.perf_counter() - wall0)
            state.take_snapshot(stepper)
            if out_dir is not None and k < n and saves.due(t):
                saves.saved(t)
                save_partial(current=True)
    except KeyboardInterrupt:
        if stop is not None:
            stop.restore()
        if out_dir is not None:
            save_partial(interrupted=True)
            if stepper.resumable:
                getattr(progress, "end_line", lambda: None)()
                get_logger("run").warning(
                    f"[{stepper.label}] interrupted at t = {state.t:g} s: kept in {out_dir} "
                    f"(continue with: exuhoist run --resume {out_dir})")
        raise
    except SimulationError:
        raise
    except Exception as exc:
        if out_dir is not None:
            save_partial(failed=True, t_failed=float(stepper.t),
                         error=str(exc).split("\n")[0])
        raise
    finally:
        if stop is not None:
            stop.restore()
        getattr(progress, "end_line", lambda: None)()     # a message after it: its own line
    account()
    state.snapshot_meta = None      # the run ended at its last snapshot: its meta is the state's
    return state
