"""The base install without its extras (pyproject.toml; exuhoist/extras.py): with dask,
distributed, pandas, xarray and h5netcdf unimportable (a child process that blocks them), a
trip runs, checkpoints and plots; a command whose extra is missing says in one line which
extra to install."""
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKED = ("dask", "distributed", "pandas", "xarray", "h5netcdf")
CHILD = ("import sys\n"
         f"for m in {BLOCKED!r}:\n"
         "    sys.modules[m] = None          # import m raises ImportError\n"
         "from exuhoist.cli import main\n"
         "sys.exit(main(sys.argv[1:]))\n")


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-c", CHILD, *args], capture_output=True, text=True,
                          cwd=cwd)


def test_the_base_runs_checkpoints_and_plots_a_trip(tmp_path):
    r = _cli("run", "--t-end", "0.2", "--checkpoint-every", "0.1", "--out", "run", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "run"
    for name in ("solution.npz", "checkpoint.npz", "summary.json", "fig5.png"):
        assert (out / name).stat().st_size > 0, name
    assert not [m for m in BLOCKED if m in r.stderr], r.stderr


@pytest.mark.parametrize("args, extra", [
    (("export", "{run}", "--format", "netcdf"), "netcdf"),
    (("export", "{run}", "--format", "csv"), "studies"),
    (("sweep", "{sweep}", "--out", "study"), "studies"),
    (("ensemble", "paper", "--n", "2", "--perturb", "sheave.A0=1%", "--t-end", "0.1", "--out", "ens"),
     "studies"),
])
def test_a_missing_extra_is_named_in_one_line(tmp_path, args, extra):
    run = tmp_path / "run"
    if "{run}" in args:
        r = _cli("run", "--t-end", "0.1", "--out", str(run), cwd=tmp_path)
        assert r.returncode == 0, r.stderr
    sweep = tmp_path / "sweep.toml"
    sweep.write_text("[run]\nt_end = 0.1\n[grid]\n\"rbrsd.mu\" = [0.0, 0.1]\n")
    r = _cli(*(a.format(run=run, sweep=sweep) for a in args), cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert f"pip install 'exuhoist[{extra}]'" in lines[0], lines[0]


def test_the_test_extra_installs_every_extra():
    """``pip install ".[test]"`` (the CI) pulls in what the tests of every extra import."""
    proj = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = proj["optional-dependencies"]
    for name in ("studies", "netcdf"):
        assert set(extras[name]) <= set(extras["test"]), name
    base = " ".join(proj["dependencies"])
    assert not [m for m in BLOCKED if m in base]
