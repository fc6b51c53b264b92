"""Hoisting rope: variable-length 3-node rod (MODEL.md s.3, paper Eqs. 1-6) as ONE
ObjectGenericODE2 in Exudyn.

Signs (docs/CONVENTIONS.md): x from the sheave contact downward, 0 <= x <= l(t); w positive
DOWNWARD, measured from the rigid hoisting motion; v = l_dot (> 0: rope pays out), a = l_ddot.
n equal elements l_e = l/n, 2n+1 nodes at the FIXED fractions s_j = j/(2n) of l(t); node 0 at
the sheave (w_0 = e(t), Eq. 17), node 2n = the conveyance coordinate q_C.

Own implementation (independent of exuhoist.reference, which uses the Galerkin closed form):
Lagrange's equations of the discretised energies, every integral by 3-point Gauss-Legendre
quadrature on global "operator" matrices P0 = N(s_g), P1 = dN/ds, P2 = d2N/ds2 (s = x/l,
d/dx = (1/l) d/ds, beta = 1 - s):
  u = Dw/Dt + v = P0 q_dot + v beta P1 q + v                      (transport velocity, MODEL s.3)
  T = 1/2 rho int u^2 dx = 1/2 qd^T Mm qd + qd^T B q + 1/2 q^T A q + v qd^T m1 + v q^T b1 + ..
      Mm = rho l P0'WP0, B = rho v P0'W beta P1, A = rho v^2/l P1'W beta^2 P1,
      m1 = rho l P0'w, b1 = rho v P1'W beta
  d/dt dT/dqd - dT/dq = Mm q'' + (Mm_dot + B - B^T) q' + (B_dot - A) q + a m1 + v m1_dot - v b1
  U = 1/2 Q_a int w_x^2 dx  -> Q_a/l P1'WP1 q;   gravity rho g int w dx -> rho g l P0'w
  Kelvin-Voigt stress zeta_v Q_a De/Dt, MATERIAL rate De/Dt = w_xt + v w_xx
      = P1 qd / l + v (gamma P2 / l^2 - P1 / l^2) q, gamma = beta ("material", default) or
      beta - 1 ("spatial", the paper's Eq. 5); virtual work -int zeta_v Q_a De/Dt dw_x dx
  open system at the sheave (extended Hamilton): row 0 gets - rho v u(0).
Result M q'' + C q' + K q = F (rows 1..2n identical to the weak form of
rho (D2w/Dt2 + a) = (Q_a (w_x + zeta_v De/Dt))_x + rho g). The conveyance's own M_C and
M_C (g - a) belong to plugin/conveyance.py (same coordinate, MODEL.md s.3 end-mass convention).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import exudyn.itemInterface as eii

from .split_mass import (check_solver_start, current_accelerations, mass_container,
                         newton_mass_factor)

__all__ = ["VariableLengthRod", "HoistingRopeItems", "add_hoisting_rope", "rebase_rope_mass",
           "prescribe_coordinate", "static_stretch", "rope_coordinates", "top_tension"]

_XG3, _WG3 = np.polynomial.legendre.leggauss(3)      # 3 points: all integrands have degree <= 4


class VariableLengthRod:
    """Global matrices (M, C, K, F) over w_0..w_2n of the variable-length rod (module docstring).

    end_mass: optional M_C lumped on the last dof (only for comparisons; in the Exudyn model the
    conveyance Mass1D carries it)."""

    def __init__(self, Q_a, rho, zeta_v=0.0, n_elements=10, g=9.81, end_mass=0.0,
                 damping_rate="material"):
        if damping_rate not in ("material", "spatial"):
            raise ValueError("damping_rate must be 'material' or 'spatial'")
        self.Q_a, self.rho, self.zeta_v, self.g = float(Q_a), float(rho), float(zeta_v), float(g)
        self.n, self.end_mass = int(n_elements), float(end_mass)
        n, nd = self.n, 2 * self.n + 1
        self.ndof = nd
        xi = 0.5 * (_XG3 + 1.0)                          # element-local Gauss points in [0,1]
        e = np.repeat(np.arange(n), xi.size)             # element of each global Gauss point
        xg = np.tile(xi, n)
        s = (e + xg) / n                                 # s = x / l at the Gauss points
        w = np.tile(0.5 * _WG3, n) / n                   # weights in s (sum = 1)
        N = np.column_stack([1 - 3 * xg + 2 * xg**2, 4 * (xg - xg**2), 2 * xg**2 - xg])
        dN = np.column_stack([-3 + 4 * xg, 4 - 8 * xg, 4 * xg - 1]) * n            # d/ds
        ddN = np.tile(np.array([4.0, -8.0, 4.0]) * n**2, (xg.size, 1))             # d2/ds2
        cols = 2 * e[:, None] + np.arange(3)[None, :]
        rows = np.repeat(np.arange(xg.size), 3).reshape(-1, 3)
        P0, P1, P2 = (np.zeros((xg.size, nd)) for _ in range(3))
        for P, V in ((P0, N), (P1, dN), (P2, ddN)):
            P[rows, cols] = V
        beta = 1.0 - s
        gamma = beta if damping_rate == "material" else beta - 1.0

        def form(A, weight, B):                          # int A^T diag(weight) B ds
            return A.T @ ((w * weight)[:, None] * B)

        one = np.ones_like(s)
        self._S00 = form(P0, one, P0)                    # int N N^T ds
        self._S01b = form(P0, beta, P1)                  # int beta N N_s^T ds
        self._S11b2 = form(P1, beta**2, P1)              # int beta^2 N_s N_s^T ds
        self._S11 = form(P1, one, P1)                    # int N_s N_s^T ds
        self._S12g = form(P1, gamma, P2)                 # int gamma N_s N_ss^T ds
        self._f0 = P0.T @ w                              # int N ds
        self._b1 = P1.T @ (w * beta)                     # int beta N_s ds
        self._dN0 = np.zeros(nd)                         # N_s at s = 0 (top element)
        self._dN0[:3] = np.array([-3.0, 4.0, -1.0]) * n

    def matrices(self, l, l_dot=0.0, l_ddot=0.0):
        """(M, C, K, F), dense (2n+1)^2, of M q'' + C q' + K q = F [+ sheave reaction on row 0]."""
        rho, Qa, z, g = self.rho, self.Q_a, self.zeta_v, self.g
        v, a = float(l_dot), float(l_ddot)
        M = rho * l * self._S00
        Mdot = rho * v * self._S00
        B = rho * v * self._S01b
        Bdot = rho * a * self._S01b
        A = rho * v * v / l * self._S11b2
        Ks = Qa / l * self._S11
        C = Mdot + B - B.T + z * Ks
        K = Bdot - A + Ks + z * Qa * v / l**2 * (self._S12g - self._S11)
        F = rho * l * (g - a) * self._f0 - rho * v * v * self._f0 + rho * v * v * self._b1
        # momentum flux over the sheave: - rho v u(0) e_0, u(0) = q0_dot + v w_x(0) + v
        C[0, 0] -= rho * v
        K[0, :] -= rho * v * v / l * self._dN0
        F[0] += rho * v * v
        if self.end_mass:
            M[-1, -1] += self.end_mass
            F[-1] += self.end_mass * (g - a)
        return M, C, K, F

    def static_displacement(self, l, e=0.0):
        """Static nodal w (v = a = 0) with w_0 = e: K_ff w_f = F_f - K_f0 e."""
        _, _, K, F = self.matrices(l, 0.0, 0.0)
        wf = np.linalg.solve(K[1:, 1:], F[1:] - K[1:, 0] * e)
        return np.concatenate([[e], wf])


@dataclass
class HoistingRopeItems:
    node: int                  # NodeGenericODE2: w_0..w_{2n-1} (w_0..w_2n without conveyance)
    object: int                # ObjectGenericODE2 (mass/force/jacobian user functions)
    markers: list              # MarkerNodeCoordinate of every nodal dof w_0..w_2n
    top_marker: int            # = markers[0]
    bottom_marker: int         # = markers[-1] (the conveyance coordinate if coupled)
    top_constraint: int        # CoordinateConstraint w_0 = e(t) (or 0)
    ground_node: int
    ground_marker: int
    rod: VariableLengthRod
    length_function: Callable
    n_dof: int
    conveyance_node: int = -1
    cache: dict = field(default_factory=dict)
    mass_split: bool = False   # mass="split" (plugin/split_mass.py); see rebase_rope_mass
    end_offset: Callable | None = None   # t -> (d, d_dot, d_ddot): w_2n = q_C - d(t)

    def nodal_w(self, mbs, t, velocities=False):
        """The rope's own nodal w_0..w_2n (or their rates) at time t: the object coordinates
        with the last one q_C - d(t) (end_offset; q_C itself without one)."""
        w = np.array(rope_coordinates(mbs, self, velocities=velocities), float)
        if self.end_offset is not None:
            w[-1] -= self.end_offset(t)[1 if velocities else 0]
        return w


def add_hoisting_rope(mbs, Q_a, rho, zeta_v, n_elements, length_function, g=9.81,
                      top_excitation=None, conveyance=None, initial_w="static",
                      initial_w_t=None, damping_rate="material", mass="split", name="",
                      end_offset=None):
    """Add one hoisting rope (MODEL.md s.3) to mbs.

    Object-local coordinates = [w_0..w_{2n-1} | q_C] (or w_0..w_2n without a conveyance).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system the rope's items are added to.
    Q_a : float
        Axial stiffness [N].
    rho : float
        Mass per length [kg/m].
    zeta_v : float
        Kelvin-Voigt damping [s]: the stress zeta_v Q_a De/Dt (module docstring).
    n_elements : int
        Number n of equal elements (2n+1 nodes at fixed fractions of l(t)).
    length_function : callable
        t -> (l, l_dot, l_ddot), the rope length sheave -> conveyance [m, m/s, m/s^2].
    g : float, default 9.81
        Gravity [m/s^2].
    top_excitation : callable, default None
        t -> (e, e_dot, e_ddot) (Eq. 17, w_0 = e(t), positive down); None: w_0 = 0. Exudyn
        uses e (index-3 offset) and e_dot (offsetUserFunction_t); e_ddot is not needed.
        Start e with e_ddot(0) = 0 if possible: the offset's time dependence is not in
        Exudyn's initial accelerations.
    conveyance : ConveyanceItems, default None
        The conveyance at the lower end (plugin/conveyance.py); None: a free lower end. Its
        coordinate becomes w_2n (no constraint); if its transport_acceleration is unset it is
        set to l_ddot(t) of this rope (load M_C (g - a)).
    initial_w : "static", None or array_like (2n+1,), default "static"
        "static": the static w of l(0), e(0) under the rope and conveyance weight only (written
        to the conveyance node too; SolveStatic for anything else hanging on q_C); None: zeros;
        an array: these. With end_offset it holds the object coordinates (last = q_C).
    initial_w_t : array_like (2n+1,), default None
        Initial rates; None: zeros (the rope at rest).
    damping_rate : {'material', 'spatial'}, default 'material'
        The strain rate of the damping: 'material' De/Dt (gamma = beta) or 'spatial'
        (gamma = beta - 1, the paper's Eq. 5); module docstring.
    mass : {'split', 'callback'}, default 'split'
        'split': constant massMatrix M(l(0)) and the remainder (M(l(t)) - M0) w_tt in the force
        user function (plugin/split_mass.py); keeps the system mass matrix constant; call
        `rebase_rope_mass` at a solver restart at t != 0. 'callback': massMatrixUserFunction
        M(l(t)); Exudyn then re-assembles the system mass matrix at every residual evaluation.
    name : str, default ''
        Name of the Exudyn object (and ``name + "node"`` of its node).
    end_offset : callable, default None
        None, or t -> (d, d_dot, d_ddot) [m, m/s, m/s^2]: the rope's last node is held at
        w_2n = q_C - d(t) (a rope of a set whose unstretched length differs by d from the
        length the conveyance coordinate is measured from, exuhoist/model/hoisting_rope_set.py);
        the rod's force gains K[:, 2n] d + C[:, 2n] d_dot + M[:, 2n] d_ddot (its equation
        M w'' + C w' + K w = F with w = q - d e_2n, q the object coordinates).

    Returns
    -------
    HoistingRopeItems
        The rope's node, object, nodal markers, top constraint w_0 = e(t) and its rod.

    Raises
    ------
    ValueError
        For an unknown mass, damping_rate or initial_w string.
    """
    if mass not in ("split", "callback"):
        raise ValueError("mass must be 'split' or 'callback'")
    rod = VariableLengthRod(Q_a, rho, zeta_v, n_elements, g, 0.0, damping_rate)
    exc = top_excitation if top_excitation is not None else (lambda t: (0.0, 0.0, 0.0))
    if isinstance(initial_w, str):
        if initial_w != "static":
            raise ValueError("initial_w must be 'static', None or an array")
        m_end = conveyance.mass if conveyance is not None else 0.0   # conveyance weight too
        w0 = VariableLengthRod(Q_a, rho, zeta_v, n_elements, g, m_end).static_displacement(
            length_function(0.0)[0], exc(0.0)[0])
    else:
        w0 = np.zeros(rod.ndof) if initial_w is None else np.asarray(initial_w, float)
    v0 = np.zeros(rod.ndof) if initial_w_t is None else np.asarray(initial_w_t, float)
    node, nodes, n_own = _add_rope_node(mbs, w0, v0, conveyance, length_function, name)
    uf = _RodCallbacks(rod, length_function, end_offset, mass == "split", name)
    kw = dict(nodeNumbers=nodes, forceUserFunction=uf.force, jacobianUserFunction=uf.jacobian,
              visualization=eii.VObjectGenericODE2(show=False), name=name)
    if uf.split:
        uf.cache["M0"], uf.cache["M0_t"] = np.array(uf.matrices(0.0)["M"], float), 0.0
        kw["massMatrix"] = mass_container(uf.cache["M0"])
    else:
        kw["massMatrixUserFunction"] = uf.mass
    obj = mbs.AddObject(eii.ObjectGenericODE2(**kw))
    markers = [int(mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=k)))
               for k in range(n_own)]
    if conveyance is not None:
        markers.append(int(conveyance.marker))
    gn, gm, tc = prescribe_coordinate(mbs, markers[0], lambda t: exc(t)[0], lambda t: exc(t)[1])
    return HoistingRopeItems(int(node), int(obj), markers, markers[0], markers[-1], tc, gn, gm,
                             rod, length_function, rod.ndof,
                             int(conveyance.node) if conveyance is not None else -1, uf.cache,
                             uf.split, end_offset)


def _add_rope_node(mbs, w0, v0, conveyance, length_function, name):
    """The rope's NodeGenericODE2 with the initial w0, v0 (the last entry on the conveyance's
    node when there is one, whose transport acceleration defaults to l_ddot): (node, the
    object's node numbers, the rope node's coordinate count)."""
    n_own = w0.size - 1 if conveyance is not None else w0.size
    node = mbs.AddNode(eii.NodeGenericODE2(numberOfODE2Coordinates=n_own,
                                           referenceCoordinates=[0.0] * n_own,
                                           initialCoordinates=list(w0[:n_own]),
                                           initialCoordinates_t=list(v0[:n_own]),
                                           name=name + "node" if name else ""))
    nodes = [node]
    if conveyance is not None:
        nodes.append(conveyance.node)
        mbs.SetNodeParameter(conveyance.node, "initialCoordinates", [float(w0[-1])])
        mbs.SetNodeParameter(conveyance.node, "initialVelocities", [float(v0[-1])])
        if conveyance.transport_acceleration is None:
            conveyance.transport_acceleration = lambda t: length_function(t)[2]
    return node, nodes, n_own


class _RodCallbacks:
    """Exudyn's mass, force and Jacobian callbacks of one hoisting rope: the rod's matrices
    (M, C, K, F) at l(t) (MODEL.md s.3, the module docstring), cached per t in ``cache``,
    which HoistingRopeItems shares (the split mass's M0 and its time M0_t, rebase_rope_mass)."""

    def __init__(self, rod, length_function, end_offset, split, name):
        self.rod, self.length_function, self.end_offset = rod, length_function, end_offset
        self.split, self.name, self.cache = split, name, {}

    def matrices(self, t):
        # user functions are called several times per Newton iteration with the same t
        cache = self.cache
        if cache.get("t") != t:
            M, C, K, F = self.rod.matrices(*self.length_function(t))
            cache.update(t=t, M=M, C=C, K=K, F=F)
        return cache

    def mass(self, mbs, t, itemNumber, q, q_t):
        return self.matrices(t)["M"]

    def _remainder(self, mbs, itemNumber, t):
        # (M(l(t)) - M0) of the split mass, or None while it vanishes
        c, cache = self.matrices(t), self.cache
        if "ltg" not in cache:
            cache["ltg"] = np.asarray(mbs.systemData.GetObjectLTGODE2(itemNumber), int)
        if cache.get("dM_t") != t:
            dM = c["M"] - cache["M0"]
            cache.update(dM_t=t, dM=dM if np.any(dM) else None)
        return cache["dM"]

    def force(self, mbs, t, itemNumber, q, q_t):
        # MODEL.md s.3 (rod Eq. of motion, applied-force sign): F - C w_t - K w [- dM w_tt]
        c = self.matrices(t)
        f = c["F"] - c["C"] @ np.asarray(q_t) - c["K"] @ np.asarray(q)
        if self.end_offset is not None:
            d, d_t, d_tt = self.end_offset(t)
            f = f + c["K"][:, -1] * d + c["C"][:, -1] * d_t + c["M"][:, -1] * d_tt
        if self.split:
            name = self.name
            check_solver_start(mbs, t, self.cache["M0_t"], f"hoisting rope {name!r}" if name else
                               f"the hoisting rope (object {itemNumber})",
                               "rebase_rope_mass(mbs, rope_items, t)")
            dM = self._remainder(mbs, itemNumber, t)
            if dM is not None:
                f = f - dM @ current_accelerations(mbs, self.cache["ltg"])
        return f

    def jacobian(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        # exact: force is linear in q, q_t; Exudyn wants fODE2 dLHS/dq + fODE2_t dLHS/dq_t
        # (+ fM dM for the split mass's remainder, fM = split_mass.newton_mass_factor)
        c = self.matrices(t)
        J = fODE2 * c["K"] + fODE2_t * c["C"]
        if self.split:
            dM = self._remainder(mbs, itemNumber, t)
            if dM is not None:
                J = J + newton_mass_factor(fODE2, fODE2_t) * dM
        return J


def rebase_rope_mass(mbs, items, t):
    """Re-base the split mass of a hoisting rope (add_hoisting_rope(mass="split")).

    Makes M0 = M(l(t)), so that the remainder vanishes at t; call before (re)initialising a
    solver at time t (Exudyn's initial accelerations see M0 only). No-op for mass="callback".

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system holding the rope.
    items : HoistingRopeItems
        What add_hoisting_rope returned.
    t : float
        The time [s] of the solver start.

    Returns
    -------
    None
    """
    if not items.mass_split:
        return
    M = np.array(items.rod.matrices(*items.length_function(t))[0], float)
    items.cache["M0"], items.cache["M0_t"] = M, float(t)
    items.cache.pop("dM_t", None)
    items.cache.pop("ltg", None)
    mbs.SetObjectParameter(items.object, "massMatrix", mass_container(M))


def prescribe_coordinate(mbs, marker, value, value_t):
    """Prescribe one ODE2 coordinate q = value(t) by a CoordinateConstraint (index 3 via
    offsetUserFunction, value_t for velocity level / initial accelerations).
    Exudyn's equation: factor1 q_m1 - q_m0 - UF(t) = 0, m0 = a ground coordinate.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system holding the coordinate.
    marker : int
        A MarkerNodeCoordinate of the coordinate (e.g. a conveyance's ``marker``).
    value : callable
        t -> q(t) [m or rad], the prescribed value (Exudyn coordinates: the displacement from
        the node's reference).
    value_t : callable
        t -> its rate.

    Returns
    -------
    tuple of int
        (ground node, ground marker, constraint); the constraint's reaction is
        ``reaction_force(mbs, constraint, node, (k,))`` for coordinate k of the node.
    """
    gn = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0],
                                         visualization=eii.VNodePointGround(show=False)))
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    c = mbs.AddObject(eii.CoordinateConstraint(
        markerNumbers=[gm, marker],
        offsetUserFunction=lambda mbs, t, itemNumber, lOffset: value(t),
        offsetUserFunction_t=lambda mbs, t, itemNumber, lOffset: value_t(t),
        visualization=eii.VCoordinateConstraint(show=False)))
    return int(gn), int(gm), int(c)


def rope_coordinates(mbs, items, velocities=False, configuration=None):
    """Nodal w_0..w_2n (or their time derivatives) of the rope, current configuration."""
    import exudyn as exu
    cfg = exu.ConfigurationType.Current if configuration is None else configuration
    ltg = np.asarray(mbs.systemData.GetObjectLTGODE2(items.object))
    q = (mbs.systemData.GetODE2Coordinates_t(configuration=cfg) if velocities
         else mbs.systemData.GetODE2Coordinates(configuration=cfg))
    return np.asarray(q)[ltg]


def top_tension(mbs, items):
    """Rope force at the sheave [N] (tension > 0) = -lambda of the top CoordinateConstraint
    (its multiplier is the generalized force on w_0, positive down; includes the momentum flux
    of row 0). Static check: (M_C + rho l) g."""
    import exudyn as exu
    return -float(np.atleast_1d(mbs.GetObjectOutput(items.top_constraint,
                                                    exu.OutputVariableType.Force))[0])


def static_stretch(n_elements, l, rho, EA, M_end, g=9.81):
    """Closed-form static w(x) of a hanging rod clamped at the top (w positive down) with end
    mass: EA w'(x) = M g + rho g (l - x) -> nodal values at x_k = k l/(2n)."""
    x = np.linspace(0.0, l, 2 * n_elements + 1)
    return (M_end * g * x + rho * g * (l * x - 0.5 * x**2)) / EA
