"""run_loop.drive, RunState and Recorder on a closed-form problem, without a hoist.

The fake backend integrates the harmonic oscillator x'' = -x (x(0) = 1, v(0) = 0) EXACTLY,
x = cos t, v = -sin t, so that every recorded output, a failure, an interruption and a resume
can be checked against the closed form (and a resumed run against the run done in one go,
bit for bit: the stepper's state is (t, x, v) and the snapshot holds it)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from exuhoist.run.progress import CHECKPOINT_NAME, PARTIAL_NAME, SavePolicy, SimulationError
from exuhoist.results.records import ChartSwitch, RemeshRecord
from exuhoist.run.driver import Recorder, RunState, StepFailure, Stepper, drive
from exuhoist.model.scenario import Scenario
from exuhoist.results.solution import load

NODE_S = np.array([0.0, 1.0, 2.0])
TIMES = [round(0.1 * k, 12) for k in range(1, 11)]        # outputs 0.1 .. 1.0 s


class Oscillator(Stepper):
    """x'' = -x advanced exactly (the state rotates by the interval's angle). fail_at / stop_at:
    advance raises StepFailure / KeyboardInterrupt for a target after that time; remesh: adapt
    returns a RemeshRecord when the check is due; chart_at: a ChartSwitch at that output."""

    label = "oscillator"
    resumable = True

    def __init__(self, snapshot=None, fail_at=None, stop_at=None, remesh=False, chart_at=None):
        snap = snapshot or dict(t=0.0, x=1.0, v=0.0)
        self.t, self.x, self.v = float(snap["t"]), float(snap["x"]), float(snap["v"])
        self.fail_at, self.stop_at, self.remesh, self.chart_at = fail_at, stop_at, remesh, chart_at
        self.steps = int(snap.get("steps", 0))
        self.checkpoints = []

    def advance(self, t):
        if self.fail_at is not None and t > self.fail_at:
            raise StepFailure(self.fail_at, dict(failed=True, t_failed=self.fail_at,
                                                 error="diverged"), "Newton diverged\nmore")
        if self.stop_at is not None and t > self.stop_at:
            raise KeyboardInterrupt("test")
        self.x, self.v = np.cos(t), -np.sin(t)               # the closed form
        self.t = t
        self.steps += 1

    def record(self, t, recorder):
        z2 = np.zeros(2)
        recorder.append(t=t, conveyance=[self.x, self.v], hoisting_left=np.array([self.x]),
                        hoisting_right=np.array([self.v]), r=np.full((3, 3), self.x),
                        phi=np.zeros(3), end_twist_rate=z2, rbrsd_slip=z2, rbrsd_torque=z2,
                        s=NODE_S.copy(), sheave_tension=z2, conveyance_tension=z2,
                        conveyance_acceleration=np.array([-self.x, -self.x]),
                        attachment_force=np.zeros((2, 3)))

    def adapt(self, t, remesh_due):
        out = []
        if self.chart_at is not None and abs(t - self.chart_at) < 1e-12:
            out.append(ChartSwitch(t, 0.0, 1.0, 0.1, 0.9, 1.0, 1.0))
        if self.remesh and remesh_due:
            out.append(RemeshRecord(t=t, k=1, s_loop=0.5, energy_before=1.0, energy_after=1.0))
        return out

    def statistics(self):
        return dict(counts=[self.steps, 0])

    def snapshot(self, state):
        return dict(t=state.t, k_out=state.k_out, x=self.x, v=self.v, steps=self.steps)

    def checkpoint(self, out_dir, state):
        self.checkpoints.append(state.t)
        (out_dir / CHECKPOINT_NAME).write_text(json.dumps(dict(snap=state.snapshot,
                                                               meta=state.checkpoint_meta())))


def recorder():
    return Recorder(Scenario.paper(), "numpy", NODE_S)


def run(stepper, state=None, rec=None, out_dir=None, every=0.25, remesh_every=None):
    state = RunState(next_check=0.2) if state is None else state
    rec = recorder() if rec is None else rec
    saves = SavePolicy(every, next_save=state.next_save)
    drive(stepper, rec, TIMES, state, saves=saves, progress=lambda *a: None, out_dir=out_dir,
          base_info=dict(backend_key=1), remesh_every=remesh_every)
    return state, rec


def test_outputs_are_the_closed_form():
    """Every output of the exact oscillator: x = cos t, v = -sin t at t = 0, 0.1, ..., 1 (to
    round-off of cos / sin); the start output recorded once."""
    state, rec = run(Oscillator())
    sol = rec.solution(dict(done=True), charts=state.charts)
    t = np.array([0.0] + TIMES)
    assert np.array_equal(sol.t, t)
    assert np.abs(sol.conveyance[:, 0] - np.cos(t)).max() < 1e-15
    assert np.abs(sol.conveyance[:, 1] + np.sin(t)).max() < 1e-15
    assert sol.balance_rope.r.shape == (11, 3, 3) and sol.balance_rope.s.shape == (3,)
    assert state.t == 1.0 and state.k_out == 10 and state.counts == [10, 0]
    assert sol.backend == "numpy" and sol.info["done"] is True


def test_saves_happen_at_the_save_policy_times(tmp_path):
    """save_every 0.25 s on 0.1 s outputs: at the first output, then at the first output at or
    after 0.25, 0.5, 0.75 (0.1; 0.3, 0.5, 0.8), never at the last output; the partial file
    holds the outputs up to the last save."""
    st = Oscillator()
    run(st, out_dir=tmp_path, every=0.25)
    assert st.checkpoints == pytest.approx([0.1, 0.3, 0.5, 0.8])
    part = load(tmp_path / PARTIAL_NAME)
    assert part.t[-1] == pytest.approx(0.8) and part.info["partial"] is True
    assert part.info["backend_key"] == 1


def test_failure_keeps_the_outputs_before_it(tmp_path):
    """A step failing after t = 0.55: SimulationError with t_failed 0.55, t_kept 0.5 and the
    partial Solution of the outputs 0 .. 0.5 (also written to out_dir with the checkpoint)."""
    st = Oscillator(fail_at=0.55)
    with pytest.raises(SimulationError, match="Newton diverged") as ei:
        run(st, out_dir=tmp_path)
    e = ei.value
    assert e.t_failed == 0.55 and e.t_kept == pytest.approx(0.5)
    assert np.array_equal(e.partial.t, [0.0] + TIMES[:5])
    assert np.abs(e.partial.conveyance[:, 0] - np.cos(e.partial.t)).max() < 1e-15
    assert e.partial.info["failed"] is True and e.partial.info["error"] == "diverged"
    on_disk = load(tmp_path / PARTIAL_NAME)
    assert np.array_equal(on_disk.t, e.partial.t)
    assert st.checkpoints[-1] == pytest.approx(0.5)


def test_other_errors_keep_the_partial_and_propagate(tmp_path):
    """An error that is not a step failure (here in record) propagates unchanged, with the
    outputs so far written."""
    class Broken(Oscillator):
        def record(self, t, rec):
            if t > 0.35:
                raise ZeroDivisionError("in record")
            super().record(t, rec)
    with pytest.raises(ZeroDivisionError):
        run(Broken(), out_dir=tmp_path)
    part = load(tmp_path / PARTIAL_NAME)
    assert part.t[-1] == pytest.approx(0.3) and part.info["failed"] is True


def test_interrupt_writes_checkpoint_and_resume_repeats_the_run(tmp_path, caplog):
    """A KeyboardInterrupt after t = 0.45 writes the partial solution (interrupted) and the
    checkpoint at 0.4 and propagates; RunState.from_meta of that checkpoint (JSON) continues
    to the end: outputs, counts, save times and remesh records equal the run done in one go."""
    whole_state, whole = run(Oscillator(remesh=True), remesh_every=0.3)
    st = Oscillator(stop_at=0.45, remesh=True)
    with pytest.raises(KeyboardInterrupt), caplog.at_level("WARNING", logger="exuhoist"):
        run(st, out_dir=tmp_path, remesh_every=0.3)
    assert "interrupted at t = 0.4 s" in caplog.text          # the exuhoist.run logger
    part = load(tmp_path / PARTIAL_NAME)
    assert part.info["interrupted"] is True and part.t[-1] == pytest.approx(0.4)
    ck = json.loads((tmp_path / CHECKPOINT_NAME).read_text())
    state = RunState.from_meta(ck["meta"], ck["snap"], records=part)
    assert state.t == pytest.approx(0.4) and state.k_out == 4 and state.resumed_from == state.t
    rec = recorder()
    rec.restore(part, with_contact=False)
    cont = Oscillator(snapshot=state.snapshot, remesh=True)
    state, rec = run(cont, state=state, rec=rec, out_dir=tmp_path, remesh_every=0.3)
    a, b = rec.solution({}), whole.solution({})
    assert np.array_equal(a.t, b.t) and np.array_equal(a.conveyance, b.conveyance)
    assert state.counts == whole_state.counts == [10, 0]
    # checks due from next_check = 0.2 on, every 0.3 s
    assert [r.t for r in state.remeshes] == [r.t for r in whole_state.remeshes] \
        == pytest.approx([0.2, 0.5, 0.8])
    assert cont.checkpoints == pytest.approx([0.5, 0.8])


def test_interrupt_between_an_outputs_remesh_and_its_snapshot(tmp_path):
    """An interrupt after output 0.5's remesh record is in the state but before its snapshot
    (here raised in observe): the checkpoint pairs the snapshot of 0.4 with the meta of 0.4
    (one remesh record, the check due at 0.5), and its resume repeats the run done in one
    go, remeshes included."""
    whole_state, whole = run(Oscillator(remesh=True), remesh_every=0.3)

    class Interrupted(Oscillator):
        def observe(self, state):
            if state.t > 0.45:
                raise KeyboardInterrupt("between remesh and snapshot")
    st = Interrupted(remesh=True)
    with pytest.raises(KeyboardInterrupt):
        run(st, out_dir=tmp_path, remesh_every=0.3)
    ck = json.loads((tmp_path / CHECKPOINT_NAME).read_text())
    assert ck["snap"]["k_out"] == 4
    assert [r["t"] for r in ck["meta"]["remeshes"]] == pytest.approx([0.2])
    assert ck["meta"]["next_check"] == pytest.approx(0.5)
    part = load(tmp_path / PARTIAL_NAME)
    state = RunState.from_meta(ck["meta"], ck["snap"], records=part)
    rec = recorder()
    rec.restore(part, with_contact=False)
    rec.rows = {k: v[:state.k_out + 1] for k, v in rec.rows.items()}   # as first_outputs
    cont = Oscillator(snapshot=state.snapshot, remesh=True)
    state, rec = run(cont, state=state, rec=rec, out_dir=tmp_path, remesh_every=0.3)
    a, b = rec.solution({}), whole.solution({})
    assert np.array_equal(a.t, b.t) and np.array_equal(a.conveyance, b.conveyance)
    assert [r.t for r in state.remeshes] == pytest.approx([r.t for r in whole_state.remeshes])


def test_adapt_records_go_to_the_state_and_not_at_the_last_output():
    """Remesh checks due every 0.2 s (next_check starts at 0.2) and a chart switch at 0.7:
    records at 0.2, 0.4, 0.6, 0.8 (not at the last output, 1.0) and the chart in charts."""
    state, _ = run(Oscillator(remesh=True, chart_at=0.7), remesh_every=0.2)
    assert [r.t for r in state.remeshes] == pytest.approx([0.2, 0.4, 0.6, 0.8])
    assert [c.t for c in state.charts] == pytest.approx([0.7])
    assert state.next_check == pytest.approx(1.0)       # no check at the last output


def test_run_state_round_trip():
    """to_meta is JSON-able and from_meta of it gives the same state."""
    s = RunState(t=1.5, k_out=15, next_check=1.7, next_save=5.0,
                 remeshes=[RemeshRecord(t=1.0, k=-2, s_loop=3.0, energy_before=2.0,
                                        energy_after=2.1, attachment_force_before=np.ones(2),
                                        attachment_force_after=np.full(2, 1.5), force_jump=0.5,
                                        rope=0, wall=0.01, fine_part_centre_after=4.0)],
                 charts=[ChartSwitch(1.2, 0.0, 1.5, 0.3, 0.9, 1.0, 1.01, rope=0)],
                 counts=[123, 45], wall_integration=9.5, rbrsd_switches=3, crossed=[0.75],
                 settings=dict(t_end=3.0, h=0.01, output_interval=0.1, moving_mesh=False))
    meta = json.loads(json.dumps(s.to_meta()))
    back = RunState.from_meta(meta, dict(t=1.5, k_out=15))
    for name in ("t", "k_out", "next_check", "next_save", "counts", "wall_integration",
                 "rbrsd_switches", "crossed", "settings"):
        assert getattr(back, name) == getattr(s, name), name
    assert back.resumed_from == 1.5
    for a, b in zip(back.remeshes + back.charts, s.remeshes + s.charts):
        assert type(a) is type(b)
        assert json.dumps(a.to_dict(), default=list) == json.dumps(b.to_dict(), default=list)


def test_a_checkpoint_meta_of_the_earlier_layout_loads():
    """The meta dict the Exudyn backend's checkpoints hold (keys t_end, h, output_interval,
    counts, loop_following, remesh_interval, moving_mesh, next_check, next_save, remeshes,
    chart_switches, wall_integration, rbrsd_switches, n_coordinates; records as to_dict with
    arrays written as lists; no acceleration_jumps_crossed): every field is read, and to_meta
    writes every one of those keys back with the same value."""
    rem = RemeshRecord(t=0.5, k=1, s_loop=2.0, energy_before=1.0, energy_after=1.0,
                       attachment_force_before=np.array([1.0, 2.0]))
    rem.restarted(np.array([1.1, 2.0]), wall=0.02)
    meta = dict(t_end=12.0, h=0.005, output_interval=0.05, counts=[400, 130],
                loop_following=True, remesh_interval=0.05, moving_mesh=False,
                next_check=0.55, next_save=5.0, remeshes=[rem.to_dict()],
                chart_switches=[ChartSwitch(0.3, 0.0, 1.5708, 0.5, 1.0, 3.0, 3.0).to_dict()],
                wall_integration=12.25, rbrsd_switches=2, n_coordinates=1234)
    meta = json.loads(json.dumps(meta, default=lambda x: x.tolist()))
    s = RunState.from_meta(meta, dict(t=np.float64(0.5), k_out=np.int64(10)))
    assert (s.t, s.k_out, s.next_check, s.next_save) == (0.5, 10, 0.55, 5.0)
    assert s.counts == [400, 130] and s.wall_integration == 12.25 and s.rbrsd_switches == 2
    assert s.crossed == [] and s.remeshes[0].k == 1 and s.remeshes[0].force_jump == pytest.approx(0.05)
    assert np.array_equal(s.remeshes[0].attachment_force_after, [1.1, 2.0])
    assert s.charts[0].psi_to == 1.5708
    assert s.settings == dict(t_end=12.0, h=0.005, output_interval=0.05, loop_following=True,
                              remesh_interval=0.05, moving_mesh=False, n_coordinates=1234)
    again = json.loads(json.dumps(s.to_meta()))
    for key, value in meta.items():
        assert again[key] == value, key
    # an older file without chart switches
    del meta["chart_switches"]
    assert RunState.from_meta(meta, dict(t=0.5, k_out=10)).charts == []
