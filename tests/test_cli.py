"""The exuhoist command: readable errors, no tracebacks, non-zero exits."""
import subprocess
import sys

import pytest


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


@pytest.mark.slow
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


def test_run_short_trip_end_to_end(tmp_path):
    """``exuhoist run`` (Exudyn backend) on 0.5 s of the paper trip: the solution file, the
    summary with the keys the issue asks for, and the paper's figures, all non-empty."""
    import json
    import numpy as np
    import pytest
    import exudyn  # noqa: F401  (a required dependency)
    from exuhoist.results.solution import load
    out = tmp_path / "run"
    r = run("run", "--t-end", "0.5", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "t =    0.500 / 0.5 s" in r.stderr           # the progress line (sim, wall, ETA)
    sol = load(out / "solution.npz")
    assert sol.backend == "exudyn" and sol.t[-1] == pytest.approx(0.5) and sol.t.size == 11
    assert np.all(np.isfinite(sol.balance_rope.r))
    summ = json.loads((out / "summary.json").read_text())
    for key in ("resonance_time_left", "resonance_time_right", "peak_conveyance_left",
                "peak_conveyance_right", "peak_twist_rate_left", "peak_twist_rate_right",
                "max_inplane_swing", "t_max_inplane_swing", "max_outofplane_swing",
                "t_max_outofplane_swing", "dominant_frequency_left_obs_x", "max_twist"):
        assert key in summ, key
    assert summ["peak_conveyance_change_left"] > 0.01        # the hoisting start loads it
    for name in ("fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "campbell", "clearance"):
        assert (out / f"{name}.png").stat().st_size > 10000, name
    assert "max_inplane_swing" in r.stdout                   # the printed table
