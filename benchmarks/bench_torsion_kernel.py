"""Milliseconds per call of the torsion object's callbacks: TorsionCoupling's NumPy paths vs the
compiled kernels of plugin/torsion_kernel.py, on the paper case (Table 2 mesh, 421 elements,
5 Gauss points) in its static U-loop with a moving state.

    python benchmarks/bench_torsion_kernel.py [--repeat 40] [--speed 6] [--no-cold]

State: the hoist's static equilibrium (plugin.run.build_hoist(Scenario.paper()): a static
solve of some seconds), rates of the rope material running along itself at --speed m/s
(r_dot = v r', r'_dot = v dr'/ds, phi_dot = v phi', phi'_dot = v dphi'/ds: every damping and
rotary-inertia term is active) plus a seeded random part (0.05 m/s); the static case q_t = 0
too. Timings: time.perf_counter around each call, one warm-up call, then --repeat calls;
median (and min) in ms. Lists in where Exudyn passes lists (uf_force, uf_jacobian and their
kernel equivalents). "kernel" rows use the class's _fields (Python) and the compiled blocks;
"all compiled" rows use torsion_kernel.fields too. Compile time: first call in this process
(loads the on-disk cache if there is one) and, unless --no-cold, a cold compile in a
subprocess with an empty NUMBA_CACHE_DIR.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy.sparse as sp

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)            # the working tree, not an installed copy

from exuhoist.plugin import torsion_kernel as tk  # noqa: E402
from exuhoist.plugin.run import build_hoist  # noqa: E402
from exuhoist.scenario import Scenario  # noqa: E402

COLD = r"""
import time, numpy as np
t0 = time.perf_counter()
from exuhoist.plugin import torsion_kernel as tk
from exuhoist.plugin.balance_rope import TorsionCoupling
t1 = time.perf_counter()
le = np.array([0.5, 0.3, 0.8]); nn = le.size + 1
s = np.concatenate([[0.0], np.cumsum(le)])
X = np.zeros((nn, 8)); X[:, 0], X[:, 1] = np.sin(s), 1 - np.cos(s)
X[:, 4], X[:, 5] = np.cos(s), np.sin(s)
X[:, 3], X[:, 7] = 0.1 * s, 0.1
tc = TorsionCoupling(le, np.zeros(8 * nn), 2e5, 3e3, 1e-3, 0.01)
from exuhoist.plugin.cable import ancf16_permutation
q = np.empty(8 * nn); q[ancf16_permutation(nn)] = X.ravel()
qt = np.random.default_rng(0).standard_normal(q.size)
out = {}
for name, f in (("jacobian", lambda: tk.coupling_jacobian(tc, q, qt, 1.0, 0.5, csr_data=True)),
                ("force", lambda: tk.coupling_force(tc, q, qt)),
                ("fields", lambda: tk.fields(q, qt, tc.idx, tc._N, tc._dN, tc._ddN))):
    t = time.perf_counter(); f(); out[name] = time.perf_counter() - t
print("import %.2f" % (t1 - t0), " ".join("%s %.2f" % kv for kv in out.items()))
"""


def timeit(f, repeat):
    f()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(ts)), 1e3 * float(np.min(ts))


def relerr(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def moving_rates(br, mbs, speed, rng):
    """Object-local q_t: the material running along the rope at ``speed`` + a random part."""
    tc = br.coupling
    X = br.coordinates(mbs)
    s = br.node_s
    V = np.zeros_like(X)
    V[:, 0:3] = speed * X[:, 4:7]
    V[:, 4:7] = speed * np.gradient(X[:, 4:7], s, axis=0)
    V[:, 3] = speed * X[:, 7]
    V[:, 7] = speed * np.gradient(X[:, 7], s)
    V += 0.05 * rng.standard_normal(V.shape)
    qt = np.empty(tc.n)
    qt[tc.perm] = V.ravel()
    return qt


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=40)
    ap.add_argument("--speed", type=float, default=6.0)
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-compile subprocess")
    a = ap.parse_args()
    if not tk.AVAILABLE:
        sys.exit("numba is not installed: pip install numba")
    t0 = time.perf_counter()
    SC, mbs, items = build_hoist(Scenario.paper())
    br = items.balance_rope
    tc = br.coupling
    print(f"paper case built in {time.perf_counter() - t0:.1f} s: {tc.ne} elements x "
          f"{tc.xi.size} Gauss points, n = {tc.n}, nnz = {tc.nnz}; jacobian_format "
          f"{tc.jacobian_format}, chart rotation: {getattr(tc, '_R', None) is not None}")
    q = np.asarray(br.object_coordinates(mbs), float)
    qt = moving_rates(br, mbs, a.speed, np.random.default_rng(0))
    fK, fD = 1.0, 0.37
    Cbc = tc.coupling_factor * tc.Q_bc
    pars = (Cbc, tc.Q_d, tc.zeta_B, tc.J_m)
    ops = (tc._N, tc._dN, tc._ddN, tc.wl)

    # ---- compile / cache-load time (first calls in this process)
    z, mv = tc._fields(q + tc.ref, qt)
    first = {}
    for name, f in (("jacobian", lambda: tk.jacobian_csr_data(z, mv, *pars, fK, fD, *ops,
                                                              tc._inv, tc.nnz)),
                    ("blocks", lambda: tk.jacobian_blocks(z, mv, *pars, fK, fD, *ops)),
                    ("force", lambda: tk.force_elements(z, mv, *pars, *ops)),
                    ("gather", lambda: tk.gather(*tk.force_elements(z, mv, *pars, *ops),
                                                 tc.idx, tc.n)),
                    ("fields", lambda: tk.fields(q + tc.ref, qt, tc.idx, tc._N, tc._dN,
                                                 tc._ddN))):
        t = time.perf_counter()
        f()
        first[name] = time.perf_counter() - t
    print("first calls in this process (compile or cache load) [s]: "
          + ", ".join(f"{k} {v:.2f}" for k, v in first.items()))
    if not a.no_cold:
        with tempfile.TemporaryDirectory() as d:
            env = dict(os.environ, NUMBA_CACHE_DIR=d)
            env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
            for label in ("cold compile (empty cache)", "warm (cache written above)"):
                out = subprocess.run([sys.executable, "-c", COLD], env=env, capture_output=True,
                                     text=True, check=True).stdout.strip()
                print(f"  subprocess, {label} [s]: {out}")

    # ---- accuracy (same state as timed)
    for label, v in (("moving", qt), ("static", np.zeros_like(qt))):
        zz, m = tc._fields(q + tc.ref, v)
        Kref = tc.lhs_jacobians_fast(q, v, (fK, fD))
        Kk = tk.jacobian_blocks(zz, m, *pars, fK, fD, *ops)
        fref = tc.lhs(q, v)
        fk = tc._gather(*tk.force_elements(zz, m, *pars, *ops))
        print(f"accuracy {label}: blocks rel. err {relerr(Kk, Kref):.1e} (of max |K| "
              f"{np.abs(Kref).max():.2e}), force rel. err {relerr(fk, fref):.1e}")

    # ---- timings
    ql, qtl, zl = list(q), list(qt), list(np.zeros_like(qt))

    def csr(data):
        return sp.csr_matrix((data, tc._indices, tc._indptr), shape=(tc.n, tc.n))

    def kern_uf_jacobian(qq, vv):
        """what uf_jacobian would do (rotation-free): class _fields + fused CSR kernel"""
        zz, m = tc._fields(np.asarray(qq, float) + tc.ref, np.asarray(vv, float))
        return csr(tk.jacobian_csr_data(zz, m, *pars, fK, fD, *ops, tc._inv, tc.nnz))

    def kern_uf_jacobian_all(qq, vv):
        zz, m = tk.fields(np.asarray(qq, float) + tc.ref, vv, tc.idx, tc._N, tc._dN, tc._ddN)
        return csr(tk.jacobian_csr_data(zz, m, *pars, fK, fD, *ops, tc._inv, tc.nnz))

    def kern_blocks_scatter(qq, vv):
        """rotation-ready path: blocks, (class _blocks), separate scatter"""
        zz, m = tc._fields(np.asarray(qq, float) + tc.ref, np.asarray(vv, float))
        Ke = tk.jacobian_blocks(zz, m, *pars, fK, fD, *ops)
        if hasattr(tc, "_blocks"):
            Ke = tc._blocks(Ke)
        return csr(tk.scatter_csr(Ke, tc._inv, tc.nnz))

    def kern_uf_force(qq, vv):
        zz, m = tc._fields(np.asarray(qq, float) + tc.ref, np.asarray(vv, float))
        return -tc._gather(*tk.force_elements(zz, m, *pars, *ops))

    def kern_uf_force_all(qq, vv):
        zz, m = tk.fields(np.asarray(qq, float) + tc.ref, vv, tc.idx, tc._N, tc._dN, tc._ddN)
        return -tk.force_vector(zz, m, *pars, *ops, tc.idx, tc.n)

    # the full callback replacements agree with the callbacks
    assert relerr(kern_uf_jacobian(ql, qtl).toarray(),
                  tc.uf_jacobian(mbs, 0.0, 0, ql, qtl, fK, fD).toarray()) < 1e-10
    assert relerr(kern_uf_force_all(ql, qtl), tc.uf_force(mbs, 0.0, 0, ql, qtl)) < 1e-10

    rows = []
    R = a.repeat
    for state, vl, va in (("moving", qtl, qt), ("static", zl, np.zeros_like(qt))):
        zz, m = tc._fields(q + tc.ref, va)
        x = q + tc.ref
        base_uf = timeit(lambda: tc.uf_jacobian(mbs, 0.0, 0, ql, vl, fK, fD), R)
        base_fast = timeit(lambda: tc.lhs_jacobians_fast(q, va, (fK, fD)), R)
        rows += [
            (state, "Jacobian", "uf_jacobian (current, lists in, CSR out)", base_uf, None),
            (state, "Jacobian", "lhs_jacobians_fast (current, blocks)", base_fast, None),
            (state, "Jacobian", "kernel jacobian_blocks alone (fields given)",
             timeit(lambda: tk.jacobian_blocks(zz, m, *pars, fK, fD, *ops), R), base_fast),
            (state, "Jacobian", "kernel jacobian_csr_data alone (fields given)",
             timeit(lambda: tk.jacobian_csr_data(zz, m, *pars, fK, fD, *ops, tc._inv, tc.nnz),
                    R), None),
            (state, "Jacobian", "kernel uf_jacobian: _fields + csr_data + csr_matrix",
             timeit(lambda: kern_uf_jacobian(ql, vl), R), base_uf),
            (state, "Jacobian", "kernel uf_jacobian, all compiled (tk.fields)",
             timeit(lambda: kern_uf_jacobian_all(ql, vl), R), base_uf),
            (state, "Jacobian", "kernel blocks + _blocks + scatter_csr + csr_matrix",
             timeit(lambda: kern_blocks_scatter(ql, vl), R), base_uf),
            (state, "fields", "TorsionCoupling._fields (arrays in)",
             timeit(lambda: tc._fields(x, va), R), None),
            (state, "fields", "torsion_kernel.fields (arrays in)",
             timeit(lambda: tk.fields(x, va, tc.idx, tc._N, tc._dN, tc._ddN), R), None),
        ]
        base_uff = timeit(lambda: tc.uf_force(mbs, 0.0, 0, ql, vl), R)
        base_lhs = timeit(lambda: tc.lhs(q, va), R)
        rows += [
            (state, "force", "uf_force (current, lists in)", base_uff, None),
            (state, "force", "lhs (current)", base_lhs, None),
            (state, "force", "kernel force_elements alone (fields given)",
             timeit(lambda: tk.force_elements(zz, m, *pars, *ops), R), None),
            (state, "force", "kernel uf_force: _fields + force_elements + _gather",
             timeit(lambda: kern_uf_force(ql, vl), R), base_uff),
            (state, "force", "kernel uf_force, all compiled (fields + force_vector)",
             timeit(lambda: kern_uf_force_all(ql, vl), R), base_uff),
        ]
    conv = timeit(lambda: (np.asarray(ql, float), np.asarray(qtl, float)), R)
    csr_t = timeit(lambda: csr(np.ones(tc.nnz)), R)
    print(f"\nms per call, median (min) of {R}; ratio = current callback / kernel row "
          f"(same inputs)")
    for state, grp, label, (med, mn), base in rows:
        ratio = f"  x{base[0] / med:5.1f}" if base is not None else ""
        print(f"  {state:7s} {grp:8s} {label:58s} {med:7.3f} ({mn:6.3f}){ratio}")
    print(f"  overheads: two lists -> arrays {conv[0]:.3f} ms, scipy csr_matrix from data "
          f"{csr_t[0]:.3f} ms")
    if hasattr(tc, "set_chart"):
        tc.set_chart(np.radians(90.0))
        try:
            t_rot = timeit(lambda: kern_blocks_scatter(ql, qtl), R)
            t_cls = timeit(lambda: tc.uf_jacobian(mbs, 0.0, 0, ql, qtl, fK, fD), R)
            print(f"  with chart psi = 90 deg (moving): uf_jacobian {t_cls[0]:.3f} ms, kernel "
                  f"blocks + _blocks + scatter {t_rot[0]:.3f} ms (x{t_cls[0] / t_rot[0]:.1f})")
        finally:
            tc.set_chart(0.0)


if __name__ == "__main__":
    main()
