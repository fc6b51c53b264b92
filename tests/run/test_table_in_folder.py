"""A run of a trip table keeps the table in its folder (runfolder.keep_table): the stored
scenario names it relative to the folder, and the folder, moved elsewhere with the original
table gone, loads and resumes."""
import shutil

import numpy as np
import pytest

import exuhoist
from exuhoist.results.format import read_member
from exuhoist.results.solution import load


def _scenario(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    t = np.arange(0.0, 158.5, 1.0)
    v = np.interp(t, [0.0, 10.0, 140.0, 158.0], [0.0, 6.0, 6.0, 0.0])
    (src / "drive.csv").write_text("time [s],speed [m/s]\n"
                                   + "".join(f"{a:.17g},{b:.17g}\n" for a, b in zip(t, v)))
    (src / "case.toml").write_text('[trip]\nprofile = "table"\ntable = "drive.csv"\n'
                                   'travel = 864.0\n')
    return exuhoist.Scenario.from_toml(src / "case.toml"), src


def test_the_run_folder_holds_its_table_and_moves(tmp_path):
    sc, src = _scenario(tmp_path)
    out = tmp_path / "run"
    sol = exuhoist.simulate(sc, 0.2, out_dir=out, save_every=0.1, progress=False)
    assert (out / "drive.csv").read_bytes() == (src / "drive.csv").read_bytes()
    stored = str(read_member(out / "solution.npz", "scenario_toml"))
    assert 'table = "drive.csv"' in stored and str(src) not in stored
    moved = tmp_path / "elsewhere" / "run"
    shutil.move(str(out), str(moved))
    shutil.rmtree(src)
    back = load(moved / "solution.npz")
    assert back.scenario.trip.table == str((moved / "drive.csv").resolve())
    assert float(exuhoist.Trip(back.scenario).v(50.0)) == pytest.approx(6.0)
    longer = exuhoist.resume(moved, t_end=0.3, progress=False)
    assert longer.t[-1] == pytest.approx(0.3)
    np.testing.assert_array_equal(longer.conveyance[:sol.t.size], sol.conveyance)
