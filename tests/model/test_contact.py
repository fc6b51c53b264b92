"""Rope-rope contact (exuhoist/model/contact.py, plugin/contact.py, reference HoistSystem).

Truths: the closed-form geometry of two crossing chords, Newton's third law and the moment
balance of the contact pair, an independent re-implementation of the force law with its
finite-difference Jacobian, and the Exudyn item's callbacks against the kernel."""
from __future__ import annotations

import numpy as np
import pytest

from exuhoist.model.contact import (ContactParameters, RopeContact, assemble_blocks,
                              near_segment_pairs, segment_distances, segment_pairs)


def crossing_rope(gap, angle=np.radians(60.0), n_side=5, seg=0.2):
    """A rope whose first part runs along X at height 0 and whose last part (far along the
    rope) crosses above it at the given centreline gap, at ``angle`` in the horizontal plane.
    Returns R (n, 3) and arc lengths s (the middle part is a long detour, not searched)."""
    x = (np.arange(n_side + 1) - n_side / 2) * seg
    A = np.stack([x, np.zeros_like(x), np.zeros_like(x)], -1)
    d = np.array([np.cos(angle), 0.0, np.sin(angle)])
    B = x[:, None] * d + np.array([0.013, gap, 0.007])
    R = np.concatenate([A, B])
    s = np.concatenate([x - x[0], 20.0 + (x - x[0])])
    return R, s


def test_segment_distance_closed_form():
    R, _ = crossing_rope(0.031)
    d, u, w = segment_distances(R[2], R[3], R[8], R[9])
    assert np.isclose(d, 0.031, rtol=1e-12)
    P = (1 - u) * R[2] + u * R[3]
    Q = (1 - w) * R[8] + w * R[9]
    assert np.isclose(np.linalg.norm(P - Q), d)


@pytest.mark.parametrize("e, gap, law", [
    (0.0, 0.031, 1e6 * 0.009),                       # plain: k (D - d)
    (0.002, 0.031, 1e6 * (0.009 - 0.001)),           # beyond e: k (delta - e / 2)
    (0.002, 0.0385, 1e6 * 0.0015 ** 2 / 0.004),      # below e: k delta^2 / (2 e)
])
def test_force_law_third_law_and_moments(e, gap, law):
    """The frictionless law's closed form on two crossing chords (module docstring, with the
    smoothing e), equal and opposite forces along the common normal."""
    p = ContactParameters(diameter=0.04, stiffness=1e6, damping=0.0, smoothing=e)
    R, s = crossing_rope(gap)
    c = RopeContact(s, p)
    F = c.forces(R)
    total = np.linalg.norm(F, axis=1).reshape(2, -1).sum(axis=1)
    assert np.allclose(total, law, rtol=1e-9)
    assert np.allclose(F.sum(0), 0.0, atol=1e-9)              # equal and opposite
    assert np.allclose(np.cross(R, F).sum(0), 0.0, atol=1e-9)  # along the common normal
    assert F[:6, 1].sum() < 0 < F[6:, 1].sum()                # pushes the upper part up
    # no contact at a gap above D, none between neighbours along the rope
    assert not np.any(c.forces(crossing_rope(0.041)[0]))
    c2 = RopeContact(np.arange(12) * 0.08, p)                 # all within min_arc along it
    assert not np.any(c2.forces(R))
    c3 = RopeContact(np.arange(12) * 0.2, p)                  # the crossing points 1.2 m apart
    assert np.any(c3.forces(R))
    with pytest.raises(ValueError, match="stiffness"):
        ContactParameters(stiffness=0.0)
    with pytest.raises(ValueError, match="smoothing"):
        ContactParameters(smoothing=0.05)


def test_smoothed_law_is_c1_at_first_touch_and_at_e():
    """f_e and its slope are continuous at delta = 0 (both zero) and at delta = e (k e / 2
    and k), where the plain law jumps from 0 to k in slope."""
    p = ContactParameters(stiffness=1e6, smoothing=0.002)
    eps = 1e-9
    f, kd, sc, _ = p.elastic(np.array([eps, 0.002 - eps, 0.002 + eps]))
    assert f[0] < 1e-8 and kd[0] < 1e-6 * 1e6 and sc[0] < 1e-6
    assert abs(f[2] - f[1]) <= 1.001 * 1e6 * 2 * eps       # no jump beyond the slope's
    assert np.isclose(f[1], 1e6 * 0.001, rtol=1e-5)
    assert np.isclose(kd[1], kd[2], rtol=1e-6) and np.isclose(kd[2], 1e6)


def _independent_forces(R, V, pairs_uv, k, c, D, e=0.0):
    """Re-implementation of the force law (smoothing e) for fixed closest-point parameters."""
    F = np.zeros_like(R)
    for (a, b, u, w) in pairs_uv:
        cf = np.array([1 - u, u, -(1 - w), -w])
        idx = [a, a + 1, b, b + 1]
        delta = cf @ R[idx]
        d = np.linalg.norm(delta)
        n = delta / d
        over = D - d
        if over < e:                                  # the smoothed start
            fe, scale = k * over ** 2 / (2 * e), over / e
        else:
            fe, scale = k * (over - e / 2), 1.0
        Fn = max(0.0, fe - c * scale * n @ (cf @ V[idx]))
        for ci, i in zip(cf, idx):
            F[i] += ci * Fn * n
    return F


@pytest.mark.parametrize("e, gap", [(0.0, 0.031), (0.002, 0.031), (0.002, 0.0388)],
                         ids=["plain", "smoothed-beyond-e", "smoothed-below-e"])
def test_jacobian_against_independent_force_law(e, gap):
    """The blocks against central differences of the re-implemented law (with damping, every
    pair pushing), on both branches of the smoothed law."""
    p = ContactParameters(diameter=0.04, stiffness=1e6, damping=2e3, smoothing=e)
    R, s = crossing_rope(gap)
    rng = np.random.default_rng(1)
    V = 0.05 * rng.standard_normal(R.shape)
    c = RopeContact(s, p)
    F = c.forces(R, V)
    act = c.active
    assert np.all(act["F"] > 0) and np.all(act["damped"])
    if e > 0:
        assert np.all(p.diameter - act["d"] < e) == (gap > 0.038)
    pairs = [(nd[0], nd[2], cf[1], -cf[3]) for nd, cf in zip(act["nodes"], act["coef"])]
    law = dict(k=1e6, c=2e3, D=0.04, e=e)
    assert np.allclose(F, _independent_forces(R, V, pairs, **law), rtol=1e-12, atol=1e-9)
    nodes, Kx, Kv = c.jacobian_blocks()
    n3 = R.size
    Jx = assemble_blocks(nodes, Kx, 3, n3).toarray()
    Jv = assemble_blocks(nodes, Kv, 3, n3).toarray()
    h = 1e-7
    fx = lambda x: _independent_forces(x.reshape(-1, 3), V, pairs, **law).ravel()
    fv = lambda v: _independent_forces(R, v.reshape(-1, 3), pairs, **law).ravel()
    Ex = np.column_stack([(fx(R.ravel() + e) - fx(R.ravel() - e)) / (2 * h) for e in h * np.eye(n3)])
    Ev = np.column_stack([(fv(V.ravel() + e) - fv(V.ravel() - e)) / (2 * h) for e in h * np.eye(n3)])
    assert np.abs(Jx - Ex).max() < 1e-5 * np.abs(Ex).max()
    assert np.abs(Jv - Ev).max() < 1e-5 * np.abs(Ev).max()


def test_broad_phase_refreshes_when_the_rope_moves():
    p = ContactParameters(margin=0.2)
    R, s = crossing_rope(0.5)
    c = RopeContact(s, p)
    assert not np.any(c.forces(R))
    n0 = c.stats["broad_phases"]
    R2 = R.copy()
    R2[6:, 1] -= 0.47                                   # moved into contact: 0.03 gap
    assert np.any(c.forces(R2))
    assert c.stats["broad_phases"] == n0 + 1
    assert np.isclose(c.stats["max_overlap"], 0.01)


import exudyn as exu


def test_exudyn_item_callbacks_match_the_kernel():
    from exuhoist.plugin.contact import _Callbacks
    p = ContactParameters(damping=1e3)
    R, s = crossing_rope(0.035)
    nn = R.shape[0]
    ref = np.zeros((nn, 6))
    ref[:, :3] = R + 0.1                                  # reference + displacement = R
    cb = _Callbacks(RopeContact(s, p), ref.ravel(), nn)
    q = np.zeros((nn, 6))
    q[:, :3] = -0.1
    rng = np.random.default_rng(2)
    qt = np.zeros((nn, 6))
    qt[:, :3] = 0.02 * rng.standard_normal((nn, 3))
    f = cb.force(None, 0.0, 0, list(q.ravel()), list(qt.ravel())).reshape(nn, 6)
    F = RopeContact(s, p).forces(R, qt[:, :3])
    assert np.allclose(f[:, :3], F) and not np.any(f[:, 3:])
    J = cb.jacobian(None, 0.0, 0, list(q.ravel()), list(qt.ravel()), 0.7, 0.2).toarray()
    nodes, Kx, Kv = cb.contact.jacobian_blocks()
    E = -(0.7 * assemble_blocks(nodes, Kx, 6, 6 * nn) + 0.2 * assemble_blocks(nodes, Kv, 6, 6 * nn))
    assert np.allclose(J, E.toarray()) and np.abs(J).max() > 1e5


def test_reference_hoist_system_applies_the_contact():
    """HoistSystem (NumPy reference): with two balance-rope nodes far apart along the rope put
    into contact, its force holds minus the kernel's contact forces on the node positions and
    its stiffness minus the kernel's blocks (df/dq, f = internal - external)."""
    from exuhoist.reference.system import HoistSystem
    from cases import small                  # the small hoist of those tests
    sc = small()
    S_on = HoistSystem(sc)
    S_off = HoistSystem(sc.with_updates({"contact.enabled": False}))
    nn = S_on.el.n_nodes
    rng = np.random.default_rng(4)
    q = rng.normal(scale=0.01, size=S_on.n)
    v = rng.normal(scale=0.01, size=S_on.n)
    qb = q[S_on.iB].reshape(nn, 8)
    s = S_on.mesh.node_s
    i, j = 2, int(np.searchsorted(s, s[2] + 5.0))
    qb[:, 0:3] = np.stack([np.zeros(nn), -s, np.zeros(nn)], -1)      # a straight vertical rope
    qb[j, 0:3] = qb[i, 0:3] + (0.03, 0.0, 0.0)                        # ... with a fold: j at i
    qb[j + 1, 0:3] = qb[i + 1, 0:3] + (0.03, 0.0, 0.0)
    q[S_on.iB] = qb.ravel()
    df = S_on.force(q, v, 0.0) - S_off.force(q, v, 0.0)
    ker = RopeContact(s, ContactParameters.of_scenario(sc.contact))
    F = ker.forces(qb[:, 0:3], v[S_on.iB].reshape(nn, 8)[:, 0:3])
    assert np.abs(F).max() > 1e3
    expect = np.zeros((nn, 8))
    expect[:, 0:3] = -F
    assert np.abs(df[S_on.iB] - expect.ravel()).max() < 1e-9 * np.abs(F).max(), np.abs(df[S_on.iB] - expect.ravel()).max()
    assert np.allclose(np.delete(df, np.arange(S_on.n)[S_on.iB]), 0.0)
    (K1, C1), (K0, C0) = S_on.force_jacobians(q, v, 0.0), S_off.force_jacobians(q, v, 0.0)
    nodes, Kx, Kv = ker.jacobian_blocks()
    nb = 8 * nn
    assert np.allclose((K1 - K0).toarray()[S_on.iB, S_on.iB], -assemble_blocks(nodes, Kx, 8, nb).toarray())
    assert np.allclose((C1 - C0).toarray()[S_on.iB, S_on.iB], -assemble_blocks(nodes, Kv, 8, nb).toarray())


def test_grid_broad_phase_finds_every_near_pair():
    """near_segment_pairs against all m (m - 1)/2 pairs by exact segment distance: every pair
    closer than 2 reach is a candidate (random 3-D walks, segment lengths 0.05-3 m)."""
    rng = np.random.default_rng(3)
    for _ in range(25):
        m = int(rng.integers(2, 250))
        steps = rng.standard_normal((m, 3)) * rng.uniform(0.05, 3.0, (m, 1))
        R = np.cumsum(np.vstack([np.zeros(3), steps]), 0) * rng.uniform(0.1, 1.0)
        reach = rng.uniform(0.01, 0.5)
        a, b = near_segment_pairs(R[:-1], R[1:], reach)
        A, B = segment_pairs(m)
        d, _, _ = segment_distances(R[A], R[A + 1], R[B], R[B + 1])
        need = set(zip(A[d < 2 * reach].tolist(), B[d < 2 * reach].tolist()))
        got = set(zip(a.tolist(), b.tolist()))
        assert need <= got and np.all(a < b) and len(got) == a.size
        assert a.size < 0.5 * A.size or m < 40                   # a filter, not all pairs


def test_contact_high_above_the_loop_is_found():
    """A hairpin (two 100 m branches 2.5 m apart, joined at the top) with a kink that brings
    one branch to 30 mm of the other 80 m above the lowest point: the default search covers
    the whole rope (the earlier 60 m cut missed such a crossing in the paper trip at 131.9 s,
    74-87 m above the loop bottom, centre lines 10.6 mm apart)."""
    y = np.linspace(0.0, 100.0, 101)
    left = np.stack([np.zeros_like(y), y, np.zeros_like(y)], -1)
    right = left[::-1] + np.array([2.5, 0.0, 0.0])
    right[20, :] = [0.03, 80.0, 0.0]                 # a kink reaching the left branch at 80 m
    R = np.concatenate([left, right])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(R, axis=0), axis=1))])
    assert RopeContact(s).state(R)[0] > 0
    assert RopeContact(s, ContactParameters(height=60.0)).state(R)[0] == 0


def test_exit_bound_finds_every_contact_of_a_full_broad_phase():
    """The broad phase kept while no segment can have closed its exit bound (module
    docstring) finds the contacts a fresh broad phase finds at every configuration: hairpins
    whose branches (0.2 m segments) start 0.1-0.5 m apart, beyond the candidates' margin, and
    are pushed together block by block (a random stretch of 3-15 nodes of one branch moved
    by 1-8 cm, mostly towards the other, plus noise), 60 configurations per trial; and it
    rebuilds less often than once per configuration."""
    rng = np.random.default_rng(5)
    p = ContactParameters(diameter=0.04, stiffness=1e6, damping=0.0, margin=0.1, reach=0.6)
    rebuilds = evaluations = touching = 0
    for _ in range(10):
        y = np.arange(0.0, 6.0, 0.2)
        left = np.stack([np.zeros_like(y), y, np.zeros_like(y)], -1)
        right = left[::-1] + [rng.uniform(0.1, 0.5), 0.0, 0.0]
        R = np.concatenate([left, right]) + rng.normal(scale=0.005, size=(2 * y.size, 3))
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(R, axis=0), axis=1))])
        c = RopeContact(s, p)
        c.forces(R)
        n0 = c.stats["broad_phases"]
        for _ in range(60):
            k = int(rng.integers(y.size, 2 * y.size - 3))
            block = slice(k, min(k + int(rng.integers(3, 16)), 2 * y.size))
            push = rng.uniform(0.01, 0.08) * np.array([-1.0, 0.0, 0.0]) + rng.normal(scale=0.01, size=3)
            R = R.copy()
            R[block] += push
            R += rng.normal(scale=0.001, size=R.shape)
            F = c.forces(R)
            fresh = RopeContact(s, p)
            F_ref = fresh.forces(R)
            pairs = set() if c.active is None else {tuple(x) for x in c.active["nodes"][:, [0, 2]]}
            ref = set() if fresh.active is None else {tuple(x) for x in fresh.active["nodes"][:, [0, 2]]}
            assert pairs == ref
            assert np.allclose(F, F_ref, rtol=1e-12, atol=1e-9)
            touching += c.active is not None
        rebuilds += c.stats["broad_phases"] - n0
        evaluations += 60
    assert touching > 0.2 * evaluations                   # contacts come and go
    assert 0 < rebuilds < 0.8 * evaluations, (rebuilds, evaluations)
