"""Input files a user gives (files.input_file_problem): a scenario, a trip table and a rope
construction are read whole, so a FIFO, a device or a huge file is refused at once with one
line naming it, never read; a trip table is checked against the ropes (its travel, its
duration) and named in every message; the profile's limits (the trip's duration, the step
count) come before any work.

The truths: the file system (a FIFO made with os.mkfifo, /dev/zero), the table's own travel
(its integral, worked out by hand), and a deadline: a read that blocks fails the test instead
of hanging it."""
from __future__ import annotations

import os
import threading

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from exuhoist import Scenario, ScenarioError, Trip
from exuhoist.errors import ConstructionError, ScenarioNote
from exuhoist.model.trip import _travel_range, plan_profile, read_table

PAPER = Scenario.paper()


def within(seconds, fn, *args):
    """fn(*args) in a thread; its exception (or result), or a failure after ``seconds``."""
    out = {}

    def run():
        try:
            out["value"] = fn(*args)
        except BaseException as exc:   # noqa: BLE001 - handed to the test
            out["error"] = exc

    th = threading.Thread(target=run, daemon=True)
    th.start()
    th.join(seconds)
    assert not th.is_alive(), f"{fn.__name__} blocked for {seconds} s"
    if "error" in out:
        raise out["error"]
    return out.get("value")


@pytest.fixture
def fifo(tmp_path):
    p = tmp_path / "pipe"
    os.mkfifo(p)
    return p


def table(**upd):
    return PAPER.with_updates({"trip.profile": "table", **upd})


def test_a_fifo_is_refused_not_read(fifo):
    """A named pipe as the scenario file, the trip table and the construction file: refused in
    one line naming it (reading would block until a writer comes)."""
    with pytest.raises(ScenarioError, match="FIFO"):
        within(10, Scenario.from_toml, fifo)
    with pytest.raises(ScenarioError, match=r"trip.table = .*pipe.* FIFO"):
        within(10, lambda: Trip(table(**{"trip.table": str(fifo)})))
    with pytest.raises(ConstructionError, match=r"construction file .*pipe.* FIFO"):
        from exuhoist.model.ropes import load_construction
        within(10, load_construction, str(fifo))
    with pytest.raises(ScenarioError, match="FIFO"):
        within(10, lambda: PAPER.with_updates({"balance_rope.construction": str(fifo)}))


def test_a_device_or_a_huge_file_is_refused(tmp_path, monkeypatch):
    """/dev/zero never ends; a scenario file above 10 MB is not a scenario."""
    with pytest.raises(ScenarioError, match="character device"):
        within(10, Scenario.from_toml, "/dev/zero")
    with pytest.raises(ScenarioError, match=r"trip.table = '/dev/zero' is a character device"):
        within(10, read_table, "/dev/zero")
    big = tmp_path / "big.toml"
    with open(big, "wb") as f:
        f.truncate(20_000_000)                      # a sparse file: 20 MB of NUL
    with pytest.raises(ScenarioError, match="20 MB, more than such a file may have"):
        Scenario.from_toml(big)


def test_table_messages_name_trip_table(tmp_path):
    """A latin-1 table, an unreadable one and a ragged one: each message names trip.table."""
    latin = tmp_path / "latin.csv"
    latin.write_bytes("time [s],speed [m/s]\n0,0\n1,1 # réglé\n2,0\n".encode("latin-1"))
    with pytest.raises(ScenarioError, match=r"trip.table = .*latin.csv.*not a UTF-8 text file"):
        read_table(latin)
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbftime [s],speed [m/s]\n0,0\n1,1\n2,0\n")
    assert read_table(bom)[0] == "speed"
    with pytest.raises(ScenarioError, match=r"trip.table = .*missing.csv.*no such file"):
        read_table(tmp_path / "missing.csv")
    with pytest.raises(ScenarioError, match=r"trip.table = .*is a folder"):
        read_table(tmp_path)


def test_a_table_is_checked_against_the_ropes(tmp_path):
    """0.5 m/s for 1e9 s travels 5e8 m: the left rope (910 m) cannot give that, and the message
    says so with the table's name; a table that runs backwards shortens the right rope
    (l_right_0 = 10 m): 1 m/s back for 70 s (its speed integral: -69.27 m, worked out from the
    PCHIP of the samples below) is refused too; a trip of 1e9 s within the ropes is refused by
    its duration."""
    far = tmp_path / "far.csv"
    far.write_text("time [s],speed [m/s]\n0,0\n1,0.5\n1e9,0.5\n1.0000001e9,0\n")
    with pytest.raises(ScenarioError) as err:
        Trip(table(**{"trip.table": str(far)}))
    msg = str(err.value)
    assert "far.csv" in msg and "travels up to 5e+08 m" in msg and "left rope allows 909 m" in msg
    back = tmp_path / "back.csv"
    back.write_text("time [s],speed [m/s]\n0,0\n10,1\n20,0\n30,-1\n100,-1\n110,0\n")
    with pytest.raises(ScenarioError, match=r"back.csv.*travels back to -69.2\d* m.*right rope "
                                            r"allows 9 m backwards"):
        Trip(table(**{"trip.table": str(back)}))
    slow = tmp_path / "slow.csv"
    slow.write_text("time [s],speed [m/s]\n0,0\n1,1e-7\n1e9,1e-7\n1.0000001e9,0\n")
    with pytest.raises(ScenarioError, match=r"the trip takes 1e\+09 s, at most 1e\+06 s.*trip.table"):
        Trip(table(**{"trip.table": str(slow)}))
    ok = tmp_path / "ok.csv"
    t, v = [0.0, 10.0, 100.0, 110.0], [0.0, 1.0, 1.0, 0.0]
    ok.write_text("time [s],speed [m/s]\n" + "".join(f"{a},{b}\n" for a, b in zip(t, v)))
    s_min, s_max = _travel_range(Trip(table(**{"trip.table": str(ok),
                                                "trip.travel": GOOD_TRAVEL})).profile)
    from scipy.integrate import quad
    from scipy.interpolate import PchipInterpolator
    travel = quad(PchipInterpolator(t, v), 0.0, 110.0, points=t[1:-1])[0]   # scipy's own
    assert s_min == pytest.approx(0.0, abs=1e-12) and s_max == pytest.approx(travel, rel=1e-12)


@pytest.mark.parametrize("updates, words", [
    ({"trip.v_max": 5e-324}, ["the trip takes inf s", "trip.v_max"]),
    ({"trip.a_max": 1e-300}, ["trip.a_max", "unphysically small"]),
    ({"trip.creep_speed": 1e-300, "trip.creep_distance": 1.0}, ["cannot be planned", "creep_speed"]),
    ({"solver.h": 5e-324}, ["solver.h = 5e-324", "unphysically small", "at least 1e-06 s"]),
    ({"solver.h": 1e-300}, ["solver.h", "unphysically small"]),
    ({"solver.h": 1e-6, "solver.t_end": 1000.0}, ["1e+09 time steps", "at most 1e+08"]),
    ({"solver.h": 1e-6}, ["time steps", "at most 1e+08"]),       # the whole trip, 158 s
    ({"balance_rope.EI": 1e-300}, ["balance_rope.EI", "unphysically small", "single 1 mm"]),
])
def test_limits_refuse_values_that_fail_late(updates, words):
    """Values that passed validation and failed only in the static solve or at the time grid
    (an OverflowError at round(interval / h), phases of inf and nan): refused with the reason."""
    with pytest.raises(ScenarioError) as err:
        PAPER.with_updates(updates)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_an_emergency_stop_after_the_trip_is_noted():
    """A stop at 500 s of a 158 s trip does nothing: a ScenarioNote says so; one inside the trip
    says nothing."""
    with pytest.warns(ScenarioNote, match=r"emergency_stop.time = 500 s .* does nothing"):
        plan_profile(PAPER.with_updates({"trip.emergency_stop": {"time": 500.0,
                                                                 "deceleration": 1.0}}).trip)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plan_profile(PAPER.with_updates({"trip.emergency_stop": {"time": 50.0,
                                                                 "deceleration": 1.0}}).trip)


# ------------------------------------------------------------------------------ property test
HYPO = settings(max_examples=150, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
GOOD = b"time [s],speed [m/s]\n0,0\n10,1\n100,1\n110,0\n"
#: its travel (the PCHIP's integral, scipy's quad in test_a_table_is_checked_against_the_ropes)
GOOD_TRAVEL = 101.83333333333334
CELLS = st.sampled_from(["0", "1", "-1", "nan", "inf", "1e308", "1e-320", "x", "", " ", "1,2",
                         "\"3\"", "0x10", "1e999", "5e8", "-0"])


@st.composite
def damaged_tables(draw):
    """A table as a user's editor or a broken copy leaves it: the good table cut at a random
    byte, a random byte replaced, random rows of random cells, a random header, or bytes."""
    kind = draw(st.sampled_from(["cut", "byte", "rows", "header", "bytes", "encoding"]))
    if kind == "cut":
        return GOOD[:draw(st.integers(0, len(GOOD)))]
    if kind == "byte":
        i = draw(st.integers(0, len(GOOD) - 1))
        return GOOD[:i] + bytes([draw(st.integers(0, 255))]) + GOOD[i + 1:]
    if kind == "rows":
        rows = draw(st.lists(st.lists(CELLS, min_size=0, max_size=3), max_size=8))
        return ("time [s],speed [m/s]\n" + "\n".join(",".join(r) for r in rows)).encode()
    if kind == "header":
        head = draw(st.sampled_from(["t,v", "time,position", "time [ms],speed", "speed,time",
                                     "time", "a,b,c", "time [s],speed [km/h]", "#time,speed"]))
        return (head + "\n" + GOOD.decode().split("\n", 1)[1]).encode()
    if kind == "encoding":
        return GOOD.decode().encode(draw(st.sampled_from(["utf-16", "utf-32", "latin-1"])))
    return draw(st.binary(max_size=200))


@HYPO
@given(damaged_tables())
def test_damaged_tables_are_refused_or_give_a_sound_profile(tmp_path, data):
    """Any damaged table: a ScenarioError naming trip.table (never another exception), or a
    profile that starts at rest, is finite, lasts at most MAX_TRIP_DURATION, and keeps both
    ropes at least l_min long (its travel range, checked here on a fine grid of its own)."""
    from exuhoist.model.scenario.limits import MAX_TRIP_DURATION
    p = tmp_path / "trip.csv"
    p.write_bytes(data)
    spec = table(**{"trip.table": str(p), "trip.travel": GOOD_TRAVEL}).trip
    try:
        prof = plan_profile(spec)
    except ScenarioError as exc:
        assert "trip.table" in str(exc) or "the trip takes" in str(exc), str(exc)
        assert "\n" not in str(exc)
        return
    tr = Trip(table(**{"trip.table": str(p), "trip.travel": GOOD_TRAVEL}), profile=prof)
    assert 0.0 < tr.duration <= MAX_TRIP_DURATION
    t = np.linspace(0.0, tr.duration, 20001)
    s = np.asarray(tr.s(t))
    assert np.all(np.isfinite(s)) and abs(tr.v(0.0)) <= 1e-9 * max(1.0, np.abs(tr.v(t)).max())
    assert spec.l_left_0 - s.max() >= spec.l_min - 1e-6
    assert spec.l_right_0 + s.min() >= spec.l_min - 1e-6
