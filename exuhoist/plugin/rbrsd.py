"""Round-balance-rope suspension device (RBRSD): set-valued Coulomb torsion friction on ONE ODE2
coordinate (MODEL.md s.5, paper Eqs. 26-28), by an exact active set.

Law (phi = the coordinate, e.g. a balance-rope end twist; T_int = torque of everything except
the friction on that coordinate, the paper's internal twisting torque T_ITF; T_F = mu |T_m|):
  stick:  phi_dot = 0  while |T_int| <= T_F          (friction torque = -T_int)
  slip:   friction torque = -T_F sign(phi_dot)
Exudyn items: a CoordinateConstraint active while sticking -- default velocity level
phi_dot = 0 (exact zero rate from the re-stick step on; stick_level="position" holds
phi = phi_stick instead, but then generalized-alpha leaves a decaying velocity oscillation,
~1e-2 rad/s after a re-stick) -- its multiplier lambda = -(holding torque), which at the
re-stick step also carries the stopping impulse; and a LoadCoordinate -dir T_F (slip).
The hook also runs in SolveStatic (stick keeps phi; slip finds the equilibrium with T_F).
Switching in the PostNewton hook (discontinuous iteration) after each converged step:
  stick -> slip   if |T_int| > T_break (default T_F), dir = sign(T_int);
  slip  -> stick  if phi_dot dir < 0 (velocity reversed within the step) and |T_int| <= T_break,
                  stick at the current phi; if |T_int| > T_break against dir: reverse dir.
Pitfalls of a stick-slip connector handled here: the criterion is T_int, not the multiplier (which
carries the impulse that stops the coordinate within a step and would chatter); at most one
switch per device per step (no reverse/stick ping-pong); a switch returns an error of
SWITCH_ERROR (1e3) so the step is repeated even with Exudyn's default
discontinuous.iterationTolerance = 1 (`configure_settings` also sets 1e-6).
An optional breakaway torque T_break > T_F (static > kinetic friction) is supported; the
paper's model is T_break = T_F (default). One PostNewton hook per mbs serves all devices
(registry in mbs.variables). Exudyn has one PostNewton slot per mbs: the devices take it
through a chain (:func:`add_post_newton`) that keeps a function the user had set before and
takes more of them; a function set with ``mbs.SetPostNewtonUserFunction`` after the devices
replaces the chain and switches the friction off, which :func:`check_post_newton` reports at
every solver start (the devices' loads check it at the start time, also under Exudyn's own
mbs.SolveDynamic).
Switch instants are resolved to O(h) (no event location).
With Exudyn's modified Newton, a switch to stick requests a new Jacobian for the repeated step,
without which the newly active stick constraint is not enforced in that step. The request goes
to the solver registered with `attach_solver(mbs, solver)` (plugin/run.py and
plugin.solve_dynamic do it), or else to the one ``mbs.SolveDynamic`` keeps in
``mbs.sys["dynamicSolver"]`` (its default ``storeSolver=True``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
import exudyn as exu
import exudyn.itemInterface as eii

from .lu_pattern import note_switches

__all__ = ["RBRSDItems", "add_rbrsd", "add_rbrsd_sensor", "rbrsd_post_newton", "attach_solver",
           "add_post_newton", "check_post_newton",
           "configure_settings", "SWITCH_ERROR"]

SWITCH_ERROR = 1.0e3
_REGISTRY = "_exuhoist_rbrsd"
_SOLVER = "_exuhoist_rbrsd_solver"


@dataclass
class RBRSDItems:
    node: int
    coordinate: int
    marker: int                     # MarkerNodeCoordinate on phi
    ground_marker: int
    constraint: int                 # CoordinateConstraint (stick)
    load: int                       # LoadCoordinate (slip friction torque)
    torque_limit: float             # T_F = mu |T_m| (kinetic)
    breakaway_torque: float         # T_break >= T_F (= T_F in the paper's model)
    internal_torque: Callable       # (mbs, t) -> T_int
    stick: bool = True
    velocity_level: bool = True     # stick constraint phi_dot = 0 (else phi = phi_stick)
    direction: float = 1.0          # slip direction (sign of phi_dot while slipping)
    switches: list = field(default_factory=list)     # (t, "slip" | "stick" | "reverse")
    _t_switch: Optional[float] = None
    _cache: dict = field(default_factory=dict)       # last (t, T_int)

    # ---- state query (usable from sensors / user functions) ------------------------------
    def coordinate_value(self, mbs, velocity=False):
        ov = exu.OutputVariableType.Coordinates_t if velocity else exu.OutputVariableType.Coordinates
        return float(np.atleast_1d(mbs.GetNodeOutput(self.node, ov))[self.coordinate])

    def invalidate(self):
        """Forget the cached internal torque T_int (call after the state was set from outside,
        e.g. a restored snapshot or a repeated step: the next ``internal`` re-evaluates it)."""
        self._cache.clear()

    def internal(self, mbs, t):
        """T_int at time t (cached per t: the PostNewton hook and sensors share one call)."""
        if self._cache.get("t") != t:
            self._cache.update(t=t, T=float(self.internal_torque(mbs, t)))
        return self._cache["T"]

    def friction_torque(self, mbs, t):
        """Friction torque acting ON the coordinate: slip -dir T_F; stick -T_int (the holding
        torque of the set-valued law, |.| <= T_break by the switching rule)."""
        if not self.stick:
            return -self.direction * self.torque_limit
        return -self.internal(mbs, t)

    def state(self, mbs, t):
        """(slipping 0/1, friction torque, internal torque)."""
        return (0.0 if self.stick else 1.0), self.friction_torque(mbs, t), self.internal(mbs, t)

    def set_stick(self, mbs, stick, direction=None):
        """Set the state by hand (e.g. after a static solve); sticks at the current phi."""
        if direction is not None:
            self.direction = float(np.sign(direction) or 1.0)
        self.stick = bool(stick)
        if self.stick and not self.velocity_level:
            mbs.SetObjectParameter(self.constraint, "offset", self.coordinate_value(mbs))
        mbs.SetObjectParameter(self.constraint, "activeConnector", self.stick)

    # ---- switching ---------------------------------------------------------------------------
    def _update(self, mbs, t):
        """One active-set update after a converged step; returns True on a switch."""
        if self._t_switch == t:
            return False                     # at most one switch per step
        T = self.internal(mbs, t)
        if self.stick:
            if abs(T) > self.breakaway_torque:
                self.stick, self.direction = False, float(np.sign(T))
                mbs.SetObjectParameter(self.constraint, "activeConnector", False)
                self.switches.append((t, "slip"))
                self._t_switch = t
                self.invalidate()
                return True
            return False
        v = self.coordinate_value(mbs, velocity=True)
        if v * self.direction >= 0.0:
            return False
        if abs(T) > self.breakaway_torque:
            if np.sign(T) == self.direction:
                return False                 # numerical overshoot; keeps slipping the same way
            self.direction = float(np.sign(T))
            self.switches.append((t, "reverse"))
        else:
            self.stick = True
            if not self.velocity_level:
                mbs.SetObjectParameter(self.constraint, "offset", self.coordinate_value(mbs))
            mbs.SetObjectParameter(self.constraint, "activeConnector", True)
            self.switches.append((t, "stick"))
        self._t_switch = t
        self.invalidate()                    # the step is repeated: T_int will change
        return True


def rbrsd_post_newton(mbs, t):
    """PostNewton hook for all RBRSDs of mbs: [discontinuous error, recommended step (-1)].

    With the solver attached (:func:`attach_solver`, else the one mbs.SolveDynamic stored in
    mbs.sys["dynamicSolver"]), a switch also requests a new Jacobian for
    the repeated step: with the modified Newton, Exudyn would repeat the step with the Jacobian
    of the old active set, in which the newly active stick constraint is not enforced
    (on the paper hoist phi_dot stayed -2.44 rad/s at the re-stick step instead of 0, stuck
    only from the next step on; full Newton gives 0). Only a switch TO stick asks for it: a
    reversal leaves the Jacobian as it is (the slip torque is a constant load), and after
    stick -> slip the old Jacobian (with the constraint row) still converges on the new
    residual (the end twist rates stay within the Newton tolerance's share on J_m). Each
    switch is also told to plugin/lu_pattern.py (its markers keep a kept LU analysis valid)."""
    err, stuck, switched = 0.0, False, 0
    for dev in mbs.variables.get(_REGISTRY, []):
        if dev._update(mbs, t):
            err = SWITCH_ERROR
            stuck = stuck or dev.stick
            switched += 1
    note_switches(mbs, switched)
    if stuck:
        solver = mbs.variables.get(_SOLVER)
        if solver is None:
            solver = mbs.sys.get("dynamicSolver")
        if solver is not None:
            solver.conv.jacobianUpdateRequested = True
    return [err, -1.0]


_CHAIN = "exuhoist.post_newton_chain"


def _post_newton_chain(mbs, t):
    """Exudyn's PostNewton function of an mbs with a chain: every function of the chain, the
    largest discontinuous error and the smallest positive recommended step (-1: none)."""
    err, step = 0.0, -1.0
    for fn in mbs.variables.get(_CHAIN, ()):
        e, h = fn(mbs, t)
        err = max(err, float(e))
        if h > 0:
            step = float(h) if step <= 0 else min(step, float(h))
    return [err, step]


def _current_post_newton(mbs):
    f = mbs.GetPostNewtonUserFunction()
    return f.get("function") if isinstance(f, dict) else None


def add_post_newton(mbs, function):
    """Add a function to the chain that fills the mbs's single PostNewton slot.

    Exudyn's discontinuous iteration: an error above ``discontinuous.iterationTolerance``
    repeats the step; a positive step is a request to the step-size control. A function the
    mbs had before the first call stays first in the chain.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system whose PostNewton slot the chain fills.
    function : callable
        ``function(mbs, t) -> [error, recommended step]``; added once.

    Returns
    -------
    list
        The chain (a list in mbs.variables).
    """
    chain = mbs.variables.setdefault(_CHAIN, [])
    if not chain:
        prev = _current_post_newton(mbs)
        if callable(prev) and prev is not _post_newton_chain:
            chain.append(prev)
    if function not in chain:
        chain.append(function)
    mbs.SetPostNewtonUserFunction(_post_newton_chain)
    return chain


def check_post_newton(mbs):
    """Raise RuntimeError when an mbs with RBRSDs lost their PostNewton chain (a function set
    with mbs.SetPostNewtonUserFunction after add_rbrsd replaced it: no stick-slip switching)."""
    if not mbs.variables.get(_CHAIN):
        return
    if _current_post_newton(mbs) is not _post_newton_chain:
        raise RuntimeError("the RBRSD friction is switched off: mbs.SetPostNewtonUserFunction "
                           "replaced the PostNewton chain after the RBRSDs were added; register "
                           "your function with exuhoist.plugin.add_post_newton(mbs, function) "
                           "instead")


def attach_solver(mbs, solver):
    """Register the Exudyn solver object that integrates mbs, so that an RBRSD switch can
    request a Jacobian update for the repeated step (rbrsd_post_newton); call it again for a
    new solver object (e.g. after a restart); None detaches."""
    if solver is None:
        mbs.variables.pop(_SOLVER, None)
    else:
        mbs.variables[_SOLVER] = solver


def add_rbrsd(mbs, coordinate, torque_limit, internal_torque, breakaway_torque=None,
              stick=True, direction=1.0, install_hook=True, stick_level="velocity", name=""):
    """Add a stick-slip Coulomb friction connector (RBRSD) on one ODE2 coordinate.

    Use configure_settings(ss) before solving.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system holding the coordinate.
    coordinate : (int, int)
        (node, index) of the coordinate phi.
    torque_limit : float
        T_F = mu |T_m| [N m] (its magnitude is used).
    internal_torque : callable
        (mbs, t) -> T_int [N m], the generalized force of everything but the friction on that
        coordinate (for the balance rope: minus the elastic/damping/inertia-coupling row of
        the end twist phi, supplied by the balance-rope object).
    breakaway_torque : float, default None
        The stick -> slip threshold T_break [N m] (None: T_F).
    stick : bool, default True
        Initial state: sticking (at the node's initial coordinate) or slipping.
    direction : float, default 1.0
        Initial slip direction (its sign: the sign of phi_dot while slipping; 0 counts as +1).
    install_hook : bool, default True
        Put rbrsd_post_newton (one for all devices) in the mbs's PostNewton chain
        (:func:`add_post_newton`; a PostNewton function the user set before stays in it).
    stick_level : {'velocity', 'position'}, default 'velocity'
        The stick constraint: phi_dot = 0, or phi = phi_stick (module docstring).
    name : str, default ''
        Name of the stick CoordinateConstraint.

    Returns
    -------
    RBRSDItems
        The device: its markers, stick constraint, slip load and state.

    Raises
    ------
    ValueError
        When breakaway_torque < torque_limit or stick_level is unknown.
    """
    node, idx = int(coordinate[0]), int(coordinate[1])
    T_F = abs(float(torque_limit))
    T_b = T_F if breakaway_torque is None else abs(float(breakaway_torque))
    if T_b < T_F:
        raise ValueError("breakaway_torque must be >= torque_limit")
    if stick_level not in ("velocity", "position"):       # checked before any item is added
        raise ValueError("stick_level must be 'velocity' or 'position'")
    vel = stick_level == "velocity"
    q0 = float(np.atleast_1d(mbs.GetNodeParameter(node, "initialCoordinates"))[idx])
    m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=idx))
    gn = mbs.AddNode(eii.NodePointGround(visualization=eii.VNodePointGround(show=False)))
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    c = mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, m], offset=0.0 if vel else q0,
                                               velocityLevel=vel,
                                               activeConnector=bool(stick), name=name,
                                               visualization=eii.VCoordinateConstraint(show=False)))
    dev = RBRSDItems(node, idx, int(m), int(gm), int(c), -1, T_F, T_b, internal_torque,
                     stick=bool(stick), velocity_level=vel,
                     direction=float(np.sign(direction) or 1.0))

    def load_uf(mbs, t, load):
        if t == mbs.systemData.GetTime(exu.ConfigurationType.Initial):
            check_post_newton(mbs)      # a solver starts (also Exudyn's own): the chain is in
        return 0.0 if dev.stick else -dev.direction * dev.torque_limit

    dev.load = int(mbs.AddLoad(eii.LoadCoordinate(markerNumber=m, load=0.0,
                                                  loadUserFunction=load_uf)))
    mbs.variables.setdefault(_REGISTRY, []).append(dev)
    if install_hook:
        add_post_newton(mbs, rbrsd_post_newton)
    return dev


def add_rbrsd_sensor(mbs, items):
    """Add a SensorUserFunction recording an RBRSD's state per step.

    The sensor stores [slipping (0/1), friction torque, internal torque] (storeInternal; read
    with mbs.GetSensorStoredData); the torques [N m] act on the coordinate (RBRSDItems.state).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system holding the RBRSD.
    items : RBRSDItems
        What add_rbrsd returned.

    Returns
    -------
    int
        The sensor number.
    """
    def uf(mbs, t, sensorNumbers, factors, configuration):
        return list(items.state(mbs, t))

    return int(mbs.AddSensor(eii.SensorUserFunction(sensorNumbers=[], factors=[],
                                                    sensorUserFunction=uf, storeInternal=True)))


def configure_settings(ss, iteration_tolerance=1e-6, max_iterations=5):
    """Discontinuous-iteration settings for the active set (Exudyn's default tolerance is 1)."""
    d = ss.timeIntegration.discontinuous
    d.iterationTolerance = iteration_tolerance
    d.maxIterations = max_iterations
    return ss
