"""Hoisting kinematics of a trip (MODEL.md s.1-3).

The trip is a trapezoidal velocity profile (triangular when the travel is too short to reach
v_max). ``s(t)`` is the rope travel, >= 0: the left conveyance rises by s, the right descends by
s, so l_left = l_left_0 - s and l_right = l_right_0 + s. The sheave excitation is locked to the
sheave angle s/R: e(t) = A0 sin(k s(t) / R), which is the paper's A0 sin(k v t / R) at constant
speed. Everything is vectorised over t.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Trip", "TripPhases", "trip_phases", "trip_duration"]


@dataclass(frozen=True)
class TripPhases:
    """Durations of acceleration, cruise and deceleration, the peak speed and the total."""
    t_acc: float
    t_cruise: float
    t_dec: float
    v_peak: float

    @property
    def duration(self) -> float:
        return self.t_acc + self.t_cruise + self.t_dec


def trip_phases(spec) -> TripPhases:
    """Phases of the trapezoidal profile of a :class:`~exuhoist.scenario.TripSpec`."""
    D, v, a = spec.travel, spec.v_max, spec.a_max
    if D <= 0:
        return TripPhases(0.0, 0.0, 0.0, 0.0)
    if D >= v * v / a:
        t_acc = v / a
        return TripPhases(t_acc, (D - v * v / a) / v, t_acc, v)
    v_peak = float(np.sqrt(D * a))  # triangular: never reaches v_max
    return TripPhases(v_peak / a, 0.0, v_peak / a, v_peak)


def trip_duration(spec) -> float:
    return trip_phases(spec).duration


class Trip:
    """Kinematics of the scenario's trip: ``s, v, a`` of the travel, rope lengths, attachments
    and the sheave excitation, all as functions of time (scalars or arrays)."""

    def __init__(self, scenario):
        self.scenario = scenario
        self.spec = scenario.trip
        self.phases = trip_phases(self.spec)

    @property
    def duration(self) -> float:
        return self.phases.duration

    # travel ---------------------------------------------------------------------------------
    def _split(self, t):
        t = np.asarray(t, dtype=float)
        p = self.phases
        t1, t2 = p.t_acc, p.t_acc + p.t_cruise
        return t, p, t1, t2, p.duration

    def s(self, t):
        """Rope travel s(t) [m]."""
        t, p, t1, t2, T = self._split(t)
        if T == 0:
            return np.zeros_like(t)
        a1 = p.v_peak / p.t_acc
        tc = np.clip(t, 0.0, T)
        s_acc = 0.5 * a1 * np.minimum(tc, t1) ** 2
        s_cru = p.v_peak * np.clip(tc - t1, 0.0, p.t_cruise)
        td = np.clip(tc - t2, 0.0, p.t_dec)
        s_dec = p.v_peak * td - 0.5 * a1 * td ** 2
        return s_acc + s_cru + s_dec

    def v(self, t):
        """Travel speed ds/dt [m/s]."""
        t, p, t1, t2, T = self._split(t)
        if T == 0:
            return np.zeros_like(t)
        a1 = p.v_peak / p.t_acc
        return np.where(t < 0, 0.0, np.where(t < t1, a1 * t, np.where(
            t < t2, p.v_peak, np.where(t < T, p.v_peak - a1 * (t - t2), 0.0))))

    def a(self, t):
        """Travel acceleration d2s/dt2 [m/s^2] (piecewise constant)."""
        t, p, t1, t2, T = self._split(t)
        if T == 0:
            return np.zeros_like(t)
        a1 = p.v_peak / p.t_acc
        return np.where(t < 0, 0.0, np.where(t < t1, a1, np.where(
            t < t2, 0.0, np.where(t < T, -a1, 0.0))))

    # ropes and attachments ------------------------------------------------------------------
    def l_left(self, t):
        """Left hoisting-rope length l2(t) = l_left_0 - s(t) (the left conveyance rises)."""
        return self.spec.l_left_0 - self.s(t)

    def l_right(self, t):
        """Right hoisting-rope length l3(t) = l_right_0 + s(t)."""
        return self.spec.l_right_0 + self.s(t)

    def attachments(self, t, q_left=0.0, q_right=0.0):
        """Balance-rope attachment positions (MODEL.md s.5), shape (..., 2, 3).

        Left (0, s - q_CL, 0), right (S_c, H - s - q_CR, 0); q_C are the conveyances' dynamic
        displacements, positive downward.
        """
        s = self.s(t)
        g = self.scenario.geometry
        out = np.zeros(np.shape(s) + (2, 3))
        out[..., 0, 1] = s - q_left
        out[..., 1, 0] = g.S_c
        out[..., 1, 1] = g.H - s - q_right
        return out

    # sheave excitation ----------------------------------------------------------------------
    def excitation(self, t):
        """e(t) = A0 sin(k s(t) / R) [m], positive downward along both ropes (Eq. 17)."""
        sh = self.scenario.sheave
        return sh.A0 * np.sin(sh.k * self.s(t) / sh.R)

    def excitation_rate(self, t):
        """de/dt = A0 (k v / R) cos(k s / R)."""
        sh = self.scenario.sheave
        w = sh.k / sh.R
        return sh.A0 * w * self.v(t) * np.cos(w * self.s(t))

    def excitation_acceleration(self, t):
        """d2e/dt2 = A0 [(k a / R) cos(k s / R) - (k v / R)^2 sin(k s / R)]."""
        sh = self.scenario.sheave
        w = sh.k / sh.R
        phase = w * self.s(t)
        return sh.A0 * (w * self.a(t) * np.cos(phase) - (w * self.v(t)) ** 2 * np.sin(phase))

    def excitation_frequency(self, t):
        """Instantaneous excitation circular frequency omega = k v / R [rad/s]."""
        sh = self.scenario.sheave
        return sh.k * self.v(t) / sh.R
