"""The whole Koepe hoist in one Exudyn system (MODEL.md s.1-6; mirrors reference/system.py).

Components (items in ``HoistItems``):
  * left rope, length l_L(t) = l_L0 - s(t) (pays IN: l_dot = -v, l_ddot = -a), right rope
    l_R(t) = l_R0 + s(t) (pays OUT) -- plugin/hoisting_rope.py, w positive DOWN, relative to
    the rigid hoisting motion; top node w_0 = e(t) = A0 sin(k s / R) on BOTH ropes (Eq. 17,
    same sign); the last rope dof is the conveyance coordinate q_C (plugin/conveyance.py,
    load M_C (g - l_ddot));
  * the balance rope (plugin/balance_rope.py, ANCF16LC on Exudyn cables + one torsion object),
    started in its static t = 0 equilibrium (plugin/static.py; the caller solves it and hands
    it to ``add_hoist``);
  * attachments (g5-g10, MODEL.md s.5, CoordinateConstraints of cable.attach_cable_end):
        r_B(left end)  = (0,   s(t) - (q_CL - q_CL0), 0),
        r_B(right end) = (S_c, H - s(t) - (q_CR - q_CR0), 0),
    q_C0 the conveyances' static displacements at t = 0 (with the balance-rope branch load P);
    the Y constraint couples q_C, so the balance rope's end force acts on the conveyance
    (the rope below pulls it down) through the common multiplier;
  * RBRSD (plugin/rbrsd.py) on phi at both ends: Coulomb limit mu |T_m|, internal torque
    T_int = minus the end-phi row of the torsion object's internal force at the current state
    (the cable has no phi, so that row is the rope's whole twisting torque on the end);
  * rope-rope contact of the balance rope with itself (plugin/contact.py, exuhoist/model/contact.py)
    when scenario.contact.enabled;
  * several balance ropes (balance_rope.count = N, exuhoist/model/rope_set.py): N such ropes, each
    with its own attachments and RBRSDs, at the Z offsets z_k of their attachment points (the
    attachment displacements above are the same for all: each end is held at its own static
    position plus the conveyance's motion); the conveyances carry the sum of the ropes' loads
    (P = sum of each rope's P_k); one contact object over all ropes (each with itself and with
    the others); HoistItems.rope_views holds one HoistItems per rope;
  * several hoisting ropes per side without tension balancing (hoisting_ropes.count = N,
    tension_balancing = false, exuhoist/model/hoisting_rope_set.py): N rods per side, each with
    Q_a/N and rho/N, its own length l(t) + d_k(t) and its last node at q_C - d_k(t) on the
    one conveyance; rope_left / rope_right are rope 0 of each side, HoistItems.hoisting_rope_set
    holds all of them (with tension balancing: the one equivalent rope per side, as the paper);
  * gravity -g e_Y everywhere.
Initial state = static equilibrium at t = 0: balance rope from the static solution, RBRSD in the
static state (slip at the limit torque -> slipping in the direction of T_int), hoisting ropes
statically stretched under M_C g + P (P = the static balance-rope support force, Y, evaluated
by Exudyn's own ODE2 residual of the balance rope in that state: P_L + P_R = rho_B g l_B).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import exudyn as exu

from ..model.contact import ContactParameters
from ..model.mesh import balance_rope_mesh
from ..model.section import RopeSection
from ..model.trip import Trip
from ..results.solution import StaticSolution
from .balance_rope import BalanceRopeItems, add_balance_rope, rebase_rotary_mass
from .cable import attach_cable_end, ode2_rhs
from .contact import add_rope_contact
from .conveyance import ConveyanceItems, add_conveyance
from .hoisting_rope import (HoistingRopeItems, VariableLengthRod, add_hoisting_rope,
                            rebase_rope_mass)
from .rbrsd import RBRSDItems, add_rbrsd
from ..model.rope_set import rope_scenario, rope_set_states, rope_static_info, static_overlap_message

__all__ = ["HoistItems", "add_hoist", "balance_rope_support", "static_rope_displacement",
           "static_rope_set_displacement"]


class TripClock:
    """The trip's kinematics (s, v, a, e, e_dot, e_ddot) at t, as every user function of the
    hoist reads them, cached for the last t (they all ask for the same t many times per
    Newton iteration). ``side = -1`` reads the accelerations a(t) and e_ddot(t) as their left
    limits (t - 1e-9 max(1, |t|)): the step that ends on a jump of the trip's acceleration
    (Trip.acceleration_jumps) sees the forcing of the interval it integrates; 0 (default): the
    right-continuous values."""

    def __init__(self, trip):
        self.trip, self.side = trip, 0
        self._key, self._k = None, None

    def __call__(self, t):
        key = (t, self.side)
        if self._key != key:
            tr = self.trip
            ta = t - 1e-9 * max(1.0, abs(t)) if self.side < 0 else t
            self._k = (float(tr.s(t)), float(tr.v(t)), float(tr.a(ta)), float(tr.excitation(t)),
                       float(tr.excitation_rate(t)), float(tr.excitation_acceleration(ta)))
            self._key = key
        return self._k


@dataclass
class HoistItems:
    """Item numbers / helper objects of the hoist built by ``add_hoist``."""
    scenario: object
    trip: Trip
    rope_left: HoistingRopeItems
    rope_right: HoistingRopeItems
    conveyance_left: ConveyanceItems
    conveyance_right: ConveyanceItems
    balance_rope: BalanceRopeItems
    rbrsd_left: RBRSDItems | None          # None when mu |T_m| = 0 (ends free in twist)
    rbrsd_right: RBRSDItems | None
    attachment_left: list                  # 3 CoordinateConstraints (X, Y coupled to q_CL, Z)
    attachment_right: list
    static: object                         # StaticSolution the state started from
    q_C0: np.ndarray                       # (2,) static conveyance displacements [m]
    P: np.ndarray                          # (2,) static balance-rope load on each conveyance [N]
    end_torques: np.ndarray                # (2,) static support torque on the rope ends [N m]
    mesh: object = None
    contact: object = None                 # RopeContactItems (scenario.contact.enabled)
    sensors: dict = field(default_factory=dict)
    cache: dict = field(default_factory=dict)     # index maps (valid after Assemble)
    #: balance_rope.count > 1: one HoistItems per rope of the set (rope_views[0] is this one),
    #: each with its rope, RBRSDs, attachments, static state and own P; they share the
    #: hoisting ropes and conveyances (exuhoist/model/rope_set.py)
    rope_views: list = field(default_factory=list)
    #: the single-rope scenario of this view's balance rope (rope_set.rope_scenario: its
    #: coefficients, length and RBRSD friction); None: ``scenario``
    rope_scenario: object = None
    #: the HoistItems of the whole set a rope view belongs to (None: this one)
    owner: object = None
    #: the TripClock every user function of the hoist reads the trip from (its ``side``
    #: selects the left limits of the accelerations at a jump)
    clock: object = None
    #: hoisting_ropes.tension_balancing = false: [left ropes, right ropes], each a list of
    #: the HoistingRopeItems of ropes 0..N-1 (exuhoist/model/hoisting_rope_set.py); None: one
    #: equivalent rope per side (rope_left, rope_right)
    hoisting_rope_set: list | None = None
    #: (2,) the static conveyance loads [N] of the user's items the start is stretched under
    conveyance_loads: np.ndarray = None
    #: add_hoist(conveyance_loads=...) as given (None: collected at the start, user_loads.py)
    declared_loads: np.ndarray | None = None
    #: ((loads, nodes, objects) before add_hoist, the same after): the hoist's own items
    own_items: tuple = ((0, 0, 0), (0, 0, 0))
    #: per side: end load [N] -> (the static w of each of its hoisting ropes, q_C)
    stretch: list = field(default_factory=list)
    #: (2,) the end loads [N] of the start without the user's: M_C g + P
    base_end_loads: np.ndarray = None

    def set_conveyance_loads(self, mbs, loads):
        """Re-stretch the start for the user's static conveyance loads (2,) [N] (positive
        down): the hoisting ropes' and conveyances' static w under M_C g + P + loads, written
        to the nodes' initial coordinates and to the Initial configuration of an assembled
        mbs; q_C0 (which the attachments read) follows. For a start at t = 0."""
        loads = np.asarray(loads, float).reshape(2)
        sd = mbs.systemData
        ini = exu.ConfigurationType.Initial
        q = np.array(sd.GetODE2Coordinates(configuration=ini), float) \
            if mbs.systemIsConsistent else None
        convs = (self.conveyance_left, self.conveyance_right)
        for k, ropes in enumerate(self.hoisting_ropes):
            ws, qC = self.stretch[k](self.base_end_loads[k] + loads[k])
            for rope, w in zip(ropes, ws):
                mbs.SetNodeParameter(rope.node, "initialCoordinates", list(w[:-1]))
                if q is not None:
                    i = mbs.GetNodeODE2Index(rope.node)
                    q[i:i + len(w) - 1] = w[:-1]
            mbs.SetNodeParameter(convs[k].node, "initialCoordinates", [float(qC)])
            if q is not None:
                q[mbs.GetNodeODE2Index(convs[k].node)] = qC
            self.q_C0[k] = qC
        if q is not None:
            sd.SetODE2Coordinates(q, configuration=ini)
        self.conveyance_loads = loads.copy()
        self.cache.pop("loads_checked", None)

    @property
    def hoisting_ropes(self) -> list:
        """[left ropes, right ropes]: the HoistingRopeItems of every hoisting rope per side."""
        return self.hoisting_rope_set or [[self.rope_left], [self.rope_right]]

    def rope_tensions(self, mbs, t):
        """(T at the sheave (2, N), T at the conveyance (2, N)) [N] of every hoisting rope at
        time t (exuhoist/model/tension.py on each rope's own nodal w, HoistingRopeItems.nodal_w);
        rows left, right."""
        from ..model.tension import rope_end_tensions
        zeta = self.scenario.hoisting_ropes.zeta_v
        sets = self.hoisting_ropes
        Ts, Tc = np.zeros((2, len(sets[0]))), np.zeros((2, len(sets[0])))
        for j, ropes in enumerate(sets):
            for k, rope in enumerate(ropes):
                l, l_dot, _ = rope.length_function(t)
                Ts[j, k], Tc[j, k] = rope_end_tensions(
                    rope.nodal_w(mbs, t), rope.nodal_w(mbs, t, velocities=True), l, l_dot,
                    rope.rod.Q_a, zeta)
        return Ts, Tc

    @property
    def balance_ropes(self) -> list:
        """BalanceRopeItems of every balance rope (scenario balance_rope.count); [0] is
        balance_rope."""
        return [v.balance_rope for v in self.rope_views] or [self.balance_rope]

    @property
    def views(self) -> list:
        """One HoistItems per balance rope ([self] for a single rope)."""
        return self.rope_views or [self]

    def item_numbers(self):
        """{name: (kind, number)} of the main Exudyn items (for checks / the renderer)."""
        out = {"rope_left_node": ("node", self.rope_left.node),
               "rope_left_object": ("object", self.rope_left.object),
               "rope_right_node": ("node", self.rope_right.node),
               "rope_right_object": ("object", self.rope_right.object),
               "conveyance_left_node": ("node", self.conveyance_left.node),
               "conveyance_left_object": ("object", self.conveyance_left.object),
               "conveyance_right_node": ("node", self.conveyance_right.node),
               "conveyance_right_object": ("object", self.conveyance_right.object),
               "torsion_node": ("node", self.balance_rope.torsion_node),
               "torsion_object": ("object", self.balance_rope.torsion_object),
               "top_left": ("object", self.rope_left.top_constraint),
               "top_right": ("object", self.rope_right.top_constraint)}
        for k, c in enumerate(self.attachment_left + self.attachment_right):
            out[f"attachment_{k}"] = ("object", c)
        for side, dev in (("left", self.rbrsd_left), ("right", self.rbrsd_right)):
            if dev is not None:
                out[f"rbrsd_{side}_constraint"] = ("object", dev.constraint)
                out[f"rbrsd_{side}_load"] = ("load", dev.load)
        for k, s in self.sensors.items():
            out[f"sensor_{k}"] = ("sensor", s)
        for k, v in enumerate(self.rope_views[1:], start=1):
            out[f"torsion_node_{k}"] = ("node", v.balance_rope.torsion_node)
            out[f"torsion_object_{k}"] = ("object", v.balance_rope.torsion_object)
        return out

    def rebase_mass(self, mbs, t):
        """Re-base the split masses (plugin/split_mass.py: hoisting ropes M(l(t)), balance rope
        M_rot(q)) to the current configuration at time t; call before (re)initialising a
        solver there (start, resume, remesh, chart switch)."""
        for ropes in self.hoisting_ropes:
            for rope in ropes:
                rebase_rope_mass(mbs, rope, t)
        for bro in self.balance_ropes:
            rebase_rotary_mass(mbs, bro, t)

    def mark_mass_start(self, t):
        """Record that the split masses' M0 in place are the bases for a solver start at t
        (split_mass.check_solver_start): after ``rebase_mass`` there, or after restoring the
        bases an interrupted solver had (a resumed run)."""
        for ropes in self.hoisting_ropes:
            for rope in ropes:
                if rope.mass_split:
                    rope.cache["M0_t"] = float(t)
        for bro in self.balance_ropes:
            bro.coupling.mass_base_time = float(t)

    def internal_end_torques(self, mbs, t=None):
        """(T_int left, T_int right) [N m]: twisting torque of the rope on its end phi
        coordinates = minus the torsion object's LHS rows (elastic + damping + quadratic-
        velocity) at the current state; kept for the next call while the state (q, q_t) and
        the chart are the same (the two RBRSDs ask for it one after the other)."""
        br = self.balance_rope
        ltg = self.cache.get("ltg")
        if ltg is None:
            ltg = self.cache["ltg"] = br.ltg(mbs)
        sd = mbs.systemData
        cur = exu.ConfigurationType.Current
        q = np.asarray(sd.GetODE2Coordinates(configuration=cur), float)[ltg]
        qt = np.asarray(sd.GetODE2Coordinates_t(configuration=cur), float)[ltg]
        last = self.cache.get("end_torques")
        psi = br.coupling.psi
        if (last is not None and last[0] == psi and np.array_equal(last[1], q)
                and np.array_equal(last[2], qt)):
            return last[3].copy()
        T = -br.coupling.end_phi_lhs(q, qt)
        self.cache["end_torques"] = (psi, q, qt, T)
        return T.copy()


def balance_rope_support(scenario, X, mesh=None):
    """Static support forces of the balance rope in state X ((n, 8) exuhoist coordinates):
    (P (2,) downward load on the left/right conveyance [N], T (2,) support torque on the end
    phi [N m]) = minus Exudyn's ODE2 right-hand side (applied - internal forces) of the rope
    alone at the end Y / phi coordinates (a throw-away system; no solve)."""
    mesh = balance_rope_mesh(scenario) if mesh is None else mesh
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    it = add_balance_rope(mbs, mesh.element_lengths, RopeSection.from_scenario(scenario),
                          np.asarray(X, float), g=scenario.g, show=False)
    mbs.Assemble()
    r = ode2_rhs(mbs)
    iL = mbs.GetNodeODE2Index(it.cable.nodes[0]) + 1
    iR = mbs.GetNodeODE2Index(it.cable.nodes[-1]) + 1
    P = np.array([-r[iL], -r[iR]])
    T = np.array([-r[it.phi_index(mbs, 0)], -r[it.phi_index(mbs, -1)]])
    return P, T


def static_rope_displacement(rod: VariableLengthRod, l, e0, end_load):
    """Static nodal w (v = a = 0) of a hoisting rope with w_0 = e0 and a downward end load
    [N] on the last dof (conveyance weight + balance-rope branch): K_ff w_f = F_f - K_f0 e0."""
    _, _, K, F = rod.matrices(l, 0.0, 0.0)
    F = F.copy()
    F[-1] += end_load
    wf = np.linalg.solve(K[1:, 1:], F[1:] - K[1:, 0] * e0)
    return np.concatenate([[e0], wf])


def static_rope_set_displacement(rods, lengths, e0, offsets, end_load):
    """Static object coordinates of hoisting ropes (VariableLengthRod) hanging side by side on
    one conveyance, v = a = 0 (hoisting_rope_set.static_set_displacement on each rod's static
    K, F); returns (list of (2n+1,) object coordinates [.., last = q_C], q_C)."""
    from ..model.hoisting_rope_set import static_set_displacement
    KF = [rod.matrices(l, 0.0, 0.0)[2:] for rod, l in zip(rods, lengths)]
    return static_set_displacement(KF, e0, offsets, end_load)


def _add_rope_set(mbs, sc, side, Qa, rho, M, lf, kin, exc, e0, end_load, mass):
    """Conveyance and N separate hoisting ropes of one side (exuhoist/model/hoisting_rope_set.py);
    returns (ropes, conveyance, static q_C, end load [N] -> (each rope's static w, q_C))."""
    from ..model.hoisting_rope_set import length_offset_function, rope_count
    hr = sc.hoisting_ropes
    N = rope_count(sc)
    offs = [length_offset_function(sc, side, k, kin) for k in range(N)]
    lfs = [(lambda t, d=d: tuple(x + y for x, y in zip(lf(t), d(t)))) for d in offs]
    rods = [VariableLengthRod(Qa / N, rho / N, hr.zeta_v, hr.n_elements, sc.g)
            for _ in range(N)]
    lengths0, offsets0 = [f(0.0)[0] for f in lfs], [d(0.0)[0] for d in offs]
    stretch = lambda load: static_rope_set_displacement(rods, lengths0, e0, offsets0, load)
    w0s, qC = stretch(end_load)
    nm = "L" if side == "left" else "R"
    conv = add_conveyance(mbs, M, sc.g, transport_acceleration=lambda t: lf(t)[2],
                          name=f"conveyance{nm}")
    ropes = [add_hoisting_rope(mbs, Qa / N, rho / N, hr.zeta_v, hr.n_elements, lfs[k], sc.g,
                               top_excitation=exc, conveyance=conv, initial_w=w0s[k],
                               mass=mass, name=f"hoistingRope{nm}{k if k else ''}",
                               end_offset=offs[k])
             for k in range(N)]
    return ropes, conv, qC, stretch


#: the backends whose StaticSolution add_hoist starts from: its own, and the NumPy
#: reference's (the same 8 coordinates per node in the exuhoist order; its Green strain makes
#: it an equilibrium of this model up to the strain measures' O(eps^2) difference)
STATIC_BACKENDS = ("exudyn", "numpy")


def add_hoist(mbs, scenario, static, trip=None, balance_rope_options=None, show=True,
              rbrsd_stick_level="velocity", mass="split", moving_mesh=False,
              conveyance_loads=None):
    """Add the coupled hoist of ``scenario`` to ``mbs``, started in the static state
    ``static`` (module docstring).

    Solve the static state first (``st = exuhoist.plugin.solve_static(sc)``), then
    ``add_hoist(mbs, sc, st)``; call mbs.Assemble() afterwards and
    rbrsd.configure_settings(ss) before solving (run.hoist_settings does).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system the hoist's items are added to.
    scenario : Scenario
        The hoist (geometry, ropes, conveyances, trip, RBRSD, contact).
    static : StaticSolution
        The balance rope's static state at t = 0 of this hoist (plugin.solve_static(scenario),
        or the NumPy reference's: STATIC_BACKENDS); its rope must hang between this
        scenario's attachments on this scenario's mesh, under the same gravity.
    trip : object, default None
        The trip: an object with s, v, a, excitation(_rate/_acceleration) (None:
        exuhoist.model.trip.Trip of the scenario).
    balance_rope_options : dict, default None
        Extra keywords for add_balance_rope (e.g. mass_update).
    show : bool, default True
        add_balance_rope's ``show``: Exudyn's renderer draws the balance rope's cable elements.
    rbrsd_stick_level : {'velocity', 'position'}, default 'velocity'
        The RBRSD stick constraint (rbrsd.add_rbrsd): 'velocity' holds phi_dot = 0 while
        sticking, 'position' holds phi at its value when it stuck.
    mass : {'split', 'callback'}, default 'split'
        The mass of the hoisting ropes and of the balance rope's rotary inertia
        (plugin/split_mass.py). 'split': a constant system mass matrix, the same residual; a
        solver start at t != 0 needs ``items.rebase_mass(mbs, t)`` first (plugin.run and
        plugin.solve_dynamic do it), and a start without it raises split_mass.MassBaseError.
    moving_mesh : bool, default False
        True: the balance rope on the axially moving mesh of exuhoist/model/moving_mesh.py (the
        pattern's nodes move with the travel s(t) of ``trip``; the whole rope in one object,
        add_balance_rope(element="kernel")); items.balance_rope.coupling.motion is the
        MeshMotion.
    conveyance_loads : (float, float), default None
        (left, right) total static downward loads [N] that the user's own items put on the
        conveyances (e.g. the weight of a mass hung from one on a spring, and any LoadCoordinate
        on a conveyance): the hoisting ropes start stretched under M_C g + P + these, so that
        the start is the static equilibrium of the composed system (the user's items start in
        their own static state). None: the LoadCoordinates the user adds on the conveyance
        coordinates (``items.conveyance_left.marker``, ``.conveyance_right.marker``; positive
        down), collected at the solver start by ``plugin.solve_dynamic``. A conveyance is a
        1-D node: a force on it is a LoadCoordinate (LoadForceVector cannot act on it); a load
        on another item of the hoist is refused at the start (plugin/user_loads.py).

    Returns
    -------
    HoistItems
        The item numbers and helper objects (``items.item_numbers()`` lists the Exudyn items).

    Raises
    ------
    TypeError
        When static is not a StaticSolution (None included: solve it first).
    ValueError
        When conveyance_loads is not two finite loads (or None), or the static state is of another
        backend (not in STATIC_BACKENDS) or of another hoist: other attachments (geometry),
        gravity, or balance-rope nodes (count or arc lengths) than the scenario's mesh.

    Warns
    -----
    UserWarning
        With scenario.contact enabled, when the static states of several balance ropes
        overlap (centrelines closer than contact.diameter; rope_set.static_overlap_message).
    """
    sc = scenario
    extra = _conveyance_loads(conveyance_loads)
    before = _item_counts(mbs)
    states = _static_states(static, sc)
    # all ropes hang on both conveyances
    P = np.sum([st.support[0] for st in states], axis=0)
    tr = Trip(sc) if trip is None else trip
    kin = TripClock(tr)
    ropes, convs, q_C0, rope_set, stretch = _add_hoisting_ropes(mbs, sc, kin, P, extra, mass)
    views = []
    for j, st in enumerate(states):
        view = HoistItems(
            scenario=sc, trip=tr, rope_left=ropes[0], rope_right=ropes[1],
            conveyance_left=convs[0], conveyance_right=convs[1], balance_rope=None,
            rbrsd_left=None, rbrsd_right=None, attachment_left=[], attachment_right=[],
            static=static, q_C0=q_C0, P=P if j == 0 else st.support[0], end_torques=None,
            mesh=st.mesh, rope_scenario=st.scenario, clock=kin, hoisting_rope_set=rope_set)
        _add_balance_rope_view(mbs, view, st, j, len(states), balance_rope_options, show,
                               rbrsd_stick_level, mass, moving_mesh)
        views.append(view)
    items = views[0]
    if len(views) > 1:
        items.rope_views = views
        for v in views[1:]:
            v.owner = items
    ct = sc.contact
    if ct.enabled:
        params = ContactParameters.of_scenario(ct)
        # one contact over all ropes: each with itself and with the others (contact.py)
        items.contact = add_rope_contact(
            mbs, items.balance_ropes if len(views) > 1 else items.balance_rope, params)
    _record_start(mbs, items, conveyance_loads, extra, stretch, before)
    return items


def _conveyance_loads(conveyance_loads):
    """add_hoist's conveyance_loads as (2,) [N] (zeros for None); ValueError unless two finite
    loads."""
    if conveyance_loads is None:
        return np.zeros(2)
    extra = np.asarray(conveyance_loads, float).reshape(-1)
    if extra.shape != (2,) or not np.all(np.isfinite(extra)):
        raise ValueError(f"conveyance_loads = {conveyance_loads!r}: two finite loads [N] "
                         "(left, right), positive down, or None")
    return extra


def _item_counts(mbs):
    """(loads, nodes, objects) in mbs."""
    sd = mbs.systemData
    return int(sd.NumberOfLoads()), int(sd.NumberOfNodes()), int(sd.NumberOfObjects())


def _record_start(mbs, items, conveyance_loads, extra, stretch, before):
    """What the start check needs (user_loads.py): the loads the start includes, the declared
    ones, the hoist's own item ranges, each side's static stretch and its base end load; the
    conveyances check the user's loads at their first evaluation."""
    from .user_loads import check_start_loads
    sc = items.scenario
    items.conveyance_loads = extra.copy()
    items.declared_loads = None if conveyance_loads is None else extra.copy()
    items.own_items = (before, _item_counts(mbs))
    items.stretch = stretch
    items.base_end_loads = np.array([sc.conveyances.M_left * sc.g + items.P[0],
                                     sc.conveyances.M_right * sc.g + items.P[1]])
    for conv in (items.conveyance_left, items.conveyance_right):
        conv.start_check = lambda mbs_, t: check_start_loads(mbs_, items, t)


@dataclass
class _RopeStatic:
    """One balance rope of the hoist in its static state: its single-rope scenario
    (rope_set.rope_scenario), mesh, (n, 8) coordinates X and static support (P, T) of
    ``balance_rope_support``."""
    scenario: object
    mesh: object
    X: np.ndarray
    support: tuple


def _static_states(static, sc):
    """The static state of every balance rope of ``sc`` from ``static`` (each rope from its
    own, or the single rope's shifted to the rope's Z offset: rope_set.rope_set_states), with
    its scenario, mesh and support; TypeError / ValueError when ``static`` is not a static
    state of this hoist (add_hoist's Raises), a UserWarning when the ropes overlap."""
    _check_static(static, sc)
    states = rope_set_states(static, sc)
    out = []
    for j, st in enumerate(states):
        r_sc = rope_scenario(sc, j)
        mesh = balance_rope_mesh(r_sc)
        X = np.asarray(st.q, float).reshape(-1, 8)
        if X.shape[0] != mesh.n_nodes:
            raise ValueError(f"the static solution has {X.shape[0]} nodes, the scenario's mesh "
                             f"{mesh.n_nodes}: a static state of another mesh")
        s = np.asarray(st.s, float)
        if np.abs(s - mesh.node_s).max() > 1e-9 * mesh.length:
            raise ValueError("the static solution's balance-rope nodes are at other arc "
                             "lengths than the scenario's mesh: a static state of another "
                             "rope length or mesh")
        out.append(_RopeStatic(r_sc, mesh, X, None))
    if sc.contact.enabled:
        why = static_overlap_message(states, sc)
        if why:
            import warnings
            warnings.warn(why, stacklevel=3)
    for st in out:
        st.support = balance_rope_support(st.scenario, st.X, st.mesh)
    return out


def _check_static(static, sc):
    """TypeError unless ``static`` is a StaticSolution, ValueError unless it is of a backend
    of STATIC_BACKENDS and of a hoist with ``sc``'s attachments and gravity."""
    if not isinstance(static, StaticSolution):
        raise TypeError(f"add_hoist needs the static state of the hoist (a StaticSolution), got "
                        f"{type(static).__name__}: st = exuhoist.plugin.solve_static(scenario), "
                        f"then add_hoist(mbs, scenario, st)")
    if static.backend not in STATIC_BACKENDS:
        raise ValueError(f"add_hoist: the static state comes from the {static.backend!r} "
                         f"backend; it takes one of {', '.join(map(repr, STATIC_BACKENDS))} "
                         f"(exuhoist.plugin.solve_static(scenario))")
    other = static.scenario
    if other is None:
        return
    for name, mine, theirs in (("geometry", sc.geometry, other.geometry), ("g", sc.g, other.g)):
        if mine != theirs:
            raise ValueError(f"add_hoist: the static state is of another hoist ({name} "
                             f"{theirs!r}, the scenario's {mine!r}); solve the scenario's own "
                             f"(exuhoist.plugin.solve_static(scenario))")


def _add_hoisting_ropes(mbs, sc, kin, P, extra, mass):
    """Both sides' conveyance and hoisting rope(s), statically stretched under M_C g + P +
    extra, the downward loads (2,) [N] of the balance ropes and of the user's items: returns
    ([left rope, right rope] (rope 0 of each side), [left, right conveyance], q_C0 (2,) static
    conveyance displacements, the per-side rope lists of a set without tension balancing or
    None, per side the static stretch: end load [N] -> (each rope's w, q_C))."""
    hr, cv, sp = sc.hoisting_ropes, sc.conveyances, sc.trip
    s_ = lambda t: kin(t)[0]
    v_ = lambda t: kin(t)[1]
    a_ = lambda t: kin(t)[2]
    exc = lambda t: kin(t)[3:6]
    len_L = lambda t: (sp.l_left_0 - s_(t), -v_(t), -a_(t))
    len_R = lambda t: (sp.l_right_0 + s_(t), v_(t), a_(t))
    sides = (("left", hr.Q_a_left, hr.rho_left, cv.M_left, len_L),
             ("right", hr.Q_a_right, hr.rho_right, cv.M_right, len_R))
    e0 = exc(0.0)[0]
    ropes, convs, q_C0, stretch = [], [], np.zeros(2), []
    if not hr.tension_balancing:           # each rope its own rod (hoisting_rope_set.py)
        rope_set = []
        kin3 = lambda t: kin(t)[:3]
        for k, (side, Qa, rho, M, lf) in enumerate(sides):
            rs, conv, q_C0[k], st = _add_rope_set(mbs, sc, side, Qa, rho, M, lf, kin3, exc,
                                                  e0, M * sc.g + P[k] + extra[k], mass)
            rope_set.append(rs)
            ropes.append(rs[0])
            convs.append(conv)
            stretch.append(st)
        return ropes, convs, q_C0, rope_set, stretch
    for k, (side, Qa, rho, M, lf) in enumerate(sides):
        nm = "L" if side == "left" else "R"
        rod = VariableLengthRod(Qa, rho, hr.zeta_v, hr.n_elements, sc.g)
        st = (lambda load, rod=rod, l0=lf(0.0)[0]:
              (lambda w: ([w], w[-1]))(static_rope_displacement(rod, l0, e0, load)))
        stretch.append(st)
        (w0,), q_C0[k] = st(M * sc.g + P[k] + extra[k])
        conv = add_conveyance(mbs, M, sc.g, name=f"conveyance{nm}")
        ropes.append(add_hoisting_rope(mbs, Qa, rho, hr.zeta_v, hr.n_elements, lf, sc.g,
                                       top_excitation=exc, conveyance=conv, initial_w=w0,
                                       mass=mass, name=f"hoistingRope{nm}"))
        convs.append(conv)
    return ropes, convs, q_C0, None, stretch


def _add_balance_rope_view(mbs, view, st, j, n_ropes, balance_rope_options, show,
                           rbrsd_stick_level, mass, moving_mesh):
    """Balance rope j of n_ropes (static state ``st``, _RopeStatic) into ``view`` (its
    HoistItems): the rope, its attachments to the conveyances and its two RBRSDs."""
    kin, sc_j, mesh_j = view.clock, st.scenario, st.mesh
    s_ = lambda t: kin(t)[0]
    v_ = lambda t: kin(t)[1]
    q0 = view.q_C0      # read at call time: set_conveyance_loads may re-stretch the start
    T_end, modes = rope_static_info(view.static, j, n_ropes)
    view.end_torques = np.where(np.isfinite(T_end), T_end, st.support[1])
    opts = dict(dict(mass=mass), **(balance_rope_options or {}))
    if moving_mesh:
        from ..model.moving_mesh import MeshMotion, pattern_weights
        opts.update(element="kernel", motion=MeshMotion(
            mesh_j, pattern_weights(mesh_j), lambda t: (s_(t), v_(t), kin(t)[2]), 0.0))
    bro = add_balance_rope(mbs, mesh_j.element_lengths, RopeSection.from_scenario(sc_j), st.X,
                           g=view.scenario.g, show=show, **opts)
    view.balance_rope = bro
    # attachments: displacement of the end node from its (static) reference position
    view.attachment_left = attach_cable_end(
        mbs, bro.cable, 0, lambda t: (0.0, s_(t) + float(q0[0]), 0.0), lambda t: (0.0, v_(t), 0.0),
        coupling_marker=view.conveyance_left.marker)
    view.attachment_right = attach_cable_end(
        mbs, bro.cable, -1, lambda t: (0.0, -s_(t) + float(q0[1]), 0.0), lambda t: (0.0, -v_(t), 0.0),
        coupling_marker=view.conveyance_right.marker)
    limit = sc_j.rbrsd.mu * abs(sc_j.rbrsd.T_m)
    if limit > 0:
        tag = "" if j == 0 else str(j)
        devs = []
        for k, (coord, mode) in enumerate(((0, modes[0]), (2 * (bro.n_nodes - 1), modes[1]))):
            # static support torque on the rope end = friction torque = -dir T_F in slip
            direction = -np.sign(view.end_torques[k]) or 1.0
            devs.append(add_rbrsd(mbs, (bro.torsion_node, coord), limit,
                                  lambda mbs, t, k=k, v=view: v.internal_end_torques(mbs, t)[k],
                                  stick=(mode != "slip"), direction=direction,
                                  stick_level=rbrsd_stick_level, name=f"RBRSD{'LR'[k]}{tag}"))
        view.rbrsd_left, view.rbrsd_right = devs
