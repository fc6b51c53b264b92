"""Trip freezing: the hoist at one instant of its trip as a scenario without travel.

What is frozen (MODEL.md s.1-5): the hoisting ropes at their current lengths
l_left(t) = l_left_0 - s(t), l_right(t) = l_right_0 + s(t) (fixed-length rods: v = a = 0, so the
transport-velocity terms of s.3 vanish), the conveyances as end masses of the ropes, and the
balance rope in its static U-loop between attachments whose height difference is
H(t) = H0 - 2 s(t) (the attachments' offsets by the conveyances' static stretch changes are
neglected: < 1 m against hundreds of metres of branch). The sheave is fixed (w_0 = 0: the
paper's "fixed boundary without any excitation").
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ScenarioError

__all__ = ["TripState", "trip_state", "frozen_scenario"]


@dataclass(frozen=True)
class TripState:
    """Where the trip is: time t [s] (nan if H lies outside the trip), travel s [m], attachment
    height difference H = H0 - 2 s [m], rope lengths [m], travel speed v(t) [m/s]."""
    t: float
    s: float
    H: float
    l_left: float
    l_right: float
    v: float

    def excitation(self, scenario):
        """(omega, 2 omega) [rad/s] of the sheave excitation at this state, omega = k v / R."""
        w = scenario.sheave.k * self.v / scenario.sheave.R
        return w, 2.0 * w


def trip_state(scenario, t=None, H=None) -> TripState:
    """The frozen trip state at time t or at attachment height difference H (exactly one).

    H = H0 - 2 s(t) (MODEL.md s.5 with the conveyances' dynamic displacements neglected); an H
    is mapped to the travel s = (H0 - H)/2, which must lie on the trip (0 <= s <= travel), and t
    to the first time the trip reaches that travel.

    Parameters
    ----------
    scenario : Scenario
        The hoist and its trip.
    t : float, default None
        Trip time [s], 0 .. the trip's duration.
    H : float, default None
        Attachment height difference [m], between H0 - 2 travel and H0.

    Returns
    -------
    TripState
        t, s, H, the rope lengths and the speed v(t) of that instant.

    Raises
    ------
    ScenarioError
        When neither or both of t and H are given, or the one given lies outside the trip.
    """
    from ..model.trip import Trip
    if (t is None) == (H is None):
        raise ScenarioError("give exactly one of t (trip time) and H (attachment height "
                            "difference)")
    tr = Trip(scenario)
    spec, H0 = scenario.trip, scenario.geometry.H
    T = tr.duration
    if t is not None:
        t = float(t)
        if not (math.isfinite(t) and -1e-12 <= t <= T + 1e-9):
            raise ScenarioError(f"t = {t!r}: outside the trip (0 .. {T:g} s)")
        t = min(max(t, 0.0), T)
        s = float(tr.s(t))
    else:
        H = float(H)
        H_end = H0 - 2.0 * spec.travel
        if not (math.isfinite(H) and H_end - 1e-9 <= H <= H0 + 1e-9):
            raise ScenarioError(f"H = {H!r}: outside the trip's range of the attachment height "
                                f"difference ({H_end:g} .. {H0:g} m)")
        s = min(max(0.5 * (H0 - H), 0.0), spec.travel)
        t = _time_of_travel(tr, s)
    v = float(tr.v(t)) if math.isfinite(t) else 0.0
    return TripState(t=float(t), s=s, H=H0 - 2.0 * s, l_left=spec.l_left_0 - s,
                     l_right=spec.l_right_0 + s, v=v)


def _time_of_travel(tr, s):
    """First t with s(t) = s (s(t) is non-decreasing)."""
    T = tr.duration
    if T == 0.0 or s <= 0.0:
        return 0.0
    if s >= float(tr.s(T)) - 1e-12:
        return float(T) if s <= float(tr.s(T)) + 1e-9 else float("nan")
    lo, hi = 0.0, T
    for _ in range(200):           # bisection to round-off (s(t) is piecewise quadratic)
        mid = 0.5 * (lo + hi)
        if float(tr.s(mid)) < s:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12 * max(T, 1.0):
            break
    return 0.5 * (lo + hi)


def frozen_scenario(scenario, state: TripState):
    """The scenario frozen at ``state``: rope lengths and H of that instant, no trip (travel 0),
    and the Table 2 part pattern re-centred on the loop (mesh.mode = "auto") unless the state is
    the scenario's own t = 0 state.

    Parameters
    ----------
    scenario : Scenario
        The hoist and its trip.
    state : TripState
        The instant (trip_state).

    Returns
    -------
    Scenario
        The frozen scenario (module docstring).
    """
    if state.s == 0.0 and state.H == scenario.geometry.H:
        upd = {"trip.travel": 0.0}
    else:
        upd = {"trip.travel": 0.0, "geometry.H": float(state.H), "mesh.mode": "auto",
               "trip.l_left_0": float(state.l_left), "trip.l_right_0": float(state.l_right)}
    return scenario.with_updates(upd)

