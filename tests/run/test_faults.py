"""Faults during a run (runfolder.py, plugin/run.py checkpoints, the CLI): Ctrl-C in the static
solve and mid-run, SIGKILL mid-run, a read-only output folder, a second writer.

The truth is the file system after the fault: what a killed or interrupted run leaves must be
complete files a resume can continue, outputs already written must come back unchanged, and a
refused run must not have started. The runs use the paper case on a coarser mesh (175
elements, static solve a few seconds) because only the file handling is under test.
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from exuhoist.cli import main
from exuhoist.errors import RunFolderError
from exuhoist.files import LOCK_NAME, run_lock

ROOT = Path(__file__).resolve().parents[2]
COARSE = """name = "coarse"
[mesh]
element_lengths = [6.4, 3.2, 3.2, 3.2, 0.8, 3.2, 3.2, 3.2, 6.4]
"""
FINE = """name = "fine"
[mesh]
element_lengths = [3.2, 1.6, 1.6, 1.6, 0.4, 1.6, 1.6, 1.6, 3.2]
"""
ENV = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))


class Cli:
    """``python -m exuhoist.cli ARGS`` with its stderr collected by a thread."""

    def __init__(self, *args, cwd):
        self.p = subprocess.Popen([sys.executable, "-m", "exuhoist.cli", *map(str, args)],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=ENV,
                                  cwd=cwd)
        self.err = b""
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()

    def _read(self):
        while True:
            chunk = self.p.stderr.read1(4096)
            if not chunk:
                return
            self.err += chunk

    @property
    def text(self):
        return self.err.decode(errors="replace")

    def wait_for(self, pattern, timeout=180.0):
        """The first match of the regex in stderr (fails if the process ends before)."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            m = re.search(pattern, self.text)
            if m:
                return m
            if self.p.poll() is not None:
                self._t.join(5)
                m = re.search(pattern, self.text)
                assert m, f"exited {self.p.returncode} before {pattern!r}:\n{self.text}"
                return m
            time.sleep(0.05)
        raise AssertionError(f"timeout waiting for {pattern!r}:\n{self.text}")

    def wait_time(self, t_min):
        """Wait until the progress line shows a simulated time >= t_min; returns it."""
        while True:
            times = [float(x) for x in re.findall(r"t =\s+([0-9.]+) /", self.text)]
            if times and times[-1] >= t_min:
                return times[-1]
            self.wait_for(r"t =\s+[0-9.]+ /")
            time.sleep(0.05)
            assert self.p.poll() is None, self.text

    def finish(self, timeout=120):
        rc = self.p.wait(timeout=timeout)
        self._t.join(5)
        return rc


@pytest.fixture
def coarse(tmp_path):
    p = tmp_path / "coarse.toml"
    p.write_text(COARSE)
    return p


def test_ctrl_c_during_the_static_solve(tmp_path, coarse):
    """Ctrl-C while Exudyn's static solver runs (inside a Python user function, which Exudyn
    turns into its own error): exit 130 with one line, no traceback, no result files, the
    folder's lock released. The compiled kernels are built into numba's cache first: a
    signal that arrives while numba compiles lands in llvmlite's ctypes callback, which
    drops the KeyboardInterrupt (a second Ctrl-C is needed then), and on a fresh install
    the first static solve is where they compile."""
    from exuhoist.api import solve_static
    from exuhoist.model.scenario import Scenario
    fine = tmp_path / "fine.toml"                # a static solve of seconds, not one
    fine.write_text(FINE)
    solve_static(Scenario.from_toml(fine), backend="exudyn")
    out = tmp_path / "run"
    cli = Cli("run", fine, "--t-end", "0.3", "--out", out, cwd=tmp_path)
    cli.wait_for("static equilibrium, then")
    time.sleep(0.3)
    before = cli.text
    assert cli.p.poll() is None, before
    cli.p.send_signal(signal.SIGINT)
    assert not re.search(r"t =\s+[0-9.]+ /", before), ("the static solve ended before the "
                                                        "signal", before)
    assert cli.finish() == 130, cli.text
    assert "interrupted" in cli.text and "Traceback" not in cli.text, cli.text
    left = [n for n in ("solution.npz", "solution.partial.npz", "checkpoint.npz", LOCK_NAME)
            if (out / n).exists()]
    assert not left, (left, cli.text)


def test_sigint_then_resume_then_sigkill(tmp_path, coarse):
    """Ctrl-C mid-run: exit 130, the partial solution and the checkpoint. The resumed run goes
    on and is killed (SIGKILL, no chance to clean up) after a wall-time checkpoint
    (``--checkpoint-every 0``: at every output, though far less than 5 simulated s): a complete
    solution file and checkpoint of the resumed run remain, which read_checkpoint accepts for
    the next resume, and the outputs written before each fault come back bit for bit.
    (Resuming to the end: test_resume.py.)"""
    from exuhoist.plugin.checkpoint import read_checkpoint
    from exuhoist.results.solution import load
    out = tmp_path / "run"
    cli = Cli("run", coarse, "--t-end", "1.0", "--out", out, "--checkpoint-every", "0",
              cwd=tmp_path)
    cli.wait_time(0.05)
    cli.p.send_signal(signal.SIGINT)
    assert cli.finish() == 130, cli.text
    assert "Traceback" not in cli.text and "--resume" in cli.text
    first = load(out / "solution.partial.npz")
    t1 = float(first.t[-1])
    assert first.info["interrupted"] is True and 0.0 < t1 < 1.0
    assert read_checkpoint(out)[0]["t"] == pytest.approx(t1)

    cli = Cli("run", "--resume", out, "--checkpoint-every", "0", cwd=tmp_path)
    cli.wait_time(t1 + 0.1)
    cli.p.send_signal(signal.SIGKILL)
    assert cli.finish() == -signal.SIGKILL
    snap, meta, second = read_checkpoint(out)     # complete files (atomic writes)
    t2 = snap["t"]
    assert t2 > t1 + 0.01 and second.t[-1] == pytest.approx(t2)   # past the first stop
    n = first.t.size
    assert np.array_equal(second.conveyance[:n], first.conveyance)
    assert np.array_equal(second.balance_rope.r[:n], first.balance_rope.r)
    assert np.all(np.isfinite(second.end_twist_rate))
    with run_lock(out):                           # the killed run's lock is free
        pass


def _read_only(path):
    """Make a folder read-only for this process (chmod; as root: the immutable attribute),
    or skip."""
    path.mkdir()
    if os.geteuid() != 0:
        path.chmod(0o555)
        return lambda: path.chmod(0o755)
    if shutil.which("chattr") and subprocess.run(["chattr", "+i", str(path)],
                                                 capture_output=True).returncode == 0:
        return lambda: subprocess.run(["chattr", "-i", str(path)], check=True)
    pytest.skip("running as root without chattr: no read-only folder")


def test_read_only_folder_refused_before_any_work(tmp_path, monkeypatch, capsys):
    """A read-only --out (and a folder to be made inside it) ends run and static at once with
    one line, before the static solve (the backends are never reached)."""
    import exuhoist.api
    from exuhoist.run.trip_run import Backend

    def never(*a, **k):
        raise AssertionError("the computation started")

    monkeypatch.setattr(Backend, "_run", never)
    monkeypatch.setattr(exuhoist.api, "backend_module", never)
    ro = tmp_path / "ro"
    undo = _read_only(ro)
    try:
        for argv in (["run", "--t-end", "0.1", "--out", str(ro)],
                     ["run", "--t-end", "0.1", "--out", str(ro / "sub")],
                     ["static", "--out", str(ro)]):
            assert main(argv) == 2, argv
            err = capsys.readouterr().err
            assert str(ro) in err and err.count("\n") == 1 and "Traceback" not in err, err
    finally:
        undo()


HOLD = """
import sys, time
from exuhoist.files import run_lock
with run_lock(sys.argv[1]):
    print("locked", flush=True)
    time.sleep(60)
"""


def _holder(folder):
    p = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], stdout=subprocess.PIPE,
                         env=ENV, text=True)
    assert p.stdout.readline().strip() == "locked"
    return p


def test_second_writer_is_refused(tmp_path, capsys):
    """While another process holds a folder's lock, a run, a resume and the API are refused
    with the holder's pid; once it is killed (SIGKILL: its lock file stays behind) the folder
    is free again."""
    folder = tmp_path / "run"
    holder = _holder(folder)
    try:
        for argv in (["run", "--t-end", "0.1", "--out", str(folder)],
                     ["run", "--resume", str(folder)]):
            assert main(argv) == 2
            err = capsys.readouterr().err
            assert "in use by another exuhoist run" in err and f"pid {holder.pid}" in err, err
        with pytest.raises(RunFolderError, match="in use"):
            with run_lock(folder):
                pass
    finally:
        holder.kill()
        holder.wait()
    assert (folder / LOCK_NAME).exists()          # left by the killed holder ...
    with run_lock(folder):                        # ... and taken over
        with run_lock(folder):                    # re-entrant in one process
            pass
    assert not (folder / LOCK_NAME).exists()


SAVER = """
import sys
import numpy as np
from exuhoist.model.scenario import Scenario
from exuhoist.results.solution import BalanceRopeHistory, Solution
nt, nn = 20, 60
rng = np.random.default_rng(int(sys.argv[2]))
sol = Solution(Scenario.paper(), np.arange(nt) * 0.05, rng.random((nt, 2)),
               BalanceRopeHistory(np.linspace(0, 966.4, nn), rng.random((nt, nn, 3)),
                                  rng.random((nt, nn))),
               rng.random((nt, 2)), np.zeros((nt, 2)), np.zeros((nt, 2)), backend="exudyn")
for _ in range(40):
    sol.save(sys.argv[1])
"""


def test_two_writers_never_collide(tmp_path):
    """Two processes saving the same solution file 40 times each at once: every save succeeds
    (unique temporary names, os.replace), the file is whole, no temporary file is left."""
    from exuhoist.results.solution import load
    target = tmp_path / "solution.npz"
    ps = [subprocess.Popen([sys.executable, "-c", SAVER, str(target), str(i)], env=ENV,
                           stderr=subprocess.PIPE, text=True) for i in range(2)]
    for p in ps:
        assert p.wait(timeout=120) == 0, p.stderr.read()
    assert load(target).balance_rope.r.shape == (20, 60, 3)
    assert [f.name for f in tmp_path.iterdir()] == ["solution.npz"]
