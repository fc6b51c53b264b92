"""The declaration of the keys that feed the static state (model/static_inputs.py).

The truth: the static solve itself. For every key of DYNAMIC_ONLY a changed value must give
a bit-identical static state (np.array_equal on the rope's coordinates and section forces,
equal solve info but its wall time); a static input changed must change the key. The default
test changes every dynamic-only key at once (one solve more); the slow one each alone, on
both backends.
"""
from __future__ import annotations

import numpy as np
import pytest

from cases import short_shaft  # noqa: E402  (the 90 m shaft: its static solve costs about 2 s)
from exuhoist.model.static_inputs import DYNAMIC_ONLY, static_key

#: a valid other value of every dynamic-only key on the short shaft
CHANGED = {
    "name": "another name",
    "hoisting_ropes.Q_a_left": 1.2e8, "hoisting_ropes.Q_a_right": 1.0e8,
    "hoisting_ropes.rho_left": 7.0, "hoisting_ropes.rho_right": 6.0,
    "hoisting_ropes.zeta_v": 0.01, "hoisting_ropes.n_elements": 6,
    "hoisting_ropes.count": 2, "hoisting_ropes.tension_balancing": False,
    "conveyances.M_left": 12000.0, "conveyances.M_right": 9000.0,
    "sheave.R": 2.0, "sheave.A0": 0.03, "sheave.k": 3.0, "sheave.mu_lining": 0.2,
    "sheave.wrap_angle": 3.0,
    "trip.l_left_0": 118.0, "trip.l_right_0": 12.0, "trip.travel": 3.0, "trip.v_max": 4.0,
    "trip.a_max": 0.5, "trip.l_min": 2.0, "trip.profile": "s_curve", "trip.jerk": 0.3,
    "trip.creep_speed": 0.5, "trip.creep_distance": 0.2,
    "trip.emergency_stop": {"time": 1.0, "deceleration": 2.0},
    "contact.enabled": False, "contact.diameter": 0.05, "contact.stiffness": 2e6,
    "contact.damping": 1e4, "contact.min_arc": 2.0, "contact.smoothing": 0.004,
    "solver.h": 0.005, "solver.rho_inf": 0.6, "solver.newton_rtol": 1e-7,
    "solver.newton_atol": 1e-7, "solver.newton_max_iterations": 30, "solver.t_end": 5.0,
    "output.interval": 0.1, "output.observation_depth": 8.0,
    "output.configuration_times": (1.0,),
}


#: keys valid only together (a creep phase has a speed and a distance)
TOGETHER = {"trip.creep_speed": "trip.creep_distance", "trip.creep_distance": "trip.creep_speed"}


def change(key):
    """The updates that change ``key`` alone (with its partner, when it has one)."""
    out = {key: CHANGED[key]}
    if key in TOGETHER:
        out[TOGETHER[key]] = CHANGED[TOGETHER[key]]
    return out


def base():
    return short_shaft()


def _same_static(a, b):
    ra, rb = a.balance_rope, b.balance_rope
    for name in ("s", "r", "phi", "q", "axial_force", "bending_moment", "twisting_moment",
                 "curvature"):
        x, y = getattr(ra, name, None), getattr(rb, name, None)
        if (x is None) != (y is None) or (x is not None and not np.array_equal(x, y)):
            return f"balance_rope.{name} differs"
    ia = {k: v for k, v in a.info.items() if k != "wall_time"}
    ib = {k: v for k, v in b.info.items() if k != "wall_time"}
    return "" if ia == ib else f"info differs: {set(ia.items()) ^ set(ib.items())}"


def test_every_dynamic_only_key_has_a_test_value():
    assert set(CHANGED) == set(DYNAMIC_ONLY)
    sc = base()
    for k, v in CHANGED.items():
        other = sc.with_updates(change(k))
        assert other != sc, k
        assert static_key(other, "exudyn") == static_key(sc, "exudyn"), k
    # a static input changes the key; so does the backend
    for k, v in (("rbrsd.mu", 0.05), ("balance_rope.zeta_B", 0.01), ("geometry.S_c", 2.0),
                 ("solver.static_load_steps", 10), ("balance_rope.EI", 60.0)):
        assert static_key(sc.with_updates({k: v}), "exudyn") != static_key(sc, "exudyn"), k
    assert static_key(sc, "numpy") != static_key(sc, "exudyn")


def test_dynamic_only_keys_leave_the_static_state_bit_identical():
    import exuhoist
    sc = base()
    other = sc.with_updates(CHANGED)
    why = _same_static(exuhoist.solve_static(sc), exuhoist.solve_static(other))
    assert not why, why
    # the check can fail: a static input changed (the end-torque limit) changes the state
    assert _same_static(exuhoist.solve_static(sc),
                        exuhoist.solve_static(sc.with_updates({"rbrsd.T_m": 30.0})))


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["exudyn", "numpy"])
@pytest.mark.parametrize("key", sorted(DYNAMIC_ONLY))
def test_each_dynamic_only_key_alone(key, backend):
    import exuhoist
    sc = base()
    why = _same_static(exuhoist.solve_static(sc, backend=backend),
                       exuhoist.solve_static(sc.with_updates(change(key)),
                                             backend=backend))
    assert not why, (key, why)
