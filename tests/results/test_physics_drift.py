"""benchmarks/physics_drift.py on synthetic runs whose swing and twist rates are known: a
run against itself is within every bound; a loop swinging 10 cm wider, a twist-rate peak 6 %
higher and a resonance 1 s later are each caught by their own bound and by no other."""
import numpy as np
import pytest

from cases import synthetic
from script_modules import benchmark_module  # noqa: E402

physics_drift = benchmark_module("physics_drift")
T_END = 60.0


@pytest.fixture(scope="module")
def base():
    return synthetic(t_end=T_END)[0]


def _failed(a, b):
    return {r[0] for r in physics_drift.compare(a, b, T_END - 1.0) if not r[5]}


def test_a_run_against_itself_is_within_every_bound(base):
    a = base
    rows = physics_drift.compare(a, a, T_END - 1.0)
    assert len(rows) == 10 and not _failed(a, a)
    assert np.isfinite(dict((r[0], r[1]) for r in rows)["resonance_time_left [s]"])


def test_a_wider_swing_is_caught_by_the_loop_extremes(base):
    a = base
    b, _ = synthetic(t_end=T_END, amp=(0.4, 0.2, 0.15))
    assert _failed(a, b) == {"loop_x_right [m]", "loop_x_left [m]"}


def test_a_higher_twist_rate_peak_is_caught(base):
    a = base
    b, _ = synthetic(t_end=T_END)
    b.end_twist_rate[:, 0] *= 1.06
    assert _failed(a, b) == {"peak_abs_twist_rate_left [rad/s]"}


def test_a_later_resonance_is_caught(base):
    a = base
    b, _ = synthetic(t_end=T_END)
    t = np.asarray(b.t)
    wave = np.exp(-0.5 * ((t - 0.6 * T_END - 1.0) / (0.1 * T_END)) ** 2)
    b.conveyance[:, 0] = 0.02 * wave * np.sin(2 * np.pi * 0.76 * t)
    assert "resonance_time_left [s]" in _failed(a, b)
