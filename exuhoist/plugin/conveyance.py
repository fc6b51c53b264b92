"""Conveyance: a rigid mass on rigid guides, one longitudinal coordinate q_C (positive DOWNWARD).

Exudyn items: Node1D (1 ODE2 coordinate) + ObjectMass1D + MarkerNodeCoordinate +
LoadCoordinate.  q_C is the dynamic displacement relative to the rigid hoisting motion (the
conveyance is at depth l(t) + q_C below the sheave), so its equation of motion is
    M_C q_C'' = M_C (g - l''(t)) - T_rope(bottom) [+ balance-rope force],
i.e. the rigid transport acceleration enters as a load; `transport_acceleration(t)` = l''(t).
"""
from __future__ import annotations

from dataclasses import dataclass

import exudyn.itemInterface as eii


@dataclass
class ConveyanceItems:
    node: int        # Node1D; its single coordinate is q_C
    object: int      # ObjectMass1D
    marker: int      # MarkerNodeCoordinate on q_C (for rope / balance-rope coupling)
    load: int        # LoadCoordinate (gravity minus transport acceleration)


def add_conveyance(mbs, mass, g=9.81, transport_acceleration=None, q0=0.0, v0=0.0,
                   name=""):
    """Add a conveyance mass with coordinate q_C (positive downward).

    transport_acceleration: None (fixed length) or a function t -> l''(t) of the rope length
    above this conveyance; the load is then M (g - l''(t)) via a loadUserFunction
    (signature (mbs, t, load) -> float).
    Returns ConveyanceItems.
    """
    n = mbs.AddNode(eii.Node1D(referenceCoordinates=[0.0], initialCoordinates=[q0],
                               initialVelocities=[v0], name=name + "node" if name else ""))
    o = mbs.AddObject(eii.ObjectMass1D(nodeNumber=n, mass=mass,
                                       visualization=eii.VObjectMass1D(show=False)))
    m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n, coordinate=0))
    if transport_acceleration is None:
        ld = mbs.AddLoad(eii.LoadCoordinate(markerNumber=m, load=mass * g))
    else:
        acc = transport_acceleration

        def load_uf(mbs, t, load):
            return mass * (g - acc(t))

        ld = mbs.AddLoad(eii.LoadCoordinate(markerNumber=m, load=0.0, loadUserFunction=load_uf))
    return ConveyanceItems(int(n), int(o), int(m), int(ld))
