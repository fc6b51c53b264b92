"""Every JSON file the project writes is strict JSON (RFC 8259: no NaN, no Infinity) with
units beside the values (files.write_json)."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from exuhoist.files import json_text, write_json


def _refuse(name):
    raise ValueError(f"not strict JSON: {name}")


def strict_load(path):
    return json.loads(path.read_text(), parse_constant=_refuse)


def run(*args):
    return subprocess.run([sys.executable, "-m", "exuhoist", *args], capture_output=True,
                          text=True)


def test_the_writer_writes_nan_and_inf_as_null(tmp_path):
    p = write_json(tmp_path / "x.json", {"a": math.nan, "b": np.float64(np.inf),
                                         "c": np.array([1.0, np.nan]), "d": (1, 2),
                                         "e": np.int64(3), "f": np.bool_(True)},
                   units={"a": "s"})
    assert strict_load(p) == {"a": None, "b": None, "c": [1.0, None], "d": [1, 2], "e": 3,
                              "f": True, "units": {"a": "s"}}
    with pytest.raises(TypeError):
        json_text({"a": object()})


def test_a_short_run_and_a_static_solve_write_strict_json_with_units(tmp_path):
    """exuhoist run (0.3 s, before the cruise phase) and exuhoist static: every *.json parses
    with a strict parser, and the summaries' units map gives the numbers' units."""
    out = tmp_path / "run"
    r = run("run", "--t-end", "0.3", "--out", str(out))
    assert r.returncode == 0, r.stderr
    r = run("static", "--backend", "numpy", "--out", str(tmp_path / "static"))
    assert r.returncode == 0, r.stderr
    files = sorted(tmp_path.rglob("*.json"))
    assert {p.name for p in files} >= {"summary.json", "static_summary.json"}
    docs = {p.name: strict_load(p) for p in files}
    summ = docs["summary.json"]
    assert summ["units"]["resonance_time_left"] == "s"
    assert summ["units"]["peak_conveyance_left"] == "m"
    assert summ["units"]["max_sheave_tension_left"] == "N"
    assert summ["units"]["max_twist"] == "rad"
    # 0.3 s of a trip whose cruise starts at 8 s: the conveyance envelope is largest at an
    # end of the run, which is no resonance: null, and the note says why
    for side in ("left", "right"):
        assert summ[f"resonance_time_{side}"] is None
        assert "no resonance peak inside the searched window" in summ[f"resonance_{side}_note"]
    numeric = [k for k, v in summ.items() if isinstance(v, (int, float))
               and not isinstance(v, bool)]
    assert not [k for k in numeric if k not in summ["units"]]
    st = docs["static_summary.json"]
    assert st["units"]["lowest_point_y"] == "m" and st["units"]["end_torque_left"] == "N m"
