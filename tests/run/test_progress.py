"""progress.SavePolicy / Progress: saves at the first output after every ``every`` simulated
seconds (however fast the machine), the state a checkpoint carries, and the one progress line;
the NumPy reference keeps its partial solution on that schedule and when it stops."""
from pathlib import Path

import numpy as np
import pytest

from exuhoist.run.progress import Progress, SavePolicy
from exuhoist import NumpyBackend


def _saves(policy, times):
    out = []
    for t in times:
        if policy.due(t):
            policy.saved(t)
            out.append(round(t, 9))
    return out


def test_saves_follow_simulated_time():
    """The first output saves (a kill after it keeps the run's start), then the first output
    at or after each multiple of ``every``."""
    t = np.arange(1, 41) * 0.05                      # outputs 0.05 .. 2.0 s
    assert _saves(SavePolicy(0.3), t) == [0.05, 0.3, 0.6, 0.9, 1.2, 1.5, 1.8]
    assert _saves(SavePolicy(0.3, first=False), t) == [0.3, 0.6, 0.9, 1.2, 1.5, 1.8]
    # an interval longer than the saving period: one save per output, no backlog
    assert _saves(SavePolicy(0.1), np.arange(1, 6) * 0.25) == [0.25, 0.5, 0.75, 1.0, 1.25]
    assert _saves(SavePolicy(0.0), t[:3]) == [0.05, 0.1, 0.15]      # 0: every output
    assert _saves(SavePolicy(5.0), t) == [0.05]


def test_next_save_is_computed_not_counted_up():
    """A period far below the resolution of t (1e-300 at t = 0.3, where adding it changes
    nothing) or a billion periods to skip (1e-9 s at t = 1 s, a second of additions each) cost
    one multiplication: the next save is the next multiple of the period after t, or the next
    output."""
    import time
    for every, t in ((1e-300, 0.3), (1e-9, 1.0), (1e-8, 1e4), (5e-324, 1e5)):
        p = SavePolicy(every, None, first=False)
        wall = time.perf_counter()
        p.saved(t)
        assert time.perf_counter() - wall < 0.05, every
        assert t < p.next_save <= t + max(2 * every, 1e-8 * t), (every, p.next_save)
        assert p.due(t + 0.05) and not p.due(t)
    p = SavePolicy(0.3, None, first=False)
    p.saved(0.9000000000000001)                      # 18 * 0.05: on the multiple 3 * 0.3
    assert p.next_save == pytest.approx(1.2)


def test_a_save_period_below_the_step_is_refused():
    from exuhoist.run.progress import check_save_every
    check_save_every(0.0, 0.01)
    check_save_every(0.01, 0.01)
    for bad in (1e-300, 0.005, -1.0, float("nan")):
        with pytest.raises(ValueError, match="below the time step h = 0.01 s"):
            check_save_every(bad, 0.01)


def test_next_save_is_the_checkpoint_state():
    """A policy restarted from the stored next_save saves where the uninterrupted one does."""
    t = np.arange(1, 41) * 0.05
    one = _saves(SavePolicy(0.3), t)
    first = SavePolicy(0.3)
    done = _saves(first, t[:15])
    again = SavePolicy(0.3, next_save=first.next_save)
    assert done + _saves(again, t[15:]) == one


def test_wall_clock_adds_saves(monkeypatch):
    clock = [0.0]
    monkeypatch.setattr("exuhoist.run.progress.time.perf_counter", lambda: clock[0])
    p = SavePolicy(10.0, wall_every=60.0, first=False)
    clock[0] = 59.0
    assert not p.due(1.0)
    clock[0] = 61.0
    assert p.due(1.0)
    p.saved(1.0)
    assert not p.due(1.1) and p.next_save == 10.0


@pytest.mark.parametrize("every, wall", [(-1.0, None), (float("nan"), None), (1.0, -5.0)])
def test_bad_periods_are_refused(every, wall):
    with pytest.raises(ValueError, match="save_every"):
        SavePolicy(every, wall)


def test_progress_line_is_throttled_and_ends(capsys, monkeypatch):
    clock = [0.0]
    monkeypatch.setattr("exuhoist.run.progress.time.perf_counter", lambda: clock[0])
    p = Progress(True, "numpy", interval=1.0)
    p(0.1, 1.0, 0.5)
    clock[0] = 0.5
    p(0.2, 1.0, 1.0)                                  # within the interval: not drawn
    clock[0] = 0.6
    p(1.0, 1.0, 3.0)                                  # the end is always drawn
    err = capsys.readouterr().err
    assert err.count("[numpy] t =") == 2 and "0.200" not in err and err.endswith("\n")
    assert "ETA      4.5 s" in err                    # 0.5 s for a tenth: 4.5 s to go
    Progress(False)(0.5, 1.0, 1.0)
    assert capsys.readouterr().err == ""


def test_progress_is_one_line_per_update_off_a_terminal_and_a_bar_on_one(capsys, monkeypatch):
    """Piped into a log file: each update its own line (no carriage return); on a terminal a
    tqdm bar redrawn in place, closed at the end."""
    clock = [0.0]
    monkeypatch.setattr("exuhoist.run.progress.time.perf_counter", lambda: clock[0])
    p = Progress(True, "exudyn", interval=1.0)
    for k in range(1, 5):
        clock[0] = 2.0 * k
        p(0.25 * k, 1.0, 2.0 * k)
    err = capsys.readouterr().err
    assert "\r" not in err and err.count("\n") == 4 and err.count("[exudyn] t =") == 4
    monkeypatch.setattr("exuhoist.run.progress.is_terminal", lambda: True)
    p = Progress(True, "exudyn", interval=1.0)
    for k in range(1, 5):
        clock[0] = 2.0 * k
        p(0.25 * k, 1.0, 2.0 * k)
    err = capsys.readouterr().err
    assert "\r" in err and "[exudyn] t =    1.000 / 1 s" in err and err.endswith("\n")
    assert p._bar is None                                       # closed at t_end


def test_reference_saves_on_simulated_time(tmp_path, monkeypatch):
    """The NumPy reference writes solution.partial.npz at the first output and the first
    outputs after 0.15 and 0.3 simulated s (output interval 0.05 s), then solution.npz."""
    from exuhoist.reference.run import simulate
    from exuhoist.results.solution import Solution
    from cases import small
    written = []
    orig = Solution.save

    def spy(self, path):
        written.append((Path(path).name, round(float(self.t[-1]), 9), dict(self.info)))
        orig(self, path)

    monkeypatch.setattr(Solution, "save", spy)
    simulate(small(), 0.4, progress=False, out_dir=tmp_path, save_every=0.15)
    assert [w[0] for w in written] == ["solution.partial.npz"] * 3 + ["solution.npz"]
    assert [w[1] for w in written] == [0.05, 0.15, 0.3, 0.4]
    assert written[1][2]["partial"] and written[1][2]["t_reached"] == pytest.approx(0.15)
    assert not (tmp_path / "solution.partial.npz").exists()


def test_reference_newton_failure_keeps_the_outputs(tmp_path):
    """A Newton failure of the reference (here a force that turns NaN after 0.2 s) raises
    SimulationError with the outputs up to the last one before it, also written as the
    partial file."""
    import exuhoist
    from exuhoist.reference.run import simulate
    from exuhoist.reference.system import HoistSystem
    from exuhoist.results.solution import load
    from cases import small
    sc = small()
    S = HoistSystem(sc)
    orig = S.force

    def force(q, v, t):
        f = orig(q, v, t)
        return f * np.nan if t > 0.2 + 1e-9 else f
    S.force = force
    with pytest.raises(exuhoist.SimulationError, match="Newton failed") as err:
        simulate(sc, 0.4, progress=False, out_dir=tmp_path, backend=NumpyBackend(system=S))
    e = err.value
    assert e.t_kept == pytest.approx(0.2) and 0.2 < e.t_failed <= 0.25
    assert e.partial.t[-1] == pytest.approx(0.2) and e.partial.info["failed"]
    part = load(tmp_path / "solution.partial.npz")
    np.testing.assert_array_equal(part.conveyance, e.partial.conveyance)
