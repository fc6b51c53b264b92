"""Rope-rope contact of the balance rope as a native Exudyn item (exuhoist/model/contact.py physics):
ONE ObjectGenericODE2 over the rope's cable nodes with a vectorised force user function (the
applied contact forces on the node positions) and its exact Jacobian user function
(fODE2 dLHS/dq + fODE2_t dLHS/dq_t, LHS = minus the applied force, as TorsionCoupling)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import exudyn.itemInterface as eii

from ..model.contact import ContactParameters, RopeContact, assemble_blocks
from .lu_pattern import pad_zeros

__all__ = ["RopeContactItems", "add_rope_contact"]


@dataclass
class RopeContactItems:
    """The contact object's number, its RopeContact and its callbacks."""
    object: int
    contact: RopeContact
    callbacks: object = None

    def touched(self, reset=True):
        """True when a force callback found ropes touching since the last reset (the solver's
        evaluations only: ``RopeContact.state`` of an output does not count)."""
        cb = self.callbacks
        if cb is None:
            return False
        out = cb.touched
        if reset:
            cb.touched = False
        return out


class _Callbacks:
    def __init__(self, contact, ref, nn):
        self.contact, self.ref, self.nn = contact, np.asarray(ref, float), nn
        self.n = 6 * nn
        self.touched = False
        self.pattern = None      # GrowingPattern and SwitchMarkers (plugin/lu_pattern.py) when
        self.markers = None      # the LU's analysis is kept

    def _state(self, q, q_t):
        x = (np.asarray(q, float) + self.ref).reshape(self.nn, 6)
        v = np.asarray(q_t, float).reshape(self.nn, 6)
        return x[:, :3], v[:, :3]

    def force(self, mbs, t, itemNumber, q, q_t):
        F = self.contact.forces(*self._state(q, q_t))
        if self.contact.active is not None:
            self.touched = True
        out = np.zeros((self.nn, 6))
        out[:, :3] = F
        return out.ravel()

    def jacobian(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        self.contact.forces(*self._state(q, q_t))
        blocks = self.contact.jacobian_blocks()
        if blocks is None:
            if self.pattern is None:
                return sp.csr_matrix((self.n, self.n))
            nodes, B = np.zeros((0, 4), dtype=np.int64), np.zeros((0, 4, 4, 3, 3))
        else:
            nodes, Kx, Kv = blocks
            B = -(fODE2 * Kx + fODE2_t * Kv)
        if self.pattern is None:
            return assemble_blocks(nodes, B, 6, self.n)
        J = assemble_blocks(*self.pattern(nodes, B), 6, self.n)
        pad_zeros(J.data)
        M = self.markers.matrix()
        return J if M is None else J + M


def add_rope_contact(mbs, balance_rope, params=None, **kw):
    """Add the rope-rope contact of one balance rope, or of several, to mbs.

    One rope: its self-contact. A list of ropes: the contact of those ropes with themselves
    and each other (one object over all their cable nodes, rope after rope:
    RopeContact.of_ropes).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system holding the rope(s).
    balance_rope : BalanceRopeItems or list of BalanceRopeItems
        What add_balance_rope returned.
    params : ContactParameters, default None
        The contact parameters (None: ContactParameters(**kw)).
    **kw
        Keywords of ContactParameters (diameter, stiffness, damping, min_arc, margin,
        height), used when params is None.

    Returns
    -------
    RopeContactItems
        The contact object's number, its RopeContact and its callbacks.

    Raises
    ------
    TypeError
        When both params and keywords are given.
    """
    if params is None:
        params = ContactParameters(**kw)
    elif kw:
        raise TypeError(f"add_rope_contact: give params or keywords, not both (got params and "
                        f"{', '.join(sorted(kw))})")
    ropes = list(balance_rope) if isinstance(balance_rope, (list, tuple)) else [balance_rope]
    nn = sum(b.n_nodes for b in ropes)
    if len(ropes) == 1:
        contact = RopeContact(ropes[0].node_s, params)
    else:
        contact = RopeContact.of_ropes([b.node_s for b in ropes], params)
    ref = np.concatenate([b.coupling.ref[:6 * b.n_nodes] for b in ropes])
    cb = _Callbacks(contact, ref, nn)
    obj = int(mbs.AddObject(eii.ObjectGenericODE2(
        nodeNumbers=[n for b in ropes for n in b.cable.nodes], forceUserFunction=cb.force,
        jacobianUserFunction=cb.jacobian, visualization=eii.VObjectGenericODE2(show=False))))
    return RopeContactItems(object=obj, contact=contact, callbacks=cb)
