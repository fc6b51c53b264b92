"""Trip profiles (exuhoist/model/trip.py): s-curve, creep, emergency stop, tables, the stored Trip.

Truths: closed forms of the jerk-limited and creep profiles and of constant-deceleration
braking, exact integrals of the tabulated test profile, and the shape properties the
interpolants promise (no overshoot of a PCHIP speed, positions met exactly by the spline).
"""
import numpy as np
import pytest

from exuhoist import Scenario, ScenarioError, Trip
from exuhoist.model.trip import stored_trip


def paper(**upd):
    return Scenario.paper().with_updates(upd)


def _fd_checks(tr, t, h=1e-5, tol=1e-6):
    """v = ds/dt and a = dv/dt by central differences at times t (away from jumps)."""
    np.testing.assert_allclose((tr.s(t + h) - tr.s(t - h)) / (2 * h), tr.v(t), atol=tol)
    np.testing.assert_allclose((tr.v(t + h) - tr.v(t - h)) / (2 * h), tr.a(t), atol=1e-5)


def test_s_curve_against_the_jerk_limited_closed_form():
    j, a, v, D = 0.5, 0.75, 6.0, 900.0
    tr = Trip(paper(**{"trip.profile": "s_curve", "trip.jerk": j}))
    # each speed ramp takes v/a + a/j and covers v/2 of it: T = D/v + v/a + a/j
    assert tr.duration == pytest.approx(D / v + v / a + a / j, rel=1e-12)
    assert float(tr.s(tr.duration)) == pytest.approx(D, rel=1e-12)
    t = np.linspace(0, tr.duration, 200001)
    acc = tr.a(t)
    assert np.max(np.abs(acc)) <= a * (1 + 1e-12) and np.max(tr.v(t)) <= v * (1 + 1e-12)
    # continuous acceleration, jerk bounded by j: |da| <= j dt between samples
    assert np.max(np.abs(np.diff(acc))) <= j * (t[1] - t[0]) * (1 + 1e-9)
    assert tr.acceleration_jumps() == []
    _fd_checks(tr, np.linspace(0.1, tr.duration - 0.1, 997))
    assert [n for n, *_ in tr.segments] == ["accelerate", "cruise", "decelerate"]


def test_short_s_curve_never_reaches_a_max():
    # dv = 0.2 m/s < a^2 / j: the acceleration peaks at sqrt(dv j) (no constant-a piece)
    tr = Trip(paper(**{"trip.profile": "s_curve", "trip.jerk": 0.5, "trip.v_max": 0.2,
                       "trip.travel": 20.0}))
    t = np.linspace(0, tr.duration, 100001)
    assert np.max(tr.a(t)) == pytest.approx(np.sqrt(0.2 * 0.5), abs=0.5 * (t[1] - t[0]))
    assert tr.duration == pytest.approx(20.0 / 0.2 + 2 * np.sqrt(0.2 / 0.5), rel=1e-12)


def test_creep_phases_trapezoid():
    vc, dc, a, v, D = 0.5, 5.0, 0.75, 6.0, 900.0
    tr = Trip(paper(**{"trip.creep_speed": vc, "trip.creep_distance": dc}))
    names = [n for n, *_ in tr.segments]
    assert names == ["accelerate to creep", "creep", "accelerate", "cruise", "decelerate", "creep",
                     "decelerate to rest"]
    for name, t0, t1 in tr.segments:
        if name == "creep":
            assert t1 - t0 == pytest.approx(dc / vc)
            tt = np.linspace(t0, t1, 11)[1:-1]
            np.testing.assert_allclose(tr.v(tt), vc, rtol=1e-12)
            assert float(tr.s(t1) - tr.s(t0)) == pytest.approx(dc, rel=1e-12)
    # hand: ramps 0 -> v and v -> 0 at a (v/a each, v^2/(2a) each), two creeps at vc
    T = 2 * v / a + 2 * dc / vc + (D - v * v / a - 2 * dc) / v
    assert tr.duration == pytest.approx(T, rel=1e-12)
    assert float(tr.s(tr.duration)) == pytest.approx(D, rel=1e-12)


def test_creep_must_fit_and_be_complete():
    with pytest.raises(ScenarioError, match="creep_distance"):
        paper(**{"trip.creep_speed": 0.5, "trip.creep_distance": 460.0})
    with pytest.raises(ScenarioError, match="give both"):
        paper(**{"trip.creep_speed": 0.5})
    with pytest.raises(ScenarioError, match="below trip.v_max"):
        paper(**{"trip.creep_speed": 6.0, "trip.creep_distance": 1.0})


def test_emergency_stop_closed_form():
    te, d = 60.0, 3.0
    sc = paper(**{"trip.emergency_stop": {"time": te, "deceleration": d}})
    base = Trip(Scenario.paper())
    tr = Trip(sc)
    ve, se = float(base.v(te)), float(base.s(te))
    assert tr.duration == pytest.approx(te + ve / d, rel=1e-12)
    assert float(tr.s(tr.duration)) == pytest.approx(se + ve * ve / (2 * d), rel=1e-12)
    assert float(tr.s(500.0)) == pytest.approx(se + ve * ve / (2 * d), rel=1e-12)
    tt = np.linspace(te, tr.duration, 9)[1:-1]
    np.testing.assert_allclose(tr.a(tt), -d)
    t = np.linspace(0, te - 1e-6, 500)
    np.testing.assert_array_equal(tr.s(t), base.s(t))       # the same trip up to the stop
    assert tr.acceleration_jumps() == pytest.approx([8.0, te, te + ve / d])
    assert [n for n, *_ in tr.segments][-1] == "emergency stop"
    # during the acceleration phase: a jumps from +a_max to -d
    tr2 = Trip(paper(**{"trip.emergency_stop": {"time": 4.0, "deceleration": 2.0}}))
    assert tr2.duration == pytest.approx(4.0 + 3.0 / 2.0)
    assert float(tr2.a(3.99)) == 0.75 and float(tr2.a(4.0)) == -2.0


def test_emergency_stop_input_errors():
    with pytest.raises(ScenarioError, match="deceleration.*positive"):
        paper(**{"trip.emergency_stop": {"time": 60.0, "deceleration": -3.0}})
    with pytest.raises(ScenarioError, match="keys time"):
        paper(**{"trip.emergency_stop": {"time": 60.0}})
    with pytest.raises(ScenarioError, match="the left rope allows"):
        paper(**{"trip.emergency_stop": {"time": 145.0, "deceleration": 0.1}})
    sc = paper(**{"trip.emergency_stop": {"time": 60.0, "deceleration": 3.0}})
    text = sc.to_toml()
    assert "[trip.emergency_stop]\ntime = 60.0\ndeceleration = 3.0" in text   # tomli-w's table
    import tomllib
    assert Scenario.from_dict(tomllib.loads(text)) == sc
    assert "emergency_stop" not in Scenario.paper().to_toml()   # none: left out
    assert paper(**{"trip.emergency_stop": {}}) == Scenario.paper()


def _write(path, header, t, x):
    path.write_text(header + "\n" + "\n".join(f"{float(a)!r},{float(b)!r}" for a, b in zip(t, x)) + "\n")
    return path


V, T = 6.0, 40.0                           # test record: v = V sin^2(pi t / T), travel V T / 2


def test_speed_table_pchip(tmp_path):
    t = np.linspace(0.0, T, 81)
    v = V * np.sin(np.pi * t / T) ** 2
    f = _write(tmp_path / "drive.csv", "# a drive record\ntime [s],speed [m/s]", t, v)
    tr = Trip(paper(**{"trip.profile": "table", "trip.table": str(f), "trip.travel": V * T / 2}))
    assert tr.duration == pytest.approx(T)
    # exact integral V T / 2; PCHIP's speed error is O(dt^3) per interval -> 1e-3 m here
    assert float(tr.s(T)) == pytest.approx(V * T / 2, abs=5e-3)
    tt = np.linspace(0, T, 40001)
    vv = tr.v(tt)
    assert vv.min() >= 0.0 and vv.max() <= V * (1 + 1e-12)     # no overshoot of the samples
    np.testing.assert_allclose(tr.v(t), v, atol=1e-12)          # the samples themselves
    exact_a = V * np.pi / T * np.sin(2 * np.pi * tt / T)
    assert np.max(np.abs(tr.a(tt) - exact_a)) < 0.02 * np.max(np.abs(exact_a))
    # continuous a between the first and the last sample; at the ends PCHIP's one-sided slope
    # may leave a small step to rest (then an event of the reference backend)
    assert set(tr.acceleration_jumps()) <= {T}
    assert abs(float(tr.a(T - 1e-9))) < 0.05 * np.max(np.abs(exact_a))
    _fd_checks(tr, np.linspace(0.3, T - 0.3, 301))


def test_position_table_c2_spline(tmp_path):
    t = np.linspace(0.0, T, 41)
    s = V / 2 * (t - T / (2 * np.pi) * np.sin(2 * np.pi * t / T)) + 100.0   # offset: removed
    f = _write(tmp_path / "pos.csv", "t,position [m]", t, s)
    tr = Trip(paper(**{"trip.profile": "table", "trip.table": str(f), "trip.travel": V * T / 2}))
    np.testing.assert_allclose(tr.s(t), s - 100.0, atol=1e-9)   # positions met exactly
    tt = np.linspace(0, T, 20001)
    assert np.max(np.abs(tr.v(tt) - V * np.sin(np.pi * tt / T) ** 2)) < 0.01 * V
    acc = tr.a(tt)
    assert np.max(np.abs(np.diff(acc))) < 1e-3          # C2: no jumps between the samples


def test_table_errors(tmp_path):
    bad = {"missing.csv": None, "hdr.csv": "time,height", "order.csv": "time,speed",
           "rest.csv": "time,speed", "unit.csv": "time [ms],speed [m/s]"}
    t = np.array([0.0, 1.0, 2.0, 3.0])
    for name, head in bad.items():
        p = tmp_path / name
        if head is not None:
            if name == "order.csv":
                _write(p, head, [0.0, 2.0, 1.0, 3.0], [0.0, 1.0, 1.0, 0.0])
            elif name == "rest.csv":
                _write(p, head, t, [0.0, 1.0, 1.0, 1.0])
            else:
                _write(p, head, t, [0.0, 1.0, 1.0, 0.0])
        sc = paper(**{"trip.profile": "table", "trip.table": str(p)})
        with pytest.raises(ScenarioError, match="trip.table"):
            Trip(sc)
    with pytest.raises(ScenarioError, match="needs trip.table"):
        paper(**{"trip.profile": "table"})
    with pytest.raises(ScenarioError, match="only read with"):
        paper(**{"trip.table": "x.csv"})


def test_table_path_relative_to_the_scenario_file(tmp_path):
    t = np.linspace(0, 10, 11)
    _write(tmp_path / "rec.csv", "time,speed", t, np.sin(np.pi * t / 10) ** 2)
    (tmp_path / "case.toml").write_text('[trip]\nprofile = "table"\ntable = "rec.csv"\n'
                                        'travel = 5.0\n')
    sc = Scenario.from_toml(tmp_path / "case.toml")
    assert Trip(sc).duration == pytest.approx(10.0)
    assert sc.t_end == pytest.approx(10.0)


#: a drive's record: 0 -> 6 m/s in 10 s, cruise to 140 s, to rest at 158 s (travel 864 m)
_RAMP = (np.array([0.0, 10.0, 140.0, 158.0]), np.array([0.0, 6.0, 6.0, 0.0]))


def _ramp_table(tmp_path):
    t = np.arange(0.0, 158.5, 1.0)
    return _write(tmp_path / "drive.csv", "time [s],speed [m/s]", t, np.interp(t, *_RAMP))


def test_a_speed_table_is_described_by_its_phases(tmp_path, capsys):
    """The table's cruise (10-140 s) read from it: acceleration 10 s, cruise 130 s,
    deceleration 18 s (to the sampling of the search, 158 s / 20000), in Trip.phases and in
    ``exuhoist info``."""
    from exuhoist import cli
    f = _ramp_table(tmp_path)
    ph = Trip(paper(**{"trip.profile": "table", "trip.table": str(f),
                       "trip.travel": 864.0})).phases
    assert (ph.t_acc, ph.t_cruise, ph.t_dec) == pytest.approx((10.0, 130.0, 18.0), abs=0.02)
    assert ph.v_peak == pytest.approx(6.0)
    p = tmp_path / "case.toml"
    p.write_text('[trip]\nprofile = "table"\ntable = "drive.csv"\ntravel = 864.0\n')
    assert cli.main(["info", str(p)]) == 0
    out = capsys.readouterr().out
    assert "acceleration 10 s, cruise 130 s, deceleration 18 s" in out


def test_a_table_must_travel_trip_travel(tmp_path):
    """The scenario's rope-length checks use trip.travel: a table travelling 864 m with
    trip.travel = 900 m is refused, naming both and the value to set; within 0.1 % it is
    accepted."""
    f = _ramp_table(tmp_path)
    with pytest.raises(ScenarioError, match=r"trip.table = .*drive.csv.* travels 864.* "
                                            r"trip.travel = 900 m.*set trip.travel = 864"):
        Trip(paper(**{"trip.profile": "table", "trip.table": str(f)}))
    assert float(Trip(paper(**{"trip.profile": "table", "trip.table": str(f),
                               "trip.travel": 864.5})).s(200.0)) == pytest.approx(864.0, abs=0.2)


def test_the_summary_names_the_profile_and_the_stop():
    """An emergency-stop run's summary says emergency_stop (the planned trapezoid as
    trip_planned_profile) and when and how it stopped; a plain trip ends at rest."""
    from types import SimpleNamespace
    from exuhoist.results.analysis import load_summary
    sc = paper(**{"trip.emergency_stop": {"time": 30.0, "deceleration": 2.5}})
    tr = Trip(sc)
    s = load_summary(SimpleNamespace(t=np.array([0.0, 1.0]), trip=tr, sheave_tension=None))
    assert s["trip_profile"] == "emergency_stop" and s["trip_planned_profile"] == "trapezoid"
    assert s["trip_stop"] == f"emergency stop at 30 s, 2.5 m/s^2, at rest at {tr.duration:g} s"
    s = load_summary(SimpleNamespace(t=np.array([0.0, 1.0]), trip=Trip(paper()),
                                     sheave_tension=None))
    assert s["trip_profile"] == "trapezoid" and s["trip_stop"].endswith("(end of the profile)")


def test_stored_trip_round_trip_and_events():
    from exuhoist.reference.run import _events
    sc = paper(**{"trip.profile": "s_curve", "trip.creep_speed": 0.5, "trip.creep_distance": 3.0,
                  "trip.emergency_stop": {"time": 30.0, "deceleration": 2.5}})
    tr = Trip(sc)
    back = Trip.from_arrays(sc, tr.to_arrays())
    t = np.linspace(-1, tr.duration + 1, 3001)
    for f in ("s", "v", "a"):
        np.testing.assert_array_equal(getattr(back, f)(t), getattr(tr, f)(t))
    assert back.segments == tr.segments
    # the reference backend ends steps on the jumps: the stop's start and end only (s-curve)
    assert _events(tr, 100.0) == pytest.approx([30.0, 30.0 + float(tr.v(29.999999)) / 2.5],
                                               rel=1e-6)

    class Custom:                      # any object with s, v (add_hoist(trip=...) accepts it)
        s = staticmethod(lambda t: 0.5 * np.asarray(t, float) ** 2)
        v = staticmethod(lambda t: np.asarray(t, float))
    st = stored_trip(Custom(), Scenario.paper(), 1.0, 0.01)
    tt = np.linspace(0, 1, 101)
    np.testing.assert_allclose(st.s(tt[:-1]), 0.5 * tt[:-1] ** 2, atol=1e-12)


def test_examples_and_info_show_the_profile(capsys):
    from pathlib import Path
    from exuhoist.cli import main
    ex = Path(__file__).resolve().parents[2] / "examples"
    for name, te in (("emergency_stop.toml", 60.0), ("emergency_stop_12s.toml", 12.0)):
        sc = Scenario.from_toml(ex / name)
        tr = Trip(sc)
        # the paper's trapezoid at full speed when the brake comes in: stop after v^2 / (2 d)
        assert float(tr.v(te - 1e-9)) == pytest.approx(6.0)
        assert tr.duration == pytest.approx(te + 2.0)
        assert float(tr.s(tr.duration)) == pytest.approx(24.0 + 6.0 * (te - 8.0) + 6.0, rel=1e-12)
        assert main(["info", str(ex / name)]) == 0
        out = capsys.readouterr().out
        assert f"emergency stop at {te:g} s, 3 m/s^2" in out
        assert f"{te + 2.0:9.3f} {float(tr.s(tr.duration)):9.3f}    0.000" in out
        assert "speed over 0.." in out
