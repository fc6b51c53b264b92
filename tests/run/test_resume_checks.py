"""What a resume checks before any work (run/trip_run.py Backend.resume, run/driver.py
read_checkpoint, run/checkpoint_content.py): the checkpoint is the run's (the scenario's
SHA-256 against the stored solution's scenario; the state-shaping options against a given
backend), whole (state vectors of the run's size, finite), and not already at its end; the
static state it holds replaces the static solve; and a run killed before its first periodic
save keeps its first output.

On the NumPy backend's small hoist (runs of a few seconds); the truths are the run done in one
go (bit for bit), the scenario that wrote each file, and "the computation never started"
(Backend.build replaced by a function that fails the test)."""
from __future__ import annotations

import json
import shutil
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from exuhoist import NumpyBackend, api
from exuhoist.reference import run as rr
from exuhoist.reference.genalpha import GeneralizedAlpha
from exuhoist.reference.checkpoint import read_checkpoint
from cases import small

RUN = dict(output_interval=0.05, progress=False)


def never(*args, **kwargs):
    raise AssertionError("the computation started")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two finished runs of 0.1 s: the small hoist and the same with rbrsd.mu = 0.05; and the
    first one in one go to 0.2 s (the truth of a resume to 0.2 s)."""
    root = tmp_path_factory.mktemp("runs")
    a, b = root / "a", root / "b"
    rr.simulate(small(), 0.1, out_dir=a, **RUN)
    rr.simulate(small(**{"rbrsd.mu": 0.05}), 0.1, out_dir=b, **RUN)
    return dict(a=a, b=b, one_go=rr.simulate(small(), 0.2, **RUN))


@pytest.fixture
def run_a(runs, tmp_path):
    """A copy of run a to damage."""
    out = tmp_path / "a"
    shutil.copytree(runs["a"], out)
    return out


def rewrite_checkpoint(folder, change):
    """checkpoint.npz with its arrays and meta passed through ``change(arrays, meta)``."""
    with np.load(folder / "checkpoint.npz") as z:
        arrays = {k: z[k] for k in z.files if k != "meta_json"}
        meta = json.loads(str(z["meta_json"]))
    change(arrays, meta)
    np.savez_compressed(folder / "checkpoint.npz", meta_json=np.array(json.dumps(meta)), **arrays)


def test_another_runs_checkpoint_is_refused_naming_both(runs, run_a, monkeypatch, capsys):
    """The checkpoint of a run with rbrsd.mu = 0.05 copied into a folder of the paper's mu: the
    resume is refused before any work, naming both scenarios and the field that differs; the
    CLI says so in one line (exit 2)."""
    from exuhoist.cli import main
    shutil.copy(runs["b"] / "checkpoint.npz", run_a / "checkpoint.npz")
    monkeypatch.setattr(NumpyBackend, "build", never)
    with pytest.raises(ValueError) as err:
        api.resume(run_a, t_end=0.2, progress=False)
    msg = str(err.value)
    assert "belongs to another run than solution.npz" in msg and "rbrsd.mu = 0.05 / 0.1" in msg
    assert "checkpoint.npz" in msg and "sha256" in msg
    assert main(["run", "--resume", str(run_a), "--t-end", "0.2"]) == 2
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip() and "resuming the run" not in ln]
    assert len(lines) == 1 and "rbrsd.mu = 0.05 / 0.1" in lines[0], err


def test_other_state_options_are_refused(run_a, monkeypatch):
    """A backend given to resume with another remesh_acceleration than the run's: refused,
    naming both values; the run's own options (backend None) resume."""
    monkeypatch.setattr(NumpyBackend, "build", never)
    with pytest.raises(ValueError, match=r"remesh_acceleration = 'remap' / 'consistent'"):
        api.resume(run_a, t_end=0.2, progress=False,
                   backend=NumpyBackend(remesh_acceleration="consistent"))


@pytest.mark.parametrize("change, words", [
    (lambda a, m: a.update(a=a["a"][:-3]), ["is damaged", "a has shape (263,)", "written as "
                                            "(266,)"]),
    (lambda a, m: a["lam"].__setitem__(0, np.nan), ["is damaged", "lam holds 1"]),
    (lambda a, m: a["q"].__setitem__(5, np.nan), ["is damaged", "q holds 1 values that are "
                                                  "not finite"]),
    (lambda a, m: a["v"].__setitem__(0, np.inf), ["is damaged", "v holds 1"]),
    (lambda a, m: a.pop("acc"), ["is damaged", "missing acc"]),
    (lambda a, m: m.pop("next_save"), ["is damaged", "missing next_save"]),
    (lambda a, m: a["static/q"].__setitem__(0, np.nan), ["is damaged", "static/q holds 1"]),
    (lambda a, m: a.update(contact_clearance=np.array(np.nan)),
     ["is damaged", "contact_clearance holds 1 values that are not finite"]),
    (lambda a, m: a.update(t=np.array(-1.0)), ["is damaged", "time t = -1.0"]),
    (lambda a, m: m.pop("scenario_sha256"), ["does not record which scenario wrote it"]),
])
def test_a_damaged_checkpoint_is_refused_before_any_work(run_a, monkeypatch, change, words):
    """A truncated state vector, a NaN or inf in the state, a missing key: refused as damaged
    (never taken for a fresh start), before the system is built."""
    rewrite_checkpoint(run_a, change)
    monkeypatch.setattr(NumpyBackend, "build", never)
    with pytest.raises(ValueError) as err:
        api.resume(run_a, t_end=0.2, progress=False)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_a_finished_run_and_a_short_save_period_are_refused_before_any_work(run_a, monkeypatch):
    monkeypatch.setattr(NumpyBackend, "build", never)
    with pytest.raises(ValueError, match="already reached t = 0.1 s"):
        api.resume(run_a, progress=False)
    with pytest.raises(ValueError, match="save_every = 1e-300 s: below the time step"):
        api.resume(run_a, t_end=0.2, progress=False, save_every=1e-300)


def test_the_resume_builds_from_the_stored_static_state(runs, run_a, monkeypatch):
    """The checkpoint holds the static state the run started from (its arrays equal the static
    solve's); the resume uses it (the static solver is never called) and continues the run
    bit for bit."""
    from exuhoist.reference import static as rstatic, system
    snap, meta, _ = read_checkpoint(run_a)
    st = rstatic.solve_static(small())
    assert np.array_equal(snap["static/q"], st.balance_rope.q)
    assert meta["static_backend"] == "numpy" and "rbrsd_left" in meta["static_info"]
    monkeypatch.setattr(rstatic, "solve_static", never)
    monkeypatch.setattr(system, "solve_static", never)
    cont = api.resume(run_a, t_end=0.2, progress=False)
    ref = runs["one_go"]
    assert np.array_equal(cont.t, ref.t)
    for name in ("conveyance", "end_twist_rate", "rbrsd_torque", "hoisting_left"):
        assert np.array_equal(getattr(cont, name), getattr(ref, name)), name
    assert np.array_equal(cont.balance_rope.r, ref.balance_rope.r)


def test_a_kill_before_the_first_periodic_save_keeps_the_first_output(runs, tmp_path,
                                                                      monkeypatch):
    """A run with the default 5 s save period dies (as by SIGKILL: SystemExit passes by the
    run's handlers) at 0.12 s: its first output (0.05 s) was saved, so the resume continues
    it, and the resumed run is the run in one go."""
    step, done = GeneralizedAlpha.step, []

    def dying(self, h=None):
        if self.t > 0.12 and not done:
            done.append(self.t)
            raise SystemExit("killed")
        return step(self, h)
    monkeypatch.setattr(GeneralizedAlpha, "step", dying)
    with pytest.raises(SystemExit):
        rr.simulate(small(), 0.2, out_dir=tmp_path, **RUN)
    monkeypatch.undo()
    snap, _, part = read_checkpoint(tmp_path)
    assert snap["t"] == pytest.approx(0.05) and part.t.size == 2      # 0, 0.05
    cont = api.resume(tmp_path, progress=False)
    assert np.array_equal(cont.conveyance, runs["one_go"].conveyance)
    assert np.array_equal(cont.balance_rope.phi, runs["one_go"].balance_rope.phi)


# ------------------------------------------------------------------------------ property test
HYPO = settings(max_examples=80, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
STATE = ["q", "v", "acc", "a", "lam", "static/q", "node_s", "t", "k_out"]


@st.composite
def damaged(draw, data: bytes):
    """The checkpoint's bytes cut or overwritten, or one array replaced: resized, given a NaN,
    another dtype, or a header that claims another shape; or the meta replaced by garbage."""
    import io
    kind = draw(st.sampled_from(["cut", "bytes", "resize", "nan", "dtype", "header", "meta"]))
    if kind == "cut":
        return data[:draw(st.integers(0, len(data) - 1))]
    if kind == "bytes":
        out = bytearray(data)
        for _ in range(draw(st.integers(1, 4))):
            out[draw(st.integers(0, len(out) - 1))] = draw(st.integers(0, 255))
        return bytes(out)
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        parts = {i.filename: zf.read(i) for i in zf.infolist()}
    key = draw(st.sampled_from(STATE)) + ".npy"
    arr = np.load(io.BytesIO(parts[key]))
    buf = io.BytesIO()
    if kind == "resize":
        np.save(buf, np.resize(arr, max(0, arr.size + draw(st.sampled_from([-7, -1, 1, 9])))))
    elif kind == "nan":
        a = np.array(arr, float).ravel()
        if a.size:
            a[draw(st.integers(0, a.size - 1))] = draw(st.sampled_from([np.nan, np.inf]))
        np.save(buf, a.reshape(arr.shape))
    elif kind == "dtype":
        np.save(buf, np.asarray(arr).astype(draw(st.sampled_from(["U3", "bool", "complex"]))))
    elif kind == "header":
        np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False,
                                                   "shape": (draw(st.integers(2 ** 20, 2 ** 40)),)})
        buf.write(b"\0" * 16)
    else:
        key = "meta_json.npy"
        np.save(buf, np.array(draw(st.sampled_from(["[]", "{", "null", "{\"t_end\": 1}",
                                                    "[" * 3000 + "]" * 3000]))))
    parts[key] = buf.getvalue()
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, raw in parts.items():
            zf.writestr(name, raw)
    return out.getvalue()


@HYPO
@given(st.data())
def test_random_damage_to_a_checkpoint_is_refused_or_changes_nothing(run_a, data):
    """Whatever the damage: read_checkpoint raises ValueError with one line naming
    checkpoint.npz (never MemoryError, IndexError, a zip or JSON error), or returns exactly
    the undamaged checkpoint's state (a zip header byte nothing reads)."""
    good = (run_a / "checkpoint.npz").read_bytes()
    ref_snap, ref_meta, _ = read_checkpoint(run_a)
    (run_a / "checkpoint.npz").write_bytes(data.draw(damaged(good)))
    try:
        snap, meta, _ = read_checkpoint(run_a)
    except ValueError as exc:
        assert "checkpoint.npz" in str(exc) and "\n" not in str(exc), str(exc)
        return
    finally:
        (run_a / "checkpoint.npz").write_bytes(good)
    assert meta == ref_meta and snap.keys() == ref_snap.keys()
    for k, v in ref_snap.items():
        a, b = np.asarray(snap[k]), np.asarray(v)
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), k


def test_integrity_takes_an_open_contact_distance_and_refuses_nan():
    """A contact with no candidate pair stores its gap and clearance as +inf, a state a
    resume must take; NaN anywhere, or -inf, is damage."""
    import numpy as np
    from exuhoist.run.checkpoint_content import check_integrity
    good = {"t": 1.0, "k_out": 3, "q": np.zeros(4), "contact_gap": np.float64(np.inf),
            "contact_clearance": np.float64(np.inf)}
    check_integrity(dict(good), {"n_coordinates": 4}, same_size=("q",))
    for name, bad in (("contact_clearance", np.nan), ("contact_gap", -np.inf),
                      ("q", np.array([0.0, np.inf, 0.0, 0.0]))):
        with pytest.raises(ValueError, match=name):
            check_integrity(dict(good, **{name: bad}), {"n_coordinates": 4}, same_size=("q",))
