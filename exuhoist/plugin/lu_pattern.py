"""The sparse LU's symbolic analysis kept from one Newton matrix to the next while its pattern
stays (Exudyn's ``linearSolver.reuseAnalyzedPattern``).

Exudyn's EigenSparse solver then redoes the analysis (the fill-reducing column order and the
elimination tree) only when the assembled matrix's count of nonzeros changes, and it drops
exact zeros when it assembles. Factors computed on the analysis of another pattern can be
wrong: the step's Newton iteration then takes more iterations or fails, it never accepts a
step whose residual is above the tolerance. So every item of the hoist whose pattern can
change is made to change the count with it, and in one direction within one solver's life:

* the whole-rope element stores the exact zeros of its fixed CSR structure as ``PAD``, so its
  pattern is the same at every call (the hoisting ropes' banded matrices, the masses and the
  coordinate constraints have no entry that turns zero);
* the rope-rope contact returns the blocks of every pair of segments that touched since the
  solver started (:class:`GrowingPattern`), ``PAD`` where a pair does not touch now, and the
  exact zeros of its matrix as ``PAD``: its pattern only grows;
* an RBRSD's stick/slip switch changes its constraint's pattern by one entry, up or down;
  each switch adds three marker entries (``PAD``, :class:`SwitchMarkers`) to the contact's
  matrix at slope coordinates no other item couples, so the count rises by two at least.

Between two factorisations the count is then unchanged only if no pattern changed. Every new
solver (each restart) starts a new analysis, and the unions and markers start afresh
(:func:`new_solver`); a checkpoint stores them (:func:`snapshot`), so that a resumed run
factorises on the pattern of the uninterrupted one. ``PAD`` = 1e-100 leaves every value it is added to as it was (any
\\|x\\| > 1e-84), and its products in the factorisation stay far above the underflow.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..log import get_logger

__all__ = ["PAD", "pad_zeros", "GrowingPattern", "SwitchMarkers", "applies", "enable",
           "new_solver", "note_switches", "snapshot", "restore"]

PAD = 1e-100
_HOOK = "exuhoist.lu_pattern"          # mbs.variables key: the SwitchMarkers of a system
MARKERS_PER_SWITCH = 3


def pad_zeros(data):
    """``data`` (an array of a fixed sparsity structure's values) with its exact zeros set to
    PAD, in place; returns it."""
    data[data == 0.0] = PAD
    return data


class GrowingPattern:
    """The union of the contact's node blocks since the last reset: the 4-node groups (the
    nodes of two touching segments, ``n_nodes`` cable nodes in all) of every Jacobian since
    then, in the order they first came, each kept with a block of PAD while its segments do
    not touch."""

    def __init__(self, n_nodes):
        self.dims = (int(n_nodes),) * 4
        self.reset()

    def reset(self):
        self.nodes = np.zeros((0, 4), dtype=np.int64)
        self.codes = np.zeros(0, dtype=np.int64)

    def add(self, nodes):
        """Take the groups ``nodes`` (m, 4) into the union; returns their codes."""
        nodes = np.asarray(nodes, dtype=np.int64).reshape(-1, 4)
        codes = np.ravel_multi_index(nodes.T, self.dims)
        new = ~np.isin(codes, self.codes)
        if new.any():
            _, first = np.unique(codes[new], return_index=True)
            first = np.sort(first)
            self.nodes = np.concatenate([self.nodes, nodes[new][first]])
            self.codes = np.concatenate([self.codes, codes[new][first]])
        return codes

    def __call__(self, nodes, blocks):
        """(nodes (u, 4), blocks (u, 4, 4, 3, 3)): the active groups ``nodes`` (m, 4) with
        their ``blocks`` and, after them, the union's other groups with PAD blocks."""
        nodes = np.asarray(nodes, dtype=np.int64).reshape(-1, 4)
        now = self.add(nodes)
        rest = ~np.isin(self.codes, now)
        if not rest.any():
            return nodes, blocks
        pad = np.full((int(rest.sum()), 4, 4, 3, 3), PAD)
        return (np.concatenate([nodes, self.nodes[rest]]),
                np.concatenate([np.asarray(blocks, float).reshape(-1, 4, 4, 3, 3), pad]))


class SwitchMarkers:
    """Marker entries (PAD) that make each RBRSD switch raise the Newton matrix's count:
    ``MARKERS_PER_SWITCH`` new ones per switch, at couplings of the slope coordinates of cable
    nodes two apart (6 coordinates per node: positions 0-2, slopes 3-5), which neither the
    rope's elements (neighbouring nodes) nor the contact (positions) couple."""

    def __init__(self, n_nodes):
        nn = int(n_nodes)
        k = np.arange(max(nn - 2, 0))
        rows = np.concatenate([6 * k + c for c in (3, 4, 5)])
        cols = rows + 12
        self.rows, self.cols = rows, cols
        self.n = 6 * nn
        self.active = 0
        self.exhausted = False

    @property
    def slots(self):
        return self.rows.size

    def reset(self):
        self.active = 0
        self.exhausted = False

    def switch(self, count=1):
        """``count`` switches happened: MARKERS_PER_SWITCH more markers each."""
        want = self.active + MARKERS_PER_SWITCH * int(count)
        if want > self.slots and not self.exhausted:
            self.exhausted = True
            get_logger("run").info(
                "%d RBRSD switches since the solver started use up the %d marker entries: a "
                "switch may now leave the count of nonzeros as it is (a stale LU analysis "
                "costs iterations, the steps stay checked on their residual)",
                want // MARKERS_PER_SWITCH, self.slots)
        self.active = min(want, self.slots)

    def matrix(self):
        """The active markers as a scipy CSR matrix (n x n), or None."""
        if not self.active:
            return None
        a = self.active
        return sp.csr_matrix((np.full(a, PAD), (self.rows[:a], self.cols[:a])),
                             shape=(self.n, self.n))


def applies(items):
    """True where the hoist's Newton matrix can keep its analysis: every balance rope is one
    whole-rope element (the axially moving mesh) and the rope-rope contact item is there
    (it carries the switch markers)."""
    return (getattr(items, "contact", None) is not None
            and all(hasattr(b.coupling, "pad_pattern") for b in items.balance_ropes))


def enable(mbs, ss, items):
    """Keep the LU's analysis in ss (reuseAnalyzedPattern) and make the hoist's items change
    the count of nonzeros with their pattern (module docstring). Returns the SwitchMarkers."""
    for b in items.balance_ropes:
        b.coupling.pad_pattern = True
    cb = items.contact.callbacks
    nn = cb.nn
    cb.pattern = GrowingPattern(nn)
    cb.markers = SwitchMarkers(nn)
    mbs.variables[_HOOK] = cb.markers
    ss.linearSolver.reuseAnalyzedPattern = True
    return cb.markers


def new_solver(items):
    """A new Exudyn solver starts (its first factorisation analyses): unions and markers
    afresh."""
    cb = _callbacks(items)
    if cb is not None:
        cb.pattern.reset()
        cb.markers.reset()


def note_switches(mbs, count):
    """``count`` RBRSD switches in this PostNewton: their markers (rbrsd.py)."""
    markers = mbs.variables.get(_HOOK)
    if markers is not None and count:
        markers.switch(count)


def _callbacks(items):
    cb = getattr(getattr(items, "contact", None), "callbacks", None)
    return cb if cb is not None and getattr(cb, "pattern", None) is not None else None


def snapshot(items):
    """The growing pattern's groups and the markers in use, for a checkpoint ({} when the
    analysis is not kept)."""
    cb = _callbacks(items)
    if cb is None:
        return {}
    return dict(lu_pattern_nodes=cb.pattern.nodes.copy(),
                lu_pattern_markers=np.asarray(cb.markers.active, dtype=np.int64))


def restore(items, snap):
    """Take a :func:`snapshot` back (a checkpoint without one: nothing)."""
    cb = _callbacks(items)
    if cb is None or "lu_pattern_nodes" not in snap:
        return
    cb.pattern.reset()
    cb.pattern.add(snap["lu_pattern_nodes"])
    cb.markers.reset()
    cb.markers.active = min(int(snap["lu_pattern_markers"]), cb.markers.slots)
