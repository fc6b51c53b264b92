"""Hoisting rope: variable-length longitudinal rod (MODEL.md s.3) as ONE ObjectGenericODE2.

Design (Exudyn 1.13.6):
  * all nodal values w_0..w_{2n} (w positive downward, x from the sheave) live in one
    NodeGenericODE2 (2n+1 coordinates), or -- if `bottom_node` is given (a conveyance Node1D) --
    the rope node holds w_0..w_{2n-1} and the last rope dof IS the conveyance coordinate q_C, so
    the conveyance Mass1D and the rope share it without a constraint;
  * ObjectGenericODE2(nodeNumbers=[rope node, (bottom node)]) with
      massMatrixUserFunction(mbs, t, itemNumber, q, q_t) -> M(t)            (dense numpy)
      forceUserFunction(mbs, t, itemNumber, q, q_t)      -> F - C q_t - K q (right-hand side)
      jacobianUserFunction(mbs, t, itemNumber, q, q_t, fODE2, fODE2_t)
                                                        -> fODE2 K + fODE2_t C
    (the jacobian is that of the LEFT-hand side, i.e. of -force; Exudyn does not add the
    factors itself);
  * the top node follows the sheave excitation e(t): CoordinateConstraint between a ground
    coordinate marker and w_0 with offsetUserFunction (index 3) and offsetUserFunction_t.

The physics is supplied by `matrices(l, l_dot, l_ddot) -> (M, C, K, F)` (global, size 2n+1,
over w_0..w_{2n}, F including gravity and transport terms of the rope only; the conveyance's
own terms belong to the conveyance).  `fixed_mesh_rod_matrices` is a stand-in that ignores the
transport-velocity terms (exact for constant length); the exact variable-length matrices come
from the reference derivation (reference/rod3.py) re-implemented here later.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import exudyn.itemInterface as eii


@dataclass
class HoistingRopeItems:
    node: int                      # NodeGenericODE2 with the rope's own coordinates
    object: int                    # ObjectGenericODE2
    top_marker: int                # MarkerNodeCoordinate on w_0
    bottom_marker: int             # MarkerNodeCoordinate on w_2n (the rope node or bottom_node)
    top_constraint: int            # CoordinateConstraint w_0 = e(t) (-1 if none)
    ground_node: int = -1
    ground_marker: int = -1
    n_dof: int = 0
    cache: dict = field(default_factory=dict)


def quadratic_element_matrices():
    """Reference quadratic-Lagrange rod element integrals on xi in [0, 1]:
    Mn = int N^T N dxi, Kn = int N'^T N' dxi (d/dxi), fn = int N dxi."""
    Mn = np.array([[4.0, 2.0, -1.0], [2.0, 16.0, 2.0], [-1.0, 2.0, 4.0]]) / 30.0
    Kn = np.array([[7.0, -8.0, 1.0], [-8.0, 16.0, -8.0], [1.0, -8.0, 7.0]]) / 3.0
    fn = np.array([1.0, 4.0, 1.0]) / 6.0
    return Mn, Kn, fn


def fixed_mesh_rod_matrices(n_elements, rho, EA, zeta=0.0, g=9.81):
    """Stand-in matrix callback (l, l_dot, l_ddot) -> (M, C, K, F) for n quadratic elements of
    length l/n: M = rho l_e Mn, K = EA/l_e Kn, C = zeta K (stiffness-proportional), F = rho
    (g - l_ddot) l_e fn.  Transport-velocity (gyroscopic, v^2, dN/dt) terms are NOT included."""
    Mn, Kn, fn = quadratic_element_matrices()
    nd = 2 * n_elements + 1
    Mg = np.zeros((nd, nd))
    Kg = np.zeros((nd, nd))
    fg = np.zeros(nd)
    for e in range(n_elements):
        s = slice(2 * e, 2 * e + 3)
        Mg[s, s] += Mn
        Kg[s, s] += Kn
        fg[s] += fn

    def matrices(l, l_dot, l_ddot):
        le = l / n_elements
        K = (EA / le) * Kg
        return rho * le * Mg, zeta * K, K, rho * (g - l_ddot) * le * fg

    return matrices


def add_hoisting_rope(mbs, n_elements, length, matrices, excitation=None, bottom_node=None,
                      initial_w=None, initial_w_t=None, name=""):
    """Add one hoisting rope.

    length:     t -> (l, l_dot, l_ddot) (rope length from the sheave contact to the conveyance)
    matrices:   (l, l_dot, l_ddot) -> (M, C, K, F), global over w_0..w_{2n}
    excitation: None (top node free) or t -> (e, e_dot): w_0 = e(t) by a CoordinateConstraint;
                pass lambda t: (0.0, 0.0) to clamp the top
    bottom_node: optional ODE2 node with ONE coordinate (conveyance Node1D) that becomes w_{2n}
    initial_w, initial_w_t: initial nodal values (2n+1), e.g. the static stretch
    Returns HoistingRopeItems.
    """
    nd = 2 * n_elements + 1
    n_own = nd - 1 if bottom_node is not None else nd
    w0 = np.zeros(nd) if initial_w is None else np.asarray(initial_w, float)
    v0 = np.zeros(nd) if initial_w_t is None else np.asarray(initial_w_t, float)
    node = mbs.AddNode(eii.NodeGenericODE2(numberOfODE2Coordinates=n_own,
                                           referenceCoordinates=[0.0] * n_own,
                                           initialCoordinates=list(w0[:n_own]),
                                           initialCoordinates_t=list(v0[:n_own]),
                                           name=name + "node" if name else ""))
    nodes = [node] if bottom_node is None else [node, bottom_node]
    cache = {}

    def _mats(t):
        # the user functions are called several times per Newton iteration with the same t
        if cache.get("t") != t:
            l, ld, ldd = length(t)
            M, C, K, F = matrices(l, ld, ldd)
            cache.update(t=t, M=M, C=C, K=K, F=F)
        return cache

    def mass_uf(mbs, t, itemNumber, q, q_t):
        return _mats(t)["M"]

    def force_uf(mbs, t, itemNumber, q, q_t):
        c = _mats(t)
        return c["F"] - c["C"] @ np.asarray(q_t) - c["K"] @ np.asarray(q)

    def jac_uf(mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        c = _mats(t)
        return fODE2 * c["K"] + fODE2_t * c["C"]

    obj = mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=nodes, massMatrixUserFunction=mass_uf,
                                              forceUserFunction=force_uf,
                                              jacobianUserFunction=jac_uf,
                                              visualization=eii.VObjectGenericODE2(show=False),
                                              name=name))
    top_marker = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
    if bottom_node is None:
        bottom_marker = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=nd - 1))
    else:
        bottom_marker = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=bottom_node, coordinate=0))
    items = HoistingRopeItems(int(node), int(obj), int(top_marker), int(bottom_marker), -1,
                              n_dof=nd, cache=cache)
    if excitation is not None:
        items.ground_node, items.ground_marker, items.top_constraint = prescribe_coordinate(
            mbs, top_marker, lambda t: excitation(t)[0], lambda t: excitation(t)[1])
    return items


def prescribe_coordinate(mbs, marker, value, value_t):
    """Prescribe one ODE2 coordinate (displacement) q = value(t) by a CoordinateConstraint.

    Constraint equation (Exudyn): factor1 q_m1 - q_m0 - UF(t) = 0 with m0 = a ground
    coordinate (q_m0 = 0), m1 = marker.  value(0) must match the initial coordinate.
    Returns (ground node, ground marker, constraint)."""
    gn = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0],
                                         visualization=eii.VNodePointGround(show=False)))
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    c = mbs.AddObject(eii.CoordinateConstraint(
        markerNumbers=[gm, marker],
        offsetUserFunction=lambda mbs, t, itemNumber, lOffset: value(t),
        offsetUserFunction_t=lambda mbs, t, itemNumber, lOffset: value_t(t),
        visualization=eii.VCoordinateConstraint(show=False)))
    return int(gn), int(gm), int(c)


def static_stretch(n_elements, l, rho, EA, M_end, g=9.81):
    """Closed-form static w(x) of a hanging rod clamped at the top (w positive down) with end
    mass: EA w'(x) = M g + rho g (l - x) -> nodal values at x_k = k l/(2n)."""
    x = np.linspace(0.0, l, 2 * n_elements + 1)
    return (M_end * g * x + rho * g * (l * x - 0.5 * x**2)) / EA
