"""The exuhoist command: readable errors, no tracebacks, non-zero exits."""
import subprocess
import sys


def run(*args):
    return subprocess.run([sys.executable, "-m", "exuhoist.cli", *args], capture_output=True, text=True)


def test_help():
    r = run("--help")
    assert r.returncode == 0 and "info" in r.stdout and "run" in r.stdout and "static" in r.stdout


def test_info_paper():
    r = run("info")
    assert r.returncode == 0
    assert "421 elements, 422 nodes, 3376 coordinates" in r.stdout
    assert "158 s" in r.stdout and "paper Table 1" in r.stdout


def test_bad_scenario_is_one_message(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[balance_rope]\nEJ = 3\n[rbrsd]\nmu = -1\n")
    for cmd in ("info", "run", "static"):
        r = run(cmd, str(p))
        assert r.returncode == 2, r.stderr
        assert "Traceback" not in r.stderr
        assert "balance_rope.EJ" in r.stderr and "did you mean 'balance_rope.EI'" in r.stderr


def test_static_command_writes_results(tmp_path):
    import json
    import numpy as np
    p = tmp_path / "mu0.toml"
    p.write_text("[rbrsd]\nmu = 0.0\n")
    out = tmp_path / "out"
    r = run("static", str(p), "--out", str(out), "--backend", "numpy")
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "static_summary.json").read_text())
    assert summary["rbrsd_left"] == "free" and -34 < summary["lowest_point_y"] < -33
    with np.load(out / "static.npz") as z:
        assert z["balance_rope/r"].shape == (422, 3)
    assert (out / "fig2_static.png").stat().st_size > 10000
