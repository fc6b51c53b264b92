"""The re-split of the axially moving mesh (plugin/adapt.py resplit_moving_mesh) carries the
solver's accelerations over: the restart continues the motion instead of kicking the rope's
stiff slope modes, and a run resumed before a re-split repeats the run in one go.

The small hoist of the reference's tests on the moving mesh (parts I and IX of 1 m elements),
a trip of 4 m/s^2 to 2 m/s: the pattern's transition element has grown by half a coarse
element (0.5 m of travel) at 0.5 s, and the mesh is re-split at the output of 0.55 s."""
from __future__ import annotations

import numpy as np
import pytest

exu = pytest.importorskip("exudyn")

import exuhoist  # noqa: E402
from exuhoist import ExudynBackend  # noqa: E402

from cases import small  # noqa: E402

UPDATES = {"mesh.element_lengths": (1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0, 1.0),
           "trip.a_max": 4.0, "trip.v_max": 2.0}
T_END = 0.7


@pytest.fixture(scope="module")
def hoist():
    sc = small(**UPDATES)
    return sc, exuhoist.solve_static(sc, backend="numpy")


def _slope_accelerations(monkeypatch, sc, static, carry=True):
    """Run to T_END; at every output the rope's slope accelerations (r', phi' rows of q_tt)
    before the adaptation, and the re-split records. carry False: the restart after a re-split
    solves for consistent accelerations instead (the start_solver call without them)."""
    import exuhoist.plugin.stepper as stepper
    seen = []
    adapt = stepper.ExudynStepper._adapt

    def recording(self, t, due):
        br = self.items.balance_rope
        qtt = np.asarray(self.mbs.systemData.GetODE2Coordinates_tt(), float)
        seen.append((t, br.velocities(self.mbs, q_t=qtt)[:, 4:8].copy()))
        return adapt(self, t, due)
    monkeypatch.setattr(stepper.ExudynStepper, "_adapt", recording)
    if not carry:
        start = stepper.start_solver
        monkeypatch.setattr(stepper, "start_solver",
                            lambda *a, accelerations=None, **k: start(*a, **k))
    sol = exuhoist.simulate(sc, T_END, progress=False, static=static,
                            backend=ExudynBackend(moving_mesh=True))
    return sol, seen


def test_resplit_carries_the_accelerations(monkeypatch, hoist):
    """One output interval (5 steps) after the re-split the slope accelerations are no larger
    than in the 0.1 s before it (which hold the trip's acceleration jump at 0.5 s); the
    restart from consistent accelerations on the re-split mesh gives 100 times more there
    (the remapped strain field's interpolation error answered by the stiff axial and torsion
    modes, rung down by rho_inf per step)."""
    sc, static = hoist
    sol, seen = _slope_accelerations(monkeypatch, sc, static)
    assert sol.info["remesh_times"] == [pytest.approx(0.55)]
    t = np.array([s[0] for s in seen])
    peak = np.array([np.abs(s[1]).max() for s in seen])
    k = int(np.flatnonzero(np.isclose(t, 0.55))[0])
    before = peak[k - 2:k + 1].max()
    assert peak[k + 1] <= before, (peak[k + 1], before)
    monkeypatch.undo()
    _, seen_old = _slope_accelerations(monkeypatch, sc, static, carry=False)
    kick = np.abs(seen_old[k + 1][1]).max()
    assert kick >= 100 * before, (kick, before)


def test_resume_before_a_resplit_repeats_the_run(tmp_path, hoist):
    """0 -> T_END in one go versus 0 -> 0.4 s, then resumed across the acceleration jump
    and the re-split: the same run to the moving mesh's round-off (1e-8 of each field's peak,
    tests/plugin/test_resume.py), with the same Newton iterations."""
    from exuhoist import resume
    sc, static = hoist
    backend = ExudynBackend(moving_mesh=True)
    ref = exuhoist.simulate(sc, T_END, progress=False, static=static, backend=backend)
    exuhoist.simulate(sc, 0.4, progress=False, static=static, backend=backend, out_dir=tmp_path)
    cont = resume(tmp_path, t_end=T_END, progress=False, static=static)
    assert cont.info["remesh_times"] == ref.info["remesh_times"] == [pytest.approx(0.55)]
    for name in ("conveyance", "end_twist_rate", "hoisting_left"):
        a, b = getattr(cont, name), getattr(ref, name)
        assert np.abs(a - b).max() <= 1e-8 * np.abs(b).max(), name
    r, r_ref = cont.balance_rope.r, ref.balance_rope.r
    assert np.abs(r - r_ref).max() <= 1e-8 * np.abs(r_ref).max()
    assert cont.info["newton_iterations"] == ref.info["newton_iterations"]
