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

import exudyn as exu  # noqa: E402

from exuhoist.model.scenario import Scenario  # noqa: E402
from exuhoist import ExudynBackend

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def paper_static():
    from exuhoist.plugin.static import solve_static
    return solve_static(Scenario.paper())


T_END = 0.6          # paper case: RBRSD switches in the first 0.3 s, both ends slipping


@pytest.fixture(scope="module")
def uninterrupted(paper_static):
    """The paper case 0 -> T_END in one go: the truth a resumed run must repeat."""
    from exuhoist.plugin.run import simulate
    return simulate(Scenario.paper(), T_END, progress=False, static=paper_static, backend=ExudynBackend(moving_mesh=False))


def assert_same_run(sol, ref, rtol=1e-12):
    """Every stored output of sol equals ref's to rtol of the field's peak (the goal of a
    resume: the checkpoint holds the integrator's whole state, docs/design.md "Checkpoints and resume")."""
    assert sol.t.shape == ref.t.shape and np.array_equal(sol.t, ref.t)
    for name in ("conveyance", "end_twist_rate", "rbrsd_slip", "rbrsd_torque",
                 "hoisting_left", "hoisting_right"):
        a, b = getattr(sol, name), getattr(ref, name)
        assert np.abs(a - b).max() <= rtol * max(np.abs(b).max(), 1e-300), name
    for name in ("r", "phi", "velocity"):
        a, b = getattr(sol.balance_rope, name), getattr(ref.balance_rope, name)
        assert np.abs(a - b).max() <= rtol * np.abs(b).max(), name
    # the section forces hold the accelerations, which the resumed solver reproduces to its
    # Newton tolerance (measured 1.5e-10 of the top tension at the attachment node): compared
    # to 1e-8 of the tension and of the bending moment
    b = ref.balance_rope
    scale = {"axial_force": b.axial_force, "shear_force": b.axial_force,
             "bending_moment": b.bending_moment, "twisting_moment": b.bending_moment,
             "curvature": b.curvature}
    for name, s in scale.items():
        d = np.abs(getattr(sol.balance_rope, name) - getattr(b, name)).max()
        assert d <= max(rtol, 1e-8) * np.abs(s).max(), name


@pytest.fixture(scope="module")
def moving_one_go(paper_static):
    """The paper case 0 -> T_END in one go on the axially moving mesh."""
    from exuhoist.plugin.run import simulate
    ref = simulate(Scenario.paper(), T_END, progress=False, static=paper_static,
                   backend=ExudynBackend(moving_mesh=True))
    assert ref.info["moving_mesh"] is True
    return ref


def test_moving_mesh_resume_continues_the_run(tmp_path, paper_static, moving_one_go):
    """The axially moving mesh: 0 -> T_END in one go versus 0 -> T_END/2, then resume: the
    same run bit for bit. The checkpoint holds the same integrator state as on the fixed mesh
    plus the mesh motion as it is (its reference mesh's own element and part lengths: a mesh
    rebuilt from the node coordinates differs in the last bits) and the whole-rope element's
    gravity vector, which the element updates by the change of its transition elements' terms
    at every new time (a running sum: rebuilt from the reference lengths it differs in the last
    bits, which the stiff rope, EA/T about 2000, carried into the state as 2.6e-10 of the
    twist-rate peak). A restart with recomputed consistent accelerations differs by 6e-4."""
    from exuhoist import resume
    from exuhoist.plugin.run import simulate
    sc = Scenario.paper()
    simulate(sc, T_END / 2, progress=False, out_dir=tmp_path, static=paper_static, backend=ExudynBackend(moving_mesh=True))
    cont = resume(tmp_path, t_end=T_END, progress=False, static=paper_static)
    assert cont.info["moving_mesh"] is True
    assert_same_run(cont, moving_one_go, rtol=0.0)
    assert cont.info["steps"] == moving_one_go.info["steps"] == 60
    assert cont.info["newton_iterations"] == moving_one_go.info["newton_iterations"]

    # the recovered section force at the rope's ends (on the moving mesh: from the material
    # balance) is the force on the conveyances, an independent output (the multipliers of
    # the attachment constraints)
    br = moving_one_go.balance_rope
    end = np.hypot(br.axial_force[:, [0, -1]], br.shear_force[:, [0, -1]])
    F = np.linalg.norm(moving_one_go.attachment_force, axis=2)
    assert np.abs(end - F).max() < 1e-8 * F.max()


def test_moving_mesh_interrupted_mid_run_resumes_bit_for_bit(tmp_path, paper_static,
                                                             moving_one_go, monkeypatch):
    """Ctrl-C inside the output interval ending at 0.35 s of a moving-mesh run (its checkpoint
    written there, mid-run: no adaptation left undone), resumed without a static state of the
    caller and with the static solver disabled: the checkpoint's static state builds the
    hoist, and the run is the run in one go bit for bit."""
    import exuhoist.plugin.static as pstatic
    from exuhoist import resume
    from exuhoist.plugin.run import simulate
    from exuhoist.plugin.stepper import ExudynStepper
    advance = ExudynStepper.advance

    def interrupted(self, t):
        if t > 0.33:
            raise KeyboardInterrupt("test")
        return advance(self, t)
    monkeypatch.setattr(ExudynStepper, "advance", interrupted)
    with pytest.raises(KeyboardInterrupt):
        simulate(Scenario.paper(), T_END, progress=False, out_dir=tmp_path, static=paper_static,
                 backend=ExudynBackend(moving_mesh=True))
    monkeypatch.undo()
    def never(*a, **k):
        raise AssertionError("a static solve on resume")
    monkeypatch.setattr(pstatic, "solve_static", never)
    cont = resume(tmp_path, progress=False)
    assert cont.info["resumed_from"] == pytest.approx(0.3)
    assert_same_run(cont, moving_one_go, rtol=0.0)


def test_finished_run_extended_makes_the_adaptation_its_end_skipped(tmp_path, paper_static):
    """A run's last output makes no adaptation (no chart switch, re-split or remesh: nothing
    follows it). Extended, the run makes it first, as the longer run did at that output: a
    chart switch forced at 0.2 s, run 0 -> 0.4 s in one go, versus 0 -> 0.2 s finished and
    extended to 0.4 s: the same run, bit for bit (as above)."""
    from exuhoist import resume
    from exuhoist.plugin.run import simulate
    sc = Scenario.paper()
    kw = dict(progress=False, static=paper_static, backend=ExudynBackend(chart_following=[(0.2, 0.6)]))
    ref = simulate(sc, 0.4, **kw)
    first = simulate(sc, 0.2, out_dir=tmp_path, **kw)
    assert ref.info["chart_switch_count"] == 1 and first.info["chart_switch_count"] == 0
    cont = resume(tmp_path, t_end=0.4, progress=False, static=paper_static)
    assert cont.info["chart_switch_count"] == 1
    assert_same_run(cont, ref, rtol=0.0)


def test_resume_continues_the_same_run(tmp_path, paper_static, uninterrupted):
    """The loop-following mesh (Exudyn's cable elements; moving_mesh=False):
    0 -> T_END in one go versus 0 -> T_END/2, then resume: the same run (1e-12 of every
    field's peak; bit for bit in practice), because the checkpoint holds the algorithmic
    accelerations, the accelerations, the solver's clock and step, the split-mass bases, the
    Newton policy and the contact cache (a restart with recomputed consistent accelerations
    differed by 6e-4 of the twist-rate peak). The outputs before T_END/2 are the stored ones."""
    from exuhoist import resume
    from exuhoist.plugin.run import simulate
    sc = Scenario.paper()
    first = simulate(sc, T_END / 2, progress=False, out_dir=tmp_path, static=paper_static, backend=ExudynBackend(moving_mesh=False))
    cont = resume(tmp_path, t_end=T_END, progress=False, static=paper_static)
    n = first.t.size
    assert np.array_equal(cont.conveyance[:n], first.conveyance)
    assert_same_run(cont, uninterrupted)
    assert cont.info["resumed_from"] == pytest.approx(T_END / 2)
    assert cont.info["steps"] == uninterrupted.info["steps"] == 60
    assert cont.info["newton_iterations"] == uninterrupted.info["newton_iterations"]
    # a finished run cannot be "resumed" to where it already is
    with pytest.raises(ValueError, match="already reached"):
        resume(tmp_path, t_end=T_END, progress=False)


RUNNER = """
import pickle, sys
from exuhoist.log import configure
configure()                      # the library's messages (logger "exuhoist") on stderr
from exuhoist.model.scenario import Scenario
from exuhoist import ExudynBackend
from exuhoist.plugin.run import simulate
static = pickle.load(open(sys.argv[1], "rb"))
simulate(Scenario.paper(), float(sys.argv[3]), progress=True, out_dir=sys.argv[2], static=static,
         save_every=float(sys.argv[4]), backend=ExudynBackend(moving_mesh=False))
"""


def _run_until_checkpoint(tmp_path, paper_static, name, save_every):
    """Start a run in a child process (the same static state, pickled) and return it as soon
    as its first checkpoint is on disk."""
    import pickle
    import time
    st = tmp_path / "static.pkl"
    if not st.exists():
        st.write_bytes(pickle.dumps(paper_static))
    script = tmp_path / "runner.py"
    script.write_text(RUNNER)
    out = tmp_path / name
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    p = subprocess.Popen([sys.executable, str(script), str(st), str(out), str(T_END),
                          str(save_every)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         env=env, cwd=tmp_path)
    t0 = time.monotonic()
    while not (out / "checkpoint.npz").exists():
        assert p.poll() is None, p.stderr.read().decode(errors="replace")
        assert time.monotonic() - t0 < 600, "no checkpoint after 600 s"
        time.sleep(0.02)
    return p, out


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_interrupted_run_resumes_to_the_same_run(tmp_path, paper_static, uninterrupted, sig):
    """A run interrupted by SIGINT (Ctrl-C: it stops after the current output interval and
    writes the checkpoint there) or killed by SIGKILL (nothing written at the kill: the last
    checkpoint, save_every = 0.1 s, is what is left), then resumed, is the run done in one go
    (1e-12 of every field's peak)."""
    from exuhoist import resume
    from exuhoist.plugin.checkpoint import read_checkpoint
    p, out = _run_until_checkpoint(tmp_path, paper_static, sig.name, save_every=0.1)
    p.send_signal(sig)
    err = p.communicate(timeout=300)[1].decode(errors="replace")
    assert p.returncode != 0, err
    snap, _, part = read_checkpoint(out)
    assert 0.0 < snap["t"] < T_END, err
    if sig == signal.SIGINT:
        assert part.info["interrupted"] is True and "--resume" in err
    cont = resume(out, progress=False, static=paper_static)
    assert cont.info["resumed_from"] == pytest.approx(snap["t"])
    assert_same_run(cont, uninterrupted)


@pytest.mark.slow          # the CLI path; test_faults kills and resumes a run in-suite
def test_cli_kill_and_resume(tmp_path):
    """A SIGTERM to ``exuhoist run`` keeps the outputs so far (exit 130, partial solution +
    checkpoint); ``exuhoist run --resume DIR`` finishes the run and writes the report."""
    from exuhoist.results.solution import load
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
    from exuhoist.errors import SimulationError
    from exuhoist.plugin.checkpoint import read_checkpoint
    from exuhoist.plugin.run import simulate
    orig = bmod.TorsionCoupling.uf_force
    calls = {"n": 0}

    def failing(self, *args):
        calls["n"] += 1
        if calls["n"] > 120:
            raise RuntimeError("injected failure in the torsion force")
        return orig(self, *args)

    monkeypatch.setattr(bmod.TorsionCoupling, "uf_force", failing)
    with pytest.raises(SimulationError) as info:
        simulate(Scenario.paper(), 1.0, progress=False, out_dir=tmp_path, static=paper_static, backend=ExudynBackend(moving_mesh=False))       # the patched callback is the cable path's
    err = info.value
    assert "injected failure" in str(err)
    assert "kept in" in str(err) and 0 < err.t_kept <= err.t_failed < 1.0
    assert err.partial.t[-1] == pytest.approx(err.t_kept)
    snap, meta, part = read_checkpoint(tmp_path)
    assert part.info["failed"] is True and "injected failure" in part.info["error"]
    assert snap["t"] == pytest.approx(err.t_kept) and part.t.size == err.partial.t.size


@pytest.mark.slow
def test_cli_reports_a_failed_run(tmp_path, monkeypatch, capsys):
    """exuhoist run on a failing integration: exit 4, the reason on stderr, and the summary
    and figures of what was computed (never lost results)."""
    import exuhoist.api
    from exuhoist import cli
    from exuhoist.errors import SimulationError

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


def test_a_truncated_a_alg_is_refused_as_damaged_before_any_work(tmp_path, paper_static,
                                                                  monkeypatch):
    """An Exudyn checkpoint whose algorithmic accelerations lost values (or hold a NaN) is
    refused as damaged before the hoist is built; it is never taken for a fresh start (which
    resumed with exit 0 and a different run)."""
    import json
    from exuhoist import resume
    from exuhoist.plugin.run import simulate
    simulate(Scenario.paper(), 0.1, progress=False, out_dir=tmp_path, static=paper_static)
    ck = tmp_path / "checkpoint.npz"
    with np.load(ck) as z:
        arrays = {k: z[k] for k in z.files if k != "meta_json"}
        meta = str(z["meta_json"])

    def never(*a, **k):
        raise AssertionError("the hoist was built")
    monkeypatch.setattr(ExudynBackend, "build", never)
    for change, words in ((lambda a: a.update(a_alg=a["a_alg"][:-5]), "a_alg has shape"),
                          (lambda a: a["a_alg"].__setitem__(3, np.nan), "a_alg holds 1")):
        damaged = {k: v.copy() for k, v in arrays.items()}
        change(damaged)
        np.savez_compressed(ck, meta_json=np.array(meta), **damaged)
        with pytest.raises(ValueError, match=f"checkpoint.npz is damaged .*{words}"):
            resume(tmp_path, t_end=0.2, progress=False)
    assert json.loads(meta)["n_coordinates"] == arrays["a_alg"].size
