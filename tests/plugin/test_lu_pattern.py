"""The kept LU analysis (plugin/lu_pattern.py): Exudyn renews it only when the Newton
matrix's count of nonzeros changes, so every pattern change of the hoist's items must change
that count. The cases that would not: a contact pair sliding to the next segment (the same
number of entries elsewhere), an RBRSD sticking at one end while it slips at the other, a
Jacobian entry of the rope that is exactly zero at one state and not at the next."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import scipy.sparse as sp

import exudyn as exu

from exuhoist.model.section import RopeSection
from exuhoist.plugin import lu_pattern
from exuhoist.plugin.balance_rope import add_balance_rope
from exuhoist.plugin.contact import _Callbacks

NN = 20                               # cable nodes of the synthetic contact


class _Contact:
    """Stands in for RopeContact: the Jacobian blocks of the given touching 4-node groups."""

    def __init__(self):
        self.groups = None
        self.active = None

    def forces(self, x, v):
        self.active = None if self.groups is None else {}
        return np.zeros_like(x)

    def jacobian_blocks(self):
        if self.groups is None:
            return None
        g = np.asarray(self.groups, int)
        rng = np.random.default_rng(len(g))
        Kx, Kv = rng.normal(size=(2, len(g), 4, 4, 3, 3))
        Kx[:, :, :, 0, 2] = Kv[:, :, :, 0, 2] = 0.0   # a loop in its plane: exact zeros
        return g, Kx, Kv


def _callbacks(kept):
    c = _Contact()
    cb = _Callbacks(c, np.zeros(6 * NN), NN)
    if kept:
        cb.pattern, cb.markers = lu_pattern.GrowingPattern(NN), lu_pattern.SwitchMarkers(NN)
    return c, cb


def _jacobian(cb, c, groups):
    c.groups = groups
    return sp.csr_matrix(cb.jacobian(None, 0.0, 0, np.zeros(6 * NN), np.zeros(6 * NN), 1.0, 0.1))


def _pattern(J):
    J = J.tocoo()
    return set(zip(J.row[J.data != 0].tolist(), J.col[J.data != 0].tolist()))


def test_a_pair_sliding_to_the_next_segment_raises_the_count():
    slide = ([[0, 1, 10, 11]], [[0, 1, 11, 12]], None, [[0, 1, 11, 12], [2, 3, 15, 16]])
    cp, plain = _callbacks(False)
    P = [_pattern(_jacobian(plain, cp, g)) for g in slide]
    assert len(P[0]) == len(P[1]) and P[0] != P[1]        # the case a count cannot see
    c, kept = _callbacks(True)
    counts, seen = [], set()
    for g, p in zip(slide, P):
        J = _jacobian(kept, c, g)
        q = _pattern(J)
        assert p <= q and seen <= q                      # the union of all so far
        assert len(q) == _jacobian(kept, c, g).nnz        # no exact zero left out
        counts.append(len(q))
        seen = q
        Jp = _jacobian(plain, cp, g)                    # values unchanged, PAD elsewhere
        Jp.sum_duplicates()
        nz = Jp.toarray() != 0
        Jk = J.toarray()
        np.testing.assert_array_equal(Jk[nz], Jp.toarray()[nz])
        assert np.all(np.abs(Jk[~nz]) <= 2 * lu_pattern.PAD)
    assert counts[1] > counts[0] and counts[2] == counts[1] and counts[3] > counts[2]
    lu_pattern.new_solver(SimpleNamespace(contact=SimpleNamespace(callbacks=kept)))
    # a new solver starts afresh: one group's 4 x 4 node blocks of 3 x 3
    assert len(_pattern(_jacobian(kept, c, slide[1]))) == 16 * 9 < counts[1]


def test_each_rbrsd_switch_raises_the_count_by_two_at_least():
    c, kept = _callbacks(True)
    n0 = len(_pattern(_jacobian(kept, c, [[0, 1, 10, 11]])))
    kept.markers.switch(1)
    n1 = len(_pattern(_jacobian(kept, c, [[0, 1, 10, 11]])))
    kept.markers.switch(2)
    n2 = len(_pattern(_jacobian(kept, c, [[0, 1, 10, 11]])))
    # a switch changes its constraint's pattern by one entry: +3 markers leave >= +2
    assert n1 - n0 == 3 and n2 - n1 == 6
    m = kept.markers
    rows, cols = m.rows[:m.active], m.cols[:m.active]
    assert set(rows % 6) <= {3, 4, 5} and np.all(cols - rows == 12)   # slopes, nodes 2 apart
    m.switch(m.slots)
    assert m.exhausted and m.active == m.slots


def test_zeros_of_the_rope_jacobian_are_kept_as_entries():
    n_el, L = 8, 4.0
    s = np.linspace(0.0, L, n_el + 1)
    X = np.zeros((n_el + 1, 8))
    X[:, 0], X[:, 4] = s, 1.0                      # straight along X at rest: Z terms vanish
    le = np.diff(s)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    it = add_balance_rope(mbs, le, RopeSection(1e6, 10.0, 20.0, 1.0, 1e-3, 1.0, 1e-4, 0.0), X,
                          g=0.0, element="kernel", show=False)
    tc = it.coupling
    q = np.zeros(tc.n)
    plain = tc.uf_jacobian(mbs, 0.0, 0, q, q, 1.0, 0.1)
    assert np.count_nonzero(plain.data == 0.0) > 0
    tc.pad_pattern = True
    kept = tc.uf_jacobian(mbs, 0.0, 0, q, q, 1.0, 0.1)
    assert kept.nnz == plain.nnz and not np.any(kept.data == 0.0)
    nz = plain.data != 0.0
    np.testing.assert_array_equal(kept.data[nz], plain.data[nz])
    assert np.all(kept.data[~nz] == lu_pattern.PAD)
