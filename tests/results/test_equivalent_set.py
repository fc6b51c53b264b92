"""The set of balance ropes a single-rope run stands for (exuhoist/results/equivalent_set.py).

Truths: a run of the set itself (N ropes of 1/N section, mixed lay directions) on the Exudyn
backend; the distance of straight ropes in closed form.
"""
from __future__ import annotations

import numpy as np
import pytest

from exuhoist import ExudynBackend
from exuhoist import Scenario
from exuhoist.model.clearance import clearance_summary
from exuhoist.results.equivalent_set import (equivalent_set, equivalent_set_scenario,
                                     equivalent_set_static, lay_layouts)
from exuhoist.results.solution import BalanceRopeHistory, Solution

PAPER = Scenario.paper()


def test_set_scenario_splits_the_equivalent_rope():
    sc = equivalent_set_scenario(PAPER, 3, spacing=0.7, lays=(1, -1, 1))
    br, one = sc.balance_rope, PAPER.balance_rope
    assert br.count == 3 and br.spacing == 0.7
    assert br.rho == pytest.approx(one.rho / 3) and br.EI == pytest.approx(one.EI / 3)
    assert sc.rbrsd.T_m == pytest.approx(PAPER.rbrsd.T_m / 3)
    assert sc.contact.diameter == PAPER.contact.diameter
    assert [r.lay for r in br.ropes] == [1, -1, 1]
    assert lay_layouts(3) == {"same": (1, 1, 1), "alternating": (1, -1, 1),
                              "alternating_reversed": (-1, 1, -1)}
    with pytest.raises(ValueError, match="lays"):
        equivalent_set_scenario(PAPER, 2, lays=(1, 0))
    with pytest.raises(ValueError, match="single balance rope"):
        equivalent_set_scenario(sc, 2)


def _line_solution(z_of_y):
    """A hand-made single-rope Solution: a straight vertical rope (x = 0, y = 0..10 m) whose
    Z is z_of_y(y, t) at the outputs t = 0, 0.1, ..., 1."""
    t = np.linspace(0.0, 1.0, 11)
    y = np.linspace(0.0, 10.0, 21)
    r = np.zeros((t.size, y.size, 3))
    r[..., 1] = y
    r[..., 2] = z_of_y(y[None, :], t[:, None])
    rope = BalanceRopeHistory(y, r, np.zeros((t.size, y.size)))
    z2 = np.zeros((t.size, 2))
    return Solution(PAPER, t, z2, rope, z2, z2, z2, backend="exudyn")


def test_copies_of_a_tilting_rope_meet_where_the_closed_form_says():
    """Same lay: rope k is the rope moved by z_k. The rope tilts in the Z-Y plane with slope
    a(t) = 20 t; two parallel lines d apart along Z are d / sqrt(1 + a^2) apart (the part of the
    offset normal to the direction (0, 1, a)); contact where that is below the diameter."""
    d, D = 0.6, PAPER.contact.diameter
    sol = _line_solution(lambda y, t: 20.0 * t * (y - 5.0))
    full = equivalent_set(sol, 2, spacing=d, until_contact=False)
    a = 20.0 * sol.t
    assert np.allclose(full.info["rope_clearance"][:, 0], d / np.sqrt(1.0 + a ** 2), rtol=1e-12)
    touching = d / np.sqrt(1.0 + a ** 2) < D
    cut = equivalent_set(sol, 2, spacing=d)
    k = int(np.argmax(touching))
    assert touching.any() and len(cut.t) == k + 1
    assert cut.info["equivalent_set_until"] == sol.t[k]
    assert clearance_summary(cut)["t_first_rope_contact"] == sol.t[k]
    assert len(cut.balance_ropes) == 2 and cut.balance_ropes[1].r.shape == (k + 1, 21, 3)


def test_mirrored_ropes_meet_on_their_mid_plane():
    """Opposite lay: rope 1 is the mirror image Z -> -Z of rope 0, moved by the spacing. A
    straight rope displaced by c(t) along Z: rope 0 at c - d/2, rope 1 at d/2 - c, |d - 2c|
    apart. Three ropes (+1, -1, +1): pair 0-2 are copies 2d apart."""
    d = 0.6
    sol = _line_solution(lambda y, t: 0.25 * t + 0.0 * y)
    c = 0.25 * sol.t
    two = equivalent_set(sol, 2, spacing=d, lays=(1, -1), until_contact=False)
    assert np.allclose(two.info["rope_clearance"][:, 0], np.abs(d - 2 * c), atol=1e-12)
    three = equivalent_set(sol, 3, spacing=d, lays=(1, -1, 1), until_contact=False)
    cl = three.info["rope_clearance"]              # pairs 0-1, 0-2, 1-2
    assert np.allclose(cl[:, 0], np.abs(d - 2 * c), atol=1e-12)
    assert np.allclose(cl[:, 1], 2 * d, atol=1e-12)
    assert np.allclose(cl[:, 2], d + 2 * c, atol=1e-12)   # -1 at 0 and +1 at d move apart
    r1 = three.balance_ropes[1].r
    assert np.allclose(r1[..., 2], -sol.balance_rope.r[..., 2])


import exudyn as exu

#: the small hoist (40 m between the attachments, 27 balance-rope elements)
from cases import SMALL  # noqa: E402  (the small hoist of the reference's tests)


def test_set_run_moves_as_the_equivalent_rope_split():
    """The truth: a run of the set itself. Three ropes of 1/3 section, lays (+1, -1, +1), 1 m
    apart, from the equivalent rope's static state split (equivalent_set_static), against the
    equivalent rope's run split by equivalent_set: the same positions, twist, conveyances and
    clearance over 1.5 s of the trip start, on the axially moving mesh (parts I and IX of 1 m
    elements), each rope re-split on its own at the same times as the equivalent rope. Tolerance 1e-9 of the positions' size: the systems
    differ in round-off and in the Newton iterates' stopping tests (rtol 1e-10). RBRSD
    friction mu = 0.02, so that the swivels slip at rest and in the run (the torque scale T_m
    then enters)."""
    from exuhoist import simulate, solve_static
    sc = PAPER.with_updates(dict(SMALL, **{"rbrsd.mu": 0.02, "trip.travel": 20.0,
                                           "trip.l_left_0": 70.0, "mesh.element_lengths":
                                           (1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0, 1.0)}))
    st = solve_static(sc, backend="numpy")
    lays, d = (1, -1, 1), 1.0
    st3 = equivalent_set_static(st, 3, spacing=d, lays=lays)
    assert min(st3.info["rope_static_clearance"]) > sc.contact.diameter
    kw = dict(t_end=1.5, progress=False, backend=ExudynBackend(newton_rtol=1e-10, newton_atol=1e-10))
    one = simulate(sc, static=st, **kw)
    real = simulate(st3.scenario, static=st3, **kw)
    split = equivalent_set(one, 3, spacing=d, lays=lays)
    size = np.abs(one.balance_rope.r).max()
    assert np.abs(one.balance_rope.r[-1] - one.balance_rope.r[0]).max() > 1e-3
    assert st.info["rbrsd_left"] == "slip" and one.rbrsd_slip.any()
    assert len(split.t) == len(real.t)
    assert one.info["moving_mesh"] and real.info["moving_mesh"]
    assert one.info["remesh_count"] >= 1
    assert real.info["remesh_times"] == sorted(3 * one.info["remesh_times"])
    for a, b in zip(real.balance_ropes, split.balance_ropes):
        assert np.abs(a.r - b.r).max() <= 1e-9 * size
        assert np.array_equal(a.s, b.s)               # the same material points
        assert np.abs(a.phi - b.phi).max() <= 1e-9
    assert np.abs(real.conveyance - split.conveyance).max() <= 1e-9 * np.abs(one.conveyance).max()
    assert np.allclose(real.info["rope_clearance"], split.info["rope_clearance"], atol=1e-9 * size)
    assert np.abs(real.attachment_force - split.attachment_force).max() <= \
        1e-9 * np.abs(one.attachment_force).max()
