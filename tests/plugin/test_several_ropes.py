"""Several balance ropes side by side (scenario balance_rope.count / spacing; Exudyn backend).

Truths: the scenario rules by their definitions (a rope set that overlaps at the attachments is
refused), the centred offsets by hand.
"""
from __future__ import annotations

import numpy as np
import pytest

from exuhoist import Scenario, ScenarioError

PAPER = Scenario.paper()


def test_defaults_are_the_paper_single_rope():
    br = PAPER.balance_rope
    assert br.count == 1 and br.spacing == 0.6


@pytest.mark.parametrize("updates, words", [
    ({"balance_rope.count": 0}, ["balance_rope.count", "positive"]),
    ({"balance_rope.count": 9}, ["balance_rope.count", "at most 8"]),
    ({"balance_rope.count": 2.5}, ["balance_rope.count", "integer"]),
    ({"balance_rope.spacing": 0.0}, ["balance_rope.spacing", "positive"]),
    ({"balance_rope.spacing": 50.0}, ["balance_rope.spacing", "at most 20"]),
    ({"balance_rope.count": 2, "balance_rope.spacing": 0.04}, ["balance_rope.spacing",
                                                               "contact.diameter"]),
])
def test_bad_rope_sets_are_refused_naming_the_field(updates, words):
    with pytest.raises(ScenarioError) as exc:
        PAPER.with_updates(updates)
    for w in words:
        assert w in str(exc.value), (w, str(exc.value))


def test_a_single_rope_may_have_any_spacing():
    """The spacing only matters between ropes: one rope with a spacing below the diameter is
    fine."""
    assert PAPER.with_updates({"balance_rope.spacing": 0.01}).balance_rope.count == 1


# ------------------------------------------------------------------------------ ropes far apart
import exudyn as exu  # noqa: E402

#: the small hoist of test_channels.py / test_reference_system.py (40 m between the
#: attachments, 27 balance-rope elements); the Exudyn runs start from the NumPy static state
from cases import SMALL  # noqa: E402  (the small hoist of the reference's tests)
from exuhoist.results.equivalent_set import SCALED_ROPE as SCALED  # noqa: E402
from cases import assert_copies_of_one_rope, n_fold  # noqa: E402
from exuhoist import ExudynBackend


@pytest.fixture(scope="module")
def small_static():
    from exuhoist import solve_static
    sc = PAPER.with_updates(SMALL)
    return sc, solve_static(sc, backend="numpy")


def test_offsets_are_centred():
    from exuhoist.model.rope_set import rope_offsets
    assert np.allclose(rope_offsets(PAPER), [0.0])
    sc = PAPER.with_updates({"balance_rope.count": 3, "balance_rope.spacing": 0.6})
    assert np.allclose(rope_offsets(sc), [-0.6, 0.0, 0.6])
    sc = PAPER.with_updates({"balance_rope.count": 2, "balance_rope.spacing": 0.6})
    assert np.allclose(rope_offsets(sc), [-0.3, 0.3])


@pytest.mark.parametrize("N", [2, 3])
def test_ropes_far_apart_are_copies_of_one_rope_of_N_fold_section(small_static, N):
    """N identical ropes far apart (5 m: no contact) on the same conveyances against ONE rope
    whose section coefficients, mass, rotary inertia, RBRSD torque and contact law are N times
    as large: its equations are the N ropes' equations summed (every term of MODEL.md s.4-5 is
    linear in Q_a..Q_d, EI, rho, J_m and T_m; zeta_B is a time constant), so each of the N
    ropes moves exactly as that rope, shifted by its Z offset, and the conveyances carry the
    same load. 0.2 s of the trip start. Tolerance: 1e-9 of the positions' size; the two systems
    differ only in round-off and in the Newton iterates' stopping tests (rtol 1e-10 here)."""
    from exuhoist import simulate
    base, st = small_static
    sc = base.with_updates({"balance_rope.count": N, "balance_rope.spacing": 5.0})
    kw = dict(t_end=0.2, progress=False, static=st,
              backend=ExudynBackend(newton_rtol=1e-10, newton_atol=1e-10))
    one, many = simulate(n_fold(base, N), **kw), simulate(sc, **kw)
    assert_copies_of_one_rope(many, one, sc, N)


# ------------------------------------------------------------------------------ contact across ropes
K, D = 1.0e6, 0.04


def _crossing(d0, n=3):
    """Two straight ropes crossing at right angles with centrelines d0 apart along Z: rope A
    along X (nodes x = 0, 1, 2), rope B along Y through x = 0.5 (nodes y = -0.5, 0.5, 1.5) at
    z = d0: the closest points are the middles of A's first and B's first segment."""
    XA = np.zeros((n, 8))
    XA[:, 0] = np.arange(n)
    XA[:, 4] = 1.0
    XB = np.zeros((n, 8))
    XB[:, 0], XB[:, 1], XB[:, 2] = 0.5, np.arange(n) - 0.5, d0
    XB[:, 5] = 1.0
    return XA, XB


def test_cross_rope_force_is_the_penalty_spring_by_hand():
    """One crossing, overlap D - d0 = 1 cm: F = k (D - d0) = 1e4 N along the common normal,
    half on each node of the two segments (chord weights 1/2), pushing A down and B up (the
    two ropes at the same arc length: pairs of different ropes count whatever the arc); the
    forces sum to zero and have no moment (momentum and angular momentum kept)."""
    from exuhoist.model.contact import ContactParameters, RopeContact
    XA, XB = _crossing(0.03)
    c = RopeContact.of_ropes([XA[:, 0], XB[:, 1] + 0.5], ContactParameters(stiffness=K, damping=0.0))
    R = np.concatenate([XA[:, :3], XB[:, :3]])
    F = c.forces(R)
    Fh = K * (D - 0.03)
    want = np.zeros_like(R)
    want[[0, 1], 2] = -0.5 * Fh
    want[[3, 4], 2] = 0.5 * Fh
    assert np.allclose(F, want, rtol=1e-12, atol=1e-9 * Fh)
    assert np.allclose(F.sum(0), 0.0, atol=1e-9 * Fh)
    assert np.allclose(np.cross(R, F).sum(0), 0.0, atol=1e-9 * Fh)
    assert c.touching_rope_pairs() == [(0, 1)]
    assert not np.any(RopeContact.of_ropes([XA[:, 0], XB[:, 1] + 0.5]).forces(
        np.concatenate([XA[:, :3], XB[:, :3] + [0.0, 0.0, 0.02]])))      # d = 0.05 > D: none


def _two_rope_system(d0, g=0.0, vB=0.0):
    from exuhoist.plugin.balance_rope import add_balance_rope
    from dataclasses import replace
    from exuhoist.model.section import RopeSection
    from exuhoist.plugin.contact import add_rope_contact
    sc = PAPER.balance_rope
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    XA, XB = _crossing(d0)
    VB = np.zeros_like(XB)
    VB[:, 2] = vB
    section = replace(RopeSection.from_balance_rope(sc), zeta_B=0.0)
    A = add_balance_rope(mbs, np.ones(2), section, XA, g=g, show=False)
    B = add_balance_rope(mbs, np.ones(2), section, XB, g=g, initial_velocities=VB, show=False)
    ct = add_rope_contact(mbs, [A, B], stiffness=K, damping=0.0)
    mbs.Assemble()
    return SC, mbs, A, B, ct


def test_exudyn_contact_item_over_two_ropes_applies_the_hand_force():
    """The Exudyn item over the nodes of two ropes (one ObjectGenericODE2): Exudyn's ODE2
    right-hand side at the crossing state (straight, stress free, no gravity: only the contact
    acts) holds the hand forces on the right coordinates of the right rope."""
    from exuhoist.plugin.cable import ode2_rhs
    SC, mbs, A, B, _ = _two_rope_system(0.03)
    r = ode2_rhs(mbs)
    Fh = K * (D - 0.03)
    got = np.zeros((2, 3, 3))
    for k, rope in enumerate((A, B)):
        for i, node in enumerate(rope.cable.nodes):
            j = mbs.GetNodeODE2Index(node)
            got[k, i] = r[j:j + 3]
    want = np.zeros((2, 3, 3))
    want[0, [0, 1], 2] = -0.5 * Fh
    want[1, [0, 1], 2] = 0.5 * Fh
    assert np.allclose(got, want, rtol=1e-9, atol=1e-6 * Fh), got
    mask = np.ones(r.size, bool)
    for rope in (A, B):
        for node in rope.cable.nodes:
            j = mbs.GetNodeODE2Index(node)
            mask[j:j + 3] = False
    assert np.abs(r[mask]).max() <= 1e-6 * Fh          # nothing on slopes and twist


def _momentum_z(rope, mbs):
    """Z momentum int rho r_dot ds of a rope (cubic Hermite: int N = le/2, +-le^2/12)."""
    V = rope.velocities(mbs)
    le = np.asarray(rope.element_lengths, float)
    v, dv = V[:, 2], V[:, 6]
    return PAPER.balance_rope.rho * np.sum(le / 2 * (v[:-1] + v[1:]) + le ** 2 / 12 * (dv[:-1] - dv[1:]))


def test_two_free_ropes_hit_and_keep_their_momentum():
    """Rope B, 1 cm above contact, flies at 1 m/s onto rope A at rest (no gravity, no
    supports, undamped contact): B is stopped and A pushed (an exchange of momentum through
    the penalty spring), and the total Z momentum stays what it was (the contact forces are
    equal and opposite; generalized-alpha keeps linear momentum for such forces): to 1e-9 of
    it (round-off and the Newton tolerance 1e-8; measured 1e-15)."""
    SC, mbs, A, B, ct = _two_rope_system(D + 0.01, vB=-1.0)
    P0 = _momentum_z(A, mbs) + _momentum_z(B, mbs)
    ss = exu.SimulationSettings()
    ss.timeIntegration.numberOfSteps = 100
    ss.timeIntegration.endTime = 0.02
    ss.timeIntegration.verboseMode = 0
    ss.timeIntegration.newton.relativeTolerance = 1e-8
    ss.timeIntegration.newton.absoluteTolerance = 1e-6
    ss.timeIntegration.generalizedAlpha.spectralRadius = 1.0
    ss.timeIntegration.newton.useModifiedNewton = True
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    mbs.SolveDynamic(ss)
    PA, PB = _momentum_z(A, mbs), _momentum_z(B, mbs)
    assert P0 == pytest.approx(-PAPER.balance_rope.rho * 2.0 * 1.0, rel=1e-12)
    assert PA < 0.2 * P0                                # A was pushed down (P0 < 0)
    assert abs(PA + PB - P0) <= 1e-9 * abs(P0)
    assert ct.contact.stats["max_overlap"] > 0


# ------------------------------------------------------------------------------ clearance
def test_polyline_distance_is_the_brute_force_minimum():
    """Against all segment pairs (contact.segment_distances over the full product) on random
    wiggly polylines, some far apart, some crossing closely."""
    from exuhoist.model.clearance import polyline_distance
    from exuhoist.model.contact import segment_distances
    rng = np.random.default_rng(7)
    for trial in range(30):
        PA = np.cumsum(rng.normal(size=(40, 3)), axis=0)
        PB = np.cumsum(rng.normal(size=(35, 3)), axis=0) + rng.normal(scale=3.0, size=3)
        d, A, B = polyline_distance(PA, PB)
        i, j = np.meshgrid(np.arange(39), np.arange(34), indexing="ij")
        dd, _, _ = segment_distances(PA[i], PA[i + 1], PB[j], PB[j + 1])
        assert d == pytest.approx(dd.min(), rel=1e-12, abs=1e-14)
        assert np.linalg.norm(A - B) == pytest.approx(d, rel=1e-9, abs=1e-12)


def test_set_clearance_of_parallel_hanging_ropes_by_hand():
    """Three U-shaped polylines (vertical branches and a flat bottom at y = -10) shifted by
    0.6 m along Z: neighbours 0.6 apart, the outer pair 1.2; the closest points lie on the
    whole rope, so only the distance is fixed, the height is between 0 and the top."""
    from exuhoist.model.clearance import rope_pairs, set_clearance
    y = np.linspace(0.0, -10.0, 21)
    x = np.linspace(0.0, 2.5, 11)
    U = np.concatenate([np.stack([0 * y, y, 0 * y], 1),
                        np.stack([x[1:-1], -10 + 0 * x[1:-1], 0 * x[1:-1]], 1),
                        np.stack([2.5 + 0 * y, y[::-1], 0 * y], 1)])
    R = [U + [0.0, 0.0, z] for z in (-0.6, 0.0, 0.6)]
    d, h = set_clearance(R)
    assert rope_pairs(3).tolist() == [[0, 1], [0, 2], [1, 2]]
    assert np.allclose(d, [0.6, 1.2, 0.6], rtol=1e-12)
    assert np.all((h >= 0) & (h <= 10.0))
    # a rope pushed into its neighbour at the bottom only: the height there is 0
    R[1] = R[1].copy()
    R[1][21:30, 2] = -0.59
    d, h = set_clearance(R)
    assert d[0] == pytest.approx(0.01, rel=1e-9) and h[0] == pytest.approx(0.0, abs=1e-12)


@pytest.fixture(scope="module")
def pair_run(small_static):
    from exuhoist import simulate
    base, st = small_static
    sc = base.with_updates({"balance_rope.count": 2, "balance_rope.spacing": 0.6})
    return simulate(sc, t_end=0.2, backend="exudyn", progress=False, static=st)


def test_clearance_outputs_of_two_identical_ropes(pair_run, tmp_path):
    """Two identical ropes 0.6 m apart move alike (the copies test above): the second is the
    first moved by 0.6 m along Z, so their distance is at most 0.6 m (each node and its copy)
    and, where the twisted loop leans in Z, a little less; it is the minimum over all segment
    pairs (brute force), they never touch, and the clearance survives the solution file and
    equals the one computed again from the stored positions."""
    from exuhoist.model.contact import segment_distances
    sol = pair_run
    A, B = sol.balance_ropes[0].r, sol.balance_ropes[1].r
    n = A.shape[1] - 1
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    brute = np.array([segment_distances(a[i], a[i + 1], b[j], b[j + 1])[0].min()
                      for a, b in zip(A, B)])
    from exuhoist import load
    from exuhoist.model.clearance import clearance_history
    sol = pair_run
    d = np.asarray(sol.info["rope_clearance"], float)
    assert d.shape == (sol.t.size, 1)
    assert np.allclose(d[:, 0], brute, rtol=1e-12) and np.all(d <= 0.6 + 1e-12)
    assert np.all(d > 0.5)
    s = sol.summary()
    assert s["rope_clearance_min_0_1"] == s["rope_clearance_min"] == pytest.approx(brute.min(),
                                                                                   rel=1e-12)
    assert np.isnan(s["t_first_rope_contact"]) and s["max_touching_rope_pairs"] == 0
    info = dict(sol.info)
    info.pop("rope_clearance")
    info.pop("rope_linking")
    import dataclasses
    again = clearance_history(dataclasses.replace(sol, info=info))
    assert np.allclose(again.distance, d, rtol=1e-12)
    lk = np.asarray(sol.info["rope_linking"], float)
    assert np.allclose(again.linking, lk, rtol=1e-12, atol=1e-15)   # recomputed: rope_linking
    assert np.all(np.abs(lk) < 0.25)        # side by side, not wound round each other (< 1/4 turn)
    sol.save(tmp_path / "pair.npz")
    back = load(tmp_path / "pair.npz")
    assert len(back.balance_ropes) == 2
    for a, b in zip(back.balance_ropes, sol.balance_ropes):
        assert np.array_equal(a.r, b.r) and np.array_equal(a.phi, b.phi)
    assert back.summary()["rope_clearance_min"] == s["rope_clearance_min"]


def test_static_states_of_a_set_are_the_single_rope_shifted(small_static):
    from exuhoist.model.rope_set import rope_set_states
    base, st = small_static
    sc = base.with_updates({"balance_rope.count": 3, "balance_rope.spacing": 0.7})
    ropes = rope_set_states(st, sc)
    for z, rope in zip((-0.7, 0.0, 0.7), ropes):
        assert np.allclose(rope.r - st.balance_rope.r, [0.0, 0.0, z], rtol=0, atol=1e-15)
        X = rope.q.reshape(-1, 8)
        assert np.array_equal(X[:, 0:3], rope.r) and np.array_equal(X[:, 3], rope.phi)
    from exuhoist.results.solution import StaticSolution
    set_ = StaticSolution(sc, ropes[0], "numpy", {}, ropes[1:])
    assert set_.balance_ropes[0] is set_.balance_rope and len(set_.balance_ropes) == 3
    assert rope_set_states(set_, sc)[2] is ropes[2]


# ------------------------------------------------------------------------------ per-rope overrides
@pytest.mark.parametrize("ropes, words", [
    ([{"lay": 0}, {}], ["balance_rope.ropes[0].lay", "-1"]),
    ([{}, {"mu": -0.1}], ["balance_rope.ropes[1].mu", ">= 0"]),
    ([{}, {"mu": 20.0}], ["balance_rope.ropes[1].mu", "at most 10"]),
    ([{"length_offset": 80.0}, {}], ["balance_rope.ropes[0].length_offset", "at most 50"]),
    ([{"length_offset": 40.0}, {}], ["balance_rope.ropes[0]", "fine part V"]),
    ([{"twist": 1}, {}], ["balance_rope.ropes[0].twist", "unknown key"]),
    ([{}], ["balance_rope.ropes", "1 tables", "count = 2"]),
    ([1.0, {}], ["balance_rope.ropes[0]", "expected a table"]),
    ("lay", ["balance_rope.ropes", "list of tables"]),
])
def test_bad_overrides_are_refused_naming_the_rope(ropes, words):
    with pytest.raises(ScenarioError) as exc:
        PAPER.with_updates({"balance_rope.count": 2, "balance_rope.ropes": ropes})
    for w in words:
        assert w in str(exc.value), (w, str(exc.value))


def test_overrides_round_trip_through_toml(tmp_path):
    import tomllib
    from exuhoist.model.rope_set import rope_scenario
    text = ("[balance_rope]\ncount = 2\n[[balance_rope.ropes]]\nlay = -1\n"
            "[[balance_rope.ropes]]\nlength_offset = 1.5\nmu = 0.0\n")
    (tmp_path / "set.toml").write_text(text)
    sc = Scenario.from_toml(tmp_path / "set.toml")
    assert Scenario.from_dict(tomllib.loads(sc.to_toml())) == sc
    r0, r1 = rope_scenario(sc, 0), rope_scenario(sc, 1)
    br = PAPER.balance_rope
    assert (r0.balance_rope.Q_b, r0.balance_rope.Q_c) == (-br.Q_b, -br.Q_c)
    assert r0.balance_rope.length == br.length and r0.rbrsd.mu == PAPER.rbrsd.mu
    assert r1.balance_rope.length == br.length + 1.5 and r1.rbrsd.mu == 0.0
    assert sum(r1.mesh.part_lengths) == pytest.approx(br.length + 1.5, rel=1e-12)
    assert r1.balance_rope.count == 1 and not r1.balance_rope.ropes


def test_numpy_backend_refuses_a_rope_set_with_separate_hoisting_ropes():
    """The reference builds a set (tests/reference/test_reference_rope_set.py), not with separate
    hoisting ropes."""
    from exuhoist import solve_static
    from exuhoist.errors import NotBuiltError
    with pytest.raises(NotBuiltError, match="separate hoisting ropes"):
        solve_static(PAPER.with_updates({"balance_rope.count": 2,
                                         "hoisting_ropes.tension_balancing": False}),
                     backend="numpy")


def test_opposite_lay_is_the_mirror_image():
    """Two ropes far apart (5 m), the second of the opposite lay (Q_b, Q_c negated): a
    reflection Z -> -Z turns phi and the torsion tau = phi' - theta3' sin(theta2) into their
    negatives (MODEL.md s.4; theta2 changes sign, theta3 not) and leaves gravity, the
    attachments' motion and the RBRSD law as they are, so the second rope is the mirror image
    of the first about the ropes' mid-plane Z = 0 (positions, phi -> -phi), static (twisted
    loop, mu = 0.1) and over 0.2 s. Tolerance 1e-9 of the positions; rtol 1e-10."""
    from exuhoist.plugin.run import simulate
    from exuhoist.reference.static import solve_static as numpy_static
    from exuhoist.run.static_set import solve_set_static
    sc = PAPER.with_updates(dict(SMALL, **{"balance_rope.count": 2, "balance_rope.spacing": 5.0,
                                           "balance_rope.ropes": [{}, {"lay": -1}]}))
    st = solve_set_static(sc, numpy_static, "numpy")
    A, B = st.balance_ropes
    mirror = np.array([1.0, 1.0, -1.0])
    assert np.abs(A.r[:, 2] + 2.5).max() > 0.01           # twisted out of its plane
    assert np.abs(B.r - A.r * mirror).max() <= 1e-9 * np.abs(A.r).max()
    assert np.abs(B.phi + A.phi).max() <= 1e-9
    assert st.info["rope_end_torque_left"][1] == pytest.approx(-st.info["rope_end_torque_left"][0])
    sol = simulate(sc, 0.2, progress=False, static=st, backend=ExudynBackend(newton_rtol=1e-10, newton_atol=1e-10))
    A, B = sol.balance_ropes
    assert np.abs(A.r[-1] - A.r[0]).max() > 1e-3
    assert np.abs(B.r - A.r * mirror).max() <= 1e-9 * np.abs(A.r).max()
    assert np.abs(B.phi + A.phi).max() <= 1e-9


def test_length_and_friction_overrides_reach_the_hoist():
    """A rope 0.5 m longer gets its own mesh and static solve (0.5 m more arc length, hanging
    lower); a rope with mu = 0 has no RBRSD; the conveyances carry both ropes' whole weight
    (the support forces of the two ropes, summed, against rho g (2 L + 0.5 m))."""
    from exuhoist.plugin.run import build_hoist
    from exuhoist.reference.static import solve_static as numpy_static
    from exuhoist.run.static_set import solve_set_static
    sc = PAPER.with_updates(dict(SMALL, **{"balance_rope.count": 2, "balance_rope.spacing": 1.0,
                                           "balance_rope.ropes": [{},
                                                                  {"length_offset": 0.5,
                                                                   "mu": 0.0}]}))
    st = solve_set_static(sc, numpy_static, "numpy")
    A, B = st.balance_ropes
    assert B.s[-1] == pytest.approx(A.s[-1] + 0.5, rel=1e-12)
    assert B.r[:, 1].min() < A.r[:, 1].min() - 0.1
    SC, mbs, items = build_hoist(sc, static=st)
    v0, v1 = items.views
    assert v0.rbrsd_left is not None and v1.rbrsd_left is None and v1.rbrsd_right is None
    # tolerance 1e-4: the states are the NumPy reference's equilibria (Green axial strain),
    # whose forces the Exudyn ropes (engineering strain) evaluate (plugin/balance_rope.py:
    # O(eps) apart, eps ~ 1e-4 on this small loop)
    br = sc.balance_rope
    assert items.P.sum() == pytest.approx(br.rho * sc.g * (2 * br.length + 0.5), rel=1e-4)
    assert v1.P.sum() == pytest.approx(br.rho * sc.g * (br.length + 0.5), rel=1e-4)


LOOP_FOLLOWING = dict(SMALL, **{"mesh.element_lengths": (1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0,
                                                         1.0)})


def test_remesh_moves_every_rope_of_a_set():
    """remesh_loop_following on each rope of a built set (k = 1: one coarse element): every
    rope gets the shifted mesh and the remapped state of one rope of N-fold section remeshed
    the same way (moved by its offset), the other ropes' coordinates are kept, and the
    contact's arcs are those of the new meshes."""
    import exuhoist.plugin.run as run
    from exuhoist import solve_static
    from exuhoist.model.rope_set import rope_offsets
    base = PAPER.with_updates(LOOP_FOLLOWING)
    st = solve_static(base, backend="numpy")
    N = 2
    sc = base.with_updates({"balance_rope.count": N, "balance_rope.spacing": 5.0})
    br = base.balance_rope
    big = base.with_updates({f"balance_rope.{k}": N * getattr(br, k) for k in SCALED})
    _, mbs1, one = run.build_hoist(big, static=st)
    _, mbs, many = run.build_hoist(sc, static=st)
    from exuhoist.plugin.adapt import remesh_loop_following
    assert remesh_loop_following(mbs1, one, 0.0, k=1) is not None
    X1 = one.balance_rope.coordinates(mbs1)
    for j, v in enumerate(many.views):
        before = [w.balance_rope.coordinates(mbs) for w in many.views]
        r = remesh_loop_following(mbs, v, 0.0, k=1)
        assert r is not None and r["k"] == 1
        after = [w.balance_rope.coordinates(mbs) for w in many.views]
        for i in range(N):
            if i != j:
                assert np.array_equal(after[i], before[i])
    for z, v in zip(rope_offsets(sc), many.views):
        assert np.array_equal(v.balance_rope.node_s, one.balance_rope.node_s)
        X = v.balance_rope.coordinates(mbs)
        assert np.abs(X[:, :3] - X1[:, :3] - [0.0, 0.0, z]).max() <= 1e-12 * np.abs(X1).max()
        assert np.abs(X[:, 3:] - X1[:, 3:]).max() <= 1e-12
    assert np.array_equal(many.contact.contact.s, RopeContactArcs(many))


def RopeContactArcs(items):
    """The contact arcs a set's contact should hold after its ropes' remeshes."""
    from exuhoist.model.contact import RopeContact
    return RopeContact.of_ropes([v.balance_rope.node_s for v in items.views],
                                items.contact.contact.p).s


@pytest.mark.slow
def test_loop_following_moves_every_rope_of_a_set(small_static, monkeypatch):
    """Loop following in a set: each rope's fine part is moved with it (one coarse element at
    the first check, forced; shift_plan patched), and the set still moves as copies of one rope
    of N-fold section remeshed the same way (the N-copies test with a remesh and the solver
    restart after it). About 15 s: after the forced remesh Newton needs about 70 iterations per
    step on this small loop (so does a single rope)."""
    import exuhoist.plugin.run as run
    from exuhoist import solve_static
    from exuhoist.model.rope_set import rope_offsets
    base = PAPER.with_updates(LOOP_FOLLOWING)
    st = solve_static(base, backend="numpy")
    from exuhoist.model.mesh import balance_rope_mesh
    first = tuple(np.asarray(balance_rope_mesh(base).element_lengths))
    monkeypatch.setattr(run, "shift_plan", lambda mesh, s_loop: int(
        tuple(np.asarray(mesh.element_lengths)) == first))
    N = 2
    sc = base.with_updates({"balance_rope.count": N, "balance_rope.spacing": 5.0})
    br, rb, ct = base.balance_rope, base.rbrsd, base.contact
    big = base.with_updates({f"balance_rope.{k}": N * getattr(br, k) for k in SCALED}
                            | {"rbrsd.T_m": N * rb.T_m, "contact.stiffness": N * ct.stiffness,
                               "contact.damping": N * ct.damping})
    # the run ends two steps after the forced remesh at 0.02 s
    kw = dict(t_end=0.04, output_interval=0.02, progress=False, static=st,
              backend=ExudynBackend(newton_rtol=1e-10, newton_atol=1e-10, loop_following=True,
                                    remesh_interval=0.02))
    one, many = run.simulate(big, **kw), run.simulate(sc, **kw)
    assert one.info["remesh_count"] == 1 and many.info["remesh_count"] == N
    r1 = one.balance_rope.r
    assert np.abs(r1[-1] - r1[0]).max() > 1e-5
    for z, rope in zip(rope_offsets(sc), many.balance_ropes):
        assert np.array_equal(rope.node_s(-1), one.balance_rope.node_s(-1))
        assert not np.array_equal(rope.node_s(0), rope.node_s(-1))      # the mesh moved
        assert np.abs(rope.r - r1 - [0.0, 0.0, z]).max() <= 1e-9 * np.abs(r1).max()


def test_first_contact_time_and_height_by_hand():
    """Hand-made histories of three U-loops 0.6 m apart; the middle one's bottom moves towards
    the first at 0.11 m/s from t = 1 s: the gap 0.6 - 0.11 (t - 1) falls below D = 0.04 m at
    t = 6.09 s, first output after it 6.1 s (outputs every 0.05 s, to 6.4 s), at the loop
    bottom (height 0), pair 0-1; one touching pair from then on; the neighbours' smallest
    distances by hand."""
    from exuhoist.results.solution import BalanceRopeHistory, Solution
    sc = PAPER.with_updates({"balance_rope.count": 3, "balance_rope.spacing": 0.6})
    t = np.round(np.arange(0.0, 6.4 + 1e-9, 0.05), 10)
    y = np.linspace(0.0, -10.0, 21)
    x = np.linspace(0.0, 2.5, 11)
    U = np.concatenate([np.stack([0 * y, y, 0 * y], 1),
                        np.stack([x[1:-1], -10 + 0 * x[1:-1], 0 * x[1:-1]], 1),
                        np.stack([2.5 + 0 * y, y[::-1], 0 * y], 1)])
    n = U.shape[0]
    R = np.repeat(U[None], t.size, axis=0)
    ropes = []
    for z in (-0.6, 0.0, 0.6):
        r = R + [0.0, 0.0, z]
        if z == 0.0:
            r = r.copy()
            r[:, 21:30, 2] -= 0.11 * np.clip(t - 1.0, 0.0, None)[:, None]
        ropes.append(BalanceRopeHistory(np.linspace(0, 1, n), r, np.zeros((t.size, n))))
    z2 = np.zeros((t.size, 2))
    sol = Solution(scenario=sc, t=t, conveyance=z2, balance_rope=ropes[0], end_twist_rate=z2,
                   rbrsd_slip=z2, rbrsd_torque=z2, other_balance_ropes=ropes[1:])
    from exuhoist.model.clearance import clearance_summary
    s = clearance_summary(sol)
    assert s["t_first_rope_contact"] == pytest.approx(6.1)
    assert s["y_first_rope_contact"] == pytest.approx(0.0, abs=1e-12)
    assert s["pair_first_rope_contact"] == "0-1"
    assert s["max_touching_rope_pairs"] == 1
    assert s["rope_clearance_min_0_1"] == pytest.approx(0.6 - 0.11 * 5.4)
    assert s["t_rope_clearance_min_0_1"] == pytest.approx(6.4)
    assert s["rope_clearance_min_1_2"] == pytest.approx(0.6)
    assert s["rope_clearance_min"] == pytest.approx(0.006)


def test_overlapping_static_states_are_reported():
    """Static states closer than the diameter (each rope is solved without the others) give a
    message naming the pair, the distance and the overlap; 0.6 m apart none."""
    from exuhoist.model.rope_set import shifted_state, static_overlap_message
    from exuhoist.results.solution import BalanceRopeState
    y = np.linspace(0.0, -10.0, 11)
    r = np.stack([0 * y, y, 0 * y], 1)
    one = BalanceRopeState(s=-y, r=r, phi=0 * y)
    sc = PAPER.with_updates({"balance_rope.count": 2})
    assert static_overlap_message([shifted_state(one, z) for z in (-0.3, 0.3)], sc) is None
    msg = static_overlap_message([shifted_state(one, z) for z in (-0.015, 0.015)], sc)
    assert "balance ropes 0 and 1" in msg and "0.03 m" in msg and "0.01 m" in msg


@pytest.mark.slow
def test_paper_set_static_with_opposite_lay_is_mirrored():
    """The Exudyn static solve of a set on the paper hoist (mu = 0.1, the twisted loop leans
    out of its plane): the opposite-lay rope is the mirror image of the other (as in the small
    case); the per-rope RBRSD states and end torques mirror too. About 1 min."""
    from exuhoist import solve_static
    sc = PAPER.with_updates({"balance_rope.count": 2, "balance_rope.ropes": [{}, {"lay": -1}]})
    st = solve_static(sc, backend="exudyn")
    A, B = st.balance_ropes
    assert np.abs(A.r[:, 2] + 0.3).max() > 0.1
    assert np.abs(B.r - A.r * [1.0, 1.0, -1.0]).max() <= 1e-9 * np.abs(A.r).max()
    assert np.abs(B.phi + A.phi).max() <= 1e-9
    T = st.info["rope_end_torque_left"]
    assert T[1] == pytest.approx(-T[0]) and st.info["rope_rbrsd_slip_left"][0] == \
        st.info["rope_rbrsd_slip_left"][1]
    assert len(st.info["rope_static_clearance"]) == 1


def test_linking_integral_of_closed_and_side_by_side_curves():
    """Closed curves: the Hopf link has linking number +-1 (its sign flips with one curve's
    direction), two separate rings 0, a (2, 4) torus link (two rings wound twice round each
    other) +-2 (to 1e-6: 400-gons); a U-loop and its copy moved sideways: 0 (the integrand is
    odd under exchanging the two curve parameters for planar translates)."""
    from exuhoist.model.clearance import linking_integral, set_linking
    t = np.linspace(0.0, 2 * np.pi, 401)
    A = np.stack([np.cos(t), np.sin(t), 0 * t], 1)
    B = np.stack([1 + np.cos(t), 0 * t, np.sin(t)], 1)
    assert abs(linking_integral(A, B)) == pytest.approx(1.0, abs=1e-9)
    assert linking_integral(A, B[::-1]) == pytest.approx(-linking_integral(A, B), abs=1e-12)
    assert linking_integral(A, B + [5.0, 0.0, 0.0]) == pytest.approx(0.0, abs=1e-9)
    # torus link T(2, 4): two strands on a torus (R = 2, r = 0.7), each going twice round the
    # tube while once round the axis, half a tube turn apart
    u = np.linspace(0.0, 2 * np.pi, 401)
    def strand(phase):
        v = 2 * u + phase
        return np.stack([(2 + 0.7 * np.cos(v)) * np.cos(u), (2 + 0.7 * np.cos(v)) * np.sin(u),
                         0.7 * np.sin(v)], 1)
    assert abs(linking_integral(strand(0.0), strand(np.pi))) == pytest.approx(2.0, abs=1e-6)
    y = np.linspace(0.0, -10.0, 21)
    x = np.linspace(0.0, 2.5, 11)
    U = np.concatenate([np.stack([0 * y, y, 0 * y], 1),
                        np.stack([x[1:-1], -10 + 0 * x[1:-1], 0 * x[1:-1]], 1),
                        np.stack([2.5 + 0 * y, y[::-1], 0 * y], 1)])
    assert set_linking([U, U + [0.0, 0.0, 0.6]]) == pytest.approx([0.0], abs=1e-12)


def test_a_forced_chart_reaches_every_rope_of_a_set(small_static):
    """simulate(chart_following=[(t, psi)]) switches every rope of a set at that output (the
    schedule is read once per output), and two ropes far apart stay copies across it."""
    from exuhoist import simulate
    from exuhoist.run.static_set import solve_set_static
    from exuhoist.reference.static import solve_static as numpy_static
    base, _ = small_static
    sc = base.with_updates({"balance_rope.count": 2, "balance_rope.spacing": 5.0})
    st = solve_set_static(sc, numpy_static, "numpy")
    sol = simulate(sc, 0.1, progress=False, static=st, backend=ExudynBackend(chart_following=[(0.05, 0.5)]))
    assert sol.info["chart_switch_count"] == 2
    assert sol.info["chart_switch_times"] == [0.05, 0.05]
    A, B = sol.balance_ropes
    assert np.abs(B.r - A.r - [0.0, 0.0, 5.0]).max() <= 1e-9 * np.abs(A.r).max()
