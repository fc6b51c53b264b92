"""Mesh (Table 2) and trip kinematics against closed forms."""
import numpy as np
import pytest

from exuhoist import Scenario, Trip, balance_rope_mesh

TABLE2 = [(6.4, 2, 3.2), (6.4, 4, 1.6), (6.4, 8, 0.8), (6.4, 16, 0.4), (16.0, 80, 0.2),
          (6.4, 16, 0.4), (6.4, 8, 0.8), (6.4, 4, 1.6), (905.6, 283, 3.2)]


@pytest.mark.parametrize("mode", ["explicit", "auto"])
def test_table2(mode):
    m = balance_rope_mesh(Scenario.paper().with_updates({"mesh.mode": mode}))
    assert (m.n_elements, m.n_nodes, m.n_coordinates) == (421, 422, 3376)
    for (L, n, le), Lm, nm in zip(TABLE2, m.part_lengths, m.part_elements):
        assert nm == n and Lm == pytest.approx(L, abs=1e-9)
    for k, (L, n, le) in enumerate(TABLE2):
        np.testing.assert_allclose(m.element_lengths[m.element_part == k], le, rtol=1e-9)
    assert m.node_s[0] == 0.0 and m.node_s[-1] == pytest.approx(966.4, abs=1e-12)
    np.testing.assert_allclose(np.diff(m.node_s), m.element_lengths, atol=1e-9)
    # the fine part holds the loop estimate (l_B - H) / 2 = 33.6 m
    fine = m.node_s[:-1][m.element_part == 4]
    assert fine[0] <= 33.6 <= fine[-1] + 0.2


def test_element_lengths_within_targets():
    sc = Scenario.paper().with_updates({"mesh.mode": "auto", "geometry.H": 890.0})
    m = balance_rope_mesh(sc)
    targets = np.array(sc.mesh.element_lengths)[m.element_part]
    assert np.all(m.element_lengths <= targets * (1 + 1e-12))
    assert m.element_lengths.sum() == pytest.approx(966.4)


def test_trip_phases_and_travel():
    tr = Trip(Scenario.paper())
    p = tr.phases
    assert (p.t_acc, p.t_cruise, p.t_dec) == pytest.approx((8.0, 142.0, 8.0))
    assert tr.duration == pytest.approx(158.0)
    assert tr.s(0.0) == 0.0 and tr.s(158.0) == pytest.approx(900.0) and tr.s(500.0) == pytest.approx(900.0)
    assert tr.s(8.0) == pytest.approx(0.5 * 0.75 * 64)
    assert tr.v(80.0) == 6.0 and tr.a(4.0) == 0.75 and tr.a(154.0) == -0.75 and tr.a(80.0) == 0.0
    # v and a are the derivatives of s (central differences away from the kinks)
    t = np.linspace(0.3, 157.7, 2000)
    t = t[np.min(np.abs(t[:, None] - np.array([8.0, 150.0])), axis=1) > 1e-3]
    h = 1e-5
    np.testing.assert_allclose((tr.s(t + h) - tr.s(t - h)) / (2 * h), tr.v(t), atol=1e-6)
    np.testing.assert_allclose((tr.v(t + h) - tr.v(t - h)) / (2 * h), tr.a(t), atol=1e-6)
    np.testing.assert_allclose(tr.l_left(t) + tr.l_right(t), 920.0)
    assert tr.l_left(158.0) == pytest.approx(10.0) and tr.l_right(158.0) == pytest.approx(910.0)


def test_triangular_profile():
    tr = Trip(Scenario.paper().with_updates({"trip.travel": 20.0}))
    v_peak = np.sqrt(20.0 * 0.75)
    assert tr.phases.t_cruise == 0 and tr.phases.v_peak == pytest.approx(v_peak)
    assert tr.s(tr.duration) == pytest.approx(20.0)
    assert np.max(tr.v(np.linspace(0, tr.duration, 1001))) <= v_peak + 1e-12


def test_attachments():
    sc = Scenario.paper()
    tr = Trip(sc)
    a = tr.attachments(np.array([0.0, 158.0]), q_left=0.1, q_right=0.2)
    np.testing.assert_allclose(a[0], [[0, -0.1, 0], [2.5, 899.2 - 0.2, 0]])
    np.testing.assert_allclose(a[1], [[0, 900 - 0.1, 0], [2.5, 899.2 - 900 - 0.2, 0]])


def test_excitation_locked_to_sheave():
    sc = Scenario.paper()
    tr = Trip(sc)
    # at cruise: the paper's A0 sin(k v t / R) up to the phase accumulated while accelerating
    t = np.linspace(20, 140, 5000)
    w = 2 * 6.0 / 2.5
    phase0 = 2 * tr.s(8.0) / 2.5 - w * 8.0
    np.testing.assert_allclose(tr.excitation(t), 0.01 * np.sin(w * t + phase0), atol=1e-12)
    assert tr.excitation_frequency(80.0) == pytest.approx(4.8)
    # rates by central differences (smooth inside phases)
    t = np.linspace(1, 7, 50)
    h = 1e-5
    np.testing.assert_allclose((tr.excitation(t + h) - tr.excitation(t - h)) / (2 * h),
                               tr.excitation_rate(t), atol=1e-8)
    np.testing.assert_allclose((tr.excitation_rate(t + h) - tr.excitation_rate(t - h)) / (2 * h),
                               tr.excitation_acceleration(t), atol=1e-6)
    assert tr.excitation(0.0) == 0.0
