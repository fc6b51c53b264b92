"""Tests of the compiled torsion-object kernels (plugin/torsion_kernel.py).

Truths: TorsionCoupling's NumPy paths (``lhs_jacobians_fast``, ``lhs``, ``_fields``,
``_csr``), each part of the physics checked on its own scale (coupling, torsion, damping,
rotary inertia), and central differences of the kernel's own force (Jacobian consistency).
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")
pytest.importorskip("exudyn")

from exuhoist.plugin import torsion_kernel as tk  # noqa: E402
from exuhoist.plugin.balance_rope import TorsionCoupling  # noqa: E402
from rope_states import bent_twisted_chain  # noqa: E402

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
    z, moving = tc._fields(q + tc.ref, qd)
    return (z, moving, tc.coupling_factor * tc.Q_bc, tc.Q_d, tc.zeta_B, tc.J_m)


def _ops(tc):
    return tc._N, tc._dN, tc._ddN, tc.wl


def test_jacobian_blocks_equal_lhs_jacobians_fast(state):
    tc, q, qd = state
    for v in (qd, np.zeros_like(qd)):
        args = _args(tc, q, v)
        assert args[1] == bool(np.any(v))
        for fK, fD in ((1.0, 0.0), (0.0, 1.0), (0.7, -0.3)):
            ref = tc.lhs_jacobians_fast(q, v, (fK, fD))
            Ke = tk.jacobian_blocks(*args[:6], fK, fD, *_ops(tc))
            assert Ke.shape == (tc.ne, 16, 16)
            assert relerr(Ke, ref) < TOL, (fK, fD, relerr(Ke, ref))
    # the pre-allocated output is filled in place
    out = np.full((tc.ne, 16, 16), np.nan)
    Ke = tk.jacobian_blocks(*_args(tc, q, qd), 1.0, 0.5, *_ops(tc), out=out)
    assert Ke is out and relerr(out, tc.lhs_jacobians_fast(q, qd, (1.0, 0.5))) < TOL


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
        ref = tc.lhs_jacobians_fast(q, qd, (fK, fD))
        if not np.abs(ref).max():
            continue                               # D of a damping-free, inertia-free part
        assert relerr(tk.jacobian_blocks(*args, fK, fD, *_ops(tc)), ref) < TOL
    f = tc.lhs(q, qd)
    assert relerr(tk.coupling_force(tc, q, qd), f) < TOL
    if part == "damping":                          # the damping part alone, on its scale
        tc0, _, _ = _coupling(seed=1, **dict(kw, zeta_B=0.0))
        for fK, fD in ((1.0, 0.0), (0.0, 1.0)):
            d_ref = tc.lhs_jacobians_fast(q, qd, (fK, fD)) - tc0.lhs_jacobians_fast(q, qd, (fK, fD))
            d_k = (tk.jacobian_blocks(*args, fK, fD, *_ops(tc))
                   - tk.jacobian_blocks(*_args(tc0, q, qd), fK, fD, *_ops(tc0)))
            assert relerr(d_k, d_ref) < 1e-8


def test_csr_data_and_scatter_equal_the_class_assembly(state):
    tc, q, qd = state
    Ke = tc.lhs_jacobians_fast(q, qd, (1.0, 0.5))
    ref = np.bincount(tc._inv, weights=Ke.ravel(), minlength=tc.nnz)
    data = tk.jacobian_csr_data(*_args(tc, q, qd), 1.0, 0.5, *_ops(tc), tc._inv, tc.nnz)
    assert data.shape == (tc.nnz,) and relerr(data, ref) < TOL
    Kk = tk.jacobian_blocks(*_args(tc, q, qd), 1.0, 0.5, *_ops(tc))
    assert np.array_equal(tk.scatter_csr(Kk, tc._inv, tc.nnz),
                          np.bincount(tc._inv, weights=Kk.ravel(), minlength=tc.nnz))
    assert np.array_equal(data, tk.scatter_csr(Kk, tc._inv, tc.nnz))   # the same sums
    J = tc.uf_jacobian(None, 0.0, 0, list(q), list(qd), 1.0, 0.5)
    import scipy.sparse as sp
    Jk = sp.csr_matrix((data, tc._indices, tc._indptr), shape=(tc.n, tc.n))
    assert relerr(Jk.toarray(), J.toarray()) < TOL
    with pytest.raises(ValueError):
        tk.jacobian_csr_data(*_args(tc, q, qd), 1.0, 0.5, *_ops(tc), tc._inv[:-1], tc.nnz)


def test_rotary_mass_equals_class_blocks(state):
    """The compiled M_rot (Eq. 12/22) against the class's NumPy assembly of
    kinematics.frame_inertia (B0^T M_u B0); the class's split-mass path uses it."""
    tc, q, qd = state
    ref = np.bincount(tc._inv, weights=tc.rotary_mass_blocks(q).ravel(), minlength=tc.nnz)
    z, _ = tc._fields(q + tc.ref, qd)
    data = tk.rotary_mass_csr_data(z[0], tc.J_m, tc._N, tc._dN, tc.wl, tc._inv, tc.nnz)
    assert relerr(data, ref) < TOL
    assert relerr(tc._rotary_mass_data(q), ref) < TOL
    with pytest.raises(ValueError):
        tk.rotary_mass_csr_data(z[0][:, :2], tc.J_m, tc._N, tc._dN, tc.wl, tc._inv, tc.nnz)


def test_force_equals_lhs(state):
    tc, q, qd = state
    for v in (qd, np.zeros_like(qd)):
        ref = tc.lhs(q, v)
        args = _args(tc, q, v)
        fr, fpe = tk.force_elements(*args, *_ops(tc))
        assert fr.shape == (tc.ne, 4, 3) and fpe.shape == (tc.ne, 4)
        assert relerr(tc._gather(fr, fpe), ref) < TOL
        assert relerr(tk.gather(fr, fpe, tc.idx, tc.n), tc._gather(fr, fpe)) < 1e-15
        assert relerr(tk.force_vector(*args, *_ops(tc), tc.idx, tc.n), ref) < TOL
        assert relerr(tk.coupling_force(tc, q, v), ref) < TOL


def test_singular_frame_raises_like_lhs(state):
    tc, q, qd = state
    z, moving = tc._fields(q + tc.ref, qd)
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
        assert np.isnan(tc.lhs(qn, qd)).any()
    assert np.isnan(tk.coupling_force(tc, qn, qd)).any()
    Ke = tk.coupling_jacobian(tc, qn, qd, 1.0, 0.5)
    with np.errstate(invalid="ignore", divide="ignore"):
        ref = tc.lhs_jacobians_fast(qn, qd, (1.0, 0.5))
    # the same elements are poisoned (the class's dense operator products spread a NaN over
    # the whole block, the kernel's sparse one over most of it); the others agree
    bad = np.isnan(ref).any(axis=(1, 2))
    assert bad.any() and np.array_equal(np.isnan(Ke).any(axis=(1, 2)), bad)
    assert relerr(Ke[~bad], ref[~bad]) < TOL


def test_kernel_jacobian_is_the_derivative_of_the_kernel_force():
    """Independent check: central differences of the kernel force (small mesh, moving)."""
    tc, q, qd = _coupling(le=LE[:3], seed=2)
    f = lambda x, v: tk.coupling_force(tc, x, v)
    h = 1e-7
    E = h * np.eye(q.size)
    K_fd = np.column_stack([(f(q + e, qd) - f(q - e, qd)) / (2 * h) for e in E])
    D_fd = np.column_stack([(f(q, qd + e) - f(q, qd - e)) / (2 * h) for e in E])
    K = tc._csr(tk.coupling_jacobian(tc, q, qd, 1.0, 0.0)).toarray()
    D = tc._csr(tk.coupling_jacobian(tc, q, qd, 0.0, 1.0)).toarray()
    assert relerr(K, K_fd) < 1e-6 and relerr(D, D_fd) < 1e-6
    # the rotary-inertia part alone (tiny next to the stiffness): its own finite differences
    tr, _, _ = _coupling(Q_bc=0.0, Q_d=0.0, zeta_B=0.0, le=LE[:3], seed=2)
    g = lambda x, v: tk.coupling_force(tr, x, v)
    K_fd = np.column_stack([(g(q + e, qd) - g(q - e, qd)) / (2 * h) for e in E])
    D_fd = np.column_stack([(g(q, qd + e) - g(q, qd - e)) / (2 * h) for e in E])
    assert relerr(tr._csr(tk.coupling_jacobian(tr, q, qd, 1.0, 0.0)).toarray(), K_fd) < 1e-6
    assert relerr(tr._csr(tk.coupling_jacobian(tr, q, qd, 0.0, 1.0)).toarray(), D_fd) < 1e-6


def test_fields_equal_class_fields(state):
    tc, q, qd = state
    x = q + tc.ref
    for v in (qd, np.zeros_like(qd)):
        zp, mp = tc._fields(x, v)
        zk, mk = tk.fields(list(x), list(v), tc.idx, tc._N, tc._dN, tc._ddN)
        assert mk == mp
        for a, b in zip(zk, zp):
            assert (a is None and b is None) or relerr(a, b) < 1e-14


def test_chart_rotation_path():
    """With the class's chart rotation (if it has one): rotated fields in, the class's
    _blocks / _gather on the outputs, equal to its own fast Jacobian and force."""
    tc, q, qd = _coupling(seed=3)
    if not hasattr(tc, "set_chart"):
        pytest.skip("TorsionCoupling has no chart rotation")
    tc.set_chart(np.radians(90.0))
    x = q + tc.ref
    z, moving = tk.fields(x, qd, tc.idx, tc._N, tc._dN, tc._ddN, R=tc._R)
    zp, _ = tc._fields(x, qd)
    assert all(relerr(a, b) < 1e-14 for a, b in zip(z, zp))
    args = (z, moving, tc.coupling_factor * tc.Q_bc, tc.Q_d, tc.zeta_B, tc.J_m)
    Ke = tc._blocks(tk.jacobian_blocks(*args, 1.0, 0.5, *_ops(tc)))
    assert relerr(Ke, tc.lhs_jacobians_fast(q, qd, (1.0, 0.5))) < TOL
    assert relerr(tc._gather(*tk.force_elements(*args, *_ops(tc))), tc.lhs(q, qd)) < TOL
    assert relerr(tk.coupling_jacobian(tc, q, qd, 1.0, 0.5), Ke) < TOL
    assert relerr(tk.coupling_force(tc, q, qd), tc.lhs(q, qd)) < TOL


def test_remeshed_operators_are_used(state):
    """Operators are read per call: after set_element_lengths the kernel follows."""
    tc, q, qd = _coupling(seed=4)
    tc.set_element_lengths(tc.le * 1.1)
    ref = tc.lhs_jacobians_fast(q, qd, (1.0, 0.5))
    assert relerr(tk.coupling_jacobian(tc, q, qd, 1.0, 0.5), ref) < TOL


def test_without_numba_functions_raise_import_error(monkeypatch, state):
    tc, q, qd = state
    monkeypatch.setattr(tk, "AVAILABLE", False)
    with pytest.raises(ImportError, match="numba"):
        tk.jacobian_blocks(*_args(tc, q, qd), 1.0, 0.0, *_ops(tc))
    with pytest.raises(ImportError):
        tk.force_elements(*_args(tc, q, qd), *_ops(tc))


def test_module_imports_without_numba():
    code = ("import sys\n"
            "class Block:\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name == 'numba' or name.startswith('numba.'):\n"
            "            raise ImportError('blocked')\n"
            "sys.meta_path.insert(0, Block())\n"
            "from exuhoist.plugin import torsion_kernel as tk\n"
            "print(tk.AVAILABLE)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).resolve().parents[1]).stdout
    assert out.split() == ["False"]
