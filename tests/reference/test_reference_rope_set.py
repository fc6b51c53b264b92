"""Several balance ropes side by side in the NumPy reference (reference/rope_set.py).

Truths: N identical ropes far apart are N shifted copies of one rope of N-fold section (every
term of MODEL.md s.4-5 is linear in the section coefficients, mass, rotary inertia and RBRSD
torque); the exact derivative of the forces (finite differences) with contact across ropes; the
Exudyn backend (a second implementation) at the level of the single-rope cross-check.
"""
from __future__ import annotations

import numpy as np
import pytest

from exuhoist import Scenario

#: the small hoist of test_reference_system.py / test_several_ropes.py (40 m between the
#: attachments, 27 balance-rope elements)
from cases import SMALL, assert_copies_of_one_rope, n_fold  # noqa: E402
from exuhoist.results.equivalent_set import SCALED_ROPE as SCALED  # noqa: E402
TIGHT = {"solver.newton_rtol": 1e-12, "solver.newton_atol": 1e-12}


@pytest.fixture(scope="module")
def small_static():
    from exuhoist import solve_static
    sc = Scenario.paper().with_updates(SMALL)
    return sc, solve_static(sc, backend="numpy")


@pytest.mark.parametrize("N", [2, 3])
def test_ropes_far_apart_are_copies_of_one_rope_of_N_fold_section(small_static, N):
    """N identical ropes 5 m apart (no contact) on the same conveyances against ONE rope of
    N-fold section (module docstring): the N-fold rope's equations are the N ropes' equations
    summed, so each rope moves as that rope shifted by its Z offset, and the conveyances carry
    the same load. 0.2 s of the trip start. Tolerance: 1e-9 of the positions' size, 1e-9 rad
    of the twist; the two systems differ only in round-off and in the Newton iterates'
    stopping tests (rtol = atol = 1e-12 here)."""
    from exuhoist import simulate
    base, st = small_static
    sc = base.with_updates({"balance_rope.count": N, "balance_rope.spacing": 5.0} | TIGHT)
    kw = dict(t_end=0.2, backend="numpy", progress=False, static=st)
    one, many = simulate(n_fold(base, N).with_updates(TIGHT), **kw), simulate(sc, **kw)
    assert_copies_of_one_rope(many, one, sc, N)
    # clearance of neighbours 5 m apart, in the info keys of the Exudyn backend
    assert np.shape(many.info["rope_clearance"]) == (many.t.size, N * (N - 1) // 2)
    summ = many.summary()
    assert summ["rope_clearance_min_0_1"] == pytest.approx(5.0, abs=0.01)
    assert np.isnan(summ["t_first_rope_contact"]) and summ["max_touching_rope_pairs"] == 0


def test_forces_and_jacobians_with_contact_across_ropes(small_static):
    """Two ropes 5 cm apart, rope 1 moved 2 cm towards rope 0 (centrelines about 3 cm apart,
    an overlap of about 1 cm with D = 4 cm along both ropes; the nodes a few mm off the
    straight chords so that no segment pair is degenerate) and given a velocity. Contact: the
    forces are equal and opposite between the ropes, the force on rope 1 points away from
    rope 0 (+Z), nothing acts on slopes and twist; the contact's part of (K, C) is
    contact.RopeContact's Jacobian of the nodal forces over both ropes' nodes at their
    coordinates. Without contact, (K, C) of the two-rope system are the central differences of
    force (tolerance 1e-6 of the largest entry: difference step 1e-6 on stiffnesses up to
    1e9 N/m, truncation and round-off well below). The contact Jacobian holds the closest-point
    parameters (contact.py), so it is checked by its place, not by differences."""
    from exuhoist.model.contact import ContactParameters, RopeContact, assemble_blocks
    from exuhoist.reference.rope_set import BalanceRopeSetSystem
    base, st = small_static
    sc = base.with_updates({"balance_rope.count": 2, "balance_rope.spacing": 0.05})
    S = BalanceRopeSetSystem(sc, static=st)
    S_off = BalanceRopeSetSystem(sc.with_updates({"contact.enabled": False}), static=st)
    ini = S.initial_state()
    S_off.initial_state()
    q = ini.q.copy()
    i1 = S.iBs[1]
    q[i1][2::8] -= 0.02
    rng = np.random.default_rng(3)
    for i in S.iBs:
        X = q[i].reshape(-1, 8)
        X[1:-1, :3] += 2e-3 * rng.normal(size=(X.shape[0] - 2, 3))
    v = np.zeros_like(q)
    v[S.iBB] = 0.01 * rng.normal(size=S.iBB.stop - S.iBB.start)
    t = 0.05
    dF = S.force(q, v, t) - S_off.force(q, v, t)
    on0, on1 = -dF[S.iBs[0]].reshape(-1, 8), -dF[i1].reshape(-1, 8)   # the applied forces
    assert on1[:, 2].sum() > 1e3
    assert np.allclose(on0[:, :3].sum(0) + on1[:, :3].sum(0), 0.0, atol=1e-9 * on1[:, 2].sum())
    assert not np.any(on0[:, 3:]) and not np.any(on1[:, 3:])
    assert not np.any(dF[S.iL]) and not np.any(dF[S.iR])
    # the contact's Jacobian at the ropes' coordinates
    K, C = S.force_jacobians(q, v, t)
    K0, C0 = S_off.force_jacobians(q, v, t)
    ct = sc.contact
    own = RopeContact.of_ropes([m.node_s for m in S.meshes], ContactParameters.of_scenario(ct))
    XB, VB = q[S.iBB].reshape(-1, 8), v[S.iBB].reshape(-1, 8)
    own.forces(XB[:, :3], VB[:, :3])
    nodes, Kx, Kv = own.jacobian_blocks()
    assert np.any(S.contact.rope[nodes[:, 0]] != S.contact.rope[nodes[:, 2]])  # across ropes
    nB = S.iBB.stop - S.iBB.start
    for J, J0, blocks in ((K, K0, Kx), (C, C0, Kv)):
        got = (J - J0)[S.iBB, S.iBB]
        assert abs(got + assemble_blocks(nodes, blocks, 8, nB)).max() <= 1e-9 * abs(got).max()
        assert abs((J - J0)[:S.iBB.start]).max() == 0
    # without contact: the exact derivatives, also of rope 1's block and its coupling rows
    idx = np.concatenate([np.arange(S.iBs[0].start, S.iBs[0].stop, 8)[[0, 5, 20]] + 2,
                          np.arange(i1.start, i1.stop, 8)[[0, 5, 20]] + 1,
                          np.arange(i1.start, i1.stop, 8)[[6, 27]] + 3,
                          np.arange(i1.start, i1.stop, 8)[[9]] + 5])
    h = 1e-6
    for j in idx:
        e = np.zeros_like(q)
        e[j] = h
        fd_q = (S_off.force(q + e, v, t) - S_off.force(q - e, v, t)) / (2 * h)
        fd_v = (S_off.force(q, v + e, t) - S_off.force(q, v - e, t)) / (2 * h)
        assert np.abs(K0[:, j].toarray().ravel() - fd_q).max() <= 1e-6 * abs(K0).max(), j
        assert np.abs(C0[:, j].toarray().ravel() - fd_v).max() <= 1e-6 * max(abs(C0).max(), 1.0), j


import exudyn as exu


def _differences(e, r):
    """Largest differences of two Solutions: conveyances and hoisting ropes [m]; per balance
    rope positions [m] and twist [rad]; attachment forces relative to their size."""
    return dict(conv=np.abs(e.conveyance - r.conveyance).max(),
                hoist=max(np.abs(e.hoisting_left - r.hoisting_left).max(),
                          np.abs(e.hoisting_right - r.hoisting_right).max()),
                r=[np.abs(a.r - b.r).max() for a, b in zip(e.balance_ropes, r.balance_ropes)],
                phi=[np.abs(a.phi - b.phi).max() for a, b in zip(e.balance_ropes, r.balance_ropes)],
                F=np.abs(e.attachment_force - r.attachment_force).max()
                / np.abs(r.attachment_force).max())


def test_cross_check_against_the_exudyn_backend(small_static):
    """Two ropes 0.6 m apart, the second of the opposite lay, 0.5 m longer and with its own
    RBRSD friction (mu = 0.05), 0.2 s of the trip start, both backends from the same static
    state (the reference's), against the single-rope cross-check of the same window: the
    backends differ by their axial strain measure (Green here, engineering in the plugin:
    tests/plugin/test_plugin_hoist.py, the paper case over 2 s, conveyances 1.8e-6 m, positions
    1e-3 m, twist 1e-2 rad, there with each backend's own static state), so each rope of the
    set differs as the single rope does (tolerance 1.5x its differences) and the conveyances,
    which carry N ropes, by up to N times the single rope's difference (1.5 N x). The
    clearance outputs agree to the positions' difference and the summary has the same keys."""
    from exuhoist import simulate, solve_static
    base, st = small_static
    kw = dict(t_end=0.2, progress=False)
    single = _differences(simulate(base, backend="exudyn", static=st, **kw),
                          simulate(base, backend="numpy", static=st, **kw))
    sc = base.with_updates({"balance_rope.count": 2, "balance_rope.spacing": 0.6,
                            "balance_rope.ropes": ({}, {"lay": -1, "length_offset": 0.5,
                                                        "mu": 0.05})})
    st2 = solve_static(sc, backend="numpy")
    e = simulate(sc, backend="exudyn", static=st2, **kw)
    r = simulate(sc, backend="numpy", static=st2, **kw)
    assert np.allclose(e.t, r.t) and len(r.balance_ropes) == 2
    pair = _differences(e, r)
    N = 2
    assert pair["conv"] <= 1.5 * N * single["conv"]
    assert pair["hoist"] <= 1.5 * N * single["hoist"]
    assert pair["F"] <= 1.5 * single["F"]
    for dr, dphi in zip(pair["r"], pair["phi"]):
        assert dr <= 1.5 * single["r"][0] and dphi <= 1.5 * single["phi"][0]
    assert np.abs(e.rbrsd_slip - r.rbrsd_slip).max() == 0
    dcl = np.abs(np.asarray(e.info["rope_clearance"]) - r.info["rope_clearance"]).max()
    assert dcl <= 2 * max(pair["r"])
    se, sr = e.summary(), r.summary()
    assert sorted(k for k in se if "rope_" in k) == sorted(k for k in sr if "rope_" in k)
    assert se["rope_clearance_min_0_1"] == pytest.approx(sr["rope_clearance_min_0_1"],
                                                         abs=2 * max(pair["r"]))


def test_what_is_not_built_for_a_set_is_refused_by_name():
    """Separate hoisting ropes with a set of balance ropes, and the linearisation of a set, in
    the numpy backend: NotBuiltError naming them."""
    from exuhoist.api import simulate
    from exuhoist.errors import NotBuiltError
    from exuhoist.modes import linear_system
    sc = Scenario.paper().with_updates({"balance_rope.count": 2})
    with pytest.raises(NotBuiltError, match="tension_balancing"):
        simulate(sc.with_updates({"hoisting_ropes.tension_balancing": False}), 0.1,
                 backend="numpy", progress=False)
    with pytest.raises(NotBuiltError, match="linearisation of several balance ropes"):
        linear_system(sc, backend="numpy")


def test_remesh_and_chart_switch_act_on_each_rope_of_a_set():
    """Two identical ropes 5 m apart and the rope of 2-fold section (as above) on a mesh whose
    parts I and IX have equal elements (loop following available): a few steps from the static
    state, each rope's fine part shifted by one coarse element (reference/run.py
    remesh_loop_following on each rope's RopeView, k = 1) as the single rope's, a step more,
    then each rope's frame moved to the chart psi = 20 deg (switch_chart, a restart with
    the consistent accelerations). Each rope of the set is then the single rope shifted by its
    Z offset, in its node arc lengths, chart, coordinates and phi in the paper's chart (1e-9
    of the coordinates' size, as in the copies test), velocities and the restart's accelerations (1e-8 of their size:
    the Newton iterates stop at rtol 1e-12, and generalized-alpha turns a position iterate's
    error into a velocity error about gamma / (beta h) ~ 3000 times larger, an acceleration
    error 1 / (beta h^2) times larger)."""
    from exuhoist.model.kinematics import twist_in_chart
    from exuhoist.model.mesh import balance_rope_mesh
    from exuhoist.reference.adapt import remesh_loop_following, switch_chart
    from exuhoist.reference.run import make_integrator
    from exuhoist.model.rope_set import rope_offsets
    base = Scenario.paper().with_updates(
        SMALL | TIGHT | {"mesh.element_lengths": (1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0, 1.0)})
    sc = base.with_updates({"balance_rope.count": 2, "balance_rope.spacing": 5.0})
    runs = []
    for s_ in (n_fold(base, 2), sc):
        S, ga, _ = make_integrator(s_)
        for _ in range(2):
            ga.step(ga.h)
        views = getattr(S, "rope_views", [S])
        for V in views:
            assert remesh_loop_following(V, ga, k=1) is not None
        ga.step(ga.h)
        for V in views:
            assert switch_chart(V, ga, psi=np.radians(20.0)) is not None
        runs.append((S, ga, views))
    (S1, g1, _), (S2, g2, views) = runs
    assert not np.array_equal(S1.mesh.node_s, balance_rope_mesh(base).node_s)   # it moved
    X1, V1, A1 = (x[S1.iB].reshape(-1, 8) for x in (g1.q, g1.v, g1.acc))
    phi1 = twist_in_chart(X1, V1, S1.el.psi)[0]
    for z, V in zip(rope_offsets(sc), views):
        X, Vd, A = (x[V.iB].reshape(-1, 8) for x in (g2.q, g2.v, g2.acc))
        assert V.el.psi == S1.el.psi and np.array_equal(V.mesh.node_s, S1.mesh.node_s)
        assert np.abs(X - X1 - [0, 0, z, 0, 0, 0, 0, 0]).max() <= 1e-9 * np.abs(X1).max()
        assert np.abs(Vd - V1).max() <= 1e-8 * np.abs(V1).max()
        assert np.abs(A - A1).max() <= 1e-8 * np.abs(A1).max()
        assert np.abs(twist_in_chart(X, Vd, V.el.psi)[0] - phi1).max() <= 1e-9 * np.abs(X1).max()


@pytest.mark.slow          # four runs at small steps: 20-45 s on a shared 2-core machine
def test_contact_across_ropes_converges_to_the_exudyn_backend():
    """Two ropes 5 cm apart, the second of the opposite lay: their static loops lean towards
    each other (rope_set.static_overlap_message), so the run starts with a 6 mm penalty overlap
    and the ropes are pushed apart by the contact across ropes (which moves them by
    centimetres against the same run without contact). Both backends from the same static
    state, 0.04 s: the same contacts at t = 0 (count, overlap, force: the same law on the same
    positions, to round-off), and the backends' difference halves with the step (h = 2 ms and
    1 ms; a ratio of 0.4-0.6): the contact releases within a step, where generalized-alpha
    is first order, each scheme at its own point of the step, so both converge to one motion
    (the axial strain measures' difference is far below, test above)."""
    import warnings
    from exuhoist import simulate, solve_static
    base = Scenario.paper().with_updates(SMALL)
    sc = base.with_updates({"balance_rope.count": 2, "balance_rope.spacing": 0.05,
                            "balance_rope.ropes": ({}, {"lay": -1})})
    st = solve_static(sc, backend="numpy")
    d = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # the overlap of the static states
        for h in (0.002, 0.001):
            kw = dict(t_end=0.04, progress=False, static=st, h=h, output_interval=0.01)
            e, r = simulate(sc, backend="exudyn", **kw), simulate(sc, backend="numpy", **kw)
            d[h] = _differences(e, r)
        r0 = simulate(sc.with_updates({"contact.enabled": False}), backend="numpy", **kw)
    for key in ("contact_count", "contact_overlap", "contact_force"):
        assert r.info[key][0] == pytest.approx(e.info[key][0], rel=1e-9)
    assert r.info["contact_count"][0] > 0 and r.info["contact_overlap"][0] > 5e-3
    effect = _differences(r0, r)
    assert max(effect["r"]) > 0.01
    for key in ("r", "phi"):
        ratio = max(d[0.001][key]) / max(d[0.002][key])
        assert 0.4 <= ratio <= 0.6, (key, ratio)
