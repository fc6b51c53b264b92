"""The coupled Exudyn hoist (plugin/hoist.py, plugin/run.py, plugin/graphics.py) and the
plugin examples: the system builds with existing items, starts in static equilibrium, runs
the paper case, and the public API / examples work."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import exudyn as exu  # noqa: E402

from exuhoist.run.progress import PARTIAL_NAME
from exuhoist.model.scenario import Scenario  # noqa: E402
from exuhoist import ExudynBackend

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def paper_static():
    from exuhoist.plugin.static import solve_static
    return solve_static(Scenario.paper())


@pytest.fixture(scope="module")
def built(paper_static):
    from exuhoist.plugin.run import build_hoist
    return build_hoist(Scenario.paper(), static=paper_static)


def _load_example(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_add_hoist_items_exist(built):
    SC, mbs, items = built
    sd = mbs.systemData
    counts = {"node": sd.NumberOfNodes(), "object": sd.NumberOfObjects(),
              "load": sd.NumberOfLoads(), "sensor": sd.NumberOfSensors()}
    numbers = items.item_numbers()
    assert {"rope_left_object", "rope_right_object", "conveyance_left_node", "torsion_object",
            "rbrsd_left_constraint", "rbrsd_right_constraint", "attachment_5"} <= set(numbers)
    for name, (kind, n) in numbers.items():
        assert 0 <= n < counts[kind], name
    for name, (kind, n) in numbers.items():
        if kind == "object":
            assert mbs.GetObject(n)["objectType"]
    # 2 x (2n+1) rope/conveyance coordinates + 8 per balance-rope node
    nn = items.balance_rope.n_nodes
    assert sd.ODE2Size() == 2 * 21 + 8 * nn == 3418
    assert items.rbrsd_left.torque_limit == pytest.approx(4.0)
    assert items.trip.duration == pytest.approx(158.0)


def test_initial_state_static_loads(built, paper_static):
    """q_C0 = closed-form stretch of each rope under M_C g + P (balance-rope branch) + own
    weight; P_L + P_R = rope weight; RBRSD start slipping at the static limit torques."""
    SC, mbs, items = built
    sc = Scenario.paper()
    hr, br = sc.hoisting_ropes, sc.balance_rope
    assert items.P.sum() == pytest.approx(br.rho * sc.g * br.length, rel=1e-9)
    assert items.P[0] == pytest.approx(paper_static.balance_rope.axial_force[0], rel=1e-3)
    for k, l in enumerate((sc.trip.l_left_0, sc.trip.l_right_0)):
        stretch = ((sc.conveyances.M_left * sc.g + items.P[k]) * l
                   + hr.rho_left * sc.g * l * l / 2) / hr.Q_a_left
        assert items.q_C0[k] == pytest.approx(stretch, rel=1e-9)
    assert not items.rbrsd_left.stick and not items.rbrsd_right.stick
    T = items.internal_end_torques(mbs)
    assert np.allclose(T, [4.0, -4.0], atol=1e-6)
    assert items.rbrsd_left.friction_torque(mbs, 0.0) == pytest.approx(-4.0)
    assert items.rbrsd_right.friction_torque(mbs, 0.0) == pytest.approx(4.0)


def test_at_rest_stays_static(paper_static):
    """Zero travel, A0 = 0: 0.5 s from the static state stays still; the attachment Y
    constraint carries the balance-rope branch load onto the conveyance.

    The static state holds the RBRSD ends' torque at the friction limit T_F = mu T_m = 4 N m
    (the static solve's Coulomb friction): within the torque bound below (1e-5 N m) an end
    may slip for a step and stick again, which gives it a twist rate of at most
    h dT / J_end (dT = 1e-5 N m, J_end = J_m L_1 / 3 the end node's rotary inertia, L_1 its
    element's length): the twist rates' bound."""
    from exuhoist.plugin.run import simulate
    sc = Scenario.paper().with_updates({"trip.travel": 0.0, "sheave.A0": 0.0})
    sol = simulate(sc, 0.5, progress=False, static=paper_static)
    assert sol.t[-1] == pytest.approx(0.5)
    assert np.abs(sol.conveyance - sol.conveyance[0]).max() < 1e-8
    assert np.allclose(sol.conveyance[0], [sol.info["q_CL0"], sol.info["q_CR0"]])
    assert np.abs(sol.hoisting_left - sol.hoisting_left[0]).max() < 1e-8
    assert np.abs(sol.balance_rope.r - paper_static.balance_rope.r).max() < 1e-6
    assert np.abs(sol.balance_rope.phi - paper_static.balance_rope.phi).max() < 1e-6
    dT = 1e-5
    T_F = sc.rbrsd.mu * sc.rbrsd.T_m
    assert np.abs(np.abs(sol.rbrsd_torque) - T_F).max() < dT
    L_ends = np.asarray(sc.mesh.element_lengths, float)[[0, -1]]
    J_end = sc.balance_rope.J_m * L_ends.min() / 3.0
    assert np.abs(sol.end_twist_rate).max() < sc.solver.h * dT / J_end


@pytest.mark.slow
def test_paper_case_2s_via_api(tmp_path):
    """exuhoist.simulate(sc, t_end=2, backend='exudyn') (own static solve) -> Solution with
    the reference backend's shapes; the partial file is removed at the end; save/load. The
    default mesh is the axially moving one: the nodes' material coordinates are stored per
    output."""
    import exuhoist
    from exuhoist.results.solution import load
    sc = Scenario.paper()
    sol = exuhoist.simulate(sc, t_end=2, backend="exudyn", progress=False, out_dir=tmp_path)
    nt, nn = 41, 422
    assert sol.backend == "exudyn"
    assert sol.t.shape == (nt,) and np.allclose(sol.t, np.linspace(0, 2, nt))
    assert sol.conveyance.shape == (nt, 2)
    assert sol.hoisting_left.shape == sol.hoisting_right.shape == (nt, 21)
    assert sol.info["moving_mesh"] is True
    assert sol.balance_rope.s.shape == (nt, nn)
    assert sol.balance_rope.r.shape == (nt, nn, 3) and sol.balance_rope.phi.shape == (nt, nn)
    assert sol.end_twist_rate.shape == sol.rbrsd_slip.shape == sol.rbrsd_torque.shape == (nt, 2)
    assert sol.static is not None and sol.static.r.shape == (nn, 3)
    for k in ("q_CL0", "q_CR0", "wall_time", "steps", "wall_per_simulated_second"):
        assert k in sol.info
    assert sol.info["steps"] == 200
    assert np.all(np.isfinite(sol.balance_rope.r)) and np.all(np.isfinite(sol.conveyance))
    # the hoisting start (a = 0.75 m/s^2) loads the left conveyance: rises above q_C0
    assert sol.conveyance[:, 0].max() > sol.info["q_CL0"] + 0.05
    # attachments follow (0, s - (q_CL - q_CL0), 0) and (S_c, H - s - (q_CR - q_CR0), 0)
    from exuhoist.model.trip import Trip
    s = Trip(sc).s(sol.t)
    yL = s - (sol.conveyance[:, 0] - sol.info["q_CL0"])
    yR = sc.geometry.H - s - (sol.conveyance[:, 1] - sol.info["q_CR0"])
    assert np.abs(sol.balance_rope.r[:, 0, 1] - yL).max() < 1e-8
    assert np.abs(sol.balance_rope.r[:, -1, 1] - yR).max() < 1e-8
    assert np.abs(sol.balance_rope.r[:, -1, 0] - sc.geometry.S_c).max() < 1e-8
    # hoisting-rope top nodes follow e(t) (same sign on both)
    e = Trip(sc).excitation(sol.t)
    assert np.abs(sol.hoisting_left[:, 0] - e).max() < 1e-10
    assert np.abs(sol.hoisting_right[:, 0] - e).max() < 1e-10
    assert np.abs(sol.rbrsd_torque).max() <= 4.0 + 1e-6
    # the run folder ends with the solution and the checkpoint (no partial file)
    assert sorted(f.name for f in tmp_path.iterdir()) == ["checkpoint.npz", "solution.npz"]
    sol.save(tmp_path / "s.npz")
    back = load(tmp_path / "s.npz")
    assert np.array_equal(back.balance_rope.r, sol.balance_rope.r)
    assert back.info["q_CL0"] == sol.info["q_CL0"]


def test_partial_save(tmp_path, paper_static, monkeypatch):
    """out_dir gets the partial Solution at the first output and then every save_every
    simulated seconds (checked by intercepting the partial writes)."""
    from exuhoist.plugin import run
    from exuhoist.results.solution import Solution
    written = []
    orig = Solution.save

    def spy(self, path):
        written.append((Path(path).name, float(self.t[-1]), dict(self.info)))
        orig(self, path)

    monkeypatch.setattr(Solution, "save", spy)
    sc = Scenario.paper().with_updates({"trip.travel": 0.0, "sheave.A0": 0.0})
    run.simulate(sc, 0.3, progress=False, out_dir=tmp_path, static=paper_static, save_every=0.1)
    assert [w[0] for w in written] == [PARTIAL_NAME] * 3 + ["solution.npz"]
    assert [round(w[1], 6) for w in written] == [0.05, 0.1, 0.2, 0.3]
    assert written[0][2]["partial"] is True
    assert not (tmp_path / PARTIAL_NAME).exists()


def test_graphics_builds(built):
    from exuhoist.plugin.graphics import (VIEWS, add_hoist_graphics, hoist_graphics_data,
                                          visualization_settings)
    SC, mbs, items = built
    for view in VIEWS:
        vs = visualization_settings(SC, items, view)
        assert vs.openGL.advanced.initialMaxSceneSize > 10
    with pytest.raises(ValueError):
        visualization_settings(SC, items, "side")
    data = hoist_graphics_data(mbs, items, configuration=exu.ConfigurationType.Current)
    assert len(data) == 1 + 2 * 3 and all(isinstance(d, dict) for d in data)
    SC2 = exu.SystemContainer()
    mbs2 = SC2.AddSystem()
    from exuhoist.plugin.hoist import add_hoist
    it2 = add_hoist(mbs2, Scenario.paper(), items.static)
    o = add_hoist_graphics(mbs2, it2)
    mbs2.Assemble()
    assert mbs2.GetObject(o)["objectType"] == "Ground"


def test_example_single_rope():
    out = _load_example("single_rope").main(["--length", "50", "--t-end", "1.5"])
    assert abs(out["f_eigen"][0] / out["f_exact"][0] - 1) < 1e-6
    assert abs(out["f_run"] / out["f_exact"][0] - 1) < 1e-3


def test_example_fig4_tensioned_rope():
    mod = _load_example("fig4_tensioned_rope")
    out = mod.main(["--t-end", "0.5"])
    sc = Scenario.paper()
    br = sc.balance_rope
    Qbc = 0.5 * (br.Q_b + br.Q_c)
    Q_eff = br.Q_a - Qbc ** 2 / br.Q_d
    stretch = sc.g * (1e4 * 50 + br.rho * 50 ** 2 / 2) / Q_eff      # free-twist closed form
    assert -out["y_static"] - 50 == pytest.approx(stretch, rel=1e-5)
    assert out["static_twist"] == pytest.approx(-Qbc / br.Q_d * stretch, rel=1e-5)
    assert out["t"][-1] == pytest.approx(0.5)
    assert 0.005 < np.abs(out["w_end"]).max() < 0.2
    assert np.all(np.isfinite(out["phi"]))


@pytest.mark.slow
def test_matches_numpy_reference_2s(paper_static):
    """Paper case, 2 s (hoisting start, mu = 0.1) against the NumPy reference backend
    (reference/run.py; Green strain there, engineering here, docs in plugin/balance_rope.py).
    Measured: conveyances 1.8e-6 m, hoisting ropes 1.8e-6 m, positions 1.0e-3 m and twist
    1.0e-2 rad (both = the static strain-measure difference at t = 0), end twist rates ~1 %.
    Both on the loop-following mesh (moving_mesh=False), so that the nodes are the same
    material points (the moving mesh's nodes are not; it is compared along the arc in
    validation notebook 4)."""
    from exuhoist.plugin.run import simulate
    from exuhoist.reference.run import simulate as ref_simulate
    sc = Scenario.paper()
    e = simulate(sc, 2.0, progress=False, static=paper_static, backend=ExudynBackend(moving_mesh=False))
    r = ref_simulate(sc, 2.0, progress=False)
    assert np.allclose(e.t, r.t)
    assert np.abs(e.conveyance - r.conveyance).max() < 1e-5
    assert np.abs(e.hoisting_left - r.hoisting_left).max() < 1e-5
    assert np.abs(e.hoisting_right - r.hoisting_right).max() < 1e-5
    assert np.abs(e.balance_rope.r - r.balance_rope.r).max() < 2e-3
    assert np.abs(e.balance_rope.phi - r.balance_rope.phi).max() < 2e-2
    scale = np.abs(r.end_twist_rate).max()
    assert np.abs(e.end_twist_rate - r.end_twist_rate).max() < 0.05 * scale


def test_released_ends_mu0():
    """mu = 0: no RBRSD items (ends free in twist; the rotary mass J_m keeps the spin mode
    regular); starts at rest from the mu = 0 static state (drift 6e-5 m in 0.3 s = the static
    solve's tolerance)."""
    from exuhoist.plugin.run import simulate
    sc = Scenario.paper().with_updates({"rbrsd.mu": 0.0, "trip.travel": 0.0, "sheave.A0": 0.0})
    sol = simulate(sc, 0.2, progress=False)
    assert np.all(sol.rbrsd_torque == 0) and np.all(sol.rbrsd_slip == 0)
    assert np.abs(sol.balance_rope.r - sol.balance_rope.r[0]).max() < 1e-3
    assert np.abs(sol.end_twist_rate).max() < 1e-3


@pytest.mark.slow
def test_stuck_ends_have_zero_twist_rate(paper_static):
    """Paper case 0-8.7 s (several RBRSD re-sticks, one at 8.60 s on the last step of an output
    interval right after a remesh restart): wherever an output says 'stuck' the end twist rate
    is zero, as the velocity-level stick constraint demands (before the solver was attached to
    the RBRSD hook, that sample read -2.44 rad/s: the modified Newton repeated the switch step
    with the old active set's Jacobian)."""
    from exuhoist.plugin.run import simulate
    sol = simulate(Scenario.paper(), 8.7, progress=False, static=paper_static)
    stuck = sol.rbrsd_slip == 0
    assert stuck.sum() > 20 and (~stuck).sum() > 20
    assert np.abs(sol.end_twist_rate[stuck]).max() < 1e-9
