"""exuhoist.results.compare and ``exuhoist compare``: the measures against runs built with known
differences (a shifted resonance, a scaled amplitude, a larger swing)."""
import numpy as np
import pandas as pd
import pytest

from exuhoist.results import compare as C
from exuhoist.results.channels import write_csv

from cases import synthetic


@pytest.fixture(scope="module")
def base():
    return synthetic(t_end=60.0, ds=2.0)[0]


# the checks of the conveyance and twist-rate measures read the loop at the nodes (fast)
NODES = None


def _row(cmp, start):
    rows = [r for r in cmp.rows if r["quantity"].startswith(start)]
    assert rows, start
    return rows[0]


def test_a_run_agrees_with_itself(base):
    cmp = C.compare(base, base)
    assert cmp.passed
    assert cmp.window == (0.0, 60.0)
    for r in cmp.rows:
        assert r["difference"] == 0.0, r


def test_shifted_resonance_and_scaled_amplitude_are_measured():
    base = synthetic(t_end=60.0, ds=2.0)[0]
    sol = synthetic(t_end=60.0, ds=2.0)[0]
    t = sol.t
    # the left conveyance's wave packet (centre 0.6 t_end = 36 s) moved by 0.3 s and by 1.0 s
    def packet(dt):
        return 0.02 * np.exp(-0.5 * ((t - 36.0 - dt) / 6.0) ** 2) * np.sin(2 * np.pi * 0.76 * t)
    sol.conveyance[:, 0] = packet(0.3)
    base.conveyance[:, 0] = packet(0.0)
    r = _row(C.compare(sol, base, loop_spacing=NODES), "conveyance left [m]: resonance time")
    assert abs(r["difference"] - 0.3) <= 0.05 + 1e-9          # one output interval
    assert r["within"]
    sol.conveyance[:, 0] = packet(1.0)
    cmp = C.compare(sol, base, loop_spacing=NODES)
    assert abs(_row(cmp, "conveyance left [m]: resonance time")["difference"] - 1.0) <= 0.05 + 1e-9
    assert not cmp.passed
    # the right conveyance scaled by 1.03: the envelope (linear in the signal) by 1.03
    sol.conveyance[:, 0] = base.conveyance[:, 0]
    sol.conveyance[:, 1] = 1.03 * base.conveyance[:, 1]
    cmp = C.compare(sol, base, loop_spacing=NODES)
    r = _row(cmp, "conveyance right [m]: envelope peak")
    assert r["difference"] == pytest.approx(0.03, rel=1e-9)
    assert not r["within"] and not cmp.passed
    assert _row(cmp, "conveyance right [m]: largest difference")["run"] == pytest.approx(
        0.03, rel=1e-9)                            # relative to the reference's peak
    # a twist rate 4 % larger passes (5 %), 6 % fails
    sol.conveyance[:, 1] = base.conveyance[:, 1]
    sol.end_twist_rate[:, 0] = 1.04 * base.end_twist_rate[:, 0]
    assert C.compare(sol, base, loop_spacing=NODES).passed
    sol.end_twist_rate[:, 0] = 1.06 * base.end_twist_rate[:, 0]
    r = _row(C.compare(sol, base, loop_spacing=NODES), "end twist rate left [rad/s]: peak")
    assert r["difference"] == pytest.approx(0.06, rel=1e-9) and not r["within"]


def test_loop_extremes(base):
    # left branch swinging in plane with 0.4 m instead of 0.3 m at the bend top (g <= 1): the
    # +X and -X extremes grow by 0.1 g_max, g_max within the loop region close to 1
    # read at the nodes: the synthetic swing jumps from g = 1 on the branches to the static
    # bend, where an interpolant between the 2 m nodes would smear or overshoot it
    sol = synthetic(t_end=60.0, ds=2.0, amp=(0.4, 0.2, 0.15))[0]
    cmp = C.compare(sol, base, loop_spacing=None)
    for q, sign in (("loop extreme in plane, +X [m]", 1), ("loop extreme in plane, -X [m]", -1)):
        r = _row(cmp, q)
        assert 0.085 <= sign * r["difference"] <= 0.1 + 1e-9, r
        assert not r["within"]
    assert _row(cmp, "loop extreme out of plane, +Z [m]")["difference"] == pytest.approx(0, abs=1e-12)


def test_window_and_t_max(base):
    short = synthetic(t_end=30.0, ds=2.0)[0]
    cmp = C.compare(short, base, loop_spacing=NODES)
    assert cmp.window == (0.0, 30.0)
    assert C.compare(base, base, t_max=20.0, loop_spacing=NODES).window == (0.0, 20.0)
    late = synthetic(t_end=60.0, ds=2.0, t0=40.0)[0]
    with pytest.raises(ValueError, match="no time window"):
        C.compare(late, base, t_max=30.0, loop_spacing=NODES)


def test_external_csv(base, tmp_path):
    p = write_csv(base, tmp_path / "channels.csv")
    cmp = C.compare_table(base, p)
    assert cmp.passed and all(r["difference"] == 0 for r in cmp.rows)
    df = pd.read_csv(p)
    # a coarser record (every 4th sample) of an external code whose left conveyance is 5 %
    # smaller: the run is compared at the reference's times
    ext = df.iloc[::4, [0, 1, 2]].copy()
    ext.iloc[:, 1] *= 0.95
    ext.to_csv(tmp_path / "ext.csv", index=False)
    cmp = C.compare_table(base, tmp_path / "ext.csv")
    r = _row(cmp, "conveyance_displacement_left [m]: envelope peak")
    assert r["difference"] == pytest.approx(1 / 0.95 - 1, rel=2e-2)   # envelope at 0.2 s sampling
    assert not cmp.passed
    assert _row(cmp, "conveyance_displacement_right [m]: envelope peak")["within"]


def test_csv_errors(base, tmp_path):
    t = base.t
    bad = {"unit": (f"time [s],conveyance_displacement_left [kg]\n",
                    r"column 'conveyance_displacement_left' is in \[kg\], which cannot be "
                    r"converted to exuhoist's \[m\]"),
           "unknown unit": (f"time [s],end_twist_rate_left [furlongs per fortnight]\n",
                            "column 'end_twist_rate_left' .* cannot be converted"),
           "name": (f"time,q_left\n", "unknown channel"),
           "time": (f"q [ms],conveyance_displacement_left\n", "first column must be the time"),
           "time unit": (f"t [kg],conveyance_displacement_left\n", r"column 'time' is in \[kg\]")}
    for key, (head, msg) in bad.items():
        f = tmp_path / f"{key}.csv"
        f.write_text(head + "".join(f"{x},{0.0}\n" for x in t))
        with pytest.raises(ValueError, match=msg):
            C.compare_table(base, f)
    f = tmp_path / "order.csv"
    f.write_text("time,end_twist_rate_left\n0,1\n0.1,2\n0.05,3\n")
    with pytest.raises(ValueError, match="increase"):
        C.compare_table(base, f)
    f = tmp_path / "text.csv"
    f.write_text("time,end_twist_rate_left\n0,1\n0.1,abc\n0.2,3\n")
    with pytest.raises(ValueError, match="non-numeric"):
        C.compare_table(base, f)


def test_cli(base, tmp_path, capsys):
    from exuhoist.cli import main
    base.save(tmp_path / "a.npz")
    other = synthetic(t_end=60.0, ds=2.0, amp=(0.4, 0.2, 0.15))[0]
    other.save(tmp_path / "b.npz")
    assert main(["compare", str(tmp_path / "a.npz"), str(tmp_path / "a.npz"), "--check"]) == 0
    assert "agree within the tolerances" in capsys.readouterr().out
    assert main(["compare", str(tmp_path / "b.npz"), str(tmp_path / "a.npz"),
                 "--json", str(tmp_path / "c.json")]) == 0
    assert main(["compare", str(tmp_path / "b.npz"), str(tmp_path / "a.npz"), "--check"]) == 1
    import json
    d = json.loads((tmp_path / "c.json").read_text())
    assert d["passed"] is False and d["window"] == [0.0, 60.0]
    assert main(["compare", str(tmp_path / "a.npz"), str(tmp_path / "missing")]) == 2
    assert main(["compare", str(tmp_path / "b.npz"), str(tmp_path / "a.npz"),
                 "--plot", str(tmp_path / "c.png")]) == 0
    assert (tmp_path / "c.png").stat().st_size > 10_000
