"""Damaged solution files (results/format.py read_npz, results/solution.py load): a header that
claims more values than its file holds is refused before anything is allocated, arrays whose
lengths do not fit together or whose times are not finite are refused naming the file, and
random damage never gives another exception nor a silently different solution.

The truths: the bytes of the file (what a member can hold: zipfile's sizes), the memory the
read takes (tracemalloc sees NumPy's allocations), and the undamaged solution itself."""
from __future__ import annotations

import io
import tracemalloc
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from exuhoist import Scenario
from exuhoist.errors import SolutionFileError
from exuhoist.results.format import read_npz
from exuhoist.results.solution import BalanceRopeHistory, Solution, load

PAPER = Scenario.paper()


def fake_solution(nt=6, nn=5):
    """A small Solution with every per-output channel (values of no physical meaning)."""
    rng = np.random.default_rng(1)
    t = np.arange(nt) * 0.05
    two = lambda: rng.random((nt, 2))
    return Solution(PAPER, t, two(), BalanceRopeHistory(np.linspace(0, 966.4, nn),
                                                        rng.random((nt, nn, 3)),
                                                        rng.random((nt, nn))),
                    two(), np.zeros((nt, 2)), two(), hoisting_left=rng.random((nt, 21)),
                    hoisting_right=rng.random((nt, 21)), backend="exudyn",
                    sheave_tension=two(), conveyance_tension=two(),
                    conveyance_acceleration=two(), attachment_force=rng.random((nt, 2, 3)),
                    info={"partial": True, "contact_count": list(range(nt))})


class Good(tuple):
    """(path, bytes) of the undamaged file, shown short in hypothesis' reports."""

    def __repr__(self):
        return f"Good({self[0].name}, {len(self[1])} bytes)"


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    p = tmp_path_factory.mktemp("good") / "solution.npz"
    fake_solution().save(p)
    return Good((p, p.read_bytes()))


def members(data: bytes) -> dict:
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        return {i.filename: zf.read(i) for i in zf.infolist()}


def zipped(parts: dict) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, raw in parts.items():
            zf.writestr(name, raw)
    return buf.getvalue()


def npy(array=None, header_shape=None, dtype="<f8", payload=None) -> bytes:
    """An .npy member: ``array``'s, or a header claiming ``header_shape`` over ``payload``."""
    buf = io.BytesIO()
    if array is not None:
        np.save(buf, array)
        return buf.getvalue()
    np.lib.format.write_array_header_1_0(buf, {"descr": dtype, "fortran_order": False,
                                               "shape": tuple(header_shape)})
    return buf.getvalue() + payload


def assert_same(a, b):
    """a is b, but for an optional channel a file may lack (then None, never other values)."""
    assert np.array_equal(a.t, b.t) and np.array_equal(a.conveyance, b.conveyance)
    assert np.array_equal(a.balance_rope.r, b.balance_rope.r)
    assert np.array_equal(a.end_twist_rate, b.end_twist_rate)
    assert a.attachment_force is None or np.array_equal(a.attachment_force, b.attachment_force)
    assert a.scenario == b.scenario


def test_a_header_claiming_2_to_the_31_values_is_refused_before_allocating(tmp_path, good):
    """A 17 kB file whose t header claims 2^31 float64 values (16 GiB): SolutionFileError
    naming the file and the claim, with less than 20 MB allocated on the way (the headers are
    read against the members' sizes first)."""
    parts = members(good[1])
    parts["t.npy"] = npy(header_shape=(2 ** 31,), payload=np.zeros(6).tobytes())
    bad = tmp_path / "bomb.npz"
    bad.write_bytes(zipped(parts))
    tracemalloc.start()
    try:
        with pytest.raises(SolutionFileError, match=r"bomb.npz: damaged: the header of t claims "
                                                    r"shape \(2147483648,\)"):
            load(bad)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20e6, peak
    # a member whose size in the zip directory claims more than its compressed bytes can
    # expand to: the uncompressed size of the first central-directory entry set to 2 GB
    forged = tmp_path / "forged.npz"
    data = bytearray(good[1])
    k = data.find(b"PK\x01\x02")
    data[k + 24:k + 28] = (2 ** 31 - 1).to_bytes(4, "little")
    forged.write_bytes(bytes(data))
    with pytest.raises(SolutionFileError, match="forged.npz"):
        read_npz(forged)


@pytest.mark.parametrize("key, value, words", [
    ("conveyance", np.zeros((5, 2)), ["conveyance has shape (5, 2), expected (6, 2)"]),
    ("balance_rope/r", np.zeros((6, 4, 3)), ["balance_rope/phi has shape (6, 5), expected (6, 4)"]),
    ("balance_rope/s", np.zeros(7), ["balance_rope/s has shape (7,)"]),
    ("hoisting_left", np.zeros((4, 21)), ["hoisting_left has shape (4, 21)"]),
    ("attachment_force", np.zeros((6, 2)), ["attachment_force"]),
    ("info/contact_count", np.zeros(3), ["info/contact_count"]),
    ("t", np.array([0.0, np.nan, 0.1, 0.15, 0.2, 0.25]), ["t holds 1 times that are not finite"]),
    ("t", np.array([0.0, 0.1, 0.05, 0.15, 0.2, 0.25]), ["do not increase"]),
    ("t", np.zeros((6, 1)), ["t has shape (6, 1)"]),
])
def test_arrays_that_do_not_fit_together_are_refused(tmp_path, good, key, value, words):
    """One array of another length than the output times (or not finite times): refused at
    load naming the file and the array, so that export, compare and render never see it."""
    d = read_npz(good[0])
    d[key] = value
    bad = tmp_path / "bad.npz"
    np.savez_compressed(bad, **d)
    with pytest.raises(SolutionFileError) as err:
        load(bad)
    assert str(bad) in str(err.value)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


# ------------------------------------------------------------------------------ property test
HYPO = settings(max_examples=120, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
KEYS = ["t.npy", "conveyance.npy", "balance_rope/r.npy", "balance_rope/s.npy",
        "end_twist_rate.npy", "scenario_toml.npy", "kind.npy", "attachment_force.npy"]


@st.composite
def damage(draw, data: bytes):
    """The good file cut, bytes overwritten, a member dropped or replaced by another shape or a
    header that claims another shape, dtype or size."""
    kind = draw(st.sampled_from(["cut", "bytes", "drop", "shape", "header", "dtype"]))
    if kind == "cut":
        return data[:draw(st.integers(0, len(data) - 1))]
    if kind == "bytes":
        out = bytearray(data)
        for _ in range(draw(st.integers(1, 4))):
            out[draw(st.integers(0, len(out) - 1))] = draw(st.integers(0, 255))
        return bytes(out)
    parts = members(data)
    key = draw(st.sampled_from(KEYS))
    if kind == "drop":
        parts.pop(key)
    elif kind == "shape":
        shape = draw(st.lists(st.integers(0, 7), min_size=0, max_size=3))
        # another shape: zeros of the member's own shape make a well-formed file of other
        # values, which no reader can tell from a real one
        assume(tuple(shape) != np.load(io.BytesIO(parts[key])).shape)
        parts[key] = npy(np.zeros(shape))
    elif kind == "header":
        shape = draw(st.lists(st.integers(0, 2 ** 40), min_size=1, max_size=3))
        parts[key] = npy(header_shape=shape, payload=b"\0" * draw(st.integers(0, 64)))
    else:
        dtype = draw(st.sampled_from(["<f4", "<i8", "|b1", "<U3", "<c16", "|S2"]))
        parts[key] = npy(header_shape=(6,), dtype=dtype, payload=b"\0" * 48)
    return zipped(parts)


@HYPO
@given(st.data())
def test_random_damage_is_refused_or_changes_nothing(tmp_path, good, data):
    """Whatever the damage: load raises SolutionFileError naming the file (never MemoryError,
    IndexError, a zip or pickle error), or returns a Solution equal to the undamaged one (a
    byte of the zip headers that nothing reads, say)."""
    path, raw = good
    ref = load(path)
    bad = tmp_path / "damaged.npz"
    bad.write_bytes(data.draw(damage(raw)))
    try:
        sol = load(bad)
    except SolutionFileError as exc:
        assert "damaged.npz" in str(exc) and "\n" not in str(exc), str(exc)
        return
    assert_same(sol, ref)
