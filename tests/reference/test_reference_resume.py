"""Interrupting and resuming a run of the NumPy reference (reference/run.py checkpoints,
``exuhoist run --resume``): the truth is the same run done in one go.

The small hoist of test_reference_system with a weak RBRSD (mu = 0.002: both ends switch
between stick and slip before and after the interruption), the trip's first acceleration jump
at 1.633 s after it, and a mesh whose parts I and IX have equal elements, so that the
loop-following remesh runs (checks every 0.25 s: shifts at 0.25 s and 1.25 s).
"""
from __future__ import annotations

import json
import os
import signal

import numpy as np
import pytest

from exuhoist import api
from exuhoist.reference import run as rr
from exuhoist.reference.genalpha import GeneralizedAlpha
from exuhoist.run.driver import first_outputs
from exuhoist.model.scenario import Scenario
from cases import SMALL
from exuhoist import NumpyBackend

LF = {**SMALL, "rbrsd.mu": 0.002,
      "mesh.part_lengths": (2.0, 0.5, 0.5, 1.0, 4.0, 2.0, 2.0, 2.0, 36.0),
      "mesh.element_lengths": (1.0, 0.5, 0.5, 1.0, 0.5, 1.0, 1.0, 1.0, 1.0)}
T = 1.7                     # past the acceleration jump at 1.633 s
RUN = dict(output_interval=0.05, backend=NumpyBackend(remesh_interval=0.25))


@pytest.fixture(scope="module")
def scenario():
    return Scenario.paper().with_updates(LF)


@pytest.fixture(scope="module")
def one_go(scenario):
    sol = rr.simulate(scenario, T, progress=False, **RUN)
    # what the comparison relies on: switches on both sides of 1.0 s, the jump, two remeshes
    slip = sol.rbrsd_slip
    assert np.any(np.diff(slip[sol.t < 1.0], axis=0)) and np.any(np.diff(slip[sol.t > 1.0],
                                                                         axis=0))
    assert sol.info["acceleration_jumps_crossed"] == pytest.approx([1.6329931618554518])
    assert sol.info["remesh_times"] == pytest.approx([0.25, 1.25])
    return sol


def differences(sol, ref):
    """max |sol - ref| / peak |ref| of every stored channel."""
    assert sol.t.shape == ref.t.shape and np.abs(sol.t - ref.t).max() <= 1e-12
    out = {}
    for name in ("conveyance", "end_twist_rate", "rbrsd_slip", "rbrsd_torque", "hoisting_left",
                 "hoisting_right", "sheave_tension", "conveyance_tension",
                 "conveyance_acceleration", "attachment_force"):
        a, b = getattr(sol, name), getattr(ref, name)
        assert a.shape == b.shape, name
        out[name] = np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)
    for name in ("r", "phi", "s"):
        a, b = (np.asarray(getattr(x.balance_rope, name)) for x in (sol, ref))
        assert a.shape == b.shape, name
        out[name] = np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)
    for name in ("contact_count", "contact_overlap", "contact_force"):
        a, b = (np.asarray(x.info[name], float) for x in (sol, ref))
        out[name] = np.abs(a - b).max() / max(np.abs(b).max(), 1.0)
    return out


def assert_same_run(sol, ref, rtol=1e-12):
    assert np.array_equal(sol.t, ref.t)
    diff = differences(sol, ref)
    assert max(diff.values()) <= rtol, diff
    for key in ("steps", "newton_iterations", "jacobians", "remesh_times",
                "acceleration_jumps_crossed"):
        assert sol.info[key] == ref.info[key], key


def _stop_in_step(monkeypatch, t_stop, action):
    """GeneralizedAlpha.step calls action() once, at the first step after t_stop (inside an
    output interval, as a Ctrl-C or a kill would come)."""
    step, done = GeneralizedAlpha.step, []

    def patched(self, h=None):
        if self.t > t_stop and not done:
            done.append(self.t)
            action()
        return step(self, h)
    monkeypatch.setattr(GeneralizedAlpha, "step", patched)


def test_killed_and_interrupted_run_resumes_to_the_run_in_one_go(tmp_path, scenario, one_go,
                                                                  monkeypatch, capsys):
    """A run that dies at 0.9 s without writing anything (SystemExit passes by drive's
    handlers, as a SIGKILL would) leaves the checkpoint of its last periodic save (save_every
    = 0.4 s: at 0.8 s, after the remesh at 0.25 s). Resumed from there (exuhoist.api.resume:
    the backend read from the run folder), it gets SIGINT at 1.02 s, inside the interval
    ending at 1.05 s: it stops after that interval with its checkpoint written there
    (run_loop.StopRequest). Resumed again, through the remesh at 1.25 s, the stick/slip
    switches and the acceleration jump: every channel equal to the run in one go, bit for bit
    (the checkpoint holds the whole generalized-alpha state), and so are the step, Newton and
    factorisation counts."""
    def die():
        raise SystemExit("killed")
    _stop_in_step(monkeypatch, 0.9, die)
    with pytest.raises(SystemExit):
        rr.simulate(scenario, T, progress=False, out_dir=tmp_path, save_every=0.4, **RUN)
    monkeypatch.undo()
    snap, meta, part = rr.read_checkpoint(tmp_path)
    assert snap["t"] == pytest.approx(0.8) and "interrupted" not in part.info
    assert meta["backend"] == "numpy" and len(meta["remeshes"]) == 1
    _stop_in_step(monkeypatch, 1.02, lambda: os.kill(os.getpid(), signal.SIGINT))
    with pytest.raises(KeyboardInterrupt):
        api.resume(tmp_path, progress=False)
    monkeypatch.undo()
    assert "--resume" in capsys.readouterr().err
    snap, meta, part = rr.read_checkpoint(tmp_path)
    assert snap["t"] == pytest.approx(1.05) and part.t.size == snap["k_out"] + 1 == 22
    assert part.info["interrupted"] is True and part.info["resumed_from"] == pytest.approx(0.8)
    assert list(snap["events"]) == pytest.approx([1.63299316])
    cont = api.resume(tmp_path, progress=False)
    assert cont.info["resumed_from"] == pytest.approx(1.05)
    assert_same_run(cont, one_go, rtol=0.0)
    assert not (tmp_path / "solution.partial.npz").exists()
    assert (tmp_path / "solution.npz").exists()


def test_finished_run_is_extended_with_its_last_adaptation(tmp_path, scenario, one_go):
    """A run finished at 0.25 s writes its checkpoint before the remesh check due there (the
    last output is not adapted); resume(t_end=0.5) makes that remesh first, so the extended
    run is the run in one go up to 0.5 s (its first 11 outputs), bit for bit. A run cannot be
    resumed to where it already is."""
    first = rr.simulate(scenario, 0.25, progress=False, out_dir=tmp_path, **RUN)
    assert first.info["remesh_count"] == 0
    with pytest.raises(ValueError, match="already reached"):
        api.resume(tmp_path, progress=False)
    cont = api.resume(tmp_path, t_end=0.5, progress=False)
    assert cont.info["remesh_times"] == [0.25]
    ref = first_outputs(one_go, 11)
    assert np.array_equal(cont.t, ref.t)
    diff = differences(cont, ref)
    assert max(diff.values()) == 0.0, diff
    assert np.array_equal(cont.conveyance[:first.t.size], first.conveyance)


def test_what_a_checkpoint_does_not_keep_stays_within_the_newton_tolerance(tmp_path):
    """What a checkpoint does not reproduce bit for bit, on the fixed mesh of the small hoist,
    0.15 s extended to 0.5 s: modified Newton's LU kept across steps (reuse_jacobian=True; the
    resumed run factorises at its first step). It moves the converged Newton iterates by no
    more than the Newton tolerance: measured 1.5e-9 of the RBRSD torque's peak, the other
    channels less. The run that ends at t_end = 0.15 has its last output where the longer run
    has it (3 * 0.05, an ulp above 0.15: one output-time rule for both backends)."""
    sc = Scenario.paper().with_updates({**SMALL, "rbrsd.mu": 0.002})
    ref = rr.simulate(sc, 0.5, progress=False, output_interval=0.05, backend=NumpyBackend(reuse_jacobian=True))
    first = rr.simulate(sc, 0.15, progress=False, output_interval=0.05, out_dir=tmp_path, backend=NumpyBackend(reuse_jacobian=True))
    assert first.t[-1] == ref.t[3] == 3 * 0.05
    cont = api.resume(tmp_path, t_end=0.5, progress=False)
    diff = differences(cont, ref)
    assert max(diff.values()) <= 1e-7, diff


def test_damaged_or_missing_checkpoint_is_one_line(tmp_path, scenario, capsys):
    """--resume of a numpy run folder whose checkpoint is damaged (a key missing, truncated)
    or a folder without one: exit 2 and a one-line reason, before any static solve."""
    from exuhoist.cli import main
    rr.simulate(scenario, 0.1, progress=False, out_dir=tmp_path, output_interval=0.05)
    good = (tmp_path / "checkpoint.npz").read_bytes()
    with np.load(tmp_path / "checkpoint.npz") as z:
        arrays = {k: z[k] for k in z.files if k != "a"}
        meta = json.loads(str(z["meta_json"]))
    assert meta["backend"] == "numpy" and meta["finished"] is True
    np.savez_compressed(tmp_path / "checkpoint.npz", **arrays)
    for content, words in ((None, "missing a"), (good[: len(good) // 2], "truncated")):
        if content is not None:
            (tmp_path / "checkpoint.npz").write_bytes(content)
        assert main(["run", "--resume", str(tmp_path)]) == 2
        err = capsys.readouterr().err
        lines = [ln for ln in err.splitlines() if ln.strip() and "resuming the run" not in ln]
        assert "Traceback" not in err and len(lines) == 1, err
        assert "checkpoint.npz is damaged" in lines[0] and words in lines[0], lines
    (tmp_path / "checkpoint.npz").unlink()
    with pytest.raises(FileNotFoundError, match="numpy backend .* no checkpoint.npz"):
        api.resume(tmp_path, progress=False)
