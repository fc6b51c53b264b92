"""Conveyance: rigid mass on rigid guides, one coordinate q_C, positive DOWNWARD (MODEL.md s.1, 3).

q_C is the dynamic displacement relative to the rigid hoisting motion (the conveyance hangs at
depth l(t) + q_C below the sheave). From T = 1/2 M_C (q_C_dot + v)^2 and the gravity work
M_C g q_C:  M_C q_C'' = M_C (g - a(t)) + (rope and balance-rope forces on q_C),
a(t) = l_ddot(t) of the hoisting rope above it -- the reference's end_mass convention
(rod3.HoistingRope: M[-1,-1] += M_C, F[-1] += M_C (g - a)).
Exudyn items: Node1D + ObjectMass1D + MarkerNodeCoordinate + LoadCoordinate (loadUserFunction).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import exudyn.itemInterface as eii

__all__ = ["ConveyanceItems", "add_conveyance"]


@dataclass
class ConveyanceItems:
    node: int        # Node1D; its single coordinate is q_C
    object: int      # ObjectMass1D
    marker: int      # MarkerNodeCoordinate on q_C (rope / balance-rope coupling)
    load: int        # LoadCoordinate M_C (g - a(t))
    mass: float = 0.0
    g: float = 9.81
    transport_acceleration: Optional[Callable] = None   # t -> a(t); read at every load call
    #: (mbs, t) -> None, called at each load evaluation until it returns without raising
    #: (add_hoist: the start check of the user's loads, plugin/user_loads.py)
    start_check: Optional[Callable] = None


def add_conveyance(mbs, mass, g=9.81, transport_acceleration=None, q0=0.0, v0=0.0, name=""):
    """Add a conveyance of mass M_C with coordinate q_C (positive down) to mbs.

    The load M_C (g - a(t)) is evaluated through items.transport_acceleration at call time.
    A force of one's own on the conveyance is a LoadCoordinate on ``items.marker`` (along q_C,
    positive down); LoadForceVector cannot act on it (its node is 1-D).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system the conveyance's items are added to.
    mass : float
        The conveyance mass M_C [kg].
    g : float, default 9.81
        Gravity [m/s^2].
    transport_acceleration : callable, default None
        t -> a(t) = l_ddot of its hoisting rope [m/s^2]; None: add_hoisting_rope(conveyance=...)
        fills it in from its length_function (0 until then).
    q0 : float, default 0.0
        Initial q_C [m] (dynamic displacement relative to the rigid hoisting motion).
    v0 : float, default 0.0
        Initial q_C rate [m/s].
    name : str, default ''
        Its node is named ``name + "node"`` (no name when empty).

    Returns
    -------
    ConveyanceItems
        The node (coordinate q_C), the ObjectMass1D, the marker on q_C and the load.
    """
    n = mbs.AddNode(eii.Node1D(referenceCoordinates=[0.0], initialCoordinates=[q0],
                               initialVelocities=[v0], name=name + "node" if name else ""))
    o = mbs.AddObject(eii.ObjectMass1D(nodeNumber=n, mass=mass,
                                       visualization=eii.VObjectMass1D(show=False)))
    m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n, coordinate=0))
    items = ConveyanceItems(int(n), int(o), int(m), -1, float(mass), float(g),
                            transport_acceleration)

    def load_uf(mbs, t, load):
        if items.start_check is not None:
            items.start_check(mbs, t)
        acc = items.transport_acceleration
        return items.mass * (items.g - (acc(t) if acc is not None else 0.0))

    items.load = int(mbs.AddLoad(eii.LoadCoordinate(markerNumber=m, load=0.0,
                                                    loadUserFunction=load_uf)))
    return items
