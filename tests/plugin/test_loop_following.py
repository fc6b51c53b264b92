"""Loop-following remesh: the fine part V moves with the U-loop during the trip.

Fast tests: one remesh of a dynamic state (after 0.2 s of the paper trip) in each backend keeps
positions and velocities at the nodes common to both meshes exactly and changes the balance
rope's strain + kinetic energy by < 1e-8 relative (measured 2.9e-11 in both backends); the
Solution round trip of (nt, n) node coordinates and list-valued info. Slow tests: a 3.6 s run
with a_max = 3 m/s^2 (the loop travels ~15 m, leaving the unshifted part V after ~2.7 s): with
loop following the lowest node stays inside part V at every output.
"""
import numpy as np
import pytest

import exuhoist
from exuhoist.model.mesh import shifted_mesh
from exuhoist.results.solution import BalanceRopeHistory, Solution, load
from exuhoist import ExudynBackend


@pytest.fixture(scope="module")
def paper():
    return exuhoist.Scenario.paper()


def _common(old, new):
    common = np.isin(np.round(new.node_s, 9), np.round(old.node_s, 9))
    return common, np.searchsorted(np.round(old.node_s, 9), np.round(new.node_s[common], 9))


@pytest.mark.slow
def test_reference_remesh_of_dynamic_state(paper):
    from exuhoist.reference.adapt import remesh_loop_following
    from exuhoist.reference.run import make_integrator
    S, ga, _ = make_integrator(paper)
    for _ in range(20):
        ga.step()
    old, q0, v0, acc0 = S.mesh, ga.q.copy(), ga.v.copy(), ga.acc.copy()
    r = remesh_loop_following(S, ga, k=1)
    assert r.k == 1 and S.mesh.part_elements[0] == old.part_elements[0] + 1
    common, io = _common(old, S.mesh)
    assert common.sum() >= 400
    nn = S.el.n_nodes
    for a, b in ((q0, ga.q), (v0, ga.v), (acc0, ga.acc)):
        A, B = a[S.iB].reshape(nn, 8), b[S.iB].reshape(nn, 8)
        np.testing.assert_array_equal(B[common], A[io])
        np.testing.assert_array_equal(b[:S.iB.start], a[:S.iB.start])     # hoisting ropes
    assert abs(r.energy_jump) < 1e-8
    assert r.force_jump < 1e-5
    # the integrator continues on the new mesh
    for _ in range(5):
        ga.step()
    assert np.all(np.isfinite(ga.q))
    # back by one element with a consistent restart (acc, lam from the remapped state)
    r = remesh_loop_following(S, ga, k=-1, acceleration="consistent")
    assert S.mesh.part_elements == old.part_elements and abs(r.energy_jump) < 1e-8
    for _ in range(5):
        ga.step()
    assert np.all(np.isfinite(ga.q))
    with pytest.raises(ValueError, match="acceleration"):
        remesh_loop_following(S, ga, k=1, acceleration="bogus")


def test_plugin_remesh_of_dynamic_state(paper):
    import exudyn as exu
    from exuhoist.plugin.adapt import remesh_loop_following
    from exuhoist.plugin.measure import attachment_forces as _attachment_forces
    from exuhoist.plugin.run import build_hoist
    from exuhoist.plugin.solver import hoist_settings
    SC, mbs, items = build_hoist(paper)
    h, t_end = paper.solver.h, 0.3
    ss = hoist_settings(paper, t_end)
    ss.timeIntegration.numberOfSteps = int(round(t_end / h))
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, ss)
    solver.it.endTime = 0.2
    assert solver.SolveSteps(mbs, ss)
    br, old = items.balance_rope, items.mesh
    X0, V0 = br.coordinates(mbs), br.velocities(mbs)
    r = remesh_loop_following(mbs, items, 0.2, k=1)
    X1, V1 = br.coordinates(mbs), br.velocities(mbs)
    common, io = _common(old, items.mesh)
    np.testing.assert_allclose(X1[common], X0[io], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(V1[common], V0[io])
    np.testing.assert_allclose(np.diff(br.node_s), items.mesh.element_lengths, rtol=1e-12)
    assert mbs.GetObjectParameter(br.cable.objects[old.part_elements[0]], "length") == \
        pytest.approx(3.2)
    assert abs(r.energy_jump) < 1e-8
    solver.FinalizeSolver(mbs, ss)
    ss.timeIntegration.startTime = 0.2
    ss.timeIntegration.numberOfSteps = int(round((t_end - 0.2) / h))
    items.rebase_mass(mbs, 0.2)                 # a solver start at t != 0 (split masses)
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, ss)
    F0, F1 = r.attachment_force_before, _attachment_forces(mbs, items)
    assert np.max(np.abs(F1 - F0)) / np.max(np.abs(F0)) < 1e-2
    np.testing.assert_allclose(br.coordinates(mbs), X1, rtol=0, atol=1e-12)
    solver.it.endTime = t_end
    assert solver.SolveSteps(mbs, ss)
    assert np.all(np.isfinite(br.coordinates(mbs)))


def test_solution_roundtrip_time_varying_s(paper, tmp_path):
    m0 = exuhoist.balance_rope_mesh(paper)
    m1 = shifted_mesh(m0, 1)
    nn, nt = m0.n_nodes, 2
    s = np.stack([m0.node_s, m1.node_s])
    sol = Solution(scenario=paper, t=np.array([0.0, 0.5]), conveyance=np.zeros((nt, 2)),
                   balance_rope=BalanceRopeHistory(s, np.zeros((nt, nn, 3)), np.zeros((nt, nn))),
                   end_twist_rate=np.zeros((nt, 2)), rbrsd_slip=np.zeros((nt, 2)),
                   rbrsd_torque=np.zeros((nt, 2)), backend="numpy",
                   info=dict(remesh_times=[0.5], remesh_k=[1], remesh_count=1, name="x"))
    sol.save(tmp_path / "a.npz")
    back = load(tmp_path / "a.npz")
    np.testing.assert_array_equal(back.balance_rope.s, s)
    np.testing.assert_array_equal(back.balance_rope.node_s(1), m1.node_s)
    assert back.info["remesh_times"] == [0.5] and back.info["remesh_k"] == [1]
    assert back.info["remesh_count"] == 1 and back.info["name"] == "x"


def _check_loop_inside_fine_part(sol):
    br = sol.balance_rope
    assert br.s.ndim == 2 and br.s.shape[0] == len(sol.t)
    for i in range(len(sol.t)):
        s = br.s[i]
        fine = np.flatnonzero(np.isclose(np.diff(s), 0.2))
        j = int(np.argmin(br.r[i][:, 1]))
        assert s[fine[0]] < s[j] < s[fine[-1] + 1], (sol.t[i], s[j])
    info = sol.info
    assert info["remesh_count"] >= 3 and all(k == 1 for k in info["remesh_k"])
    assert info["remesh_max_energy_jump"] < 1e-6
    # without loop following the loop would have left part V (25.6 .. 41.6 m)
    assert sol.balance_rope.node_s(-1)[np.argmin(br.r[-1][:, 1])] > 41.6


@pytest.mark.slow
def test_reference_run_loop_stays_in_fine_part(paper):
    from exuhoist.reference.run import simulate
    sc = paper.with_updates({"trip.a_max": 3.0})
    sol = simulate(sc, 3.6, progress=False, output_interval=0.1)
    _check_loop_inside_fine_part(sol)


@pytest.mark.slow
def test_plugin_run_loop_stays_in_fine_part(paper):
    from exuhoist.plugin.run import simulate
    sc = paper.with_updates({"trip.a_max": 3.0})
    sol = simulate(sc, 3.6, progress=False, output_interval=0.1, backend=ExudynBackend(loop_following=True))
    _check_loop_inside_fine_part(sol)
