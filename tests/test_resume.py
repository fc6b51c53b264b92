"""Interrupting and resuming an Exudyn run (plugin/run.py checkpoints, ``exuhoist run
--resume``): the independent truth is the same run done in one go."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

exu = pytest.importorskip("exudyn")

from exuhoist.scenario import Scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def paper_static():
    from exuhoist.plugin.static import solve_static
    return solve_static(Scenario.paper())


def test_resume_continues_the_same_run(tmp_path, paper_static):
    """0 -> 1 s in one go versus 0 -> 0.5 s, then resume to 1 s: the restart (consistent
    accelerations) changes the conveyance by < 1e-5 of its range and the end twist rates by
    < 1 % of their peak; the outputs before 0.5 s are the stored ones, bit for bit."""
    from exuhoist.plugin.run import resume, simulate
    sc = Scenario.paper()
    whole = simulate(sc, 1.0, progress=False, static=paper_static)
    first = simulate(sc, 0.5, progress=False, out_dir=tmp_path, static=paper_static)
    cont = resume(tmp_path, t_end=1.0, progress=False)
    assert np.allclose(cont.t, whole.t, atol=1e-12, rtol=0)
    n = first.t.size
    assert np.array_equal(cont.conveyance[:n], first.conveyance)
    rng = np.ptp(whole.conveyance, axis=0).max()
    assert np.abs(cont.conveyance - whole.conveyance).max() < 1e-5 * rng
    peak = np.abs(whole.end_twist_rate).max()
    assert np.abs(cont.end_twist_rate - whole.end_twist_rate).max() < 1e-2 * peak
    assert np.abs(cont.balance_rope.r - whole.balance_rope.r).max() < 1e-4
    assert cont.info["resumed_from"] == pytest.approx(0.5)
    assert cont.info["steps"] == whole.info["steps"] == 100
    # a finished run cannot be "resumed" to where it already is
    with pytest.raises(ValueError, match="already reached"):
        resume(tmp_path, t_end=1.0, progress=False)


def test_cli_kill_and_resume(tmp_path):
    """A SIGTERM to ``exuhoist run`` keeps the outputs so far (exit 130, partial solution +
    checkpoint); ``exuhoist run --resume DIR`` finishes the run and writes the report."""
    from exuhoist.solution import load
    out = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    cmd = [sys.executable, "-m", "exuhoist.cli", "run", "--t-end", "1.5", "--out", str(out)]
    p = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, env=env,
                         cwd=tmp_path)
    seen = b""
    while b"[exudyn] t =" not in seen:           # integration under way
        ch = p.stderr.read(1)
        assert ch, seen.decode(errors="replace")
        seen += ch
    p.send_signal(signal.SIGTERM)
    err = seen + p.stderr.read()
    assert p.wait(timeout=120) == 130, err.decode(errors="replace")
    assert b"--resume" in err
    part = load(out / "solution.partial.npz")
    assert (out / "checkpoint.npz").exists() and part.info["interrupted"] is True
    t_stop = float(part.t[-1])
    assert 0.0 < t_stop < 1.5
    r = subprocess.run([sys.executable, "-m", "exuhoist.cli", "run", "--resume", str(out)],
                       capture_output=True, env=env, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr.decode(errors="replace")
    sol = load(out / "solution.npz")
    assert sol.t[-1] == pytest.approx(1.5) and sol.t.size == 31
    assert np.array_equal(sol.t[:part.t.size], part.t)
    assert np.array_equal(sol.conveyance[:part.t.size], part.conveyance)
    assert not (out / "solution.partial.npz").exists()
    assert (out / "summary.json").stat().st_size > 0 and (out / "fig5.png").stat().st_size > 0


def test_cli_resume_bad_folder(tmp_path):
    from exuhoist.cli import main
    assert main(["run", "--resume", str(tmp_path / "nothing")]) == 2
    assert main(["run", "--resume", str(tmp_path)]) == 2


def test_failure_keeps_results_and_says_why(tmp_path, paper_static, monkeypatch):
    """A failure inside Exudyn's integration (here: an error raised by the torsion object's
    force callback after a hundred calls) stops the run with a SimulationError that names the
    cause and the kept time; the partial solution and the checkpoint are on disk and can be
    resumed. (A singular frame in a Newton iterate does not stop the run: it gives a NaN force
    and Exudyn halves the step.)"""
    from exuhoist.plugin import balance_rope as bmod
    from exuhoist.plugin.run import SimulationError, read_checkpoint, simulate
    orig = bmod.TorsionCoupling.uf_force
    calls = {"n": 0}

    def failing(self, *args):
        calls["n"] += 1
        if calls["n"] > 120:
            raise RuntimeError("injected failure in the torsion force")
        return orig(self, *args)

    monkeypatch.setattr(bmod.TorsionCoupling, "uf_force", failing)
    with pytest.raises(SimulationError) as info:
        simulate(Scenario.paper(), 1.0, progress=False, out_dir=tmp_path, static=paper_static)
    err = info.value
    assert "injected failure" in str(err)
    assert "kept in" in str(err) and 0 < err.t_kept <= err.t_failed < 1.0
    assert err.partial.t[-1] == pytest.approx(err.t_kept)
    snap, meta, part = read_checkpoint(tmp_path)
    assert part.info["failed"] is True and "injected failure" in part.info["error"]
    assert snap["t"] == pytest.approx(err.t_kept) and part.t.size == err.partial.t.size


def test_cli_reports_a_failed_run(tmp_path, monkeypatch, capsys):
    """exuhoist run on a failing integration: exit 4, the reason on stderr, and the summary
    and figures of what was computed (never lost results)."""
    import exuhoist.api
    from exuhoist import cli
    from exuhoist.plugin.run import SimulationError

    def fake(sc, t_end=None, backend="exudyn", progress=True, out_dir=None, **kw):
        from exuhoist.plugin.run import simulate
        part = simulate(sc, 0.4, progress=False)
        part.info.update(failed=True, t_failed=0.43, error="ValueError: test")
        raise SimulationError("integration failed at t = 0.43 s (test)", 0.43, 0.4, part)

    monkeypatch.setattr(exuhoist.api, "simulate", fake)
    out = tmp_path / "run"
    assert cli.main(["run", "--out", str(out)]) == 4
    err = capsys.readouterr().err
    assert "integration failed at t = 0.43 s" in err
    import json
    summ = json.loads((out / "summary.json").read_text())
    assert summ["failed"] is True and summ["t_failed"] == 0.43
    assert (out / "fig5.png").stat().st_size > 10000
