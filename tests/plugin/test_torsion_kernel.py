"""Tests of the compiled torsion-object kernels (plugin/torsion_kernel.py).

Truths: the NumPy evaluation of the same closed forms (tests/oracles/torsion.py
``numpy_force``, ``numpy_jacobians``; ``TorsionOperators.fields`` / ``gather`` / ``assemble``;
the rotary mass of ``TorsionCoupling.rotary_mass_blocks``), each part of the physics checked
on its own scale (coupling, torsion, damping, rotary inertia), and central differences of the
kernel's own force (Jacobian consistency).
"""
from __future__ import annotations

import numpy as np
import pytest

from exuhoist.plugin import torsion_kernel as tk
from exuhoist.plugin.torsion_coupling import TorsionCoupling
from oracles.torsion import numpy_force, numpy_jacobians
from rope_states import bent_twisted_chain

Q_BC, Q_D, J_M, ZETA = 2.336e5, 2.751e3, 1e-3, 0.01
LE = np.array([0.5, 0.3, 0.8, 0.4, 0.6, 0.25])
TOL = 1e-10


def relerr(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)


def _coupling(Q_bc=Q_BC, Q_d=Q_D, J_m=J_M, zeta_B=ZETA, le=LE, seed=0):
    """A bent (helix-like), stretched, twisted 3-D state on a non-uniform mesh, a different
    reference, random velocities (seeded); object-local q, q_t."""
    _, x, ref, qd = bent_twisted_chain(le, seed)
    tc = TorsionCoupling(le, ref, Q_bc, Q_d, J_m, zeta_B)
    return tc, x - ref, qd


@pytest.fixture(scope="module")
def state():
    tc, q, qd = _coupling()
    tc.coupling_factor = 0.8          # Cbc = coupling_factor * Q_bc must reach the kernel
    return tc, q, qd


def _args(tc, q, qd):
    ops = tc.operators
    z, moving = ops.fields(q + tc.ref, qd)
    return (z, moving, ops.Cbc, ops.Q_d, ops.zeta_B, ops.J_m)


def _ops(tc):
    ops = tc.operators
    return ops.N, ops.dN, ops.ddN, ops.wl


def _tables(tc):
    ops = tc.operators
    return ops.idx, ops.N, ops.dN, ops.ddN


def _numpy_lhs(tc, q, v):
    """The NumPy oracle's LHS force at object-local displacements q, rates v."""
    return numpy_force(tc.operators, q + tc.ref, v)


def _numpy_blocks(tc, q, v, factors):
    """The NumPy oracle's element blocks fK K + fD D at q, v."""
    return numpy_jacobians(tc.operators, q + tc.ref, v, factors)


def test_jacobian_blocks_equal_the_numpy_jacobian(state):
    tc, q, qd = state
    for v in (qd, np.zeros_like(qd)):
        args = _args(tc, q, v)
        assert args[1] == bool(np.any(v))
        for fK, fD in ((1.0, 0.0), (0.0, 1.0), (0.7, -0.3)):
            ref = _numpy_blocks(tc, q, v, (fK, fD))
            Ke = tk.jacobian_blocks(*args[:6], fK, fD, *_ops(tc))
            assert Ke.shape == (tc.ne, 16, 16)
            assert relerr(Ke, ref) < TOL, (fK, fD, relerr(Ke, ref))
    # the pre-allocated output is filled in place
    out = np.full((tc.ne, 16, 16), np.nan)
    Ke = tk.jacobian_blocks(*_args(tc, q, qd), 1.0, 0.5, *_ops(tc), out=out)
    assert Ke is out and relerr(out, _numpy_blocks(tc, q, qd, (1.0, 0.5))) < TOL


@pytest.mark.parametrize("part", ["coupling", "torsion", "damping", "rotary"])
def test_each_term_on_its_own_scale(part):
    """Every term alone (the others zero), so small ones (f_qv ~ 1e-7 of the stiffness) are
    checked at their own magnitude, K and D separately, moving state."""
    kw = dict(coupling=dict(Q_bc=Q_BC, Q_d=0.0, J_m=0.0, zeta_B=0.0),
              torsion=dict(Q_bc=0.0, Q_d=Q_D, J_m=0.0, zeta_B=0.0),
              damping=dict(Q_bc=Q_BC, Q_d=Q_D, J_m=0.0, zeta_B=ZETA),
              rotary=dict(Q_bc=0.0, Q_d=0.0, J_m=J_M, zeta_B=0.0))[part]
    tc, q, qd = _coupling(seed=1, **kw)
    args = _args(tc, q, qd)
    for fK, fD in ((1.0, 0.0), (0.0, 1.0)):
        ref = _numpy_blocks(tc, q, qd, (fK, fD))
        if not np.abs(ref).max():
            continue                               # D of a damping-free, inertia-free part
        assert relerr(tk.jacobian_blocks(*args, fK, fD, *_ops(tc)), ref) < TOL
    f = _numpy_lhs(tc, q, qd)
    assert relerr(tk.coupling_force(tc.operators, q + tc.ref, qd), f) < TOL
    if part == "damping":                          # the damping part alone, on its scale
        tc0, _, _ = _coupling(seed=1, **dict(kw, zeta_B=0.0))
        for fK, fD in ((1.0, 0.0), (0.0, 1.0)):
            d_ref = _numpy_blocks(tc, q, qd, (fK, fD)) - _numpy_blocks(tc0, q, qd, (fK, fD))
            d_k = (tk.jacobian_blocks(*args, fK, fD, *_ops(tc))
                   - tk.jacobian_blocks(*_args(tc0, q, qd), fK, fD, *_ops(tc0)))
            assert relerr(d_k, d_ref) < 1e-8


def test_csr_data_and_scatter_equal_the_class_assembly(state):
    tc, q, qd = state
    Ke = _numpy_blocks(tc, q, qd, (1.0, 0.5))
    ref = np.bincount(tc.operators.inv, weights=Ke.ravel(), minlength=tc.nnz)
    data = tk.jacobian_csr_data(*_args(tc, q, qd), 1.0, 0.5, *_ops(tc), tc.operators.inv, tc.nnz)
    assert data.shape == (tc.nnz,) and relerr(data, ref) < TOL
    Kk = tk.jacobian_blocks(*_args(tc, q, qd), 1.0, 0.5, *_ops(tc))
    assert np.array_equal(tk.scatter_csr(Kk, tc.operators.inv, tc.nnz),
                          np.bincount(tc.operators.inv, weights=Kk.ravel(), minlength=tc.nnz))
    assert np.array_equal(data, tk.scatter_csr(Kk, tc.operators.inv, tc.nnz))   # the same sums
    J = tc.uf_jacobian(None, 0.0, 0, list(q), list(qd), 1.0, 0.5)
    import scipy.sparse as sp
    Jk = sp.csr_matrix((data, tc.operators.indices, tc.operators.indptr), shape=(tc.n, tc.n))
    assert relerr(Jk.toarray(), J.toarray()) < TOL
    with pytest.raises(ValueError):
        tk.jacobian_csr_data(*_args(tc, q, qd), 1.0, 0.5, *_ops(tc), tc.operators.inv[:-1], tc.nnz)


def test_rotary_mass_equals_class_blocks(state):
    """The compiled M_rot (Eq. 12/22) against the class's NumPy assembly of
    kinematics.frame_inertia (B0^T M_u B0); the class's split-mass path uses it."""
    tc, q, qd = state
    ops = tc.operators
    ref = np.bincount(ops.inv, weights=tc.rotary_mass_blocks(q).ravel(), minlength=ops.nnz)
    z, _ = ops.fields(q + tc.ref, qd)
    data = tk.rotary_mass_csr_data(z[0], ops.J_m, ops.N, ops.dN, ops.wl, ops.inv, ops.nnz)
    assert relerr(data, ref) < TOL
    assert relerr(tk.rotary_mass(tc.operators, q + tc.ref), ref) < TOL
    assert relerr(tc._rotary_mass_data(q), ref) < TOL
    with pytest.raises(ValueError):
        tk.rotary_mass_csr_data(z[0][:, :2], ops.J_m, ops.N, ops.dN, ops.wl, ops.inv, ops.nnz)


def test_force_equals_the_numpy_force(state):
    tc, q, qd = state
    for v in (qd, np.zeros_like(qd)):
        ref = _numpy_lhs(tc, q, v)
        args = _args(tc, q, v)
        fr, fpe = tk.force_elements(*args, *_ops(tc))
        assert fr.shape == (tc.ne, 4, 3) and fpe.shape == (tc.ne, 4)
        assert relerr(tc.operators.gather(fr, fpe), ref) < TOL
        assert relerr(tk.gather(fr, fpe, tc.idx, tc.n), tc.operators.gather(fr, fpe)) < 1e-15
        assert relerr(tk.force_vector(*args, *_ops(tc), tc.idx, tc.n), ref) < TOL
        assert relerr(tk.coupling_force(tc.operators, q + tc.ref, v), ref) < TOL


def test_singular_frame_raises_like_the_numpy_force(state):
    tc, q, qd = state
    z, moving = tc.operators.fields(q + tc.ref, qd)
    a = z[0].copy()
    a[2, 1] = (0.0, 0.0, 1.0)                           # tangent along Z at one Gauss point
    z = (a,) + z[1:]
    with pytest.raises(ValueError, match="singular"):
        tk.force_elements(z, moving, Q_BC, Q_D, ZETA, J_M, *_ops(tc))


def test_nan_state_propagates_like_numpy(state):
    """No fastmath: a NaN iterate gives NaN forces and blocks (no exception, no garbage),
    which the class's nan_on_singular / Newton logic relies on."""
    tc, q, qd = state
    qn = q.copy()
    qn[5] = np.nan
    with np.errstate(invalid="ignore", divide="ignore"):
        assert np.isnan(_numpy_lhs(tc, qn, qd)).any()
    assert np.isnan(tk.coupling_force(tc.operators, qn + tc.ref, qd)).any()
    Ke = tk.coupling_jacobian(tc.operators, qn + tc.ref, qd, 1.0, 0.5)
    with np.errstate(invalid="ignore", divide="ignore"):
        ref = _numpy_blocks(tc, qn, qd, (1.0, 0.5))
    # the same elements are poisoned (the oracle's dense operator products spread a NaN over
    # the whole block, the kernel's sparse one over most of it); the others agree
    bad = np.isnan(ref).any(axis=(1, 2))
    assert bad.any() and np.array_equal(np.isnan(Ke).any(axis=(1, 2)), bad)
    assert relerr(Ke[~bad], ref[~bad]) < TOL


def test_kernel_jacobian_is_the_derivative_of_the_kernel_force():
    """Independent check: central differences of the kernel force (small mesh, moving)."""
    tc, q, qd = _coupling(le=LE[:3], seed=2)
    f = lambda x, v: tk.coupling_force(tc.operators, x + tc.ref, v)
    h = 1e-7
    E = h * np.eye(q.size)
    K_fd = np.column_stack([(f(q + e, qd) - f(q - e, qd)) / (2 * h) for e in E])
    D_fd = np.column_stack([(f(q, qd + e) - f(q, qd - e)) / (2 * h) for e in E])
    K = tc._csr(tk.coupling_jacobian(tc.operators, q + tc.ref, qd, 1.0, 0.0)).toarray()
    D = tc._csr(tk.coupling_jacobian(tc.operators, q + tc.ref, qd, 0.0, 1.0)).toarray()
    assert relerr(K, K_fd) < 1e-6 and relerr(D, D_fd) < 1e-6
    # the rotary-inertia part alone (tiny next to the stiffness): its own finite differences
    tr, _, _ = _coupling(Q_bc=0.0, Q_d=0.0, zeta_B=0.0, le=LE[:3], seed=2)
    g = lambda x, v: tk.coupling_force(tr.operators, x + tr.ref, v)
    K_fd = np.column_stack([(g(q + e, qd) - g(q - e, qd)) / (2 * h) for e in E])
    D_fd = np.column_stack([(g(q, qd + e) - g(q, qd - e)) / (2 * h) for e in E])
    Kr, Dr = (tr.operators.csr(tk.coupling_jacobian(tr.operators, q + tr.ref, qd, fK, fD,
                                                    csr_data=True)).toarray()
              for fK, fD in ((1.0, 0.0), (0.0, 1.0)))
    assert relerr(Kr, K_fd) < 1e-6 and relerr(Dr, D_fd) < 1e-6


def test_fields_equal_class_fields(state):
    tc, q, qd = state
    x = q + tc.ref
    for v in (qd, np.zeros_like(qd)):
        zp, mp = tc.operators.fields(x, v)
        zk, mk = tk.fields(list(x), list(v), *_tables(tc))
        assert mk == mp
        for a, b in zip(zk, zp):
            assert (a is None and b is None) or relerr(a, b) < 1e-14


def test_chart_rotation_path():
    """In a chart: rotated fields in, the operators' global_blocks / gather on the outputs,
    equal to the NumPy oracle's Jacobian and force."""
    tc, q, qd = _coupling(seed=3)
    tc.set_chart(np.radians(90.0))
    x = q + tc.ref
    z, moving = tk.fields(x, qd, *_tables(tc), R=tc.operators.R)
    zp, _ = tc.operators.fields(x, qd)
    assert all(relerr(a, b) < 1e-14 for a, b in zip(z, zp))
    args = (z, moving, tc.operators.Cbc, tc.Q_d, tc.zeta_B, tc.J_m)
    Ke = tc.operators.global_blocks(tk.jacobian_blocks(*args, 1.0, 0.5, *_ops(tc)))
    assert relerr(Ke, _numpy_blocks(tc, q, qd, (1.0, 0.5))) < TOL
    f = _numpy_lhs(tc, q, qd)
    assert relerr(tc.operators.gather(*tk.force_elements(*args, *_ops(tc))), f) < TOL
    assert relerr(tk.coupling_jacobian(tc.operators, q + tc.ref, qd, 1.0, 0.5), Ke) < TOL
    assert relerr(tk.coupling_force(tc.operators, q + tc.ref, qd), f) < TOL


def test_remeshed_operators_are_used(state):
    """Operators are read per call: after set_element_lengths the kernel follows."""
    tc, q, qd = _coupling(seed=4)
    tc.set_element_lengths(tc.le * 1.1)
    ref = _numpy_blocks(tc, q, qd, (1.0, 0.5))
    assert relerr(tk.coupling_jacobian(tc.operators, q + tc.ref, qd, 1.0, 0.5), ref) < TOL


@pytest.mark.parametrize("psi", [0.0, 70.0])
def test_callbacks_equal_the_numpy_oracle(psi):
    """The callbacks Exudyn calls (compiled) give the NumPy oracle's force and Jacobian and
    the rotary mass of the NumPy assembly (rotary_mass_blocks), also in a chart."""
    tc, q, qd = _coupling(seed=5)
    tc.set_chart(np.radians(psi))
    M = tc._csr(tc.rotary_mass_blocks(q))
    assert relerr(tc.uf_force(None, 0.0, 0, list(q), list(qd)), -_numpy_lhs(tc, q, qd)) < TOL
    J = tc.uf_jacobian(None, 0.0, 0, list(q), list(qd), 0.7, 0.3).toarray()
    assert relerr(J, tc._csr(_numpy_blocks(tc, q, qd, (0.7, 0.3))).toarray()) < TOL
    assert relerr(tc.rotary_mass_matrix(q).toarray(), M.toarray()) < TOL
    assert relerr(tc.rotary_inertia(q, qd), M @ qd) < TOL
    if psi:
        with pytest.raises(ValueError, match="chart"):
            tk.rotary_mass(tc.operators, q + tc.ref)
